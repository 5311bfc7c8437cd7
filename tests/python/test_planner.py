"""The depth-image grasp planner on synthetic, exactly known scenes (no physics engine)."""

import math

import numpy as np
import pytest

from synthetic import BIN, CAMERA, depth_image
from dcf import planner

# A reasonable setting from which each test moves one parameter.
BASE = {"p1": 0.0, "p2": 10.0, "p3": 50.0, "p4": 15.0, "p5": 10.0, "p6": 20.0, "p7": 50.0,
        "p8": 12.0, "p9": 3.0}


def params(**changes):
    p = dict(BASE)
    p.update(changes)
    return p


def plan(shapes, **changes):
    return planner.plan(depth_image(shapes), CAMERA, BIN, params(**changes))


def box(cx, cy, sx, sy, sz, yaw=0.0):
    return ("box", (cx, cy, sx, sy, sz, yaw))


def kinds(result):
    return sorted(c["kind"] for c in result.candidates if c["status"] == "rejected")


def same_direction(a, b, tol):
    """Closing directions are lines: a and a + pi are the same grasp."""
    d = (a - b) % math.pi
    return min(d, math.pi - d) < tol


def test_parameters_follow_table_one():
    assert planner.NAMES == tuple("p%d" % i for i in range(1, 10))
    bounds = [(lo, up) for _, lo, up, _, _ in planner.PARAMETERS]
    assert bounds == [(-20, 20), (5, 15), (16, 100), (5, 30), (5, 30), (5, 40), (30, 300),
                      (5, 20), (1, 10)]
    assert planner.as_params([1, 2, 3, 4, 5, 6, 7, 8, 9])["p9"] == 9.0
    with pytest.raises(ValueError, match="9 grasp parameters"):
        planner.as_params([1, 2, 3])
    with pytest.raises(ValueError, match="missing"):
        planner.as_params({"p1": 0})


def test_camera_projection_inverts_deprojection():
    depth = np.full((CAMERA.height, CAMERA.width), 0.55)
    x, y, z = CAMERA.deproject(depth)
    u, v = CAMERA.project(x, y, z)
    rows, cols = np.indices(depth.shape)
    assert np.allclose(u, cols) and np.allclose(v, rows)
    # Image columns run along +x, rows along -y.
    assert x[0, -1] > x[0, 0] and y[0, 0] > y[-1, 0]


def test_regions_are_connected_components():
    mask = np.zeros((6, 8), dtype=bool)
    mask[0:2, 0:3] = True
    mask[4:6, 1:7] = True
    mask[2:4, 6] = True  # joins the second blob upwards
    mask[0, 7] = True
    labels = planner.label_regions(mask)
    assert labels.max() == 2
    assert len(np.unique(labels[0:2, 0:3])) == 1
    assert labels[2, 6] == labels[5, 1]
    assert labels[0, 7] not in (labels[0, 0], labels[5, 1])
    assert (labels[~mask] == -1).all()


def test_empty_bin_gives_no_grasp():
    result = plan([])
    assert result.grasp is None
    assert result.reason == "the bin is empty"


def test_bin_walls_are_not_parts():
    result = plan([])
    assert result.heights.max() < planner.FLOOR_TOLERANCE_MM


def test_one_box_is_grasped_across_its_short_side():
    yaw = 0.3
    result = plan([box(0.01, -0.02, 0.06, 0.03, 0.03, yaw)])
    g = result.grasp
    assert g is not None, result.reason
    assert abs(g["x"] - 0.01) < 0.003 and abs(g["y"] + 0.02) < 0.003
    assert same_direction(g["angle"], yaw + math.pi / 2, math.radians(3))
    assert g["top"] == pytest.approx(0.03, abs=0.001)
    assert g["z"] == pytest.approx(0.03 - 0.010, abs=0.001)
    assert g["opening"] == pytest.approx(0.05)
    assert g["width"] == pytest.approx(0.03, abs=0.005)
    # The grasp is drawn where the camera sees the box's top.
    u, v = CAMERA.project(0.01, -0.02, 0.03)
    assert abs(g["u"] - u) < 4 and abs(g["v"] - v) < 4


def test_lying_cylinder_is_grasped_across_its_axis():
    result = plan([("cylinder", (0.0, 0.0, 0.015, 0.08, 0.0))], p4=25.0)
    g = result.grasp
    assert g is not None, result.reason
    assert same_direction(g["angle"], math.pi / 2, math.radians(3))
    # The chord at 10 mm under the top of a 15 mm radius: 2 * sqrt(15^2 - 5^2) = 28 mm.
    assert g["width"] == pytest.approx(0.028, abs=0.005)


def test_segmentation_only_labels_the_target():
    shapes = [box(0.0, 0.0, 0.06, 0.03, 0.03)]
    depth = depth_image(shapes)
    seg = np.where(depth < 0.59, 7, 0)
    with_seg = planner.plan(depth, CAMERA, BIN, BASE, segmentation=seg)
    without = planner.plan(depth, CAMERA, BIN, BASE)
    assert with_seg.grasp["target"] == 7 and without.grasp["target"] is None
    del with_seg.grasp["target"], without.grasp["target"]
    assert with_seg.grasp == without.grasp


# Two boxes touching end to end, 4 mm apart in height.
TOUCHING = [box(-0.03, 0.0, 0.06, 0.03, 0.034), box(0.03, 0.0, 0.06, 0.03, 0.030)]


def test_touching_parts_are_split_by_a_low_edge_threshold():
    result = plan(TOUCHING, p4=10.0)
    assert len(result.candidates) == 2
    assert result.grasp["x"] == pytest.approx(-0.03, abs=0.004)


def test_touching_parts_merge_under_a_high_edge_threshold():
    result = plan(TOUCHING, p4=25.0)
    assert len(result.candidates) == 1
    # One region over both parts: the grasp lands on the joint between them.
    assert abs(result.grasp["x"]) < 0.01


def test_curved_parts_shrink_under_a_low_edge_threshold():
    cylinder = [("cylinder", (0.0, 0.0, 0.015, 0.08, 0.0))]
    areas = [plan(cylinder, p4=t, p6=40.0).candidates[0]["area_mm2"] for t in (5.0, 10.0, 30.0)]
    assert areas[0] < areas[1] < areas[2]


def test_part_at_the_wall_needs_a_small_margin():
    # 30 mm wide along x, 10 mm between the outer finger face and the wall at x = 0.1.
    at_wall = [box(0.06, 0.0, 0.03, 0.06, 0.03)]
    assert plan(at_wall, p3=40.0, p5=5.0).grasp is not None
    result = plan(at_wall, p3=40.0, p5=20.0)
    assert result.grasp is None
    assert kinds(result) == ["wall"]
    assert "too close to a wall" in result.reason


def test_small_regions_are_rejected_by_the_area_threshold():
    small = [box(0.0, 0.0, 0.02, 0.02, 0.02)]
    assert plan(small, p7=50.0).grasp is not None
    result = plan(small, p7=150.0)
    assert result.grasp is None and kinds(result) == ["area"]


def test_the_largest_region_is_what_the_area_threshold_is_held_against():
    # What binpick's look at a part measures: the planner's own regions, outside plan().
    scene = [box(-0.04, 0.0, 0.06, 0.03, 0.03), box(0.04, 0.0, 0.02, 0.02, 0.02)]
    p = params(p6=15.0)
    hmap = planner.HeightMap(depth_image(scene), CAMERA, BIN)
    largest = planner.largest_region_mm2(hmap.h, hmap.cell * 1000.0, p)
    assert largest == max(c["area_mm2"] for c in plan(scene, p6=15.0).candidates)
    assert planner.largest_region_mm2(np.zeros((5, 5)), 2.0, p) == 0.0


def test_the_most_permissive_parameters_leave_the_largest_regions():
    p = planner.permissive_params()
    bounds = {name: (lo, up) for name, lo, up, _, _ in planner.PARAMETERS}
    assert (p["p4"], p["p6"], p["p7"]) == (bounds["p4"][1], bounds["p6"][1], bounds["p7"][0])
    assert planner.least_area_mm2(p) == 120.0
    # A lying cylinder: a lower edge threshold or a thinner top layer cuts its region down.
    cylinder = [("cylinder", (0.0, 0.0, 0.015, 0.08, 0.0))]
    hmap = planner.HeightMap(depth_image(cylinder), CAMERA, BIN)
    largest = planner.largest_region_mm2(hmap.h, 2.0, p)
    assert planner.largest_region_mm2(hmap.h, 2.0, dict(p, p4=5.0)) < largest
    assert planner.largest_region_mm2(hmap.h, 2.0, dict(p, p6=5.0)) < largest


def test_parts_wider_than_the_opening_are_rejected():
    part = [box(0.0, 0.0, 0.06, 0.03, 0.03)]
    assert plan(part, p3=50.0).grasp is not None
    result = plan(part, p3=25.0)
    assert result.grasp is None and kinds(result) == ["opening"]
    huge = plan([box(0.0, 0.0, 0.15, 0.14, 0.02)], p7=30.0)
    assert kinds(huge) == ["wide"]


def test_finger_footprints_need_clearance():
    # A 20 mm high neighbour under one finger of the 30 mm part: 10 mm free below its top.
    scene = [box(0.0, 0.0, 0.06, 0.03, 0.03), box(0.0, 0.035, 0.06, 0.02, 0.02)]
    accepted = plan(scene, p8=5.0, p7=150.0)
    assert accepted.grasp is not None and abs(accepted.grasp["y"]) < 0.004
    # Each part stands under a finger of the other.
    result = plan(scene, p8=15.0, p7=150.0)
    assert result.grasp is None and kinds(result) == ["blocked", "blocked"]


def test_top_layer_thickness_selects_candidates():
    scene = [box(-0.04, 0.0, 0.06, 0.03, 0.03), box(0.04, 0.0, 0.06, 0.03, 0.02)]
    assert len(plan(scene, p6=5.0).candidates) == 1
    assert len(plan(scene, p6=15.0).candidates) == 2


def test_ranking_weighs_height_against_centrality():
    high_off_centre = box(0.045, 0.045, 0.04, 0.02, 0.030)
    low_central = box(0.0, -0.01, 0.04, 0.02, 0.028)
    scene = [high_off_centre, low_central]
    by_height = plan(scene, p6=15.0, p9=10.0).grasp
    by_centre = plan(scene, p6=15.0, p9=1.0).grasp
    assert by_height["x"] == pytest.approx(0.045, abs=0.004)
    assert by_centre["x"] == pytest.approx(0.0, abs=0.004)


def test_angle_offset_turns_the_closing_direction():
    part = [box(0.0, 0.0, 0.06, 0.03, 0.03)]
    a0 = plan(part, p1=0.0).grasp["angle"]
    a15 = plan(part, p1=15.0, p3=60.0).grasp["angle"]
    assert same_direction(a15 - a0, math.radians(15.0), math.radians(0.5))


def test_finger_depth_and_opening_are_applied():
    part = [box(0.0, 0.0, 0.06, 0.03, 0.03)]
    shallow = plan(part, p2=5.0, p3=40.0).grasp
    deep = plan(part, p2=15.0, p3=70.0).grasp
    assert shallow["z"] - deep["z"] == pytest.approx(0.010, abs=1e-6)
    assert (shallow["opening"], deep["opening"]) == (pytest.approx(0.04), pytest.approx(0.07))


def test_every_parameter_changes_some_plan():
    """Each parameter, moved alone across its range, changes the plan of a cluttered scene."""
    scene = [box(-0.03, -0.06, 0.06, 0.03, 0.034), box(0.03, -0.06, 0.06, 0.03, 0.030),
             box(0.045, 0.045, 0.04, 0.02, 0.034), box(0.0, 0.0, 0.04, 0.02, 0.032),
             box(0.07, -0.01, 0.02, 0.02, 0.02), box(0.0, 0.032, 0.03, 0.008, 0.02),
             ("cylinder", (-0.05, 0.05, 0.012, 0.07, 0.2))]
    depth = depth_image(scene)

    def summary(p):
        r = planner.plan(depth, CAMERA, BIN, p)
        g = r.grasp
        pose = None if g is None else tuple(round(g[k], 4) for k in ("x", "y", "z", "angle",
                                                                     "opening"))
        return pose, tuple((c["status"], c["kind"]) for c in r.candidates)

    for name, lo, up, _, _ in planner.PARAMETERS:
        seen = {summary(params(**{name: v})) for v in np.linspace(lo, up, 5)}
        assert len(seen) > 1, name
