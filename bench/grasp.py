"""Benchmark of the bin-picking objective: CPU cost of one evaluation on every part of the
object library (the speed target: median <= 2.5 s, max <= 5 s), where the time goes, and the
scores of a few parameter settings (does the landscape respond to tuning?).

Run from the package root with a Python that has numpy and pybullet:

    /usr/bin/python3 bench/grasp.py                  # per-part table over the whole library
    /usr/bin/python3 bench/grasp.py --profile        # the same with the CPU per phase
    /usr/bin/python3 bench/grasp.py --landscape      # scores of hand-picked settings
    /usr/bin/python3 bench/grasp.py --parallel       # trials per second, 1 and 2 processes
    /usr/bin/python3 bench/grasp.py --set solver_iterations=15   # another fidelity
    /usr/bin/python3 bench/grasp.py --quick          # a smoke run

Parts: the library (inst/extdata/objects) or the OBJ files of --objects; --generated uses
simple meshes written to a temporary folder (box, cube, plate, lying cylinder, tube,
L-bracket). Results are printed as markdown and written to bench/results/grasp.json.
"""

import argparse
import json
import multiprocessing
import os
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "inst", "python"))
sys.path.insert(0, os.path.join(ROOT, "tests", "python"))

from dcf import binpick, planner  # noqa: E402

# Hand-picked settings: the centre of the default box, a setting that suits mid-sized parts,
# and moves of single parameters away from it.
TUNED = {"p1": 0.0, "p2": 12.0, "p3": 60.0, "p4": 18.0, "p5": 20.0, "p6": 30.0, "p7": 100.0,
         "p8": 14.0, "p9": 3.0}
SETTINGS = {
    "centre": planner.default_params(),
    "tuned": TUNED,
    "narrow p3=30": dict(TUNED, p3=30.0),
    "wide p3=95": dict(TUNED, p3=95.0),
    "shallow p2=5": dict(TUNED, p2=5.0),
    "p1=20": dict(TUNED, p1=20.0),
    "p4=6": dict(TUNED, p4=6.0),
    "p5=5": dict(TUNED, p5=5.0),
    "p6=5": dict(TUNED, p6=5.0),
    "p7=250": dict(TUNED, p7=250.0),
    "p8=5": dict(TUNED, p8=5.0),
    "p9=10": dict(TUNED, p9=10.0),
}


def generated_parts(folder):
    import meshes
    parts = {
        "box": meshes.box(0.06, 0.035, 0.025),
        "cube": meshes.box(0.03, 0.03, 0.03),
        "plate": meshes.box(0.08, 0.05, 0.008),
        "cylinder": meshes.cylinder(0.015, 0.08),
        "tube": meshes.tube(0.03, 0.024, 0.03),
        "bracket": meshes.l_bracket(0.07, 0.07, 0.012, 0.025),
    }
    return {name: meshes.write_obj(os.path.join(folder, name + ".obj"), *mesh)
            for name, mesh in parts.items()}


def library_parts(folder, limit):
    files = sorted(f for f in os.listdir(folder) if f.endswith(".obj"))[:limit]
    return {os.path.splitext(f)[0]: os.path.join(folder, f) for f in files}


def one(job):
    """Worker: one evaluation in this process's own pybullet client."""
    path, params, seed, trials, cache, settings = job
    start = time.perf_counter()
    r = binpick.evaluate(path, params, trials=trials, seed=seed, cache_dir=cache, **settings)
    return {"score": r["score"], "cpu": r["cpu_seconds"], "wall": time.perf_counter() - start,
            "steps": r["steps"], "stages": [t["stage"] for t in r["trials"]]}


def timing(parts, trials, repeats, cache, settings):
    """Seconds per evaluation and trials per second, sequentially and on two processes."""
    rows = []
    for name, path in parts.items():
        jobs = [(path, TUNED, 100 + i, trials, cache, settings) for i in range(repeats)]
        one(jobs[0])  # warm the V-HACD cache outside the timing
        start = time.perf_counter()
        seq = [one(j) for j in jobs]
        wall1 = time.perf_counter() - start
        ctx = multiprocessing.get_context("spawn")
        with ctx.Pool(2) as pool:
            pool.map(one, jobs[:2])  # start both workers before timing
            start = time.perf_counter()
            # The same evaluations twice, one copy per worker: the work is identical.
            pool.map(one, jobs + jobs, chunksize=1)
            wall2 = time.perf_counter() - start
        rows.append({
            "part": name, "evaluations": repeats, "trials": trials,
            "cpu_per_eval": float(np.mean([r["cpu"] for r in seq])),
            "wall_per_eval_1p": wall1 / repeats,
            "trials_per_s_1p": repeats * trials / wall1,
            "trials_per_s_2p": 2 * repeats * trials / wall2,
            "steps_per_eval": float(np.mean([r["steps"] for r in seq])),
        })
    return rows


def landscape(parts, trials, seeds, cache, settings, processes):
    jobs, keys = [], []
    for name, path in parts.items():
        for label, params in SETTINGS.items():
            for seed in seeds:
                jobs.append((path, params, seed, trials, cache, settings))
                keys.append((name, label))
    if processes > 1:
        with multiprocessing.get_context("spawn").Pool(processes) as pool:
            results = pool.map(one, jobs, chunksize=1)
    else:
        results = [one(j) for j in jobs]
    table = {}
    for (name, label), r in zip(keys, results):
        table.setdefault(name, {}).setdefault(label, []).append(r["score"])
    return table


PHASES = ["heap", "plan", "approach", "close", "lift", "carry", "refill"]


def library_cost(parts, trials, seeds, cache, settings, profile):
    """Per part: CPU seconds of each evaluation of ``tuned`` (one per seed), its score and, with
    ``profile``, the CPU seconds and steps per phase summed over the evaluations."""
    rows = []
    for name, path in parts.items():
        part = binpick.prepare(path, cache_dir=cache, **settings)
        runs = [binpick.evaluate(path, TUNED, trials=trials, seed=seed, cache_dir=cache,
                                 **settings) for seed in seeds]
        row = {"part": name, "hulls": part.n_hulls,
               "cpu": [r["cpu_seconds"] for r in runs], "score": [r["score"] for r in runs],
               "steps": [r["steps"] for r in runs],
               "contacts": [r["heap_contacts"] for r in runs]}
        if profile:
            row["profile"] = {ph: [sum(r["profile"].get(ph, [0, 0])[0] for r in runs),
                                   sum(r["profile"].get(ph, [0, 0])[1] for r in runs)]
                              for ph in PHASES}
        rows.append(row)
        print("  %-20s %5.2f s  %3.0f %%" % (name, np.mean(row["cpu"]), np.mean(row["score"])),
              file=sys.stderr, flush=True)
    return rows


def cost_markdown(rows, profile):
    head = ("| part | hulls | heap contacts | CPU s / eval (mean) | max | score % (mean) | "
            "steps / eval |")
    sep = "|---|---:|---:|---:|---:|---:|---:|"
    if profile:
        head += "".join(" %s |" % ph for ph in PHASES)
        sep += "---:|" * len(PHASES)
    lines = [head, sep]
    for r in rows:
        line = "| %s | %d | %.0f | %.2f | %.2f | %.0f | %.0f |" % (
            r["part"], r["hulls"], np.mean(r["contacts"]), np.mean(r["cpu"]), np.max(r["cpu"]), np.mean(r["score"]),
            np.mean(r["steps"]))
        if profile:
            total = sum(v[0] for v in r["profile"].values()) or 1.0
            line += "".join(" %.0f %% |" % (100 * r["profile"][ph][0] / total) for ph in PHASES)
        lines.append(line)
    per_part = [np.mean(r["cpu"]) for r in rows]
    lines += ["", "Over %d parts: median %.2f s, max %.2f s (%s) of CPU per evaluation; "
              "mean score %.1f %%." % (len(rows), np.median(per_part), np.max(per_part),
                                       rows[int(np.argmax(per_part))]["part"],
                                       np.mean([np.mean(r["score"]) for r in rows]))]
    return "\n".join(lines)


def markdown(times, table):
    lines = ["| part | CPU s / eval | wall s / eval (1 proc) | trials/s (1 proc) | "
             "trials/s (2 procs) | steps / eval |", "|---|---|---|---|---|---|"] if times else []
    for r in times:
        lines.append("| %s | %.2f | %.2f | %.1f | %.1f | %.0f |" % (
            r["part"], r["cpu_per_eval"], r["wall_per_eval_1p"], r["trials_per_s_1p"],
            r["trials_per_s_2p"], r["steps_per_eval"]))
    if not table:
        return "\n".join(lines)
    labels = list(SETTINGS)
    lines += ["", "Mean score (%) over the seeds (the same seeds for every setting):", "",
              "| setting | " + " | ".join(table) + " |", "|---" * (len(table) + 1) + "|"]
    for label in labels:
        lines.append("| %s | " % label + " | ".join(
            "%.0f" % np.mean(table[name][label]) for name in table) + " |")
    return "\n".join(lines)


def parse_settings(items):
    out = {}
    for item in items or []:
        key, value = item.split("=", 1)
        out[key] = float(value) if "." in value or "e" in value else int(value)
    return binpick.fidelity(**out) and out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--objects", default=os.path.join(ROOT, "inst", "extdata", "objects"),
                    help="folder of mesh files (default: the library)")
    ap.add_argument("--generated", action="store_true", help="generated parts instead")
    ap.add_argument("--limit", type=int, default=100, help="most parts taken")
    ap.add_argument("--trials", type=int, default=15)
    ap.add_argument("--seeds", type=int, default=3, help="evaluations (seeds) per part")
    ap.add_argument("--profile", action="store_true", help="CPU per phase")
    ap.add_argument("--landscape", action="store_true", help="scores of hand-picked settings")
    ap.add_argument("--parallel", action="store_true", help="1 and 2 processes (3 parts)")
    ap.add_argument("--processes", type=int, default=2, help="workers for the landscape")
    ap.add_argument("--set", action="append", metavar="NAME=VALUE",
                    help="a fidelity setting (repeatable)")
    ap.add_argument("--quick", action="store_true", help="2 parts, 3 trials, 1 seed")
    ap.add_argument("--out", default=os.path.join(ROOT, "bench", "results", "grasp.json"))
    args = ap.parse_args()
    if not binpick.has_pybullet():
        sys.exit("pybullet is needed for this benchmark")
    settings = parse_settings(args.set)
    tmp = tempfile.mkdtemp(prefix="dcf-bench-")
    cache = os.path.join(tmp, "cache")
    parts = generated_parts(tmp) if args.generated else library_parts(args.objects, args.limit)
    trials, seeds = args.trials, list(range(1, args.seeds + 1))
    if args.quick:
        parts = dict(list(parts.items())[:2])
        trials, seeds = 3, [1]
    out = {"fidelity": binpick.fidelity(**settings), "trials": trials, "seeds": seeds,
           "cpus": os.cpu_count()}
    if args.landscape:
        table = landscape(parts, trials, seeds, cache, settings, args.processes)
        print(markdown([], table))
        out["landscape"] = table
    elif args.parallel:
        times = timing(dict(list(parts.items())[::2][:3]), trials, len(seeds), cache, settings)
        print(markdown(times, {}))
        out["timing"] = times
    else:
        rows = library_cost(parts, trials, seeds, cache, settings, args.profile)
        print(cost_markdown(rows, args.profile))
        out["cost"] = rows
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
