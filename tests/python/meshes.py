"""Small closed triangle meshes written as Wavefront OBJ (metres), for tests and benchmarks
that need parts without the object library: boxes, cylinders, tubes, L-brackets."""

import math

import numpy as np


def write_obj(path, vertices, faces):
    with open(path, "w") as f:
        for v in vertices:
            f.write("v %.6f %.6f %.6f\n" % tuple(v))
        for t in faces:
            f.write("f %d %d %d\n" % tuple(int(i) + 1 for i in t))
    return str(path)


def prism(polygon, height):
    """A polygon (counter-clockwise, star-shaped from its first vertex) extruded along z,
    centred on the origin."""
    poly = np.asarray(polygon, dtype=float)
    n = len(poly)
    bottom = np.column_stack([poly, np.full(n, -height / 2)])
    top = np.column_stack([poly, np.full(n, height / 2)])
    verts = np.vstack([bottom, top])
    faces = []
    for i in range(n):
        j = (i + 1) % n
        faces += [(i, j, n + j), (i, n + j, n + i)]
    for i in range(1, n - 1):
        faces += [(0, i + 1, i), (n, n + i, n + i + 1)]
    return verts, np.asarray(faces)


def box(sx, sy, sz):
    return prism([(-sx / 2, -sy / 2), (sx / 2, -sy / 2), (sx / 2, sy / 2), (-sx / 2, sy / 2)], sz)


def cylinder(radius, length, segments=24):
    a = np.linspace(0, 2 * math.pi, segments, endpoint=False)
    return prism(np.column_stack([radius * np.cos(a), radius * np.sin(a)]), length)


def l_bracket(length, width, thickness, depth):
    """An L profile (legs ``length`` long, ``thickness`` thick) extruded over ``depth``."""
    t, L = thickness, length
    poly = [(t, t), (t, L), (0, L), (0, 0), (L, 0), (L, t)]
    v, f = prism([(x - L / 3, y - L / 3) for x, y in poly], depth)
    return v, f


def tube(r_out, r_in, length, segments=24):
    """A hollow cylinder along z (concave: V-HACD splits it)."""
    a = np.linspace(0, 2 * math.pi, segments, endpoint=False)
    ring = []
    for r in (r_out, r_in):
        for z in (-length / 2, length / 2):
            ring.append(np.column_stack([r * np.cos(a), r * np.sin(a), np.full(segments, z)]))
    verts = np.vstack(ring)
    ob, ot, ib, it = (k * segments for k in range(4))
    faces = []
    for i in range(segments):
        j = (i + 1) % segments
        faces += [(ob + i, ob + j, ot + j), (ob + i, ot + j, ot + i)]
        faces += [(ib + i, it + j, ib + j), (ib + i, it + i, it + j)]
        faces += [(ot + i, ot + j, it + j), (ot + i, it + j, it + i)]
        faces += [(ob + i, ib + j, ob + j), (ob + i, ib + i, ib + j)]
    return verts, np.asarray(faces)


def torus(radius, tube_radius, segments=48, sides=24):
    """A torus about z (a ring of round section: V-HACD at its default resolution makes it
    one convex hull, its hole solid)."""
    u = np.linspace(0, 2 * math.pi, segments, endpoint=False)
    w = np.linspace(0, 2 * math.pi, sides, endpoint=False)
    uu, ww = np.meshgrid(u, w, indexing="ij")
    r = radius + tube_radius * np.cos(ww)
    verts = np.column_stack([(r * np.cos(uu)).ravel(), (r * np.sin(uu)).ravel(),
                             (tube_radius * np.sin(ww)).ravel()])
    idx = np.arange(segments * sides).reshape(segments, sides)
    a, b = idx, np.roll(idx, -1, axis=0)
    c, d = np.roll(b, -1, axis=1), np.roll(a, -1, axis=1)
    faces = np.vstack([np.column_stack([a.ravel(), b.ravel(), c.ravel()]),
                       np.column_stack([a.ravel(), c.ravel(), d.ravel()])])
    return verts, faces
