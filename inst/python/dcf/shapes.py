"""Procedural CAD-like shapes: triangle meshes, OBJ files, surface sampling, descriptors.

numpy only (Debian 12 has no trimesh). A mesh is a pair ``(vertices, faces)``: a float64
``(V, 3)`` array in metres and an int64 ``(F, 3)`` array of 0-based vertex indices, with
faces oriented outwards. Every part of a mesh is a closed surface, so the signed volume is
meaningful. Convention: z is up; an object rests in its natural pose (bottles stand, hammers
lie), so rotations about z are the only nuisance the embedding network learns to ignore.

Every random function takes ``rng``: a ``numpy.random.Generator``, a
``numpy.random.RandomState`` or an integer seed (see :func:`as_rng`).

Families (:data:`FAMILIES`) have dimension ranges that overlap on purpose (a thick plate is
a flat box, a short tube is a washer, a wide shallow cone is nearly a cylinder) so that
recognising them is not trivial.
"""

import json
import math

import numpy as np

from dcf import mesh

__all__ = [
    "FAMILIES", "as_rng", "sample_params", "make_shape", "random_shape", "write_obj",
    "read_mesh", "sample_surface", "sample_mesh", "sample_mesh_checked", "normalize",
    "rotate_z", "mesh_area", "mesh_volume", "shape_descriptors", "DESCRIPTOR_NAMES", "params_json",
]


# --------------------------------------------------------------------------------------
# Random numbers


def as_rng(rng):
    """A numpy random generator from a Generator, a RandomState or an integer seed.

    ``None`` is refused: every caller must say where its randomness comes from. Negative
    seeds (R's seeds may be negative) are taken modulo 2^64.
    """
    if isinstance(rng, (np.random.Generator, np.random.RandomState)):
        return rng
    if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool):
        return np.random.default_rng(int(rng) % 2 ** 64)
    raise TypeError("rng must be a numpy Generator, a RandomState or an integer seed, "
                    "not %r" % (type(rng).__name__,))


def _uniform(rng, lo, hi):
    return float(rng.uniform(lo, hi))


# --------------------------------------------------------------------------------------
# Mesh primitives. Each returns (vertices, faces) with outward faces.


def _concat(parts):
    verts, faces, offset = [], [], 0
    for v, f in parts:
        verts.append(np.asarray(v, dtype=np.float64))
        faces.append(np.asarray(f, dtype=np.int64) + offset)
        offset += len(v)
    return np.vstack(verts), np.vstack(faces)


def _orient(vertices, faces):
    """Flip every face when the signed volume is negative (after a reflection)."""
    if mesh_volume(vertices, faces) < 0:
        faces = faces[:, ::-1].copy()
    return vertices, faces


def _revolve(profile, segments=32, scale_xy=(1.0, 1.0)):
    """Surface of revolution about z of a closed (r, z) polyline.

    Profile points with r == 0 lie on the axis and become single pole vertices; edges
    between two axis points are skipped. ``scale_xy`` stretches x and y afterwards (an
    elliptical cross-section).
    """
    profile = np.asarray(profile, dtype=np.float64)
    theta = 2.0 * np.pi * np.arange(segments) / segments
    cos, sin = np.cos(theta), np.sin(theta)
    verts, rings = [], []
    for r, z in profile:
        start = len(verts)
        if r <= 1e-12:
            verts.append((0.0, 0.0, z))
            rings.append([start])
        else:
            verts.extend(zip(r * cos, r * sin, np.full(segments, z)))
            rings.append(list(range(start, start + segments)))
    faces = []
    n = len(profile)
    for i in range(n):
        a_ring, b_ring = rings[i], rings[(i + 1) % n]
        if len(a_ring) == 1 and len(b_ring) == 1:
            continue
        for k in range(segments):
            k1 = (k + 1) % segments
            if len(a_ring) == 1:
                faces.append((a_ring[0], b_ring[k1], b_ring[k]))
            elif len(b_ring) == 1:
                faces.append((a_ring[k], a_ring[k1], b_ring[0]))
            else:
                faces.append((a_ring[k], a_ring[k1], b_ring[k1]))
                faces.append((a_ring[k], b_ring[k1], b_ring[k]))
    v = np.array(verts)
    v[:, 0] *= scale_xy[0]
    v[:, 1] *= scale_xy[1]
    return _orient(v, np.array(faces, dtype=np.int64))


def _box(size, center=(0.0, 0.0, 0.0)):
    sx, sy, sz = (float(s) / 2.0 for s in size)
    corners = np.array([[x, y, z] for x in (-sx, sx) for y in (-sy, sy) for z in (-sz, sz)])
    # Corner index = 4 * ix + 2 * iy + iz.
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    faces = []
    for a, b, c, d in quads:
        faces.append((a, b, c))
        faces.append((a, c, d))
    return _orient(corners + np.asarray(center, dtype=np.float64), np.array(faces))


def _triangulate_polygon(poly):
    """Ear clipping of a simple counter-clockwise polygon; returns index triples."""
    idx = list(range(len(poly)))
    tris = []

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    def inside(p, a, b, c):
        return cross(a, b, p) >= 0 and cross(b, c, p) >= 0 and cross(c, a, p) >= 0

    guard = 0
    while len(idx) > 3 and guard < 10000:
        guard += 1
        for j in range(len(idx)):
            i0, i1, i2 = idx[j - 1], idx[j], idx[(j + 1) % len(idx)]
            a, b, c = poly[i0], poly[i1], poly[i2]
            if cross(a, b, c) <= 1e-15:
                continue
            others = [poly[m] for m in idx if m not in (i0, i1, i2)]
            if any(inside(p, a, b, c) for p in others):
                continue
            tris.append((i0, i1, i2))
            del idx[j]
            break
    tris.append(tuple(idx))
    return tris


def _extrude(poly, height):
    """Prism of a simple counter-clockwise polygon in the xy plane, from z = 0 to height."""
    poly = np.asarray(poly, dtype=np.float64)
    n = len(poly)
    bottom = np.column_stack([poly, np.zeros(n)])
    top = np.column_stack([poly, np.full(n, float(height))])
    verts = np.vstack([bottom, top])
    faces = []
    for i in range(n):
        j = (i + 1) % n
        faces.append((i, j, n + j))
        faces.append((i, n + j, n + i))
    for a, b, c in _triangulate_polygon([tuple(p) for p in poly]):
        faces.append((n + a, n + b, n + c))
        faces.append((c, b, a))
    return _orient(verts, np.array(faces, dtype=np.int64))


def _frames(path):
    """Tangents and parallel-transported normals along a polyline (n x b = t)."""
    path = np.asarray(path, dtype=np.float64)
    t = np.gradient(path, axis=0)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    ref = np.array([0.0, 0.0, 1.0])
    if abs(np.dot(ref, t[0])) > 0.9:
        ref = np.array([1.0, 0.0, 0.0])
    normals = np.empty_like(t)
    n = ref - np.dot(ref, t[0]) * t[0]
    for i in range(len(t)):
        n = n - np.dot(n, t[i]) * t[i]
        n /= np.linalg.norm(n)
        normals[i] = n
    binormals = np.cross(t, normals)
    return t, normals, binormals


def _sweep_rings(path, radius, segments):
    _, nrm, bin_ = _frames(path)
    phi = 2.0 * np.pi * np.arange(segments) / segments
    rings = (path[:, None, :]
             + radius * (np.cos(phi)[None, :, None] * nrm[:, None, :]
                         + np.sin(phi)[None, :, None] * bin_[:, None, :]))
    return rings  # (M, S, 3)


def _grid_faces(m, s, offset=0, flip=False):
    faces = []
    for i in range(m - 1):
        for k in range(s):
            k1 = (k + 1) % s
            a, b = offset + i * s + k, offset + i * s + k1
            c, d = offset + (i + 1) * s + k1, offset + (i + 1) * s + k
            if flip:
                faces.extend([(a, c, b), (a, d, c)])
            else:
                faces.extend([(a, b, c), (a, c, d)])
    return faces


def _sweep_tube(path, outer, inner=0.0, segments=24):
    """A circular (inner == 0) or annular section swept along an open polyline, capped."""
    path = np.asarray(path, dtype=np.float64)
    m = len(path)
    out = _sweep_rings(path, outer, segments).reshape(-1, 3)
    faces = _grid_faces(m, segments)
    if inner > 0:
        inn = _sweep_rings(path, inner, segments).reshape(-1, 3)
        off = len(out)
        verts = np.vstack([out, inn])
        faces += _grid_faces(m, segments, offset=off, flip=True)
        for k in range(segments):
            k1 = (k + 1) % segments
            # Start cap (normal -t) and end cap (normal +t) between the two walls.
            faces.extend([(k1, k, off + k), (k1, off + k, off + k1)])
            e, ei = (m - 1) * segments, off + (m - 1) * segments
            faces.extend([(e + k, e + k1, ei + k1), (e + k, ei + k1, ei + k)])
    else:
        c0, c1 = len(out), len(out) + 1
        verts = np.vstack([out, path[0], path[-1]])
        e = (m - 1) * segments
        for k in range(segments):
            k1 = (k + 1) % segments
            faces.append((c0, k1, k))
            faces.append((c1, e + k, e + k1))
    return _orient(verts, np.array(faces, dtype=np.int64))


def _arc(center, radius, start, stop, steps, plane="xy"):
    a = np.linspace(start, stop, steps)
    u, v = radius * np.cos(a), radius * np.sin(a)
    if plane == "xy":
        pts = np.column_stack([u, v, np.zeros_like(a)])
    else:  # xz
        pts = np.column_stack([u, np.zeros_like(a), v])
    return pts + np.asarray(center, dtype=np.float64)


# --------------------------------------------------------------------------------------
# Families: parameter samplers and builders. Lengths in metres.


def _p_box(rng):
    a = _uniform(rng, 0.03, 0.12)
    b = a * _uniform(rng, 0.4, 1.0)
    return {"length": a, "width": b, "height": b * _uniform(rng, 0.3, 1.0)}


def _b_box(p):
    return _box((p["length"], p["width"], p["height"]), (0, 0, p["height"] / 2))


def _p_plate(rng):
    a = _uniform(rng, 0.05, 0.20)
    b = a * _uniform(rng, 0.3, 1.0)
    return {"length": a, "width": b, "thickness": b * _uniform(rng, 0.04, 0.35)}


def _b_plate(p):
    return _box((p["length"], p["width"], p["thickness"]), (0, 0, p["thickness"] / 2))


def _p_cylinder(rng):
    r = _uniform(rng, 0.01, 0.05)
    return {"radius": r, "height": 2 * r * _uniform(rng, 0.3, 4.0)}


def _b_cylinder(p):
    r, h = p["radius"], p["height"]
    return _revolve([(0, 0), (r, 0), (r, h), (0, h)])


def _p_tube(rng):
    r = _uniform(rng, 0.01, 0.05)
    return {"outer_radius": r, "inner_radius": r * _uniform(rng, 0.45, 0.9),
            "height": 2 * r * _uniform(rng, 0.3, 4.0)}


def _b_tube(p):
    ro, ri, h = p["outer_radius"], p["inner_radius"], p["height"]
    return _revolve([(ri, 0), (ro, 0), (ro, h), (ri, h)])


def _p_elbow_tube(rng):
    r = _uniform(rng, 0.008, 0.03)
    return {"outer_radius": r, "inner_radius": r * _uniform(rng, 0.5, 0.85),
            "bend_radius": r * _uniform(rng, 1.5, 4.0),
            "angle": _uniform(rng, 45.0, 135.0),
            "leg1": r * _uniform(rng, 0.0, 4.0), "leg2": r * _uniform(rng, 0.0, 4.0)}


def _b_elbow_tube(p):
    ro, rb, ang = p["outer_radius"], p["bend_radius"], math.radians(p["angle"])
    steps = max(6, int(round(p["angle"] / 7.5)) + 1)
    # Bend about the origin in the xy plane, from angle -pi/2 (point (0, -rb)).
    arc = _arc((0, 0, 0), rb, -np.pi / 2, -np.pi / 2 + ang, steps)
    pts = [arc]
    if p["leg1"] > 1e-6:
        pts.insert(0, arc[:1] + np.array([[-p["leg1"], 0, 0]]))
    if p["leg2"] > 1e-6:
        t_end = np.array([-math.sin(-np.pi / 2 + ang), math.cos(-np.pi / 2 + ang), 0.0])
        pts.append(arc[-1:] + p["leg2"] * t_end[None, :])
    path = np.vstack(pts)
    v, f = _sweep_tube(path, ro, p["inner_radius"], segments=20)
    v[:, 2] += ro  # rest on the table
    return v, f


def _p_ring(rng):
    r_major = _uniform(rng, 0.015, 0.06)
    return {"major_radius": r_major, "minor_radius": r_major * _uniform(rng, 0.15, 0.5)}


def _b_ring(p):
    rm, r = p["major_radius"], p["minor_radius"]
    a = 2 * np.pi * np.arange(16) / 16
    profile = np.column_stack([rm + r * np.cos(a), r + r * np.sin(a)])
    return _revolve(profile, segments=32)


def _p_hammer(rng):
    length = _uniform(rng, 0.15, 0.35)
    head_length = length * _uniform(rng, 0.25, 0.6)
    head_width = head_length * _uniform(rng, 0.2, 0.45)
    return {"handle_length": length, "handle_radius": length * _uniform(rng, 0.03, 0.07),
            "head_length": head_length, "head_width": head_width,
            "head_height": head_width * _uniform(rng, 0.8, 1.2),
            "head_offset": _uniform(rng, -0.2, 0.2),
            "head_shape": "box" if rng.uniform() < 0.5 else "cylinder"}


def _b_hammer(p):
    """Handle along x from the origin; the head, across y, touches the handle's end."""
    L, rh = p["handle_length"], p["handle_radius"]
    hl, hw, hh = p["head_length"], p["head_width"], p["head_height"]
    z0 = max(hh, 2 * rh) / 2
    handle = _sweep_tube(np.array([[0, 0, z0], [L, 0, z0]]), rh, segments=16)
    yc = p["head_offset"] * hl
    if p["head_shape"] == "box":
        head = _box((hw, hl, hh), (L + hw / 2, yc, z0))
    else:
        r = (hw + hh) / 4
        path = np.array([[L + r, yc - hl / 2, z0], [L + r, yc + hl / 2, z0]])
        head = _sweep_tube(path, r, segments=20)
    return _concat([handle, head])


def _p_bottle(rng):
    r = _uniform(rng, 0.02, 0.05)
    return {"radius": r, "body_height": 2 * r * _uniform(rng, 0.8, 3.0),
            "shoulder_height": r * _uniform(rng, 0.3, 1.2),
            "neck_radius": r * _uniform(rng, 0.2, 0.5),
            "neck_height": r * _uniform(rng, 0.2, 1.0),
            "aspect": _uniform(rng, 0.5, 1.0) if rng.uniform() < 0.4 else 1.0,
            "cap": bool(rng.uniform() < 0.5)}


def _b_bottle(p):
    r, hb, hs = p["radius"], p["body_height"], p["shoulder_height"]
    rn, hn = p["neck_radius"], p["neck_height"]
    prof = [(0, 0), (r, 0)]
    for s in np.linspace(0, 1, 6):
        # A smooth (cosine) shoulder from the body to the neck.
        prof.append((rn + (r - rn) * (1 + math.cos(math.pi * s)) / 2, hb + hs * s))
    top = hb + hs + hn
    prof.append((rn, top))
    if p.get("cap", False):
        rc, hc = rn * 1.25, max(hn * 0.6, rn * 0.5)
        prof.extend([(rc, top), (rc, top + hc)])
        top += hc
    prof.append((0, top))
    return _revolve(prof, segments=32, scale_xy=(1.0, p.get("aspect", 1.0)))


def _p_cone(rng):
    r = _uniform(rng, 0.015, 0.06)
    return {"radius": r, "top_radius": r * _uniform(rng, 0.0, 0.6),
            "height": 2 * r * _uniform(rng, 0.4, 3.0)}


def _b_cone(p):
    r, rt, h = p["radius"], p["top_radius"], p["height"]
    prof = [(0, 0), (r, 0)] + ([(rt, h)] if rt > 1e-4 else []) + [(0, h)]
    return _revolve(prof)


def _p_bracket(rng):
    a = _uniform(rng, 0.03, 0.12)
    return {"leg_a": a, "leg_b": a * _uniform(rng, 0.4, 1.2),
            "thickness": a * _uniform(rng, 0.05, 0.2), "width": a * _uniform(rng, 0.3, 1.2)}


def _b_bracket(p):
    a, b, t, w = p["leg_a"], p["leg_b"], p["thickness"], p["width"]
    poly = [(0, 0), (a, 0), (a, t), (t, t), (t, b), (0, b)]
    v, f = _extrude(poly, w)
    # The L profile stands in the xz plane, extruded along y.
    v = v[:, [0, 2, 1]] - np.array([0, w / 2, 0])
    return _orient(v, f)


def _p_flange(rng):
    r = _uniform(rng, 0.02, 0.08)
    bore = _uniform(rng, 0.15, 0.5)
    return {"radius": r, "bore_radius": r * bore, "thickness": r * _uniform(rng, 0.1, 0.35),
            "hub_radius": r * _uniform(rng, bore + 0.1, 0.75),
            "hub_height": r * _uniform(rng, 0.1, 0.8)}


def _b_flange(p):
    r, rb, t = p["radius"], p["bore_radius"], p["thickness"]
    rh, hh = p["hub_radius"], p["hub_height"]
    return _revolve([(rb, 0), (r, 0), (r, t), (rh, t), (rh, t + hh), (rb, t + hh)])


def _p_mug(rng):
    r = _uniform(rng, 0.03, 0.05)
    h = 2 * r * _uniform(rng, 0.7, 1.6)
    return {"radius": r, "height": h, "wall": r * _uniform(rng, 0.06, 0.15),
            "handle_reach": r * _uniform(rng, 0.35, 0.7),
            "handle_span": h * _uniform(rng, 0.45, 0.75),
            "handle_radius": r * _uniform(rng, 0.08, 0.15)}


def _b_mug(p):
    r, h, w = p["radius"], p["height"], p["wall"]
    cup = _revolve([(0, 0), (r, 0), (r, h), (r - w, h), (r - w, w), (0, w)])
    # A C-shaped handle outside the wall at +x; its ends sink a little into the wall.
    half = p["handle_span"] / 2
    a = np.linspace(-np.pi / 2, np.pi / 2, 12)
    path = np.column_stack([r - w / 2 + p["handle_reach"] * np.cos(a), np.zeros_like(a),
                            h / 2 + half * np.sin(a)])
    handle = _sweep_tube(path, p["handle_radius"], segments=12)
    return _concat([cup, handle])


#: Shape families: ``name -> (parameter sampler, builder)``.
FAMILIES = {
    "box": (_p_box, _b_box),
    "plate": (_p_plate, _b_plate),
    "cylinder": (_p_cylinder, _b_cylinder),
    "tube": (_p_tube, _b_tube),
    "elbow_tube": (_p_elbow_tube, _b_elbow_tube),
    "ring": (_p_ring, _b_ring),
    "hammer": (_p_hammer, _b_hammer),
    "bottle": (_p_bottle, _b_bottle),
    "cone": (_p_cone, _b_cone),
    "bracket": (_p_bracket, _b_bracket),
    "flange": (_p_flange, _b_flange),
    "mug": (_p_mug, _b_mug),
}


def _check_family(family):
    if family not in FAMILIES:
        raise ValueError("unknown shape family %r; known: %s"
                         % (family, ", ".join(sorted(FAMILIES))))


def sample_params(family, rng):
    """Random generator parameters of a family (a dict of floats, strings, booleans)."""
    _check_family(family)
    return FAMILIES[family][0](as_rng(rng))


def make_shape(family, params):
    """The mesh ``(vertices, faces)`` of a family for given parameters (no randomness)."""
    _check_family(family)
    return FAMILIES[family][1](dict(params))


def random_shape(family, rng):
    """A random member of a family: ``(vertices, faces, params)``."""
    params = sample_params(family, rng)
    v, f = make_shape(family, params)
    return v, f, params


# --------------------------------------------------------------------------------------
# OBJ files


# Files are read and written by dcf.mesh, the one reader of the simulator and the memory.
write_obj = mesh.write_obj
read_mesh = mesh.read_mesh


# --------------------------------------------------------------------------------------
# Sampling and normalisation


def _triangle_areas(vertices, faces):
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)


def sample_surface(vertices, faces, n, rng):
    """``n`` points uniformly distributed over the surface area, shape ``(n, 3)``.

    A triangle is drawn with probability proportional to its area, then a point inside it
    from uniform barycentric coordinates u = 1 - sqrt(r1), v = sqrt(r1) (1 - r2),
    w = sqrt(r1) r2.
    """
    rng = as_rng(rng)
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    areas = _triangle_areas(vertices, faces)
    total = areas.sum()
    if not total > 0:
        # A mesh's fault (a MeshError, still a ValueError): R says it as one.
        raise mesh.MeshError("the mesh has no surface area to sample points from")
    tri = rng.choice(len(faces), size=int(n), p=areas / total)
    r1 = np.sqrt(rng.uniform(size=int(n)))
    r2 = rng.uniform(size=int(n))
    u, v, w = 1.0 - r1, r1 * (1.0 - r2), r1 * r2
    f = faces[tri]
    return (u[:, None] * vertices[f[:, 0]] + v[:, None] * vertices[f[:, 1]]
            + w[:, None] * vertices[f[:, 2]])


def normalize(points):
    """Centre a point cloud on its mean and scale it into the unit sphere."""
    points = np.asarray(points, dtype=np.float64)
    centred = points - points.mean(axis=0, keepdims=True)
    radius = np.sqrt((centred ** 2).sum(axis=1)).max()
    if not radius > 0:
        raise ValueError("a point cloud of identical points cannot be normalised")
    return centred / radius


def sample_mesh(path, n, seed, normalise=True):
    """``n`` surface points of the mesh in an OBJ, STL or PLY file, normalised by default."""
    v, f = mesh.read_mesh(path)
    pts = sample_surface(v, f, n, as_rng(seed))
    return normalize(pts) if normalise else pts


def sample_mesh_checked(path, n, seed, normalise=True):
    """``sample_mesh`` for R's dcf_sample_mesh(): a dict with ``points``, or with ``problem``
    when the file can't be sampled: why, as a sentence that doesn't name the file
    (``dcf.mesh.reason``), as the simulation's check gives it to grasp_objective(), for a
    caller whose own message names the file. Other errors are raised."""
    try:
        return {"points": sample_mesh(path, n, seed, normalise), "problem": None}
    except mesh.MeshError as e:
        return {"points": None, "problem": mesh.reason(str(e), path)}


def rotate_z(points, angle):
    """Rotate points about the up (z) axis by ``angle`` radians."""
    c, s = math.cos(angle), math.sin(angle)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return np.asarray(points, dtype=np.float64) @ rot.T


# --------------------------------------------------------------------------------------
# Descriptors


def mesh_area(vertices, faces):
    """Total surface area."""
    return float(_triangle_areas(np.asarray(vertices, float), np.asarray(faces)).sum())


def mesh_volume(vertices, faces):
    """Signed enclosed volume (divergence theorem); positive for outward faces."""
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


#: Keys of :func:`shape_descriptors`, in a fixed order.
DESCRIPTOR_NAMES = ("extent_1", "extent_2", "extent_3", "elongation", "flatness",
                    "area", "volume", "box_fill", "compactness", "area_per_volume")


def shape_descriptors(vertices, faces):
    """Simple, stable shape descriptors of a closed triangle mesh (a dict of floats).

    The principal axes are those of the surface's second moments (exact per triangle);
    extents are the lengths of the mesh along them, so the descriptors do not depend on
    how the mesh is rotated or translated.

    - ``extent_1 >= extent_2 >= extent_3``: principal extents, in mesh units (metres).
    - ``elongation = 1 - extent_2 / extent_1`` in [0, 1): 0 for a cube or a disc, near 1
      for a rod.
    - ``flatness = 1 - extent_3 / extent_2`` in [0, 1): 0 for a rod or a cube, near 1 for
      a plate.
    - ``area``, ``volume``: surface area and enclosed volume (parts are summed, so
      overlapping parts count twice).
    - ``box_fill = volume / (extent_1 * extent_2 * extent_3)`` in (0, 1]: a convexity and
      hollowness proxy; 1 for a box, ~0.52 for a sphere, small for tubes, rings, brackets.
    - ``compactness = 36 pi volume^2 / area^3`` in (0, 1]: 1 for a sphere, small for thin
      or hollow parts.
    - ``area_per_volume = area / volume^(2/3)``: scale-free surface-to-volume ratio.

    The keys (:data:`DESCRIPTOR_NAMES`) and definitions are a stable contract.
    """
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    areas = _triangle_areas(v, f)
    total = areas.sum()
    tri = v[f]  # (F, 3, 3)
    centroid = (areas[:, None] * tri.mean(axis=1)).sum(axis=0) / total
    rel = tri - centroid
    s = rel.sum(axis=1)
    second = (np.einsum("f,fki,fkj->ij", areas, rel, rel)
              + np.einsum("f,fi,fj->ij", areas, s, s)) / (12.0 * total)
    _, axes = np.linalg.eigh(second)
    proj = (v - centroid) @ axes
    ext = np.sort(proj.max(axis=0) - proj.min(axis=0))[::-1]
    volume = abs(mesh_volume(v, f))
    e1, e2, e3 = (float(x) for x in ext)
    return {
        "extent_1": e1, "extent_2": e2, "extent_3": e3,
        "elongation": 1.0 - e2 / e1,
        "flatness": 1.0 - e3 / e2,
        "area": float(total),
        "volume": volume,
        "box_fill": volume / (e1 * e2 * e3),
        "compactness": 36.0 * math.pi * volume ** 2 / total ** 3,
        "area_per_volume": float(total / volume ** (2.0 / 3.0)) if volume > 0 else math.inf,
    }


def params_json(params):
    """Generator parameters as compact JSON (floats rounded to micrometres)."""
    def fmt(x):
        if isinstance(x, float):
            return round(x, 6)
        return x
    return json.dumps({k: fmt(v) for k, v in params.items()}, sort_keys=True)
