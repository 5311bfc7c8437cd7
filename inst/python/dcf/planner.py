"""A depth-image grasp planner for a parallel-jaw gripper picking from a bin.

It plays the part of the industrial planner of the paper (section IV): it sees the bin through a
top-view depth camera, knows where the bin is, and proposes one grasp (centre, closing direction,
opening, depth) for a two-finger gripper, or none with the reasons why every candidate was
turned down. It depends on numpy and scipy only, so it is tested without a physics engine.

How it works
------------
1. The metric depth image is turned into an orthographic height map over the inside of the bin
   (cells of ``cell`` metres; the highest point seen in a cell wins, cells no pixel saw are
   filled from their neighbours). Heights are in millimetres above the bin floor.
2. The *top layer* is every cell within ``p6`` mm of the highest point.
3. Cells where the height changes faster than ``p4`` mm per 10 mm towards a neighbour are
   *edges*. Top-layer cells that are not edges are split into 4-connected *regions*: each is a
   candidate part surface.
4. Regions smaller than ``p7`` x 4 mm^2 are dropped. For each other region: the principal axis
   of its cells gives the part's long axis; the jaws close across it, turned by ``p1`` degrees.
   The fingertips go ``p2`` mm below the local top. The chord of material at that depth along the
   closing line is measured, the grasp is centred on it, and it must fit in the opening ``p3``.
5. Each finger footprint (a ``finger_thickness`` x ``finger_width`` rectangle just outside the
   opening) must stay ``p5`` mm away from the bin walls, and everything under it must lie at
   least ``p8`` mm below the local top (room for the finger to go down).
6. Surviving candidates are ranked by ``(p9 * height + centrality) / (p9 + 1)``, where height is
   the local top's position within the top layer (0 at its bottom, 1 at the highest point) and
   centrality is 1 at the bin centre and 0 at its corners. The best one is returned.

The nine parameters
-------------------
Their default search ranges are the paper's Table I, row "Def." (``PARAMETERS``).

===  ==========  =======  ==========================================================================
 #   range       unit     meaning
===  ==========  =======  ==========================================================================
p1   -20:20      deg      offset added to the closing direction (perpendicular to the long axis)
p2   5:15        mm       depth of the fingertips below the local top of the part
p3   16:100      mm       opening of the jaws before closing (inner distance between the fingers)
p4   5:30        mm/cm    depth-gradient edge threshold: height change per 10 mm that makes an edge
p5   5:30        mm       margin kept between the finger footprints and the inner bin walls
p6   5:40        mm       thickness of the top layer, measured down from the highest point
p7   30:300      4 mm2    smallest visible area of a candidate region (in 2 mm x 2 mm cells)
p8   5:20        mm       clearance: depth below the local top that must be free under each finger
p9   1:10        ratio    ranking weight of height against centrality (1: equal, 10: mostly height)
===  ==========  =======  ==========================================================================

Why each one matters: a too small ``p3`` rejects the part or closes on it from above, a large one
needs free room on both sides; ``p2`` trades a firm hold against collisions (its interplay with
``p8``: fingers collide when ``p8 < p2`` and something stands in between); ``p4`` splits curved
parts into slivers when low and merges touching parts when high; ``p5`` and ``p8`` turn down
grasps next to walls and neighbours (safe but fewer options); ``p6`` and ``p9`` choose between
unoccluded high parts and reachable central ones; ``p7`` drops fragments or, too high, the part
itself; ``p1`` compensates an axis estimate biased by the shape. The best values depend on the
size, shape and stacking of the part.

Coordinates: world metres, z up, bin floor at ``Bin.floor``. The camera looks straight down; the
image's columns run along +x and its rows along -y (as pybullet's view matrix with up = +y).
"""

from dataclasses import dataclass, field
import math

import numpy as np
from scipy import ndimage

#: (name, lower, upper, unit, meaning) of the nine parameters, in order.
PARAMETERS = (
    ("p1", -20.0, 20.0, "deg", "closing direction offset"),
    ("p2", 5.0, 15.0, "mm", "finger depth below the local top"),
    ("p3", 16.0, 100.0, "mm", "opening of the jaws"),
    ("p4", 5.0, 30.0, "mm/cm", "depth-gradient edge threshold"),
    ("p5", 5.0, 30.0, "mm", "margin to the bin walls"),
    ("p6", 5.0, 40.0, "mm", "top-layer thickness"),
    ("p7", 30.0, 300.0, "4 mm2", "smallest candidate area"),
    ("p8", 5.0, 20.0, "mm", "clearance under the finger footprints"),
    ("p9", 1.0, 10.0, "ratio", "ranking weight of height against centrality"),
)

NAMES = tuple(p[0] for p in PARAMETERS)

# Cells lower than this (mm) above the floor are bin floor, not parts.
FLOOR_TOLERANCE_MM = 2.0
# Free space (mm) wanted between the measured chord and each finger before closing.
OPENING_MARGIN_MM = 2.0
# Unit of p7: one cell of the default 2 mm height map.
AREA_UNIT_MM2 = 4.0


@dataclass(frozen=True)
class Camera:
    """A pinhole camera at ``eye`` looking straight down (-z), image top towards +y.

    ``fov`` is the vertical field of view in degrees, as pybullet's
    ``computeProjectionMatrixFOV``; pixels are square.
    """

    width: int
    height: int
    fov: float
    eye: tuple
    near: float = 0.1
    far: float = 2.0

    @property
    def focal(self):
        return (self.height / 2.0) / math.tan(math.radians(self.fov) / 2.0)

    @property
    def centre(self):
        return (self.width / 2.0 - 0.5, self.height / 2.0 - 0.5)

    def deproject(self, depth):
        """World x, y, z (metres) of every pixel of a metric depth image."""
        depth = np.asarray(depth, dtype=float)
        v, u = np.indices(depth.shape, dtype=float)
        cx, cy = self.centre
        f = self.focal
        x = self.eye[0] + (u - cx) * depth / f
        y = self.eye[1] - (v - cy) * depth / f
        z = self.eye[2] - depth
        return x, y, z

    def project(self, x, y, z):
        """Pixel column and row (floats) of a world point."""
        d = self.eye[2] - z
        cx, cy = self.centre
        f = self.focal
        return cx + (x - self.eye[0]) * f / d, cy - (y - self.eye[1]) * f / d


@dataclass(frozen=True)
class Bin:
    """The inside of the bin: an axis-aligned rectangle (metres) and the floor height."""

    x_min: float
    x_max: float
    y_min: float
    y_max: float
    floor: float = 0.0

    @property
    def centre(self):
        return (0.5 * (self.x_min + self.x_max), 0.5 * (self.y_min + self.y_max))


@dataclass(frozen=True)
class Gripper:
    """What the planner needs to know of the parallel-jaw gripper (metres)."""

    finger_thickness: float = 0.010
    finger_width: float = 0.020
    max_opening: float = 0.100


@dataclass
class Plan:
    """Outcome of planning: the chosen grasp (a dict) or None, every candidate, and a reason."""

    grasp: dict = None
    candidates: list = field(default_factory=list)
    reason: str = ""
    heights: np.ndarray = None
    labels: np.ndarray = None


def as_params(params):
    """The nine parameters as a dict of floats, from a dict or a sequence in order p1..p9."""
    if isinstance(params, dict):
        missing = [n for n in NAMES if n not in params]
        if missing:
            raise ValueError("missing grasp parameters: " + ", ".join(missing))
        values = [params[n] for n in NAMES]
    else:
        values = list(params)
        if len(values) != len(NAMES):
            raise ValueError("expected 9 grasp parameters, got %d" % len(values))
    values = [float(v) for v in values]
    if not all(math.isfinite(v) for v in values):
        raise ValueError("grasp parameters must be finite numbers")
    return dict(zip(NAMES, values))


def default_params():
    """The centre of every default range (a neutral starting point, not a tuned one)."""
    return {name: 0.5 * (lo + up) for name, lo, up, _, _ in PARAMETERS}


class HeightMap:
    """Orthographic height map (mm above the floor) over the inside of the bin."""

    def __init__(self, depth, camera, bin, cell=0.002, segmentation=None):
        self.bin = bin
        self.cell = float(cell)
        self.nx = max(1, int(math.ceil((bin.x_max - bin.x_min) / cell)))
        self.ny = max(1, int(math.ceil((bin.y_max - bin.y_min) / cell)))
        depth = np.asarray(depth, dtype=float)
        x, y, z = camera.deproject(depth)
        ix = np.floor((x - bin.x_min) / cell).astype(int)
        iy = np.floor((y - bin.y_min) / cell).astype(int)
        # Points on the inner faces of the walls lie on the bin's border: keep off it.
        crop = cell / 2.0
        ok = (np.isfinite(depth) & (depth < camera.far * 0.999)
              & (x > bin.x_min + crop) & (x < bin.x_max - crop)
              & (y > bin.y_min + crop) & (y < bin.y_max - crop))
        h = (z - bin.floor) * 1000.0
        flat = iy[ok] * self.nx + ix[ok]
        hm = np.full(self.nx * self.ny, -np.inf)
        # The highest point of each cell: sort by cell, then height, and keep each cell's last
        # (what np.maximum.at does, several times faster).
        order = np.lexsort((h[ok], flat))
        cells, heights = flat[order], h[ok][order]
        last = np.append(cells[1:] != cells[:-1], True)
        hm[cells[last]] = heights[last]
        self.seg = None
        if segmentation is not None:
            seg = np.full(self.nx * self.ny, -1, dtype=int)
            seg_ok = np.asarray(segmentation)[ok].astype(int)
            winner = h[ok] >= hm[flat]
            seg[flat[winner]] = seg_ok[winner]
            self.seg = seg.reshape(self.ny, self.nx)
        self.h = fill_holes(hm.reshape(self.ny, self.nx))

    def xy(self, iy, ix):
        """World coordinates (metres) of cell centres."""
        return (self.bin.x_min + (np.asarray(ix) + 0.5) * self.cell,
                self.bin.y_min + (np.asarray(iy) + 0.5) * self.cell)

    def index(self, x, y):
        """Cell indices (row, column) of world points, clipped to the map."""
        ix = np.clip(np.floor((np.asarray(x) - self.bin.x_min) / self.cell).astype(int),
                     0, self.nx - 1)
        iy = np.clip(np.floor((np.asarray(y) - self.bin.y_min) / self.cell).astype(int),
                     0, self.ny - 1)
        return iy, ix

    def at(self, x, y):
        iy, ix = self.index(x, y)
        return self.h[iy, ix]


def fill_holes(h, max_iter=20):
    """Give cells that no pixel saw the highest height among their neighbours (conservative:
    an unseen cell next to a part is taken as part); what stays unseen is floor."""
    h = h.copy()
    for _ in range(max_iter):
        hole = ~np.isfinite(h)
        if not hole.any():
            break
        pad = np.pad(h, 1, constant_values=-np.inf)
        neigh = np.maximum.reduce([pad[:-2, 1:-1], pad[2:, 1:-1], pad[1:-1, :-2], pad[1:-1, 2:]])
        h[hole] = neigh[hole]
    h[~np.isfinite(h)] = 0.0
    return h


def edge_mask(h, cell_mm, threshold):
    """Cells with a height change above ``threshold`` mm per 10 mm towards a 4-neighbour."""
    limit = threshold * cell_mm / 10.0
    edge = np.zeros(h.shape, dtype=bool)
    dy = np.abs(np.diff(h, axis=0)) > limit
    dx = np.abs(np.diff(h, axis=1)) > limit
    edge[:-1, :] |= dy
    edge[1:, :] |= dy
    edge[:, :-1] |= dx
    edge[:, 1:] |= dx
    return edge


def label_regions(mask):
    """4-connected components of a boolean mask: labels 0..n-1 in the order of each component's
    first cell (row-major), -1 outside."""
    labels, _ = ndimage.label(mask)
    return labels.astype(int) - 1


def plan(depth, camera, bin, params, gripper=Gripper(), segmentation=None, cell=0.002):
    """Plan one grasp on a metric depth image.

    ``params`` are the nine parameters (dict or sequence, real scale, see the module docs).
    ``segmentation`` is optional and never used to decide: it only labels the chosen grasp with
    the id of the body under its centre (``target``), for scoring and pictures.
    Returns a ``Plan``; ``plan.grasp`` is None when no candidate survived, and ``plan.reason``
    then says why.
    """
    p = as_params(params)
    hmap = HeightMap(depth, camera, bin, cell=cell, segmentation=segmentation)
    h = hmap.h
    cell_mm = hmap.cell * 1000.0
    result = Plan(heights=h)
    top, labels = top_regions(h, cell_mm, p)
    if top is None:
        result.reason = "the bin is empty"
        return result
    result.labels = labels
    n = int(labels.max()) + 1
    if n == 0:
        result.reason = "no part surface in the top layer (all edges)"
        return result
    counts = np.bincount(labels[labels >= 0], minlength=n)
    for region in range(n):
        cand = candidate(hmap, labels, region, counts[region], top, p, gripper)
        result.candidates.append(cand)
    accepted = [c for c in result.candidates if c["status"] == "accepted"]
    if not accepted:
        result.reason = summarise_rejections(result.candidates)
        return result
    best = max(accepted, key=lambda c: c["score"])
    result.grasp = grasp_from(best, hmap, camera, bin)
    result.reason = "chose region %d of %d candidates" % (best["region"], len(result.candidates))
    return result


def top_regions(h, cell_mm, p):
    """Steps 2 and 3: the highest point of a height map (mm) and the labels of its candidate
    regions (``label_regions``), or (None, None) when no cell stands above the floor."""
    parts = h > FLOOR_TOLERANCE_MM
    if not parts.any():
        return None, None
    top = float(h[parts].max())
    layer = parts & (h >= top - p["p6"])
    return top, label_regions(layer & ~edge_mask(h, cell_mm, p["p4"]))


def largest_region_mm2(h, cell_mm, params):
    """Area (mm^2) of the largest candidate region of a height map ``h`` (mm, cells of
    ``cell_mm``) under ``params``, 0 when there is none: what step 4's area threshold
    (``p7``) is held against."""
    _, labels = top_regions(h, cell_mm, as_params(params))
    if labels is None or labels.max() < 0:
        return 0.0
    return float(np.bincount(labels[labels >= 0]).max() * cell_mm ** 2)


def permissive_params():
    """The parameters of the default ranges under which every region is largest and least
    area is asked of it: the highest edge threshold (``p4``: fewer edges cut regions), the
    thickest top layer (``p6``) and the smallest area (``p7``); the others, which do not shape
    regions, at their centre. What no tuning of the default ranges can get past."""
    p = default_params()
    bounds = {name: (lo, up) for name, lo, up, _, _ in PARAMETERS}
    p.update(p4=bounds["p4"][1], p6=bounds["p6"][1], p7=bounds["p7"][0])
    return p


def least_area_mm2(params):
    """Smallest visible area (mm^2) of a candidate region under ``params`` (step 4)."""
    return as_params(params)["p7"] * AREA_UNIT_MM2


def candidate(hmap, labels, region, count, top, p, gripper):
    """Evaluate one region: a dict with status 'accepted' (and a score) or 'rejected' (reason)."""
    cell_mm = hmap.cell * 1000.0
    area = count * cell_mm ** 2
    cand = {"region": region, "area_mm2": float(area), "status": "rejected", "kind": ""}
    iy, ix = np.nonzero(labels == region)
    xs, ys = hmap.xy(iy, ix)
    cx, cy = float(xs.mean()), float(ys.mean())
    cand.update(x=cx, y=cy)
    least = least_area_mm2(p)
    if area < least:
        return reject(cand, "area", "area %.0f mm2 below %.0f mm2" % (area, least))
    # Snap the centroid onto the region: the centroid of an L or a ring is off the part.
    d2 = (xs - cx) ** 2 + (ys - cy) ** 2
    j = int(np.argmin(d2))
    cx, cy = float(xs[j]), float(ys[j])
    angle = closing_angle(xs, ys) + math.radians(p["p1"])
    heights = hmap.h[iy, ix]
    near = (xs - cx) ** 2 + (ys - cy) ** 2 <= (gripper.finger_width / 2.0 + hmap.cell) ** 2
    local_top = float(np.percentile(heights[near] if near.any() else heights, 90))
    depth_mm = max(local_top - p["p2"], 1.0)
    chord = measure_chord(hmap, labels, region, cx, cy, angle, depth_mm, gripper)
    cand.update(angle=angle, top_mm=local_top, depth_mm=depth_mm)
    if chord is None:
        return reject(cand, "wide", "part wider than the gripper's largest opening")
    lo, hi = chord
    shift = 0.5 * (lo + hi)
    cx, cy = cx + shift * math.cos(angle), cy + shift * math.sin(angle)
    width = hi - lo
    opening = min(p["p3"] / 1000.0, gripper.max_opening)
    cand.update(x=cx, y=cy, width=width, opening=opening)
    if width / 2.0 + OPENING_MARGIN_MM / 1000.0 > opening / 2.0:
        return reject(cand, "opening", "chord %.0f mm does not fit the opening %.0f mm" % (
            width * 1000.0, opening * 1000.0))
    problem = check_fingers(hmap, cx, cy, angle, opening, local_top, p, gripper)
    if problem:
        return reject(cand, *problem)
    height_term = min(max((local_top - (top - p["p6"])) / p["p6"], 0.0), 1.0)
    bx, by = hmap.bin.centre
    half_diag = 0.5 * math.hypot(hmap.bin.x_max - hmap.bin.x_min, hmap.bin.y_max - hmap.bin.y_min)
    centrality = 1.0 - math.hypot(cx - bx, cy - by) / half_diag
    cand.update(status="accepted", kind="", reason="",
                score=(p["p9"] * height_term + centrality) / (p["p9"] + 1.0))
    return cand


def closing_angle(xs, ys):
    """Direction (radians from +x) perpendicular to the principal axis of a set of points."""
    if len(xs) < 3:
        return math.pi / 2.0
    cov = np.cov(np.vstack([xs, ys]))
    w, v = np.linalg.eigh(cov)
    major = v[:, int(np.argmax(w))]
    return math.atan2(major[1], major[0]) + math.pi / 2.0


def measure_chord(hmap, labels, region, cx, cy, angle, depth_mm, gripper):
    """Extent (metres, signed along the closing direction from the centre) of the material that
    stands above the fingertip depth, walking out from the centre until the height falls below
    that depth or another region starts. None when it runs past the largest opening."""
    reach = gripper.max_opening / 2.0 + gripper.finger_thickness
    step = hmap.cell / 2.0
    s = np.arange(step, reach + step, step)
    ends = []
    for sign in (-1.0, 1.0):
        px = cx + sign * s * math.cos(angle)
        py = cy + sign * s * math.sin(angle)
        iy, ix = hmap.index(px, py)
        inside = ((px >= hmap.bin.x_min) & (px <= hmap.bin.x_max)
                  & (py >= hmap.bin.y_min) & (py <= hmap.bin.y_max))
        lab = labels[iy, ix]
        solid = inside & (hmap.h[iy, ix] >= depth_mm) & ((lab == region) | (lab < 0))
        stop = np.nonzero(~solid)[0]
        if len(stop) == 0:
            return None
        ends.append(sign * (s[stop[0]] - step / 2.0))
    return ends[0], ends[1]


def finger_footprints(cx, cy, angle, opening, gripper, step):
    """Sample points (x, y arrays) covering each finger's footprint, one array pair per finger."""
    t, w = gripper.finger_thickness, gripper.finger_width
    along = np.arange(opening / 2.0, opening / 2.0 + t + 1e-9, step)
    across = np.arange(-w / 2.0, w / 2.0 + 1e-9, step)
    a, b = np.meshgrid(along, across)
    ca, sa = math.cos(angle), math.sin(angle)
    out = []
    for sign in (-1.0, 1.0):
        u = sign * a.ravel()
        v = b.ravel()
        out.append((cx + u * ca - v * sa, cy + u * sa + v * ca))
    return out


def check_fingers(hmap, cx, cy, angle, opening, local_top, p, gripper):
    """(kind, reason) why the fingers can't go down here (wall margin, then clearance), or None
    when they can."""
    margin = p["p5"] / 1000.0
    b = hmap.bin
    feet = finger_footprints(cx, cy, angle, opening, gripper, hmap.cell / 2.0)
    for fx, fy in feet:
        if (fx.min() < b.x_min + margin or fx.max() > b.x_max - margin
                or fy.min() < b.y_min + margin or fy.max() > b.y_max - margin):
            return "wall", "finger within %.0f mm of the bin wall" % p["p5"]
    for fx, fy in feet:
        highest = float(hmap.at(fx, fy).max())
        if highest > local_top - p["p8"]:
            return "blocked", "finger footprint blocked: %.0f mm free below the top, %.0f mm " \
                "needed" % (local_top - highest, p["p8"])
    return None


def grasp_from(cand, hmap, camera, bin):
    """The chosen candidate as a grasp: world pose (metres, radians) and image pixel."""
    z_top = bin.floor + cand["top_mm"] / 1000.0
    z = bin.floor + cand["depth_mm"] / 1000.0
    u, v = camera.project(cand["x"], cand["y"], z_top)
    target = None
    if hmap.seg is not None:
        iy, ix = hmap.index(cand["x"], cand["y"])
        target = int(hmap.seg[iy, ix])
    return {
        "x": cand["x"], "y": cand["y"], "z": z, "top": z_top,
        "angle": float(math.atan2(math.sin(cand["angle"]), math.cos(cand["angle"]))),
        "opening": cand["opening"], "width": cand["width"], "score": cand["score"],
        "region": cand["region"], "u": float(u), "v": float(v), "target": target,
    }


def reject(cand, kind, reason):
    cand.update(kind=kind, reason=reason)
    return cand


#: Kinds of rejection, as counted in ``Plan.reason``.
REJECTIONS = {"area": "too small", "wide": "wider than the gripper", "opening":
              "not fitting the opening", "wall": "too close to a wall", "blocked":
              "finger footprint blocked"}


def summarise_rejections(cands):
    """'all 3 candidates rejected (2 too small, 1 too close to a wall)'."""
    counts = {}
    for c in cands:
        counts[c["kind"]] = counts.get(c["kind"], 0) + 1
    parts = ", ".join("%d %s" % (k, REJECTIONS[v])
                      for v, k in sorted(counts.items(), key=lambda kv: -kv[1]))
    return "all %d candidates rejected (%s)" % (len(cands), parts)
