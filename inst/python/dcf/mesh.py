"""dcf's one mesh reader: the parts that the simulation picks, that PointNet samples and that
the memory registers all come through ``read_mesh``.

Formats, as CAD parts and public models arrive:

* Wavefront OBJ: triangles, quads and n-gons (fanned), ``v``, ``v/vt``, ``v//vn`` and
  ``v/vt/vn`` indices, negative (relative) indices, several objects and groups (one mesh),
  vertex colours after x y z (ignored), line continuations; texture coordinates, normals,
  materials, lines and points are ignored. Texture and normal counts need not match the
  vertex count (a maintained reader, meshio, fails on such files).
* STL, binary and ASCII (told apart by the binary header's triangle count, not by the word
  ``solid``, which many binary files also start with).
* PLY, ASCII and binary (little- and big-endian), with any vertex and face properties.

The result is a triangle mesh: float64 vertices (n, 3) and int64 faces (m, 3), with
coincident vertices welded (STL files and unwelded OBJ exports repeat each corner per
triangle) and degenerate triangles dropped. ``check_mesh`` says what, if anything, makes a mesh
unfit for simulation; ``write_obj`` writes the plain triangulated OBJ that V-HACD is given.
"""

import os
import struct

import numpy as np


class MeshError(ValueError):
    """A mesh file that cannot be used: unreadable, empty, or not a closed surface."""


def read_mesh(path):
    """Vertices (n, 3) and triangles (m, 3) of an OBJ, STL or PLY file, welded. Raises
    ``MeshError`` with the reason when the file cannot be read or holds no triangle."""
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise MeshError("%s is not a file" % path)
    ext = os.path.splitext(path)[1].lower()
    readers = {".obj": _read_obj, ".stl": _read_stl, ".ply": _read_ply}
    if ext not in readers:
        raise MeshError("%s: unknown mesh format %r (OBJ, STL or PLY)" % (path, ext))
    try:
        vertices, faces = readers[ext](path)
    except MeshError:
        raise
    except (ValueError, IndexError, struct.error, UnicodeDecodeError, OverflowError) as e:
        raise MeshError("%s can't be read as %s: %s" % (path, ext[1:].upper(), e)) from e
    vertices = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(faces) == 0:
        raise MeshError("%s holds no faces" % path)
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise MeshError("%s has faces that refer to missing vertices" % path)
    if not np.isfinite(vertices).all():
        raise MeshError("%s has vertices that are not finite numbers" % path)
    return weld(vertices, faces)


def weld(vertices, faces, tolerance=1e-9):
    """Merge vertices closer than ``tolerance`` times the mesh's extent, drop unused vertices
    and triangles that collapse (two equal corners). Vertices keep the order of their first
    appearance, so a clean mesh comes back as it was."""
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    used = np.unique(faces)
    extent = float(np.ptp(vertices[used], axis=0).max()) if len(used) else 0.0
    step = max(extent * tolerance, 1e-300)
    keys = np.round(vertices / step).astype(np.int64)
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    canonical = first[inverse.reshape(-1)]  # each vertex -> first vertex at its place
    faces = canonical[faces]
    ok = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & \
        (faces[:, 0] != faces[:, 2])
    faces = faces[ok]
    keep = np.unique(faces)
    remap = np.full(len(vertices), -1, dtype=np.int64)
    remap[keep] = np.arange(len(keep))
    return vertices[keep], remap[faces]


# Real files are rarely watertight (a scanned mug, a brick with a stray seam): V-HACD voxelises
# the surface and fills it from outside, so a few open edges do no harm; many mean a shell that
# V-HACD would turn into a thin crust (or nothing).
MAX_OPEN_EDGES = 0.05


def open_edges(faces):
    """Number of edges that belong to one triangle only, and the number of edges."""
    edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), 1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    return int((counts == 1).sum()), len(counts)


def check_mesh(vertices, faces, max_open=MAX_OPEN_EDGES):
    """The reason a triangle mesh can't be simulated, or None: it must have faces, enclose a
    volume and be closed up to a few open edges (at most ``max_open`` of them)."""
    if len(faces) == 0:
        return "it has no faces"
    extent = np.ptp(vertices, axis=0)
    if not extent.max() > 0:
        return "its vertices all coincide"
    n_open, n_edges = open_edges(faces)
    if n_open > max_open * n_edges:
        return ("it is not a closed surface: %d of its %d edges belong to one triangle only "
                "(holes or unconnected pieces)" % (n_open, n_edges))
    a, b, c = vertices[faces[:, 0]], vertices[faces[:, 1]], vertices[faces[:, 2]]
    volume = abs(float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum()) / 6.0)
    if not volume > 1e-9 * float(extent.max()) ** 3:
        return "it encloses no volume (a flat or inside-out surface)"
    return None


def write_obj(path, vertices, faces, comment=None):
    """Write a plain Wavefront OBJ file: ``v`` lines and triangular ``f`` lines (1-based)."""
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    with open(path, "w", encoding="utf-8") as fh:
        if comment:
            for line in str(comment).splitlines():
                fh.write("# %s\n" % line)
        fh.write("".join("v %.9g %.9g %.9g\n" % tuple(v) for v in vertices))
        fh.write("".join("f %d %d %d\n" % tuple(t) for t in faces + 1))
    return path


def _fan(idx):
    return [(idx[0], idx[j], idx[j + 1]) for j in range(1, len(idx) - 1)]


# -- OBJ ---------------------------------------------------------------------------------------

def _obj_lines(fh):
    """Lines of an OBJ file with backslash continuations joined."""
    pending = ""
    for line in fh:
        line = line.rstrip("\r\n")
        if line.endswith("\\"):
            pending += line[:-1] + " "
            continue
        yield pending + line
        pending = ""
    if pending:
        yield pending


def _read_obj(path):
    verts, faces = [], []
    with open(path, "r", encoding="utf-8", errors="replace") as fh:
        for number, line in enumerate(_obj_lines(fh), start=1):
            parts = line.split("#", 1)[0].split()
            if not parts:
                continue
            if parts[0] == "v":
                if len(parts) < 4:
                    raise MeshError("%s line %d: a vertex needs three coordinates"
                                    % (path, number))
                verts.append([float(x) for x in parts[1:4]])
            elif parts[0] == "f":
                idx = []
                for token in parts[1:]:
                    i = int(token.split("/")[0])
                    if i == 0:
                        raise MeshError("%s line %d: vertex index 0" % (path, number))
                    idx.append(i - 1 if i > 0 else len(verts) + i)
                if len(idx) < 3:
                    raise MeshError("%s line %d: a face needs three vertices" % (path, number))
                faces.extend(_fan(idx))
    return verts, faces


# -- STL ---------------------------------------------------------------------------------------

def _read_stl(path):
    with open(path, "rb") as fh:
        data = fh.read()
    if len(data) >= 84:
        (n,) = struct.unpack_from("<I", data, 80)
        if 84 + 50 * n == len(data):
            return _stl_binary(data, n)
    if data.lstrip()[:5].lower() == b"solid":
        return _stl_ascii(data.decode("utf-8", errors="replace"))
    raise MeshError("%s is neither a binary STL (size does not match its triangle count) nor "
                    "an ASCII STL" % path)


def _stl_binary(data, n):
    rec = np.dtype([("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
    tri = np.frombuffer(data, dtype=rec, count=n, offset=84)["v"].astype(np.float64)
    return tri.reshape(-1, 3), np.arange(3 * n).reshape(-1, 3)


def _stl_ascii(text):
    verts = [[float(x) for x in line.split()[1:4]] for line in text.splitlines()
             if line.strip().lower().startswith("vertex")]
    if len(verts) % 3:
        raise MeshError("an ASCII STL with %d vertices, not three per facet" % len(verts))
    return verts, np.arange(len(verts)).reshape(-1, 3)


# -- PLY ---------------------------------------------------------------------------------------

_PLY_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2",
              "int16": "i2", "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4",
              "uint": "u4", "uint32": "u4", "float": "f4", "float32": "f4", "double": "f8",
              "float64": "f8"}


def _ply_header(fh, path):
    if fh.readline().strip() != b"ply":
        raise MeshError("%s does not start with 'ply'" % path)
    fmt, elements = None, []
    while True:
        line = fh.readline()
        if not line:
            raise MeshError("%s: the PLY header has no end_header" % path)
        words = line.decode("ascii", errors="replace").split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "end_header":
            return fmt, elements
        if words[0] == "format":
            fmt = words[1]
        elif words[0] == "element":
            elements.append((words[1], int(words[2]), []))
        elif words[0] == "property":
            if words[1] == "list":
                elements[-1][2].append((words[4], "list", _PLY_TYPES[words[2]],
                                        _PLY_TYPES[words[3]]))
            else:
                elements[-1][2].append((words[2], _PLY_TYPES[words[1]], None, None))


def _read_ply(path):
    with open(path, "rb") as fh:
        fmt, elements = _ply_header(fh, path)
        body = fh.read()
    if fmt == "ascii":
        return _ply_ascii(body.decode("ascii", errors="replace").split(), elements)
    if fmt not in ("binary_little_endian", "binary_big_endian"):
        raise MeshError("%s: unknown PLY format %r" % (path, fmt))
    return _ply_binary(body, elements, "<" if fmt == "binary_little_endian" else ">")


def _ply_vertex_columns(props, path="PLY"):
    names = [p[0] for p in props]
    if not all(a in names for a in "xyz"):
        raise MeshError("%s: the vertices have no x, y, z" % path)
    return [names.index(a) for a in "xyz"]


def _ply_ascii(tokens, elements):
    pos, verts, faces = 0, [], []
    for name, count, props in elements:
        for _ in range(count):
            row = []
            for _, kind, _, _ in props:
                if kind == "list":
                    k = int(tokens[pos])
                    row.append([int(t) for t in tokens[pos + 1:pos + 1 + k]])
                    pos += 1 + k
                else:
                    row.append(float(tokens[pos]))
                    pos += 1
            if name == "vertex":
                verts.append([row[i] for i in _ply_vertex_columns(props)])
            elif name == "face":
                faces.extend(_fan(_ply_face_list(row, props)))
    return verts, faces


def _ply_face_list(row, props):
    for value, (pname, kind, _, _) in zip(row, props):
        if kind == "list" and pname in ("vertex_indices", "vertex_index"):
            return value
    raise MeshError("PLY faces have no vertex_indices")


def _ply_binary(body, elements, endian):
    pos, verts, faces = 0, np.zeros((0, 3)), []
    for name, count, props in elements:
        if all(kind != "list" for _, kind, _, _ in props):
            dt = np.dtype([(p[0], endian + p[1]) for p in props])
            table = np.frombuffer(body, dtype=dt, count=count, offset=pos)
            pos += dt.itemsize * count
            if name == "vertex":
                _ply_vertex_columns(props)
                verts = np.column_stack([table[a].astype(np.float64) for a in "xyz"])
            continue
        for _ in range(count):
            row = []
            for _, kind, count_type, item_type in props:
                if kind == "list":
                    ct, it = np.dtype(endian + count_type), np.dtype(endian + item_type)
                    k = int(np.frombuffer(body, ct, 1, pos)[0])
                    pos += ct.itemsize
                    row.append([int(i) for i in np.frombuffer(body, it, k, pos)])
                    pos += it.itemsize * k
                else:
                    t = np.dtype(endian + kind)
                    row.append(float(np.frombuffer(body, t, 1, pos)[0]))
                    pos += t.itemsize
            if name == "face":
                faces.extend(_fan(_ply_face_list(row, props)))
    return verts, faces
