"""Benchmark of dcf's mesh reader (inst/python/dcf/mesh.py) on large generated files: a torus
of about 1M vertices (2M triangles) as ASCII PLY, one row a line and with its rows wrapped
and joined, and a torus of about 200k quads as OBJ and ASCII PLY. Each reading runs in a
fresh process (its peak memory, VmHWM, is that process's); the best of --repeat is printed,
wall-clock and CPU seconds. Given several --module, the runs alternate between them, so that
a machine busy with other work slows each alike.

Run from the package root with the Python that has numpy:

    /usr/bin/python3 bench/mesh-read.py                       # this checkout's reader
    git show REV:inst/python/dcf/mesh.py > /tmp/old-mesh.py
    /usr/bin/python3 bench/mesh-read.py --module /tmp/old-mesh.py \
        --module inst/python/dcf/mesh.py                      # REV's reader against this one

Times: ``parse`` is the format's reader alone (``_read_ply``, ``_read_obj``: text to
vertices and triangles), ``read_mesh`` the whole reading (welding and orienting included).
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def torus(nu, nv, R=0.05, r=0.02):
    """Vertices (nu * nv, 3) and outward quads (nu * nv, 4) of a torus."""
    u = np.linspace(0, 2 * np.pi, nu, endpoint=False)[:, None]
    v = np.linspace(0, 2 * np.pi, nv, endpoint=False)[None, :]
    x = (R + r * np.cos(v)) * np.cos(u)
    y = (R + r * np.cos(v)) * np.sin(u)
    z = r * np.sin(v) * np.ones_like(u)
    verts = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    at = lambda a, b: (a % nu) * nv + (b % nv)  # noqa: E731
    quads = np.column_stack([at(i, j).ravel(), at(i + 1, j).ravel(),
                             at(i + 1, j + 1).ravel(), at(i, j + 1).ravel()])
    a, b, c = verts[quads[:, 0]], verts[quads[:, 1]], verts[quads[:, 2]]
    if np.einsum("ij,ij->i", a, np.cross(b, c)).sum() < 0:
        quads = quads[:, ::-1]
    return verts, quads


def rows(values, fmt):
    return "".join(fmt % tuple(r) for r in values.tolist())


def write_ply(path, verts, faces, layout="lines"):
    k = faces.shape[1]
    head = "ply\nformat ascii 1.0\nelement vertex %d\nproperty float x\nproperty float y\n" \
        "property float z\nelement face %d\nproperty list uchar int vertex_indices\n" \
        "end_header\n" % (len(verts), len(faces))
    wrapped = layout == "wrapped"  # each vertex row over two lines, two face rows a line
    vtext = rows(verts, "%.7g %.7g\n%.7g\n" if wrapped else "%.7g %.7g %.7g\n")
    table = np.column_stack([np.full(len(faces), k), faces])
    if wrapped and len(table) % 2 == 0:
        ftext = rows(table.reshape(-1, 2 * (k + 1)), " ".join(["%d" + " %d" * k] * 2) + "\n")
    else:
        ftext = rows(table, "%d" + " %d" * k + "\n")
    with open(path, "w") as fh:
        fh.write(head + vtext + ftext)
    return path


def write_obj(path, verts, faces):
    with open(path, "w") as fh:
        fh.write(rows(verts, "v %.7g %.7g %.7g\n"))
        fh.write(rows(faces + 1, "f" + " %d" * faces.shape[1] + "\n"))
    return path


def triangles(quads):
    return np.vstack([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])


CHILD = r"""
import importlib.util, json, sys, time
spec = importlib.util.spec_from_file_location("dcf_mesh_bench", sys.argv[1])
mesh = importlib.util.module_from_spec(spec)
spec.loader.exec_module(mesh)
what, path = sys.argv[2], sys.argv[3]
reader = {"parse": getattr(mesh, "_read_" + path.rsplit(".", 1)[1]),
          "read_mesh": mesh.read_mesh}[what]
t, cpu = time.perf_counter(), time.process_time()
v, f = reader(path)
t, cpu = time.perf_counter() - t, time.process_time() - cpu
# VmHWM, not ru_maxrss: that holds the forking parent's size, kept over exec.
with open("/proc/self/status") as fh:
    peak = [int(l.split()[1]) for l in fh if l.startswith("VmHWM:")][0]
print(json.dumps({"s": t, "cpu": cpu, "faces": len(f), "peak_mb": peak / 1024}))
"""


def run(modules, what, path, repeat):
    """The best wall-clock and CPU seconds of each module, and its peak memory, or the
    error it stopped with."""
    best = {m: None for m in modules}
    for _ in range(repeat):
        for m in modules:
            if isinstance(best[m], str):
                continue
            done = subprocess.run([sys.executable, "-c", CHILD, m, what, path],
                                  capture_output=True, text=True)
            if done.returncode:
                best[m] = done.stderr.strip().splitlines()[-1]
                continue
            got = json.loads(done.stdout.strip().splitlines()[-1])
            if best[m] is None:
                best[m] = got
            else:
                best[m] = {"s": min(got["s"], best[m]["s"]), "cpu": min(got["cpu"], best[m]["cpu"]),
                           "faces": got["faces"], "peak_mb": max(got["peak_mb"],
                                                                 best[m]["peak_mb"])}
    return best


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--module", action="append", help="a mesh.py to time (repeatable; "
                    "default: this checkout's)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--dir", default=None, help="where the files are written (kept)")
    ap.add_argument("--only", default=None, help="run only the files whose name holds this")
    ap.add_argument("--read-mesh", action="store_true", help="also time read_mesh")
    args = ap.parse_args()
    modules = args.module or [os.path.join(ROOT, "inst", "python", "dcf", "mesh.py")]
    folder = args.dir or tempfile.mkdtemp(prefix="dcf-mesh-bench-")
    os.makedirs(folder, exist_ok=True)
    big_v, big_q = torus(1000, 1000)  # 1M vertices
    small_v, small_q = torus(500, 400)  # 200k quads
    files = {
        "torus-1M-lines.ply": lambda p: write_ply(p, big_v, triangles(big_q)),
        "torus-1M-wrapped.ply": lambda p: write_ply(p, big_v, triangles(big_q), "wrapped"),
        "quads-200k.obj": lambda p: write_obj(p, small_v, small_q),
        "quads-200k.ply": lambda p: write_ply(p, small_v, small_q),
    }
    print("files: %s" % folder)
    for n, m in enumerate(modules):
        print("module %d: %s" % (n + 1, m))
    print("\n| file | reading | module | seconds | CPU seconds | peak MB | triangles |\n"
          "| --- | --- | --- | --- | --- | --- | --- |")
    for name, write in files.items():
        if args.only and args.only not in name:
            continue
        path = os.path.join(folder, name)
        if not os.path.exists(path):
            write(path)
        for what in ("parse", "read_mesh") if args.read_mesh else ("parse",):
            for n, got in enumerate(run(modules, what, path, args.repeat).values()):
                if isinstance(got, str):
                    print("| %s | %s | %d | failed: %s | | | |" % (name, what, n + 1, got))
                else:
                    print("| %s | %s | %d | %.2f | %.2f | %.0f | %d |" % (
                        name, what, n + 1, got["s"], got["cpu"], got["peak_mb"], got["faces"]))
            sys.stdout.flush()


if __name__ == "__main__":
    main()
