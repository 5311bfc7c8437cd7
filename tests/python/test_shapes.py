"""Tests of dcf.shapes: meshes, OBJ files, area-uniform sampling, descriptors.

Run from the package root:  PYTHONPATH=inst/python /usr/bin/python3 -m pytest tests/python
"""

import math

import numpy as np
import pytest

import meshes
from dcf import shapes


@pytest.mark.parametrize("family", sorted(shapes.FAMILIES))
def test_every_family_builds_closed_outward_meshes(family):
    for seed in range(5):
        v, f, params = shapes.random_shape(family, seed)
        assert v.shape[1] == 3 and f.shape[1] == 3
        assert f.min() >= 0 and f.max() < len(v)
        assert len(f) <= 5000  # small enough for the library and for V-HACD
        # Closed: every edge is shared by exactly two faces, in opposite directions.
        edges = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
        directed = {tuple(e) for e in edges}
        assert len(directed) == len(edges), "an edge is used twice in one direction"
        assert all((b, a) in directed for a, b in directed), "open boundary"
        assert shapes.mesh_volume(v, f) > 0


def test_unknown_family_is_refused():
    with pytest.raises(ValueError, match="unknown shape family"):
        shapes.sample_params("teapot", 1)


def test_volumes_match_the_analytic_ones():
    # Polygonal approximations with 32 (or 20) segments: within 3 %.
    v, f = shapes.make_shape("tube", dict(outer_radius=0.02, inner_radius=0.01, height=0.05))
    assert shapes.mesh_volume(v, f) == pytest.approx(math.pi * 3e-4 * 0.05, rel=0.03)
    v, f = shapes.make_shape("ring", dict(major_radius=0.05, minor_radius=0.01))
    assert shapes.mesh_volume(v, f) == pytest.approx(2 * math.pi ** 2 * 0.05 * 1e-4, rel=0.05)
    v, f = shapes.make_shape("box", dict(length=0.1, width=0.05, height=0.02))
    assert shapes.mesh_volume(v, f) == pytest.approx(1e-4, rel=1e-9)
    assert shapes.mesh_area(v, f) == pytest.approx(2 * (0.005 + 0.002 + 0.001), rel=1e-9)
    elbow = dict(outer_radius=0.02, inner_radius=0.01, bend_radius=0.05, angle=90.0,
                 leg1=0.03, leg2=0.0)
    v, f = shapes.make_shape("elbow_tube", elbow)
    length = 0.03 + 0.05 * math.pi / 2
    assert shapes.mesh_volume(v, f) == pytest.approx(math.pi * 3e-4 * length, rel=0.03)


def test_generation_is_deterministic_and_accepts_generators_and_randomstates():
    a = shapes.random_shape("hammer", 42)
    b = shapes.random_shape("hammer", np.random.default_rng(42))
    assert a[2] == b[2]
    np.testing.assert_array_equal(a[0], b[0])
    c = shapes.random_shape("hammer", np.random.RandomState(42))
    d = shapes.random_shape("hammer", np.random.RandomState(42))
    assert c[2] == d[2]
    with pytest.raises(TypeError):
        shapes.random_shape("hammer", None)


def test_obj_round_trip(tmp_path):
    v, f, _ = shapes.random_shape("mug", 3)
    path = tmp_path / "mug.obj"
    shapes.write_obj(str(path), v, f, comment="a mug\nsecond line")
    v2, f2 = shapes.read_mesh(str(path))
    np.testing.assert_array_equal(f2, f)
    np.testing.assert_allclose(v2, v, atol=1e-6)


def test_read_mesh_fans_polygons_and_reads_slashes_and_negative_indices(tmp_path):
    path = tmp_path / "quad.obj"
    path.write_text("o quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\n"
                    "f 1//1 2//1 3//1 4//1\nf -4 -3 -1\n")
    v, f = shapes.read_mesh(str(path))
    assert v.shape == (4, 3)
    np.testing.assert_array_equal(f, [[0, 1, 2], [0, 2, 3], [0, 1, 3]])


def test_surface_sampling_is_uniform_by_area():
    # A long thin box: the four long faces hold known fractions of the area.
    v, f = shapes.make_shape("box", dict(length=0.4, width=0.1, height=0.05))
    n = 20000
    pts = shapes.sample_surface(v, f, n, 7)
    assert pts.shape == (n, 3)
    # Points lie on the surface: on at least one face plane.
    half = np.array([0.2, 0.05, 0.025])
    rel = pts - np.array([0.0, 0.0, 0.025])
    on_face = np.isclose(np.abs(rel), half, atol=1e-9)
    assert on_face.any(axis=1).all()
    # Counts per face pair against the area fractions: a chi-square test (3 dof).
    areas = np.array([0.1 * 0.05, 0.4 * 0.05, 0.4 * 0.1])  # x, y and z faces
    expected = n * areas / areas.sum()
    axis = np.argmax(on_face, axis=1)
    observed = np.bincount(axis, minlength=3)
    chi2 = ((observed - expected) ** 2 / expected).sum()
    assert chi2 < 13.8  # chi-square(2 dof) 0.999 quantile
    # Within one face, uniform: the x coordinate on the top face is uniform on [-0.2, 0.2].
    top = pts[axis == 2][:, 0]
    hist, _ = np.histogram(top, bins=10, range=(-0.2, 0.2))
    e = len(top) / 10
    assert ((hist - e) ** 2 / e).sum() < 27.9  # chi-square(9 dof) 0.999 quantile


def test_barycentric_sampling_is_uniform_inside_a_triangle():
    v = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    f = np.array([[0, 1, 2]])
    pts = shapes.sample_surface(v, f, 40000, 11)
    assert (pts[:, 0] >= 0).all() and (pts[:, 1] >= 0).all()
    assert (pts[:, 0] + pts[:, 1] <= 1 + 1e-12).all()
    # Uniform on the triangle: P(x + y < 1/2) = 1/4, and the mean is the centroid.
    frac = np.mean(pts[:, 0] + pts[:, 1] < 0.5)
    assert frac == pytest.approx(0.25, abs=4 * math.sqrt(0.25 * 0.75 / 40000))
    np.testing.assert_allclose(pts[:, :2].mean(axis=0), [1 / 3, 1 / 3], atol=0.006)


def test_sampling_is_reproducible_from_a_seed():
    v, f, _ = shapes.random_shape("bottle", 5)
    a = shapes.sample_surface(v, f, 100, 9)
    b = shapes.sample_surface(v, f, 100, np.random.default_rng(9))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, shapes.sample_surface(v, f, 100, 10))


def test_normalize_centres_and_scales_into_the_unit_sphere():
    rng = np.random.default_rng(0)
    pts = rng.normal(size=(500, 3)) * [3.0, 1.0, 0.5] + [10.0, -2.0, 4.0]
    out = shapes.normalize(pts)
    np.testing.assert_allclose(out.mean(axis=0), 0, atol=1e-12)
    assert np.sqrt((out ** 2).sum(axis=1)).max() == pytest.approx(1.0)
    with pytest.raises(ValueError):
        shapes.normalize(np.ones((5, 3)))


def test_descriptors_are_stable_and_rotation_invariant():
    v, f = shapes.make_shape("box", dict(length=0.1, width=0.05, height=0.02))
    d = shapes.shape_descriptors(v, f)
    assert tuple(d) == shapes.DESCRIPTOR_NAMES
    assert all(isinstance(x, float) for x in d.values())
    assert [d["extent_1"], d["extent_2"], d["extent_3"]] == pytest.approx([0.1, 0.05, 0.02])
    assert d["elongation"] == pytest.approx(0.5)
    assert d["flatness"] == pytest.approx(0.6)
    assert d["box_fill"] == pytest.approx(1.0)
    rot = shapes.rotate_z(v, 0.7) + [1.0, 2.0, 3.0]
    d2 = shapes.shape_descriptors(rot, f)
    for k in shapes.DESCRIPTOR_NAMES:
        assert d2[k] == pytest.approx(d[k], rel=1e-6)


def test_descriptors_tell_rods_plates_and_hollow_parts_apart():
    rod = shapes.shape_descriptors(*shapes.make_shape(
        "cylinder", dict(radius=0.005, height=0.2)))
    plate = shapes.shape_descriptors(*shapes.make_shape(
        "plate", dict(length=0.1, width=0.08, thickness=0.004)))
    tube = shapes.shape_descriptors(*shapes.make_shape(
        "tube", dict(outer_radius=0.02, inner_radius=0.018, height=0.04)))
    solid = shapes.shape_descriptors(*shapes.make_shape(
        "cylinder", dict(radius=0.02, height=0.04)))
    assert rod["elongation"] > 0.9 and rod["flatness"] < 0.05
    assert plate["flatness"] > 0.9 and plate["elongation"] < 0.3
    assert tube["box_fill"] < 0.3 < solid["box_fill"]
    assert tube["compactness"] < solid["compactness"]


def test_a_mesh_that_cannot_be_sampled_says_why_without_naming_the_file(tmp_path):
    # R's dcf_sample_mesh() quoted the raw exceptions ("dcf.mesh.MeshError: /x/empty.obj
    # holds no faces", "ValueError: the mesh has no surface area").
    empty = tmp_path / "empty.obj"
    empty.write_text("# no faces\n")
    out = shapes.sample_mesh_checked(str(empty), 10, 1)
    assert out == {"points": None, "problem": "It holds no faces."}
    v, f = meshes.box(0.06, 0.035, 0.025)
    # A tetrahedron whose triangles' areas underflow to 0.
    tiny = tmp_path / "tiny.obj"
    tiny.write_text("v 0 0 0\nv 1e-200 0 0\nv 0 1e-200 0\nv 0 0 1e-200\n"
                    "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")
    assert shapes.sample_mesh_checked(str(tiny), 10, 1)["problem"] == (
        "The mesh has no surface area to sample points from.")
    box = meshes.write_obj(tmp_path / "box.obj", v, f)
    out = shapes.sample_mesh_checked(box, 10, 1)
    assert out["problem"] is None and out["points"].shape == (10, 3)


def test_the_object_library_script_rebuilds_the_shipped_files_byte_for_byte(tmp_path):
    # The embeddings, descriptors and protocols shipped were computed from these files:
    # data-raw/objects.py must give them back exactly, coordinates written as they were.
    import importlib.util
    import os

    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    script = os.path.join(root, "data-raw", "objects.py")
    if not os.path.exists(script):
        pytest.skip("data-raw/ is not in this tree (an installed package)")
    spec = importlib.util.spec_from_file_location("dcf_objects_script", script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    shipped = module.OUT
    module.OUT = str(tmp_path)
    module.main()
    names = sorted(n for n in os.listdir(tmp_path))
    assert "objects.csv" in names and len(names) == 17
    for name in names:
        with open(os.path.join(shipped, name), "rb") as a, open(tmp_path / name, "rb") as b:
            assert a.read() == b.read(), name


def test_write_obj_writes_coordinates_in_the_format_given(tmp_path):
    v = np.array([[0.07, -0.03, 0.0], [1e-7, 2.0, 3.0], [0.0, 0.0, 1.0]])
    f = np.array([[0, 1, 2]])
    shapes.write_obj(str(tmp_path / "a.obj"), v, f)
    shapes.write_obj(str(tmp_path / "b.obj"), v, f, vertex_format="%.6f")
    assert (tmp_path / "a.obj").read_text().splitlines()[0] == "v 0.07 -0.03 0"
    assert (tmp_path / "a.obj").read_text().splitlines()[1] == "v 1e-07 2 3"
    assert (tmp_path / "b.obj").read_text().splitlines()[0] == "v 0.070000 -0.030000 0.000000"
