"""dcf's one mesh reader (dcf.mesh) on files written the ways real parts arrive: a textured OBJ
with quads, an n-gon, v/vt/vn and negative indices, several objects and unwelded vertices;
binary and ASCII STL (a binary one whose header starts with 'solid'); ASCII and binary PLY."""

import struct

import numpy as np
import pytest

import meshes
from dcf import mesh

BOX = meshes.box(0.06, 0.04, 0.02)


def box_volume(v, f):
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    return abs(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def corners(sx=0.06, sy=0.04, sz=0.02):
    return np.array([[x, y, z] for z in (-sz / 2, sz / 2) for y in (-sy / 2, sy / 2)
                     for x in (-sx / 2, sx / 2)])


# The box's six sides as quads (indices into corners(), counter-clockwise from outside).
QUADS = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]


def textured_obj(path):
    """A box as exported by modelling tools: texture coordinates and normals counted apart
    from the vertices, quads, negative indices, an 'o' and a 'g', comments, a material."""
    v = corners()
    lines = ["# exported", "mtllib box.mtl", "o Box"]
    lines += ["v %.6f %.6f %.6f 0.5 0.5 0.5" % tuple(p) for p in v]
    lines += ["vt 0 0", "vt 1 0", "vt 1 1", "vt 0 1", "vt 0.5 0.5"]
    lines += ["vn 0 0 -1", "vn 0 0 1", "vn 0 -1 0", "vn 0 1 0", "vn -1 0 0", "vn 1 0 0"]
    lines += ["usemtl wood", "s 1"]
    for k, q in enumerate(QUADS[:3]):
        lines.append("f " + " ".join("%d/%d/%d" % (i + 1, j + 1, k + 1) for j, i in enumerate(q)))
    lines.append("g second")
    for q in QUADS[3:5]:  # negative: relative to the 8 vertices read so far
        lines.append("f " + " ".join("%d//%d" % (i - 8, 1) for i in q))
    lines.append("f %d/1 %d/2 %d/3 \\\n %d/4" % tuple(i + 1 for i in QUADS[5]))
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def test_a_textured_obj_with_quads_and_negative_indices_is_the_box(tmp_path):
    v, f = mesh.read_mesh(textured_obj(tmp_path / "box.obj"))
    assert v.shape == (8, 3) and f.shape == (12, 3)
    assert mesh.check_mesh(v, f) is None
    assert box_volume(v, f) == pytest.approx(0.06 * 0.04 * 0.02)


def test_an_ngon_is_fanned_and_unwelded_triangles_are_welded(tmp_path):
    # A hexagonal prism with each triangle's corners written anew (as STL-like exports do),
    # caps as one hexagon each.
    a = np.linspace(0, 2 * np.pi, 6, endpoint=False)
    ring = np.column_stack([0.02 * np.cos(a), 0.02 * np.sin(a)])
    lines, n = [], 0
    for i in range(6):
        j = (i + 1) % 6
        for tri in (((i, 0), (j, 0), (j, 1)), ((i, 0), (j, 1), (i, 1))):
            for k, top in tri:
                lines.append("v %.6f %.6f %.6f" % (ring[k, 0], ring[k, 1], 0.01 * top))
            lines.append("f %d %d %d" % (n + 1, n + 2, n + 3))
            n += 3
    lines.append("o caps")
    for top, order in ((0, range(5, -1, -1)), (1, range(6))):
        for k in order:
            lines.append("v %.6f %.6f %.6f" % (ring[k, 0], ring[k, 1], 0.01 * top))
        lines.append("f " + " ".join(str(-6 + m) for m in range(6)))
    path = tmp_path / "hex.obj"
    path.write_text("\n".join(lines) + "\n")
    v, f = mesh.read_mesh(str(path))
    assert v.shape == (12, 3)
    assert f.shape == (12 + 8, 3)
    assert mesh.check_mesh(v, f) is None


def write_stl_binary(path, v, f, header=b"solid but binary"):
    with open(path, "wb") as fh:
        fh.write(header.ljust(80, b" "))
        fh.write(struct.pack("<I", len(f)))
        for t in f:
            fh.write(struct.pack("<3f", 0, 0, 0))
            for i in t:
                fh.write(struct.pack("<3f", *v[i]))
            fh.write(struct.pack("<H", 0))
    return str(path)


def write_stl_ascii(path, v, f):
    lines = ["solid part"]
    for t in f:
        lines += ["  facet normal 0 0 0", "    outer loop"]
        lines += ["      vertex %.6e %.6e %.6e" % tuple(v[i]) for i in t]
        lines += ["    endloop", "  endfacet"]
    path.write_text("\n".join(lines + ["endsolid part"]) + "\n")
    return str(path)


@pytest.mark.parametrize("writer", [write_stl_binary, write_stl_ascii])
def test_stl_binary_and_ascii(tmp_path, writer):
    v, f = BOX
    got_v, got_f = mesh.read_mesh(writer(tmp_path / "box.stl", v, f))
    assert got_v.shape == (8, 3) and got_f.shape == (12, 3)
    assert mesh.check_mesh(got_v, got_f) is None
    assert box_volume(got_v, got_f) == pytest.approx(0.06 * 0.04 * 0.02, rel=1e-5)


def write_ply(path, v, quads, binary):
    head = ["ply", "format %s 1.0" % ("binary_little_endian" if binary else "ascii"),
            "comment made by a test", "element vertex %d" % len(v), "property float x",
            "property float y", "property float z", "property uchar red",
            "element face %d" % len(quads), "property list uchar int vertex_indices",
            "end_header"]
    with open(path, "wb") as fh:
        fh.write(("\n".join(head) + "\n").encode())
        if binary:
            for p in v:
                fh.write(struct.pack("<3fB", *p, 200))
            for q in quads:
                fh.write(struct.pack("<B%di" % len(q), len(q), *q))
        else:
            fh.write("".join("%.6f %.6f %.6f 200\n" % tuple(p) for p in v).encode())
            fh.write("".join("%d %s\n" % (len(q), " ".join(map(str, q))) for q in quads).encode())
    return str(path)


@pytest.mark.parametrize("binary", [False, True])
def test_ply_with_quads(tmp_path, binary):
    v, f = mesh.read_mesh(write_ply(tmp_path / "box.ply", corners(), QUADS, binary))
    assert v.shape == (8, 3) and f.shape == (12, 3)
    assert box_volume(v, f) == pytest.approx(0.06 * 0.04 * 0.02, rel=1e-5)


def test_unusable_files_say_why(tmp_path):
    with pytest.raises(mesh.MeshError, match="not a file"):
        mesh.read_mesh(str(tmp_path / "none.obj"))
    (tmp_path / "empty.obj").write_text("# nothing\nv 0 0 0\n")
    with pytest.raises(mesh.MeshError, match="no faces"):
        mesh.read_mesh(str(tmp_path / "empty.obj"))
    (tmp_path / "bad.obj").write_text("v 0 0 zero\nf 1 2 3\n")
    with pytest.raises(mesh.MeshError, match="can't be read"):
        mesh.read_mesh(str(tmp_path / "bad.obj"))
    (tmp_path / "far.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")
    with pytest.raises(mesh.MeshError, match="missing vertices"):
        mesh.read_mesh(str(tmp_path / "far.obj"))
    (tmp_path / "part.step").write_text("ISO-10303-21;\n")
    with pytest.raises(mesh.MeshError, match="unknown mesh format"):
        mesh.read_mesh(str(tmp_path / "part.step"))
    (tmp_path / "trunc.stl").write_bytes(b"\0" * 80 + struct.pack("<I", 5) + b"\0" * 20)
    with pytest.raises(mesh.MeshError, match="neither"):
        mesh.read_mesh(str(tmp_path / "trunc.stl"))


def test_open_and_flat_surfaces_are_not_parts():
    v, f = BOX
    assert "not a closed surface" in mesh.check_mesh(v, f[2:])
    flat = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    twice = np.array([[0, 1, 2], [0, 2, 1]])
    assert "no volume" in mesh.check_mesh(flat, twice)
    assert "no faces" in mesh.check_mesh(v, f[:0])
    # A few open edges (a stray seam in a large mesh) are tolerated: V-HACD fills from outside.
    tv, tf = meshes.tube(0.03, 0.024, 0.03, segments=64)
    assert mesh.check_mesh(tv, tf[1:]) is None


def test_written_obj_reads_back_exactly(tmp_path):
    v, f = BOX
    path = mesh.write_obj(str(tmp_path / "clean.obj"), v, f, comment="clean")
    v2, f2 = mesh.read_mesh(path)
    np.testing.assert_array_equal(f2, f)
    np.testing.assert_allclose(v2, v, atol=1e-9)
