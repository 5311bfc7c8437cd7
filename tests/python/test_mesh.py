"""dcf's one mesh reader (dcf.mesh) on files written the ways real parts arrive: a textured OBJ
with quads, an n-gon, v/vt/vn and negative indices, several objects and unwelded vertices;
binary and ASCII STL (a binary one whose header starts with 'solid'); ASCII and binary PLY."""

import struct
import warnings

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


# An L-shaped prism whose caps are single 6-gons, starting at a corner from which a fan
# covers the L's notch (the sweep's reproduction): area 0.0088 m2, volume 4e-5 m3.
L_PROFILE = [(0.02, 0.06), (0, 0.06), (0, 0), (0.06, 0), (0.06, 0.02), (0.02, 0.02)]
L_FACES = [(5, 4, 3, 2, 1, 0), (6, 7, 8, 9, 10, 11)] + \
    [(i, (i + 1) % 6, (i + 1) % 6 + 6, i + 6) for i in range(6)]


def l_prism(turn=np.eye(3)):
    return np.array([[x, y, z] for z in (0, 0.02) for x, y in L_PROFILE]) @ turn.T


def areas(v, f):
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)


def write_obj_polygons(path, v, polygons):
    path.write_text("".join("v %.17g %.17g %.17g\n" % tuple(p) for p in v)
                    + "".join("f %s\n" % " ".join(str(i + 1) for i in q) for q in polygons))
    return str(path)


# Tilted: the caps' plane is no coordinate plane, and far from the origin.
TILT = np.linalg.qr(np.array([[1.0, 0.3, 0.2], [0.1, 1.0, -0.4], [0.5, 0.2, 1.0]]))[0]


@pytest.mark.parametrize("kind", ["obj", "obj tilted", "ascii ply", "binary ply"])
def test_a_concave_ngon_is_triangulated_inside_its_outline(tmp_path, kind):
    v = l_prism(TILT) + [3.0, -2.0, 1.0] if kind == "obj tilted" else l_prism()
    if "ply" in kind:
        path = write_ply(tmp_path / "l.ply", v, L_FACES, binary=kind == "binary ply")
    else:
        path = write_obj_polygons(tmp_path / "l.obj", v, L_FACES)
    got_v, got_f = mesh.read_mesh(path)
    # A fan from the first corner covers the notch twice (once each way): more area than the
    # part has, though the same volume.
    assert got_f.shape == (2 * 4 + 12, 3)
    assert areas(got_v, got_f).sum() == pytest.approx(0.0088, rel=1e-6)
    assert box_volume(got_v, got_f) == pytest.approx(4e-5, rel=1e-6)
    assert mesh.check_mesh(got_v, got_f) is None


def test_a_convex_ngon_is_fanned_as_before(tmp_path):
    # Clean files and caches of parts read before stay as they were.
    a = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    ring = np.column_stack([0.03 * np.cos(a), 0.03 * np.sin(a)])
    v = np.array([[x, y, z] for z in (-0.01, 0.01) for x, y in ring])
    caps = [tuple(range(7, -1, -1)), tuple(range(8, 16))]
    sides = [(i, (i + 1) % 8, (i + 1) % 8 + 8, i + 8) for i in range(8)]
    _, f = mesh.read_mesh(write_obj_polygons(tmp_path / "oct.obj", v, caps + sides))
    expected = [t for q in caps + sides for t in mesh._fan(list(q))]
    np.testing.assert_array_equal(f, expected)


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


def test_a_mesh_error_is_told_without_its_path_where_the_caller_names_the_file():
    path = "/x/part one.stl"
    assert mesh.reason(path + " can't be simulated: it is not a closed surface", path) == \
        "It is not a closed surface."
    assert mesh.reason(path + " holds no faces", path) == "It holds no faces."
    assert mesh.reason(path + " line 3: a vertex needs three coordinates", path) == \
        "Line 3: a vertex needs three coordinates."
    assert mesh.reason(path + ": unknown mesh format '.step'", path) == \
        "Unknown mesh format '.step'."
    assert mesh.reason("V-HACD found no convex hull in it", path) == \
        "V-HACD found no convex hull in it."
    assert mesh.reason("/x/other.stl holds no faces", path) == "/x/other.stl holds no faces."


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


# -- files as some tools write them: a byte-order mark, padded or ambiguous STL, PLY types ----

BOM = b"\xef\xbb\xbf"


def obj_text(v, f):
    return "".join("v %.6f %.6f %.6f\n" % tuple(p) for p in v) + \
        "".join("f %d %d %d\n" % tuple(t + 1) for t in f)


def test_a_byte_order_mark_is_ignored(tmp_path):
    v, f = BOX
    # An unused vertex at the end: were the first one dropped, every face would shift by one.
    (tmp_path / "bom.obj").write_bytes(BOM + (obj_text(v, f) + "v 1 1 1\n").encode())
    got_v, got_f = mesh.read_mesh(str(tmp_path / "bom.obj"))
    np.testing.assert_array_equal(got_f, f)
    np.testing.assert_allclose(got_v, v, atol=1e-9)
    stl = write_stl_ascii(tmp_path / "bom.stl", v, f)
    with open(stl, "rb") as fh:
        data = fh.read()
    (tmp_path / "bom.stl").write_bytes(BOM + data)
    assert mesh.read_mesh(stl)[1].shape == (12, 3)
    ply = write_ply(tmp_path / "bom.ply", corners(), QUADS, binary=True)
    with open(ply, "rb") as fh:
        data = fh.read()
    (tmp_path / "bom.ply").write_bytes(BOM + data)
    assert mesh.read_mesh(ply)[1].shape == (12, 3)


def test_binary_stl_with_trailing_bytes_is_binary(tmp_path):
    v, f = BOX
    for header in (b"solid but binary", b"binary"):
        path = write_stl_binary(tmp_path / "pad.stl", v, f, header=header)
        with open(path, "ab") as fh:
            fh.write(b"\0\0")
        got_v, got_f = mesh.read_mesh(path)
        assert got_f.shape == (12, 3) and box_volume(got_v, got_f) == pytest.approx(
            0.06 * 0.04 * 0.02, rel=1e-5)
    path = recount_stl(write_stl_binary(tmp_path / "count0.stl", v, f), 0)
    with pytest.raises(mesh.MeshError, match="counts 0 triangles, yet 600 bytes follow"):
        mesh.read_mesh(path)


def recount_stl(path, n):
    """The binary STL at `path` with its header's triangle count set to `n`."""
    with open(path, "r+b") as fh:
        fh.seek(80)
        fh.write(struct.pack("<I", n))
    return path


def test_binary_stl_counting_too_few_triangles_is_refused(tmp_path):
    # 12 triangles counted as 10: reading the 10 would drop two faces of the box unseen;
    # 50 bytes of zeros after a right count are padding.
    v, f = BOX
    path = recount_stl(write_stl_binary(tmp_path / "under.stl", v, f), 10)
    with pytest.raises(mesh.MeshError, match="counts 10 triangles, yet 2 more whole triangles"):
        mesh.read_mesh(path)
    path = write_stl_binary(tmp_path / "zeros.stl", v, f)
    with open(path, "ab") as fh:
        fh.write(b"\0" * 50)
    assert mesh.read_mesh(path)[1].shape == (12, 3)


def ply_ascii(path, vertex_props, face_props, vertex_rows, face_rows):
    head = ["ply", "format ascii 1.0", "element vertex %d" % len(vertex_rows)]
    head += ["property %s" % p for p in vertex_props]
    head += ["element face %d" % len(face_rows)] + ["property %s" % p for p in face_props]
    body = [" ".join(map(str, r)) for r in list(vertex_rows) + list(face_rows)]
    path.write_text("\n".join(head + ["end_header"] + body) + "\n")
    return str(path)


def test_ascii_ply_lists_and_64_bit_types_are_read_as_declared(tmp_path):
    # MeshLab writes texture coordinates as a float list per face; some tools int64 columns.
    verts = [list(p) + [2 ** 40] for p in corners()]
    faces = []
    for q in QUADS:
        faces.append([4] + list(q) + [8] + [0.1, 0.25] * 4 + [7])
    path = ply_ascii(tmp_path / "tex.ply",
                     ["float x", "float y", "float z", "uint64 stamp"],
                     ["list uchar int vertex_indices", "list uchar float texcoord",
                      "int64 id"], verts, faces)
    v, f = mesh.read_mesh(path)
    assert v.shape == (8, 3) and f.shape == (12, 3)
    assert box_volume(v, f) == pytest.approx(0.06 * 0.04 * 0.02, rel=1e-5)


def test_a_binary_ply_with_a_list_on_its_vertices_is_read_as_its_ascii_twin(tmp_path):
    # Texture coordinates as a list per vertex: rows of varying length, read one by one.
    head = ["ply", "format %s 1.0", "element vertex 8", "property float x", "property float y",
            "property float z", "property list uchar float texcoord", "property uchar red",
            "element face %d" % len(QUADS), "property list uchar int vertex_indices",
            "end_header", ""]
    binary = tmp_path / "bin.ply"
    with open(binary, "wb") as fh:
        fh.write("\n".join(head).replace("%s", "binary_little_endian").encode())
        for i, p in enumerate(corners()):
            fh.write(struct.pack("<3fB%dfB" % (i % 3), *p, i % 3, *[0.5] * (i % 3), 7))
        for q in QUADS:
            fh.write(struct.pack("<B4i", 4, *q))
    ascii_ = tmp_path / "ascii.ply"
    ascii_.write_text("\n".join(head).replace("%s", "ascii")
                      + "".join("%.6f %.6f %.6f %d%s 7\n" % (*p, i % 3, " 0.5" * (i % 3))
                                for i, p in enumerate(corners()))
                      + "".join("4 %d %d %d %d\n" % tuple(q) for q in QUADS))
    v, f = mesh.read_mesh(str(binary))
    twin_v, twin_f = mesh.read_mesh(str(ascii_))
    assert v.shape == (8, 3) and f.shape == (12, 3)
    assert np.allclose(v, twin_v) and (f == twin_f).all()


def test_a_mesh_of_degenerate_triangles_only_holds_no_faces(tmp_path):
    # Every triangle with two equal corners (a broken export): nothing is left once welded.
    (tmp_path / "flat.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 1 2\nf 2 3 3\n")
    with pytest.raises(mesh.MeshError, match=r"flat.obj holds no faces: all its 2 triangles "
                                             r"are degenerate \(two equal corners\)"):
        mesh.read_mesh(str(tmp_path / "flat.obj"))


def test_ply_reading_failures_are_mesh_errors(tmp_path):
    path = ply_ascii(tmp_path / "odd.ply", ["float x", "float y", "float z", "quad w"],
                     ["list uchar int vertex_indices"], [[0, 0, 0, 1]], [[3, 0, 0, 0]])
    with pytest.raises(mesh.MeshError, match="unknown PLY property type 'quad'"):
        mesh.read_mesh(path)
    path = ply_ascii(tmp_path / "short.ply", ["float x", "float y", "float z"],
                     ["list uchar int vertex_indices"], [[0, 0, 0]] * 3, [[3, 0, 1]])
    with pytest.raises(mesh.MeshError, match="end inside the face element"):
        mesh.read_mesh(path)


def test_absurd_coordinates_are_a_clear_error_without_warnings(tmp_path):
    v, f = BOX
    (tmp_path / "huge.obj").write_text(obj_text(v * 1e160, f))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(mesh.MeshError, match="coordinates as large as"):
            mesh.read_mesh(str(tmp_path / "huge.obj"))
    # Far from the origin is not absurd.
    (tmp_path / "far.obj").write_text(obj_text(v + 1e8, f))
    assert mesh.read_mesh(str(tmp_path / "far.obj"))[1].shape == (12, 3)


# -- orientation ----------------------------------------------------------------------------

def mass_properties(v, f):
    from dcf import binpick
    return binpick.mesh_mass_properties(v, f)


def wound(kind, f):
    f = f.copy()
    if kind == "inside out":
        return f[:, ::-1].copy()
    if kind == "checkerboard":
        f[::2] = f[::2, ::-1]
    elif kind == "one face":
        f[5] = f[5, ::-1]
    elif kind == "first face":  # the face orientation spreads from
        f[0] = f[0, ::-1]
    return f


@pytest.mark.parametrize("kind", ["inside out", "checkerboard", "one face", "first face"])
def test_faces_are_turned_outward_over_each_closed_piece(tmp_path, kind):
    v, f = meshes.l_bracket(0.08, 0.08, 0.01, 0.03)
    v = v + [0.01, -0.02, 0.03]
    good_v, good_f = mesh.read_mesh(meshes.write_obj(tmp_path / "good.obj", v, f))
    repairs = []
    got_v, got_f = mesh.read_mesh(meshes.write_obj(tmp_path / "bad.obj", v, wound(kind, f)),
                                  repairs)
    assert mesh.check_mesh(got_v, got_f) is None
    volume, com = mass_properties(got_v, got_f)
    good_volume, good_com = mass_properties(good_v, good_f)
    assert volume == pytest.approx(good_volume, rel=1e-12)
    np.testing.assert_allclose(com, good_com, atol=1e-12)
    assert mesh._signed_volumes(got_v, got_f).sum() > 0
    assert len(repairs) == 1
    if kind == "inside out":
        np.testing.assert_array_equal(got_f, good_f)  # the very mesh: the same clean file
        assert "inside out" in repairs[0]
    else:
        assert "inconsistently" in repairs[0]


def test_a_mostly_inside_out_mesh_is_not_said_to_be_turned_like_the_others(tmp_path):
    # Three faces outward, the rest inward: the turned faces are the majority.
    v, f = meshes.l_bracket(0.08, 0.08, 0.01, 0.03)
    bad = f[:, ::-1].copy()
    bad[[1, 4, 9]] = f[[1, 4, 9]]
    repairs = []
    mesh.read_mesh(meshes.write_obj(tmp_path / "bad.obj", v, bad), repairs)
    assert repairs == ["Its faces were wound inconsistently, most of them inward: %d of its "
                       "%d faces were turned to face outward" % (len(f) - 3, len(f))]


def test_a_well_wound_mesh_comes_back_as_it_was():
    for v, f in (BOX, meshes.tube(0.03, 0.024, 0.03), meshes.cylinder(0.02, 0.05)):
        got, repairs = mesh.orient(v, f)
        assert got is f or np.array_equal(got, f)
        assert repairs == []


def box_at(size, centre, offset=0):
    v, f = meshes.box(*size)
    return v + centre, f + offset


def test_a_cavity_stays_inward_and_crossing_pieces_outward():
    # A hollow box: an inner shell wound inward is a cavity, not a part to turn over.
    ov, of = box_at((0.06, 0.04, 0.04), (0, 0, 0))
    iv, i_f = box_at((0.02, 0.02, 0.02), (0.01, 0, 0), offset=len(ov))
    v, f = np.vstack([ov, iv]), np.vstack([of, i_f[:, ::-1]])
    got, repairs = mesh.orient(v, f)
    assert repairs == [] and np.array_equal(got, f)
    assert mass_properties(v, got)[0] == pytest.approx(0.06 * 0.04 * 0.04 - 0.02 ** 3)
    # Inside out as a whole, both shells are turned back.
    got, repairs = mesh.orient(v, f[:, ::-1])
    np.testing.assert_array_equal(got, f)
    assert "in 2 of its 2 closed pieces" in repairs[0]
    # A hammer: head and handle cross each other; each is outward, one comes inverted.
    hv, hf = box_at((0.03, 0.1, 0.03), (0, 0, 0))
    sv, sf = box_at((0.2, 0.015, 0.015), (0.09, 0, 0), offset=len(hv))
    v, f = np.vstack([hv, sv]), np.vstack([hf, sf])
    assert mesh.orient(v, f)[1] == []
    got, repairs = mesh.orient(v, np.vstack([hf, sf[:, ::-1]]))
    np.testing.assert_array_equal(got, f)
    assert "in 1 of its 2 closed pieces" in repairs[0]


def test_open_surfaces_keep_their_winding():
    v, f = BOX
    opened = wound("checkerboard", f)[2:]
    got, repairs = mesh.orient(v, opened)
    assert repairs == [] and np.array_equal(got, opened)
    assert "not a closed surface" in mesh.check_mesh(v, got)


@pytest.mark.parametrize("flaw", ["a triangle missing", "a triangle doubled"])
def test_a_nearly_closed_inside_out_mesh_is_turned_outward(tmp_path, flaw):
    # The triangle's edges belong to one triangle, or to three: no piece is closed.
    v, f = meshes.cylinder(0.03, 0.06)
    f = f[1:] if flaw == "a triangle missing" else np.vstack([f, f[:1]])
    repairs = []
    got_v, got_f = mesh.read_mesh(meshes.write_obj(tmp_path / "bad.obj", v, f[:, ::-1]),
                                  repairs)
    np.testing.assert_array_equal(got_f, mesh.read_mesh(
        meshes.write_obj(tmp_path / "good.obj", v, f))[1])
    assert mesh._signed_volumes(got_v, got_f).sum() > 0
    assert repairs == ["Its faces were wound inward (inside out): all %d were turned "
                       "outward" % len(f)]
    assert mesh.check_mesh(got_v, got_f) is None


def test_an_open_cavity_stays_inward_and_an_inside_out_tangle_is_refused():
    ov, of = box_at((0.06, 0.04, 0.04), (0, 0, 0))
    iv, i_f = box_at((0.02, 0.02, 0.02), (0.01, 0, 0), offset=len(ov))
    v, f = np.vstack([ov, iv]), np.vstack([of, i_f[1:, ::-1]])
    got, repairs = mesh.orient(v, f)
    assert repairs == [] and np.array_equal(got, f)
    # Inside out, open and wound both ways: nothing to go by, so no part to simulate.
    cv, cf = meshes.cylinder(0.03, 0.06)
    cf = cf[1:, ::-1].copy()
    cf[10] = cf[10, ::-1]
    got, repairs = mesh.orient(cv, cf)
    assert repairs == [] and np.array_equal(got, cf)
    assert "wound inward (inside out) and can't be turned outward" in mesh.check_mesh(cv, got)


def test_boxes_within_are_all_pairs_of_nested_boxes():
    rng = np.random.default_rng(1)
    lo = rng.integers(0, 6, size=(300, 3)).astype(float)
    hi = lo + rng.integers(0, 4, size=(300, 3))
    lo[:5], hi[:5] = lo[5:10], hi[5:10]  # equal boxes: each inside the other
    brute = (lo[:, None] >= lo[None]).all(-1) & (hi[:, None] <= hi[None]).all(-1)
    np.fill_diagonal(brute, False)
    assert mesh._boxes_within(lo, hi) == np.argwhere(brute).tolist()
    assert mesh._boxes_within(lo, hi, chunk=7) == np.argwhere(brute).tolist()


def test_thousands_of_separate_bodies_are_oriented_each():
    # 3,000 boxes side by side (no box within another: the nesting test compares no pair),
    # every third inside out, and one hollow box whose cavity must stay inward.
    parts, n = [], 0
    for k in range(3000):
        v, f = box_at((0.01, 0.01, 0.01), (0.02 * (k % 60), 0.02 * (k // 60), 0), offset=n)
        parts.append((v, f[:, ::-1] if k % 3 == 0 else f))
        n += len(v)
    ov, of = box_at((0.06, 0.04, 0.04), (0, 0, 0.1), offset=n)
    iv, i_f = box_at((0.02, 0.02, 0.02), (0.01, 0, 0.1), offset=n + 8)
    parts += [(ov, of), (iv, i_f[:, ::-1])]
    v = np.vstack([p[0] for p in parts])
    f = np.vstack([p[1] for p in parts])
    got, repairs = mesh.orient(v, f)
    turned = np.repeat(np.arange(3002) % 3 == 0, 12) & (np.arange(12 * 3002) < 12 * 3000)
    expected = np.where(turned[:, None], f[:, ::-1], f)
    np.testing.assert_array_equal(got, expected)
    assert repairs == ["Its faces were wound inward (inside out) in 1000 of its 3002 closed "
                       "pieces: all 12000 were turned outward"]


def test_a_short_ascii_stl_vertex_line_is_named(tmp_path):
    v, f = BOX
    path = write_stl_ascii(tmp_path / "ragged.stl", v, f)
    lines = (tmp_path / "ragged.stl").read_text().split("\n")
    lines[3] = "      vertex 0.01 0.02"
    (tmp_path / "ragged.stl").write_text("\n".join(lines))
    with pytest.raises(mesh.MeshError, match=r"ragged.stl line 4: a vertex needs three "
                                             r"coordinates$"):
        mesh.read_mesh(path)


@pytest.mark.parametrize("header", [b"solid part exported by a CAD tool", b"binary"])
def test_a_truncated_binary_stl_is_a_size_mismatch_whatever_its_header(tmp_path, header):
    v, f = BOX
    path = write_stl_binary(tmp_path / "trunc.stl", v, f, header=header)
    with open(path, "rb") as fh:
        data = fh.read()
    (tmp_path / "trunc.stl").write_bytes(data[:-30])
    with pytest.raises(mesh.MeshError, match="neither a binary STL \\(size does not match"):
        mesh.read_mesh(path)


@pytest.mark.parametrize("reversed_first", [False, True])
def test_a_double_sided_export_is_read_single_sided(tmp_path, reversed_first):
    # Each face given twice, once each way (as double-sided exports write them): the surface
    # encloses no volume however it is wound, until one of each pair is dropped.
    v, f = BOX
    both = np.vstack([f[:, ::-1], f] if reversed_first else [f, f[:, ::-1]])
    repairs = []
    got_v, got_f = mesh.read_mesh(meshes.write_obj(tmp_path / "two.obj", v, both), repairs)
    assert got_f.shape == (12, 3) and mesh.check_mesh(got_v, got_f) is None
    assert mesh._signed_volumes(got_v, got_f).sum() == pytest.approx(0.06 * 0.04 * 0.02)
    assert repairs[0] == ("Its faces were given twice, once each way (a double-sided "
                          "surface): 12 of its 24 faces were dropped, one of each pair")
    assert len(repairs) == (2 if reversed_first else 1)  # the first of each pair is kept
    # Faces repeated the same way are not twins: read as before.
    repairs = []
    got_v, got_f = mesh.read_mesh(meshes.write_obj(tmp_path / "same.obj", v, np.vstack([f, f])),
                                  repairs)
    assert got_f.shape == (24, 3) and repairs == []


def test_a_thin_sheet_given_both_ways_is_refused_as_open():
    sheet = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    f = np.array([[0, 1, 2], [0, 2, 3]])
    single, repairs = mesh.drop_reversed_twins(np.vstack([f, f[:, ::-1]]))
    assert np.array_equal(single, f) and len(repairs) == 1
    assert "not a closed surface" in mesh.check_mesh(sheet, single)


@pytest.mark.parametrize("binary", [False, True])
def test_ply_triangle_strips_are_read(tmp_path, binary):
    # The box's quads as strips (a, b, d, c), as scanners' PLY files give them: split by -1,
    # or joined by degenerate triangles (which keep the alternation), winding alternating.
    s = [[q[0], q[1], q[3], q[2]] for q in QUADS]
    rows = [s[0] + [-1] + s[1] + [-1] + s[2],
            s[3] + [s[3][-1], s[4][0]] + s[4] + [-1] + s[5]]
    head = ["ply", "format %s 1.0" % ("binary_big_endian" if binary else "ascii"),
            "element vertex 8", "property float x", "property float y", "property float z",
            "element tristrips %d" % len(rows), "property list int int vertex_indices",
            "end_header"]
    with open(tmp_path / "strips.ply", "wb") as fh:
        fh.write(("\n".join(head) + "\n").encode())
        if binary:
            fh.write(b"".join(struct.pack(">3f", *p) for p in corners()))
            fh.write(b"".join(struct.pack(">%di" % (len(r) + 1), len(r), *r) for r in rows))
        else:
            fh.write("".join("%.6f %.6f %.6f\n" % tuple(p) for p in corners()).encode())
            fh.write("".join("%d %s\n" % (len(r), " ".join(map(str, r))) for r in rows).encode())
    repairs = []
    v, f = mesh.read_mesh(str(tmp_path / "strips.ply"), repairs)
    assert v.shape == (8, 3) and f.shape == (12, 3) and mesh.check_mesh(v, f) is None
    assert repairs == []  # wound as the quads: the alternation is undone
    assert mesh._signed_volumes(v, f).sum() == pytest.approx(0.06 * 0.04 * 0.02, rel=1e-5)


def test_an_ascii_ply_row_is_read_from_its_own_line(tmp_path):
    # MeshLab's VCG writes more values on a face row than its header declares; read as one
    # stream of words, the extra ones shifted every later row (a float read as a count).
    faces = [[4] + list(q) + [8] + [0.629012, 0.417026] * 4 + [9] + [1] * 9 for q in QUADS]
    path = ply_ascii(tmp_path / "vcg.ply", ["float x", "float y", "float z"],
                     ["list uchar int vertex_indices", "list uchar float texcoord",
                      "uchar red", "uchar green", "uchar blue", "uchar alpha"],
                     corners(), faces)
    v, f = mesh.read_mesh(path)
    assert v.shape == (8, 3) and f.shape == (12, 3) and mesh.check_mesh(v, f) is None
    # A row that doesn't hold what its header declares is named by element and line.
    faces[2][1] = 0.5
    path = ply_ascii(tmp_path / "bad.ply", ["float x", "float y", "float z"],
                     ["list uchar int vertex_indices"], corners(), faces)
    with pytest.raises(mesh.MeshError, match="line 20: a row of the face element can't be "
                                             "read as its header declares it"):
        mesh.read_mesh(path)


def test_twins_in_a_solid_are_kept(tmp_path):
    # Two tetrahedra glued at a face (each with its own copy of it): the solid encloses a
    # volume with the inner wall, so it is read as before, wall and all.
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.3, 0.3, 1], [0.3, 0.3, -1]], float)
    f = np.array([(0, 2, 1), (0, 1, 3), (1, 2, 3), (2, 0, 3),
                  (0, 1, 2), (0, 4, 1), (1, 4, 2), (2, 4, 0)])
    repairs = []
    got_v, got_f = mesh.read_mesh(meshes.write_obj(tmp_path / "glued.obj", v, f), repairs)
    assert np.array_equal(got_f, f) and repairs == []


# -- messages: one face, one edge, one vertex -------------------------------------------------

def octahedron_with_a_fin():
    """An octahedron (poles 0 and 1) with a fin from pole to pole through corner 2: the fin's
    edge between the poles is the one open edge (its other two are the octahedron's)."""
    v = np.array([[0, 0, 1], [0, 0, -1], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]], float)
    ring = [2, 3, 4, 5]
    f = [(0, ring[i], ring[(i + 1) % 4]) for i in range(4)]
    f += [(1, ring[(i + 1) % 4], ring[i]) for i in range(4)] + [(0, 1, 2)]
    return v, np.array(f)


@pytest.mark.parametrize("case", ["turned", "dropped", "inside out", "open edge", "stl vertex",
                                  "stl byte"])
def test_messages_count_one_in_the_singular(tmp_path, case):
    if case == "turned":
        v, f = meshes.l_bracket(0.08, 0.08, 0.01, 0.03)
        repairs = []
        mesh.read_mesh(meshes.write_obj(tmp_path / "one.obj", v, wound("one face", f)), repairs)
        assert repairs == ["Its faces were wound inconsistently: 1 of its %d faces was turned "
                           "to face outward like the others" % len(f)]
    elif case == "dropped":  # a sheet of two triangles, the second given both ways
        single, repairs = mesh.drop_reversed_twins(np.array([[0, 1, 2], [0, 2, 3], [0, 3, 2]]))
        assert len(single) == 2 and repairs == ["Its faces were given twice, once each way (a "
                                                "double-sided surface): 1 of its 3 faces was "
                                                "dropped, one of each pair"]
    elif case == "inside out":  # one triangle, inside out about the middle of its box
        tri = np.array([[0, 0, 0], [1, 0, 0.2], [0, 1, 0.5]])
        _, repairs = mesh.orient(tri, np.array([[0, 2, 1]]))
        assert repairs == ["Its face was wound inward (inside out): it was turned outward"]
    elif case == "open edge":
        assert mesh.check_mesh(*octahedron_with_a_fin()) == (
            "it is not a closed surface: 1 of its 13 edges belongs to one triangle only (holes "
            "or unconnected pieces)")
    elif case == "stl vertex":
        (tmp_path / "one.stl").write_text("solid x\n vertex 0 0 0\nendsolid x\n")
        with pytest.raises(mesh.MeshError, match="an ASCII STL with 1 vertex, not three per "
                                                 "facet"):
            mesh.read_mesh(str(tmp_path / "one.stl"))
    else:
        (tmp_path / "count0.stl").write_bytes(b"\0" * 80 + struct.pack("<I", 0) + b"\0")
        with pytest.raises(mesh.MeshError, match="counts 0 triangles, yet 1 byte follows$"):
            mesh.read_mesh(str(tmp_path / "count0.stl"))


# -- ASCII PLY: a stream of words, rows wrapped over lines or joined on one -------------------

def ply_ascii_body(path, n_vertices, n_faces, body, vertex_props=("float x", "float y",
                                                                   "float z")):
    head = ["ply", "format ascii 1.0", "element vertex %d" % n_vertices]
    head += ["property %s" % p for p in vertex_props]
    head += ["element face %d" % n_faces, "property list uchar int vertex_indices",
             "end_header"]
    path.write_text("\n".join(head) + "\n" + body)
    return str(path)


def box_words():
    """The box's corners and quads as PLY rows of words."""
    verts = [["%.6f" % x for x in p] for p in corners()]
    faces = [[str(len(q))] + [str(i) for i in q] for q in QUADS]
    return verts, faces


@pytest.mark.parametrize("layout", ["wrapped", "joined", "one line", "mixed"])
def test_ascii_ply_rows_wrapped_over_lines_or_joined_on_one_are_read(tmp_path, layout):
    verts, faces = box_words()
    if layout == "wrapped":  # each row over two lines, a list cut after two indices
        body = "".join("%s %s\n%s\n" % tuple(r) for r in verts)
        body += "".join(" ".join(r[:3]) + "\n" + " ".join(r[3:]) + "\n" for r in faces)
    elif layout == "joined":  # two rows a line, vertices and faces
        rows = [" ".join(r) for r in verts + faces]
        body = "".join(" ".join(rows[i:i + 2]) + "\n" for i in range(0, len(rows), 2))
    elif layout == "one line":
        body = " ".join(" ".join(r) for r in verts + faces) + "\n"
    else:  # eight words a line, whatever the rows; and faces of three and four corners
        faces = faces[:1] + [["3"] + r[1:4] for r in faces[1:]] + \
            [["3", r[1], r[3], r[4]] for r in faces[1:]]
        words = [w for r in verts + faces for w in r]
        body = "".join(" ".join(words[i:i + 8]) + "\n" for i in range(0, len(words), 8))
    v, f = mesh.read_mesh(ply_ascii_body(tmp_path / "box.ply", 8, len(faces), body))
    plain = ply_ascii_body(tmp_path / "plain.ply", 8, len(faces),
                           "".join(" ".join(r) + "\n" for r in verts + faces))
    want_v, want_f = mesh.read_mesh(plain)
    np.testing.assert_array_equal(v, want_v)
    np.testing.assert_array_equal(f, want_f)
    assert f.shape == (12, 3) and mesh.check_mesh(v, f) is None


def test_a_short_ascii_ply_says_how_many_rows_it_holds(tmp_path):
    verts, faces = box_words()
    body = "".join(" ".join(r) + "\n" for r in verts[:5])
    path = ply_ascii_body(tmp_path / "five.ply", 8, 6, body)
    with pytest.raises(mesh.MeshError, match=r"five.ply can't be read as PLY: the PLY data end "
                                             r"inside the vertex element: the header declares "
                                             r"8 vertices but the data end after 5$"):
        mesh.read_mesh(path)
    # Wrapped rows, cut inside the fourth face's list.
    words = [w for r in verts + faces for w in r][:24 + 5 * 3 + 2]
    body = "".join(" ".join(words[i:i + 7]) + "\n" for i in range(0, len(words), 7))
    path = ply_ascii_body(tmp_path / "cut.ply", 8, 6, body)
    with pytest.raises(mesh.MeshError, match=r"the PLY data end inside the face element: the "
                                             r"header declares 6 faces but the data end after "
                                             r"3$"):
        mesh.read_mesh(path)


@pytest.mark.parametrize("extra", ["a row", "a word", "values"])
def test_an_ascii_ply_holding_more_than_its_header_declares_is_refused(tmp_path, extra):
    verts, faces = box_words()
    rows = [" ".join(r) for r in verts + faces]
    if extra == "a row":  # a seventh face
        rows.append("3 0 1 2")
    elif extra == "a word":  # text after the data
        rows.append("end")
    else:  # the last face's row joined with stray values on one line
        rows[-1] += " 7 7 7 7 7 7 7"
        rows[-2] += " 1 2\n3"
    path = ply_ascii_body(tmp_path / "extra.ply", 8, 6, "\n".join(rows) + "\n")
    if extra == "a word":
        message = r"line 24: 'end' is not a number$"
    elif extra == "a row":
        message = (r"line 24: the PLY data go on after the rows that the header declares "
                   r"\(8 vertices, 6 faces\): 4 more values$")
    else:  # read as a stream (a line short of a row a line), "1 2" is the sixth face
        message = (r"line 23: the PLY data go on after the rows that the header declares "
                   r"\(8 vertices, 6 faces\): 13 more values$")
    with pytest.raises(mesh.MeshError, match=message):
        mesh.read_mesh(path)


def test_a_word_that_is_no_number_is_named_with_its_line(tmp_path):
    verts, faces = box_words()
    verts[3][1] = "0.02x"
    path = ply_ascii_body(tmp_path / "x.ply", 8, 6, "".join(" ".join(r) + "\n"
                                                            for r in verts + faces))
    with pytest.raises(mesh.MeshError, match=r"x.ply can't be read as PLY: line 13: '0.02x' is "
                                             r"not a number$"):
        mesh.read_mesh(path)
    # Wrapped, the same word on its own line.
    body = "".join("%s\n%s\n%s\n" % tuple(r) for r in verts) + \
        "".join(" ".join(r) + "\n" for r in faces)
    path = ply_ascii_body(tmp_path / "y.ply", 8, 6, body)
    with pytest.raises(mesh.MeshError, match=r"line 20: '0.02x' is not a number$"):
        mesh.read_mesh(path)


# -- numbers written with a decimal comma (exporters in some locales) -------------------------

COMMA = r"'-0,03' is written with a decimal comma: re-export the file with a point as the " \
    r"decimal separator \(1\.5, not 1,5\)$"


@pytest.mark.parametrize("fmt", ["stl", "obj", "ascii ply", "wrapped ply"])
def test_a_decimal_comma_is_named_with_how_to_fix_it(tmp_path, fmt):
    v, f = BOX
    if fmt == "stl":
        path = write_stl_ascii(tmp_path / "box.stl", v, f)
        (tmp_path / "box.stl").write_text((tmp_path / "box.stl").read_text().replace(
            "vertex -3.000000e-02", "vertex -0,03", 1))
        line = 4
    elif fmt == "obj":
        (tmp_path / "box.obj").write_text(obj_text(v, f).replace("v -0.030000", "v -0,03", 1))
        path, line = str(tmp_path / "box.obj"), 1
    else:
        verts, faces = box_words()
        verts[0][0] = "-0,03"
        end = "\n" if fmt == "ascii ply" else " "
        body = "".join(" ".join(r) + end for r in verts + faces)
        path, line = ply_ascii_body(tmp_path / "box.ply", 8, 6, body), 10
    with pytest.raises(mesh.MeshError, match=r"box\.%s\b.* line %d: %s" % (fmt.split()[-1], line,
                                                                          COMMA)):
        mesh.read_mesh(path)


def test_commas_between_numbers_are_not_guessed_at(tmp_path):
    # "1,5,2" could be 1.5 and 2, or 1, 5 and 2: refused, as one decimal comma is.
    (tmp_path / "commas.obj").write_text("v 0,5,1,0,2,5\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(mesh.MeshError, match=r"commas.obj line 1: '0,5,1,0,2,5' holds commas: "
                                             r"decimal commas and commas between numbers can't "
                                             r"be told apart; re-export the file with a point as "
                                             r"the decimal separator and spaces between numbers$"):
        mesh.read_mesh(str(tmp_path / "commas.obj"))


def test_obj_errors_name_the_file_line_after_continued_lines(tmp_path):
    (tmp_path / "cont.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 \\\n0\nf 1 2 \\\n3\nv 1 1\n")
    with pytest.raises(mesh.MeshError, match=r"cont.obj line 7: a vertex needs three "
                                             r"coordinates$"):
        mesh.read_mesh(str(tmp_path / "cont.obj"))


# -- polygons whose outline crosses itself ----------------------------------------------------

# The box with its top's corners out of order: 4 5 6 7 runs across the top and back, a
# bow-tie whose two halves cancel (its Newell normal is zero).
BOW_TIE_QUADS = QUADS[:1] + [(4, 5, 6, 7)] + QUADS[2:]


def pentagon(order):
    a = np.pi / 2 + 2 * np.pi * np.arange(5) / 5
    ring = np.column_stack([np.cos(a), np.sin(a), np.zeros(5)])
    return ring[list(order)]


@pytest.mark.parametrize("kind", ["obj", "ascii ply", "binary ply", "lopsided", "pentagram",
                                  "tilted"])
def test_a_face_whose_outline_crosses_itself_is_refused_naming_it(tmp_path, kind):
    if kind in ("obj", "ascii ply", "binary ply"):
        v, faces = corners(), BOW_TIE_QUADS
        where = {"obj": "line 10: a face", "ascii ply": "line 21: a face",
                 "binary ply": "face 2"}[kind]
        edges = "2 to 3 crosses the one from corner 4 to 1"
    elif kind == "lopsided":  # a bow-tie of unequal halves: its normal is the larger's
        v, faces = np.array([[0, 0, 0], [2, 1, 0], [2, 0, 0], [0, 2, 0]], float), [(0, 1, 2, 3)]
        where, edges = "line 5: a face", "1 to 2 crosses the one from corner 3 to 4"
    else:  # a five-pointed star: it turns the same way at each corner, twice around
        v, faces = pentagon([0, 2, 4, 1, 3]), [(0, 1, 2, 3, 4)]
        if kind == "tilted":
            v = v @ TILT.T + [3.0, -2.0, 1.0]
        where, edges = "line 6: a face", "1 to 2 crosses the one from corner 3 to 4"
    if "ply" in kind:
        path = write_ply(tmp_path / "part.ply", v, faces, binary=kind == "binary ply")
    else:
        path = write_obj_polygons(tmp_path / "part.obj", v, faces)
    corners_n = len(faces[-1]) if kind in ("lopsided", "pentagram", "tilted") else 4
    message = (r"part\.(obj|ply) can't be read as (OBJ|PLY): %s%s crosses itself: its edge from "
               r"corner %s" % (where, " of %d corners" % corners_n if "line" in where
                               else r" \(of %d corners\)" % corners_n, edges))
    with pytest.raises(mesh.MeshError, match=message):
        mesh.read_mesh(path)


def test_self_crossing_faces_are_counted_and_the_first_named(tmp_path):
    v = corners()
    faces = [(0, 2, 1, 3)] + BOW_TIE_QUADS[1:]  # the bottom crosses itself too
    with pytest.raises(mesh.MeshError, match=r"line 9: a face of 4 corners crosses itself: .*"
                                             r"re-export the part \(1 more face crosses "
                                             r"itself\)$"):
        mesh.read_mesh(write_obj_polygons(tmp_path / "two.obj", v, faces))


def test_outlines_that_touch_but_do_not_cross_are_triangulated(tmp_path):
    # A square with a square hole, its outline running to the hole and back along one edge
    # (a keyhole: corners 0 and 4 given twice); and a triangle given as a quad whose last two
    # corners, 1e-9 of its size apart, came out of order (rounding's doing, not a bow-tie).
    v = np.array([[0, 0, 0], [4, 0, 0], [4, 4, 0], [0, 4, 0],
                  [1, 1, 0], [3, 1, 0], [3, 3, 0], [1, 3, 0],
                  [10, 0, 0], [11, 0, 0], [10.5, 1, 0], [10.5 + 1e-9, 1 - 1e-9, 0]], float)
    keyhole = (0, 1, 2, 3, 0, 4, 7, 6, 5, 4)
    got_v, got_f = mesh.read_mesh(write_obj_polygons(tmp_path / "touch.obj", v,
                                                     [keyhole, (8, 9, 10, 11)]))
    assert areas(got_v, got_f).sum() == pytest.approx(16 - 4 + 0.5, rel=1e-6)


def test_a_polygon_with_a_coordinate_that_is_no_number_is_said_so(tmp_path):
    # Not compared edge by edge (the best-fit plane of such corners is no plane).
    (tmp_path / "nan.obj").write_text("v nan 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 3 2 4\n")
    with pytest.raises(mesh.MeshError, match="vertices that are not finite numbers"):
        mesh.read_mesh(str(tmp_path / "nan.obj"))
