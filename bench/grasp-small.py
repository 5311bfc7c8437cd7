"""Benchmark of the look at small parts (``dcf.binpick.view_problem``, run by ``check_part``
before any evaluation): what it costs beside one evaluation, and whether the scales it refuses
and warns of are honest, i.e. what real evaluations score there.

Run from the package root with a Python that has numpy and pybullet:

    /usr/bin/python3 bench/grasp-small.py --cost       # the look's cost beside an evaluation's
    /usr/bin/python3 bench/grasp-small.py --boundary   # the scales it refuses, warns of, passes,
                                                       # and evaluations at 10 and 11 mm and
                                                       # on either side of both boundaries
    /usr/bin/python3 bench/grasp-small.py --boundary --objects ring_thick mug_tall

Parts: the library (inst/extdata/objects). Evaluations use three settings that suit small
parts (narrow openings, the most permissive edge, layer, area and clearance bounds) and two
seeds, 15 trials each. Results are printed as markdown and written to
bench/results/grasp-small.json (each mode replaces its own part).
"""

import argparse
import glob
import json
import os
import shutil
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "inst", "python"))

from dcf import binpick, mesh  # noqa: E402

SMALL = {"p1": 0.0, "p2": 5.0, "p3": 30.0, "p4": 30.0, "p5": 5.0, "p6": 40.0, "p7": 30.0,
         "p8": 5.0, "p9": 3.0}
SETTINGS = {"small": SMALL, "deeper": dict(SMALL, p2=8.0, p3=45.0),
            "narrow": dict(SMALL, p3=22.0, p9=10.0)}
TUNED = {"p1": 0.0, "p2": 12.0, "p3": 60.0, "p4": 18.0, "p5": 20.0, "p6": 30.0, "p7": 100.0,
         "p8": 14.0, "p9": 3.0}
SEEDS = (1, 2)


def library(names):
    paths = sorted(glob.glob(os.path.join(ROOT, "inst", "extdata", "objects", "*.obj")))
    if names:
        paths = [p for p in paths if os.path.basename(p)[:-4] in names]
    return paths


def largest_extent(path):
    v, _ = mesh.read_mesh(path)
    return float(np.ptp(v, axis=0).max())


def verdict(path, scale, cache):
    """'refused', 'warned' or 'passed', and the look's largest region (mm^2)."""
    view = binpick.largest_view(path, scale, cache)
    if view["largest_mm2"] >= view["least_mm2"]:
        return "passed", view["largest_mm2"]
    if view["largest_mm2"] < binpick.VIEW_TOUCHING * view["least_mm2"]:
        return "refused", view["largest_mm2"]
    return "warned", view["largest_mm2"]


def boundary(path, cache, worse, lo, hi):
    """The scale (within 1 %) below which the look says ``worse`` ('refused', or 'warned' for
    'refused or warned'), searched between largest extents ``lo`` and ``hi`` (metres)."""
    extent = largest_extent(path)
    bad = ("refused",) if worse == "refused" else ("refused", "warned")
    a, b = lo / extent, hi / extent
    while verdict(path, b, cache)[0] in bad:
        a, b = b, 2 * b
    while b / a > 1.01:
        mid = (a * b) ** 0.5
        if verdict(path, mid, cache)[0] in bad:
            a = mid
        else:
            b = mid
    return a, b


def scores(path, scale, cache):
    return [binpick.evaluate(path, p, trials=15, seed=s, scale=scale, cache_dir=cache)["score"]
            for p in SETTINGS.values() for s in SEEDS]


def cold(cache):
    """Forget every look, in the process and on disk (not the decompositions)."""
    binpick._VIEWS.clear()
    shutil.rmtree(os.path.join(cache, "views"), ignore_errors=True)


def run_cost(paths, cache):
    """CPU seconds: the look alone, check_part with its look (and, for a part refused or
    warned of, the looks at larger scales that find the scale it suggests) and check_part
    again from the disk cache; beside one evaluation of the part at full size."""
    rows = []
    for path in paths:
        name = os.path.basename(path)[:-4]
        extent = largest_extent(path)
        row = {"part": name}
        for label, scale in (("full", "auto"), ("10 mm", 0.010 / extent)):
            binpick.prepare(path, scale, cache)  # the decomposition, out of the look's time
            cold(cache)
            start = time.process_time()
            binpick.largest_view(path, scale, cache)
            row["look " + label] = time.process_time() - start
            cold(cache)
            start = time.process_time()
            binpick.check_part(path, scale, cache)
            row["check " + label] = time.process_time() - start
            binpick._VIEWS.clear()
            start = time.process_time()
            binpick.check_part(path, scale, cache)
            row["cached " + label] = time.process_time() - start
        start = time.process_time()
        binpick.evaluate(path, TUNED, trials=15, seed=1, cache_dir=cache)
        row["evaluation"] = time.process_time() - start
        rows.append(row)
        print("| %s | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.2f |" % (
            name, row["look full"], row["check full"], row["cached full"], row["look 10 mm"],
            row["check 10 mm"], row["cached 10 mm"], row["evaluation"]), flush=True)
    return rows


def run_boundary(paths, cache):
    rows = []
    for path in paths:
        name = os.path.basename(path)[:-4]
        extent = largest_extent(path)
        refused = boundary(path, cache, "refused", 0.003, 0.02)
        warned = boundary(path, cache, "warned", 0.006, 0.03)
        scales = {"10 mm": 0.010 / extent, "11 mm": 0.011 / extent,
                  "refused, 3 % below": refused[0] * 0.97, "warned, 3 % above": refused[1] * 1.03,
                  "warned, 3 % below": warned[0] * 0.97, "passed, 3 % above": warned[1] * 1.03}
        for label, scale in scales.items():
            seen, largest = verdict(path, scale, cache)
            got = scores(path, scale, cache)
            row = {"part": name, "at": label, "scale": scale, "extent_mm": 1000 * extent * scale,
                   "look": seen, "largest_mm2": largest, "scores": got,
                   "refused_below": refused[0], "warned_below": warned[0]}
            rows.append(row)
            print("| %s | %s | %.4g | %.1f | %s (%.0f) | %s |" % (
                name, label, scale, row["extent_mm"], seen, largest,
                " ".join("%.0f" % g for g in got)), flush=True)
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cost", action="store_true")
    ap.add_argument("--boundary", action="store_true")
    ap.add_argument("--objects", nargs="*", default=[])
    args = ap.parse_args()
    paths = library(args.objects)
    out = {}
    with tempfile.TemporaryDirectory() as cache:
        if args.cost:
            print("| part | look, full size | check_part | again, cached | look, 10 mm "
                  "| check_part | again, cached | one evaluation, full size |")
            print("|---|---:|---:|---:|---:|---:|---:|---:|")
            out["cost"] = run_cost(paths, cache)
        if args.boundary:
            print("| part | at | scale | largest extent (mm) | look (largest mm^2) | scores, %% "
                  "(%s x seeds %s) |" % (", ".join(SETTINGS), ", ".join(map(str, SEEDS))))
            print("|---|---|---:|---:|---|---|")
            out["boundary"] = run_boundary(paths, cache)
    # Each mode replaces its own part of the results file.
    file = os.path.join(ROOT, "bench", "results", "grasp-small.json")
    if os.path.exists(file):
        with open(file) as f:
            out = dict(json.load(f), **out)
    with open(file, "w") as f:
        json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
