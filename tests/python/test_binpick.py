"""The bin-picking simulation. Tests that need pybullet skip without it, and fail instead when
DCF_REQUIRE_PYBULLET=1 (a machine that promises pybullet)."""

import math
import os

import numpy as np
import pytest

import meshes
from dcf import binpick, mesh, planner

GOOD = {"p1": 0.0, "p2": 12.0, "p3": 60.0, "p4": 18.0, "p5": 20.0, "p6": 30.0, "p7": 100.0,
        "p8": 14.0, "p9": 3.0}


@pytest.fixture(scope="module")
def pybullet():
    if os.environ.get("DCF_REQUIRE_PYBULLET") == "1":
        import pybullet as pb
        return pb
    return pytest.importorskip("pybullet")


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return str(tmp_path_factory.mktemp("cache"))


@pytest.fixture(scope="module")
def box_obj(tmp_path_factory):
    path = tmp_path_factory.mktemp("parts") / "box.obj"
    return meshes.write_obj(path, *meshes.box(0.06, 0.035, 0.025))


# -- without pybullet --------------------------------------------------------------------------

def test_units_of_meshes_are_guessed(tmp_path):
    v, f = meshes.box(0.06, 0.035, 0.025)
    assert binpick.mesh_scale(v) == 1.0
    assert binpick.mesh_scale(v * 1000) == 1e-3
    assert binpick.mesh_scale(v / 0.06) == pytest.approx(0.08)
    assert binpick.mesh_scale(v, scale=0.5) == 0.5


def test_how_the_scale_was_chosen_is_known():
    v, f = meshes.box(0.06, 0.035, 0.025)
    assert binpick.scale_rule(v) == (1.0, "metres")
    assert binpick.scale_rule(v * 1000) == (1e-3, "millimetres")
    assert binpick.scale_rule(v * 10000) == (pytest.approx(0.08 / 600), "rescaled")
    assert binpick.scale_rule(v, scale=0.5) == (0.5, "given")


def test_the_narrowest_width_of_a_part_is_found_in_any_direction():
    v, f = meshes.box(0.15, 0.12, 0.11)
    assert binpick.narrowest_width(v) == pytest.approx(0.11, abs=2e-4)
    # A plate turned off its axes: its bounding box is wide, its thickness is not.
    a = math.radians(35)
    turn = np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])
    plate = meshes.box(0.2, 0.2, 0.01)[0] @ turn.T
    assert np.ptp(plate, axis=0).min() > 0.1
    assert binpick.narrowest_width(plate) == pytest.approx(0.01, abs=2e-4)


def test_parts_the_cell_cannot_hold_or_see_are_problems():
    assert binpick.size_problem((0.06, 0.035, 0.025), {}) is None
    assert binpick.size_problem((0.36, 0.2, 0.1), {}) is None
    large = binpick.size_problem((0.5, 0.3, 0.2), {})
    assert "too large" in large and "500 x 300 x 200 mm" in large and "360 mm" in large
    small = binpick.size_problem((0.006, 0.004, 0.002), {})
    assert "too small" in small and "6 x 4 x 2 mm" in small
    # The height map's cell (no finer than a pixel on the floor) follows the fidelity: a finer
    # one sees smaller parts.
    assert "1.89 mm" in binpick.size_problem((0.006, 0.004, 0.002), {"cell": 0.001})
    assert binpick.size_problem((0.006, 0.004, 0.002), {"cell": 0.001, "image_size": 400}) \
        is None


def test_bodies_apart_are_counted_touching_or_nested_ones_are_one():
    def cubes(*offsets, size=0.03):
        v, f = meshes.box(size, size, size)
        return (np.vstack([v + o for o in offsets]),
                np.vstack([f + len(v) * i for i in range(len(offsets))]))

    assert binpick.separate_bodies(*meshes.box(0.06, 0.035, 0.025)) == 1
    assert binpick.separate_bodies(*cubes((0, 0, 0), (0.1, 0, 0))) == 2
    assert binpick.separate_bodies(*cubes((0, 0, 0), (0.1, 0, 0), (0, 0.2, 0))) == 3
    # Side by side (unwelded faces in one plane), crossing (a hammer's head and handle),
    # nested (a cavity, or a part inside another): one body.
    assert binpick.separate_bodies(*cubes((0, 0, 0), (0.03, 0, 0))) == 1
    assert binpick.separate_bodies(*cubes((0, 0, 0), (0.02, 0.01, 0))) == 1
    outer, inner = meshes.box(0.06, 0.06, 0.06), meshes.box(0.02, 0.02, 0.02)
    nested = (np.vstack([outer[0], inner[0]]), np.vstack([outer[1], inner[1] + len(outer[0])]))
    assert binpick.separate_bodies(*nested) == 1
    # A chain of boxes that meet, one after the other, is one body too.
    assert binpick.separate_bodies(*cubes(*[(0.025 * i, 0, 0) for i in range(5)])) == 1


def test_mass_properties_of_a_closed_mesh():
    v, f = meshes.box(0.02, 0.03, 0.04)
    volume, centroid = binpick.mesh_mass_properties(v + [0.1, 0, 0], f)
    assert volume == pytest.approx(0.02 * 0.03 * 0.04)
    assert np.allclose(centroid, [0.1, 0, 0], atol=1e-9)
    inside_out = binpick.mesh_mass_properties(v + [0.1, 0, 0], f[:, ::-1])
    assert inside_out[0] == pytest.approx(volume) and np.allclose(inside_out[1], centroid)
    tv, tf = meshes.tube(0.03, 0.02, 0.01)
    assert binpick.mesh_mass_properties(tv, tf)[0] == pytest.approx(
        math.pi * (0.03 ** 2 - 0.02 ** 2) * 0.01, rel=0.03)


def test_fidelity_settings_are_checked():
    assert binpick.fidelity(heap_size=3)["heap_size"] == 3
    assert binpick.fidelity()["solver_iterations"] == binpick.FIDELITY["solver_iterations"]
    with pytest.raises(ValueError, match="unknown fidelity"):
        binpick.fidelity(heapsize=3)
    assert set(binpick.FIDELITY_RULES) == set(binpick.FIDELITY)
    # Every default passes its own rule.
    assert binpick.fidelity(**binpick.FIDELITY) == binpick.FIDELITY
    assert binpick.fidelity(heap_size=np.int64(2), speed=1)["heap_size"] == 2
    assert isinstance(binpick.fidelity(image_size=96.0)["image_size"], int)


@pytest.mark.parametrize("name, value, match", [
    ("heap_size", 0, "whole number from 1 to 2147483647"),
    ("heap_size", 2.5, "whole number"),
    ("heap_size", 2 ** 31, "whole number from 1"),
    ("heap_size", 1e300, "whole number from 1"),
    ("solver_iterations", 10 ** 400, "whole number from 1"),
    ("vhacd_max_vertices", 3, "from 4"),
    ("heap_size", True, "finite number"),
    ("speed", 0, "above 0"),
    ("time_step", -1e-3, "above 0"),
    ("settle_time_step", float("nan"), "finite number"),
    ("cell", -0.001, "at least 0"),
    ("vhacd_concavity", "0.02", "finite number"),
    ("image_size", float("inf"), "finite number"),
    ("cell", 10 ** 400, "finite number"),
])
def test_fidelity_refuses_values_its_rules_refuse(name, value, match):
    with pytest.raises(ValueError, match=match):
        binpick.fidelity(**{name: value})


# -- with pybullet -----------------------------------------------------------------------------

def scripted_grasp(sim, body, depth=0.012, room=0.03):
    """A grasp computed from the true pose of a lying box: across its shorter horizontal side,
    centred on it, ``depth`` below its top."""
    pos, orn = sim.c.getBasePositionAndOrientation(body)
    rot = np.array(sim.c.getMatrixFromQuaternion(orn)).reshape(3, 3)
    half = sim.part_extent / 2
    up = int(np.argmax(np.abs(rot[2])))
    side = min((i for i in range(3) if i != up), key=lambda i: half[i])
    top = pos[2] + float(np.abs(rot[2]) @ half)
    return {"x": pos[0], "y": pos[1], "z": top - depth,
            "angle": math.atan2(rot[1, side], rot[0, side]), "opening": 2 * half[side] + room}


def test_heap_settles_inside_the_bin(pybullet, box_obj, cache):
    sim = binpick.BinPicking(box_obj, seed=3, cache_dir=cache, heap_size=6)
    try:
        assert len(sim.parts) == 6
        assert all(sim.in_bin(b) for b in sim.parts)
        assert all(sim.still(b) for b in sim.parts)
        assert sim.heap_top() < binpick.BIN_WALL_HEIGHT
    finally:
        sim.close()


def test_scripted_grasp_on_a_box_delivers_it(pybullet, box_obj, cache):
    sim = binpick.BinPicking(box_obj, seed=5, cache_dir=cache, heap_size=1)
    try:
        body = sim.parts[0]
        score, stage, held = sim.execute(scripted_grasp(sim, body))
        assert (score, stage, held) == (1.0, "delivered", body)
        assert sim.in_box(body)
    finally:
        sim.close()


def test_grasp_in_empty_space_scores_zero(pybullet, box_obj, cache):
    sim = binpick.BinPicking(box_obj, seed=5, cache_dir=cache, heap_size=1)
    try:
        body = sim.parts[0]
        x, y, _ = sim.c.getBasePositionAndOrientation(body)[0]
        # The bin quadrant opposite the part.
        empty = {"x": -math.copysign(0.08, x), "y": -math.copysign(0.08, y), "z": 0.012,
                 "angle": 0.0, "opening": 0.06}
        score, stage, held = sim.execute(empty)
        assert (score, stage, held) == (0.0, "missed", None)
        assert sim.in_bin(body)
    finally:
        sim.close()


def test_planner_sees_the_simulated_part(pybullet, box_obj, cache):
    sim = binpick.BinPicking(box_obj, seed=5, cache_dir=cache, heap_size=1)
    try:
        body = sim.parts[0]
        result = sim.plan(GOOD)
        assert result.grasp is not None, result.reason
        assert result.grasp["target"] == body
        x, y, _ = sim.c.getBasePositionAndOrientation(body)[0]
        assert math.hypot(result.grasp["x"] - x, result.grasp["y"] - y) < 0.01
    finally:
        sim.close()


def test_same_seed_same_score(pybullet, box_obj, cache):
    kw = {"trials": 4, "cache_dir": cache, "heap_size": 4}
    a = binpick.evaluate(box_obj, GOOD, seed=9, **kw)
    b = binpick.evaluate(box_obj, GOOD, seed=9, **kw)
    assert a["score"] == b["score"] and a["trials"] == b["trials"] and a["steps"] == b["steps"]
    assert 0 <= a["score"] <= 100 and len(a["trials"]) == 4
    assert a["score"] == pytest.approx(100 * np.mean([t["score"] for t in a["trials"]]))
    c = binpick.evaluate(box_obj, GOOD, seed=10, **kw)
    assert c["trials"] != a["trials"]


def test_planner_that_rejects_everything_scores_zero(pybullet, box_obj, cache):
    strict = dict(GOOD, p7=300.0, p3=16.0)
    result = binpick.evaluate(box_obj, strict, trials=2, seed=1, cache_dir=cache, heap_size=3)
    assert result["score"] == 0.0
    assert [t["stage"] for t in result["trials"]] == ["no grasp", "no grasp"]


def test_convex_decomposition_is_cached(pybullet, tmp_path):
    tube = meshes.write_obj(tmp_path / "tube.obj", *meshes.tube(0.03, 0.024, 0.03))
    first = binpick.vhacd(tube, str(tmp_path / "cache"))
    stamp = os.path.getmtime(first)
    assert binpick.vhacd(tube, str(tmp_path / "cache")) == first
    assert os.path.getmtime(first) == stamp
    # The hole stays open: the tube is split into several convex hulls.
    assert sum(line.startswith("o ") for line in open(first)) > 1


def _ray_hits(pybullet, hulls, z=0.2):
    """Whether a vertical ray down through the origin hits a part of ``hulls`` (metres)."""
    c = pybullet.connect(pybullet.DIRECT)
    try:
        col = pybullet.createCollisionShape(pybullet.GEOM_MESH, fileName=hulls,
                                            physicsClientId=c)
        body = pybullet.createMultiBody(0, col, -1, [0, 0, 0], physicsClientId=c)
        return pybullet.rayTest([0, 0, z], [0, 0, -z], physicsClientId=c)[0][0] == body
    finally:
        pybullet.disconnect(physicsClientId=c)


def test_a_hole_filled_by_one_hull_is_decomposed_again_finer(pybullet, tmp_path):
    # At the default resolution V-HACD makes this torus one convex hull: its hole is solid.
    path = meshes.write_obj(tmp_path / "torus.obj", *meshes.torus(0.027, 0.0133, 64, 32))
    cache = str(tmp_path / "cache")
    first = binpick.vhacd(path, cache)
    assert binpick.hull_count(first) == 1 and _ray_hits(pybullet, first)
    v, f = mesh.read_mesh(path)
    assert binpick.hull_fill(v, f, first) > binpick.HULL_FILL_LIMIT
    part = binpick.prepare(path, cache_dir=cache)
    assert part.vhacd_resolution == 4 * binpick.FIDELITY["vhacd_resolution"]
    assert part.n_hulls > 1 and part.hull_fill <= binpick.HULL_FILL_LIMIT
    assert not _ray_hits(pybullet, part.hulls)
    assert binpick.hulls_warning(part) is None
    # Cached as the given resolution's: a new process decomposes nothing again.
    files = sorted(os.listdir(os.path.join(cache, "vhacd")))
    binpick._PARTS.clear()
    assert binpick.prepare(path, cache_dir=cache).hulls == part.hulls
    assert sorted(os.listdir(os.path.join(cache, "vhacd"))) == files


def test_hulls_that_still_fill_the_hole_are_kept_at_their_best_and_told(pybullet, tmp_path,
                                                                        monkeypatch):
    path = meshes.write_obj(tmp_path / "torus.obj", *meshes.torus(0.027, 0.0133, 64, 32))
    monkeypatch.setattr(binpick, "HULL_FILL_LIMIT", 1.01)
    monkeypatch.setattr(binpick, "VHACD_RETRIES", (4,))
    part = binpick.prepare(path, cache_dir=str(tmp_path / "cache"))
    assert part.vhacd_resolution == 400000 and 1.01 < part.hull_fill < 1.2
    checked = binpick.check_part(path, cache_dir=str(tmp_path / "cache"))
    assert checked["problem"] is None
    assert ("holds %.2f times its volume" % part.hull_fill) in checked["hulls_warning"]
    assert "vhacd_resolution = 4e+05" in checked["hulls_warning"]


def test_parts_whose_hulls_hold_little_more_are_decomposed_once(pybullet, tmp_path):
    # A convex box and the library's bottles (one hull each) and its ring (several): their
    # hulls stay those of the given resolution, on which the shipped results stand.
    box = meshes.write_obj(tmp_path / "box.obj", *meshes.box(0.06, 0.035, 0.025))
    cache = str(tmp_path / "cache")
    for path in (box, library_part("bottle_soda"), library_part("bottle_detergent"),
                 library_part("ring_thick")):
        part = binpick.prepare(path, cache_dir=cache)
        assert part.vhacd_resolution == binpick.FIDELITY["vhacd_resolution"], path
        assert part.hulls == binpick.vhacd(part.clean, cache), path
        assert part.hull_fill is None or part.hull_fill <= binpick.HULL_FILL_LIMIT
    assert binpick.prepare(box, cache_dir=cache).hull_fill == pytest.approx(1.0, abs=0.01)


def test_a_part_in_tiny_file_units_gets_the_collision_shape_it_has_in_metres(pybullet,
                                                                             tmp_path):
    # V-HACD saw the part in its file's units and pybullet writes hulls with 6 decimals: the
    # 60 mm box written with coordinates 1e-4 times its size in metres (an extent of 6e-6)
    # got a hull of a few quantised steps (hull_fill 0, every grasp missed), at 1e-3 one off
    # by 3-4 %.
    v, f = meshes.box(0.06, 0.035, 0.025)
    cache = str(tmp_path / "cache")

    def hulls_in_metres(vertices, factor, scale):
        # dcf.mesh writes 9 significant digits (the test meshes' writer, 6 decimals).
        path = mesh.write_obj(str(tmp_path / ("box-%g-%s.obj" % (factor, scale))),
                              vertices * factor, f)
        part = binpick.prepare(path, scale=scale, cache_dir=cache)
        assert part.hull_fill == pytest.approx(1.0, abs=0.01), (factor, scale)
        return np.vstack(binpick.hull_vertices(part.hulls)) * part.scale

    metres = hulls_in_metres(v, 1.0, 1.0)
    for factor in (1e-3, 1e-4):
        hulls = hulls_in_metres(v, factor, 1.0 / factor)
        assert hulls.shape == metres.shape
        np.testing.assert_allclose(hulls, metres, atol=2e-6)
    # Rescaled by scale = "auto" to 80 mm, as faithful as the 80 mm box in metres.
    metres = hulls_in_metres(v * 0.08 / 0.06, 1.0, "auto")
    for factor in (1e-3, 1e-4):
        hulls = hulls_in_metres(v, factor, "auto")
        assert hulls.shape == metres.shape
        np.testing.assert_allclose(hulls, metres, atol=2e-6)


def _grid_sphere(n):
    """A closed sphere of radius 0.04 m as a latitude-longitude grid: 2 n (n - 1) triangles."""
    theta = np.linspace(0, math.pi, n + 1)[1:-1]
    phi = np.linspace(0, 2 * math.pi, n, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    ring = np.column_stack([np.sin(t).ravel() * np.cos(p).ravel(),
                            np.sin(t).ravel() * np.sin(p).ravel(), np.cos(t).ravel()])
    verts = 0.04 * np.vstack([[0, 0, 1], ring, [0, 0, -1]])
    idx = 1 + np.arange((n - 1) * n).reshape(n - 1, n)
    nxt = np.roll(idx, -1, axis=1)
    faces = [np.column_stack([np.zeros(n, int), idx[0], nxt[0]])]
    faces.append(np.column_stack([idx[:-1].ravel(), idx[1:].ravel(), nxt[1:].ravel()]))
    faces.append(np.column_stack([idx[:-1].ravel(), nxt[1:].ravel(), nxt[:-1].ravel()]))
    faces.append(np.column_stack([np.full(n, len(verts) - 1), nxt[-1], idx[-1]]))
    return verts, np.vstack(faces)


def test_a_dense_part_is_seen_through_a_welded_copy(tmp_path):
    # The camera's renderer leaves holes in meshes much finer than its pixels: a part of more
    # than VISUAL_FACES triangles is rendered from a copy welded at VISUAL_CELL.
    verts, faces = _grid_sphere(800)  # 0.3 mm between meridians at the equator
    assert len(faces) > binpick.VISUAL_FACES
    clean = str(meshes.write_obj(tmp_path / "dense.obj", verts, faces))
    visual = binpick.visual_mesh(clean, verts, faces, 1.0)
    assert visual != clean and os.path.exists(visual)
    v = np.array([l.split()[1:4] for l in open(visual) if l.startswith("v ")], dtype=float)
    f = sum(1 for l in open(visual) if l.startswith("f "))
    assert f < len(faces) / 2
    # The same shape within a cell: every kept vertex is one of the sphere's.
    assert np.ptp(v, axis=0) == pytest.approx(np.ptp(verts, axis=0), abs=binpick.VISUAL_CELL)
    assert np.abs(np.linalg.norm(v, axis=1) - 0.04).max() < 1e-9
    # Written once; a part of ordinary density is seen as it is.
    stamp = os.path.getmtime(visual)
    assert binpick.visual_mesh(clean, verts, faces, 1.0) == visual
    assert os.path.getmtime(visual) == stamp
    # Another scale, another weld: a copy is keyed on its cell in the file's units, never
    # taken from another scale's (the clean file is the same at every scale).
    coarse = binpick.visual_mesh(clean, verts, faces, 0.25)
    assert coarse != visual and os.path.exists(visual)
    assert sum(1 for l in open(coarse) if l.startswith("v ")) < len(v) / 4
    assert binpick.visual_mesh(clean, verts, faces, 1.0) == visual
    small_v, small_f = _grid_sphere(40)
    small = str(meshes.write_obj(tmp_path / "small.obj", small_v, small_f))
    assert binpick.visual_mesh(small, small_v, small_f, 1.0) == small


def test_a_square_plate_is_rotated_for_the_decomposition_and_back(tmp_path):
    # V-HACD sizes its voxel grid from z when x and y tie (see binpick._vhacd_needs_rotation).
    plate = meshes.write_obj(tmp_path / "plate.obj", *meshes.box(0.1, 0.1, 0.001))
    assert binpick._vhacd_needs_rotation(str(plate))
    for dims in [(0.1, 0.09, 0.001), (0.001, 0.1, 0.1), (0.1, 0.001, 0.1), (0.05, 0.05, 0.05),
                 (0.02, 0.02, 0.1)]:
        other = meshes.write_obj(tmp_path / "other.obj", *meshes.box(*dims))
        assert not binpick._vhacd_needs_rotation(str(other)), dims
    turned = str(tmp_path / "turned.obj")
    binpick._rotate_obj(str(plate), turned, 1)
    assert binpick._obj_extent(turned) == pytest.approx([0.001, 0.1, 0.1])
    assert not binpick._vhacd_needs_rotation(turned)
    back = str(tmp_path / "back.obj")
    binpick._rotate_obj(turned, back, -1)
    assert open(back).read() == open(str(plate)).read()


def test_a_square_thin_plate_decomposes_in_little_memory(pybullet, tmp_path):
    # Without the rotation this plate's voxel grid needs many gigabytes (about 10 GB in a minute
    # was measured): under a 2 GB address-space limit V-HACD then aborts, and the child with it.
    import subprocess
    import sys
    plate = meshes.write_obj(tmp_path / "plate.obj", *meshes.box(0.1, 0.1, 0.0005))
    script = (
        "import resource, sys\n"
        "resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))\n"
        "from dcf import binpick\n"
        "print(binpick.vhacd(sys.argv[1], sys.argv[2]))\n"
    )
    done = subprocess.run([sys.executable, "-c", script, str(plate), str(tmp_path / "cache")],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    hulls = done.stdout.strip().splitlines()[-1]
    assert binpick.hull_count(hulls) >= 1
    extent = binpick._obj_extent(hulls)
    # The hulls are back on the plate's axes; V-HACD's voxels (about 0.5 mm here, as for any
    # plate of this size) thicken the thin one, as they do a plate that is not square.
    assert extent[:2] == pytest.approx([0.1, 0.1], rel=0.05)
    assert 0.0005 <= extent[2] < 0.003


def test_a_part_wider_than_the_jaws_open_is_warned_of(pybullet, cache, tmp_path):
    # 150 mm across every way: the jaws open 100 mm at most, no trial can grasp it.
    cube = meshes.write_obj(tmp_path / "cube.obj", *meshes.box(0.15, 0.15, 0.15))
    out = binpick.check_part(cube, cache_dir=cache)
    assert out["problem"] is None and out["part"] is not None
    wide = out["width_warning"]
    assert "wider than the gripper's jaws open (100 mm" in wide["warning"]
    assert wide["hint"].startswith("Give scale = 0.")
    # A part as long but 60 mm thick fits between them.
    bar = meshes.write_obj(tmp_path / "bar.obj", *meshes.box(0.15, 0.15, 0.06))
    assert binpick.check_part(bar, cache_dir=cache)["width_warning"] is None


def test_snapshot_pictures_the_plan(pybullet, box_obj, cache, tmp_path):
    png = str(tmp_path / "snap.png")
    img = binpick.snapshot(box_obj, GOOD, seed=2, file=png, cache_dir=cache, heap_size=3,
                           image_size=100)
    assert img.shape == (100, 200, 3) and img.dtype == np.uint8
    assert open(png, "rb").read(8) == b"\x89PNG\r\n\x1a\n"
    # Taller: the same camera image (the one an evaluation plans on) enlarged.
    big = binpick.snapshot(box_obj, GOOD, seed=2, cache_dir=cache, heap_size=3,
                           image_size=100, height=200)
    assert big.shape == (200, 400, 3)
    assert (big[::2, ::2] == img).all(axis=2).mean() > 0.95


def test_a_part_is_prepared_from_a_clean_copy(pybullet, tmp_path):
    # The tube in millimetres with quads and texture indices: V-HACD reads dcf's clean file.
    v, f = meshes.tube(30.0, 24.0, 30.0)
    lines = ["v %.4f %.4f %.4f" % tuple(p) for p in v] + ["vt 0 0", "vt 1 1"]
    lines += ["f %d/1 %d/2 %d/1" % tuple(t + 1) for t in f]
    path = tmp_path / "tube.obj"
    path.write_text("\n".join(lines) + "\n")
    part = binpick.prepare(str(path), cache_dir=str(tmp_path / "cache"))
    assert part.scale == 1e-3 and part.n_hulls > 1
    assert part.clean != str(path) and open(part.clean).read().count("vt") == 0
    assert np.allclose(part.extent, (0.06, 0.06, 0.03), atol=1e-6)
    assert binpick.prepare(str(path), cache_dir=str(tmp_path / "cache")) is part
    checked = binpick.check_part(str(path), cache_dir=str(tmp_path / "cache"))
    assert checked["problem"] is None and checked["part"]["n_hulls"] == part.n_hulls
    open_box = tmp_path / "open.obj"
    bv, bf = meshes.box(0.06, 0.04, 0.02)
    meshes.write_obj(open_box, bv, bf[2:])
    problem = binpick.check_part(str(open_box))["problem"]
    # R's message names the file: the problem doesn't, or the file would be named twice.
    assert problem.startswith("It is not a closed surface") and str(open_box) not in problem


def test_an_inside_out_part_is_simulated_as_the_outward_one(pybullet, tmp_path):
    v, f = meshes.box(0.06, 0.035, 0.025)
    good = meshes.write_obj(tmp_path / "good.obj", v, f)
    bad = meshes.write_obj(tmp_path / "inside_out.obj", v, f[:, ::-1])
    cache = str(tmp_path / "cache")
    a, b = binpick.prepare(good, cache_dir=cache), binpick.prepare(bad, cache_dir=cache)
    assert a.repairs == () and "inside out" in b.repairs[0]
    assert (b.clean, b.mass, b.com, b.extent) == (a.clean, a.mass, a.com, a.extent)
    scores = [binpick.evaluate(p, GOOD, trials=2, seed=4, cache_dir=cache, heap_size=3)["score"]
              for p in (good, bad)]
    assert scores[0] == scores[1]


def test_a_file_of_bodies_apart_is_checked_with_a_warning(pybullet, tmp_path):
    v, f = meshes.box(0.03, 0.03, 0.03)
    two = meshes.write_obj(tmp_path / "two.obj", np.vstack([v, v + [0.1, 0, 0]]),
                           np.vstack([f, f + len(v)]))
    checked = binpick.check_part(two, cache_dir=str(tmp_path / "cache"))
    assert checked["problem"] is None and checked["part"]["bodies"] == 2
    assert checked["bodies_warning"].startswith("It holds 2 separate bodies")
    one = meshes.write_obj(tmp_path / "one.obj", v, f)
    checked = binpick.check_part(one, cache_dir=str(tmp_path / "cache"))
    assert checked["part"]["bodies"] == 1 and checked["bodies_warning"] is None


def test_a_part_too_small_to_see_fails_its_check(pybullet, tmp_path):
    path = meshes.write_obj(tmp_path / "speck.obj", *meshes.box(0.001, 0.0006, 0.0004))
    checked = binpick.check_part(path, scale=1, cache_dir=str(tmp_path / "cache"))
    assert "too small" in checked["problem"] and checked["part"]["scale"] == 1.0


def test_has_pybullet(pybullet):
    assert binpick.has_pybullet()


# -- what the planner can see of small parts (binpick.view_problem) ----------------------------

LIBRARY = os.path.join(os.path.dirname(__file__), "..", "..", "inst", "extdata", "objects")


def library_part(name):
    return os.path.join(LIBRARY, name + ".obj")


def at_size(path, largest):
    """The scale that gives a library part (in metres) a largest extent of ``largest``."""
    v, _ = mesh.read_mesh(path)
    return largest / float(np.ptp(v, axis=0).max())


def test_parts_that_show_no_region_the_planner_takes_are_refused(pybullet, tmp_path):
    # An 11 mm tube and 10 and 11 mm hammers: regions of a few cells, after edge removal.
    tube = meshes.write_obj(tmp_path / "tube.obj", *meshes.tube(0.03, 0.024, 0.03))
    hammer = library_part("hammer_claw")
    cache = str(tmp_path / "cache")
    for path, scale in ((tube, 0.011 / 0.06), (hammer, at_size(hammer, 0.010)),
                        (hammer, at_size(hammer, 0.011))):
        checked = binpick.check_part(path, scale=scale, cache_dir=cache)
        assert "(after scaling) no resting pose shows the planner" in checked["problem"]
        assert "not even two parts touching" in checked["problem"]
        assert checked["hint"].startswith("Give scale = ") and checked["warning"] is None
        # The scale it suggests is one at which a part shows a large enough region.
        view = binpick.view_problem(path, binpick.prepare(path, scale, cache), scale, cache)
        suggested = float(view["hint"].split()[3])
        seen = binpick.largest_view(path, suggested, cache)
        assert suggested > scale and seen["largest_mm2"] >= seen["least_mm2"] == 120.0


def test_parts_seen_only_where_they_touch_are_warned_of(pybullet, tmp_path):
    # A 10 mm ring lies flat and loses no cell to edges, but shows under 120 mm^2: in a heap
    # two rings touching make a region the planner takes.
    ring = library_part("ring_thick")
    checked = binpick.check_part(ring, scale=at_size(ring, 0.010), cache_dir=str(tmp_path))
    assert checked["problem"] is None and checked["part"] is not None
    assert checked["warning"].startswith("At 10 x 10 x 2.55 mm (after scaling)")
    assert "only parts touching" in checked["warning"]
    assert checked["hint"].startswith("Give scale = 0.1")


def test_a_thin_plate_is_never_told_a_scale_the_size_check_refuses(pybullet, tmp_path,
                                                                    monkeypatch):
    # 100 x 100 x 0.5 mm lying flat stands under the height map's floor tolerance: the scale
    # that makes it show a region would make it too large, but for the largest the cell holds.
    cache = str(tmp_path / "cache")
    plate = meshes.write_obj(tmp_path / "plate.obj", *meshes.box(0.1, 0.1, 0.0005))
    checked = binpick.check_part(plate, scale=1, cache_dir=cache)
    assert "no resting pose shows the planner" in checked["problem"]
    assert checked["hint"].startswith("Give scale = 3.5, the largest the cell holds: at 350")
    part = binpick.prepare(plate, 1, cache)
    assert binpick.size_problem(np.array(part.extent) * 3.5, {}) is None
    assert binpick.size_problem(np.array(part.extent) * 3.6, {}) is not None
    # Where no scale the cell holds works (a look that never sees a region), the hint says
    # so, and why, naming no scale at all.
    def blind(path, scale="auto", cache_dir=None, **settings):
        return {"largest_mm2": 0.0, "footprint_mm2": 0.0, "least_mm2": 120.0,
                "cell_mm": 2.0 if scale == 1 else 5.0, "views": 10}

    monkeypatch.setattr(binpick, "largest_view", blind)
    foil = meshes.write_obj(tmp_path / "foil.obj", *meshes.box(0.1, 0.1, 0.0001))
    hint = binpick.check_part(foil, scale=1, cache_dir=cache)["hint"]
    assert hint.startswith("No scale within the cell's limit works: even at 350 x 350 x 0.35 "
                           "mm (scale = 3.5), the largest part the cell holds (360 mm)")
    assert "too thin for the planner's height map, 0.35 mm thick" in hint


@pytest.fixture(scope="module")
def graspable_parts(tmp_path_factory):
    """The test meshes, one random shape of each family of dcf.shapes and the library."""
    from dcf import shapes
    folder = tmp_path_factory.mktemp("graspable")
    paths = [meshes.write_obj(folder / (name + ".obj"), v, f) for name, (v, f) in {
        "box": meshes.box(0.06, 0.035, 0.025), "cube": meshes.box(0.03, 0.03, 0.03),
        "plate": meshes.box(0.08, 0.05, 0.008), "cylinder": meshes.cylinder(0.015, 0.08),
        "tube": meshes.tube(0.03, 0.024, 0.03),
        "bracket": meshes.l_bracket(0.07, 0.03, 0.008, 0.03)}.items()]
    rng = np.random.default_rng(1)
    for family in sorted(shapes.FAMILIES):
        v, f, _ = shapes.random_shape(family, rng)
        paths.append(str(folder / (family + ".obj")))
        shapes.write_obj(paths[-1], v, f)
    return paths + sorted(library_part(n[:-4]) for n in os.listdir(LIBRARY) if n.endswith(".obj"))


def test_graspable_parts_pass_the_look(pybullet, graspable_parts, tmp_path):
    assert len(graspable_parts) == 6 + 12 + 16
    for path in graspable_parts:
        checked = binpick.check_part(path, cache_dir=str(tmp_path))
        assert (checked["problem"], checked["warning"]) == (None, None), path


def test_the_look_is_deterministic_and_cached_with_the_part(pybullet, tmp_path):
    ring = library_part("ring_thick")
    scale, cache = at_size(ring, 0.010), str(tmp_path)
    first = binpick.largest_view(ring, scale, cache)
    assert binpick.largest_view(ring, scale, cache) == first
    files = os.listdir(os.path.join(cache, "views"))
    assert len(files) == 1
    binpick._VIEWS.clear()  # a new worker reads the look from the cache
    assert binpick.largest_view(ring, scale, cache) == first
    os.remove(os.path.join(cache, "views", files[0]))
    binpick._VIEWS.clear()  # and looks again to the same result
    assert binpick.largest_view(ring, scale, cache) == first
    assert 0 < first["largest_mm2"] < first["least_mm2"] and first["views"] > 10
