"""Bin-picking simulation in pybullet: the black box that the grasp parameters are tuned on.

A bin holds a heap of identical parts dropped one at a time; a top-view camera gives a metric
depth image; the planner (``dcf.planner``) picks a grasp; a free-floating parallel-jaw gripper
(100 mm largest opening, ``inst/extdata/gripper/gripper.urdf``) approaches, closes, lifts,
carries the part to a second box and releases it. The bin, the box and the camera's height are
sized for the part (``layout_for``): a 0.30 m bin for parts up to 12 cm.

Scoring (the paper's section IV): a trial scores 1 when the grasped part ends inside the
second box's bounds, 0.5 when it was grasped and lifted but not delivered (it slipped), 0
otherwise (no grasp planned, a miss, a collision). An evaluation is ``trials`` trials on one
heap; parts that leave the bin are replaced so the heap keeps its size, and after a trial that
scored 0 one random part is dropped anew (the heap is stirred). Its score is the mean trial
score in percent.

Determinism: every evaluation builds a fresh world in its own DIRECT client from its seed, with
its own ``numpy.random.RandomState``; nothing depends on the wall clock. The same object,
parameters, seed and fidelity give the same score. Use one evaluation at a time per process;
processes are independent (``evaluate`` connects and disconnects its own client).

Fidelity settings (``FIDELITY``, keyword arguments of ``evaluate``, checked by
``FIDELITY_RULES``):

* ``solver_iterations`` (30): constraint solver iterations per step (pybullet's default is 50).
* ``time_step`` (1/240 s): physics step.
* ``heap_size`` (8): parts in the bin.
* ``image_size`` (180): width and height of the depth image in pixels.
* ``cell`` (0.002 m): height-map cell of the planner (at least one pixel on the bin floor).
* ``vhacd_resolution`` (100000): voxel resolution of the convex decomposition.
* ``vhacd_concavity`` (0.02): largest concavity V-HACD leaves in a hull. V-HACD's own default,
  0.0025, splits an elbow tube into 43 hulls and makes it four times dearer to simulate;
  0.02 gives it 15 and still keeps rings and tubes open.
* ``vhacd_max_vertices`` (64, V-HACD's default): most vertices of one convex hull.
* ``settle_steps`` (120): most steps to wait for dropped parts to come to rest.
* ``settle_time_step`` (1/120 s): physics step while the heap settles, with the gripper away
  (the trials themselves run at ``time_step``). Settling is most of an evaluation's cost; parts
  falling 1 cm onto a heap need no finer step.
* ``speed`` (0.8 m/s): speed of the loaded gripper's moves (it goes down at 0.25 m/s).

Parts come from Wavefront OBJ files. The collision shape is a volumetric hierarchical approximate
convex decomposition (pybullet's V-HACD), computed once per file and cached in ``cache_dir``
(default: ``$DCF_CACHE_DIR``, else ``$XDG_CACHE_HOME/dcf``, else ``~/.cache/dcf``); the original
mesh is the visual shape. ``scale="auto"`` reads the mesh in metres when its largest extent is
between 1 cm and 40 cm, in millimetres when it is between 10 and 400, and otherwise rescales it
to a largest extent of 8 cm. ``check_part`` refuses a part that, scaled, is larger than the
largest bin holds (0.36 m), spans under a few cells of the planner's height map, or shows the
planner no region it would take even where two parts touch (``view_problem``: the part is
dropped in the bin and seen by the camera in a few resting poses); it warns of one that shows
such a region only where parts touch.
"""

import contextlib
from dataclasses import dataclass
import errno
import fcntl
import hashlib
import json
import math
import numbers
import os
import re
import sys
import tempfile
import time

import numpy as np
from scipy import ndimage

from dcf import mesh, picture, planner

FIDELITY = {
    "solver_iterations": 30,
    "time_step": 1.0 / 240.0,
    "heap_size": 8,
    "image_size": 180,
    "cell": 0.002,
    "vhacd_resolution": 100000,
    "vhacd_concavity": 0.02,
    "vhacd_max_vertices": 64,
    "settle_steps": 120,
    "settle_time_step": 1.0 / 120.0,
    "speed": 0.8,
}

# Fixed dimensions of the world (metres); the rest is sized for the part (``Layout``).
BIN_WALL_HEIGHT = 0.08
BOX_WALL_HEIGHT = 0.06
WALL_THICKNESS = 0.01
CAMERA_FOV = 32.0
FINGER_FORCE = 15.0
GRIPPER_FORCE = 120.0
FRICTION = 0.9
DENSITY = 700.0
# The camera's renderer leaves holes where triangles are much smaller than its pixels (about
# 2 mm on the bin's floor at the default image size): a scan of 400,000 triangles is seen
# speckled, one of 1.6 million as dots, and every frame renders slowly. A part of more
# triangles than VISUAL_FACES is seen through a copy welded at VISUAL_CELL (metres).
VISUAL_FACES = 150000
VISUAL_CELL = 0.0005

GRIPPER_URDF = os.path.join(os.path.dirname(__file__), "..", "..", "extdata", "gripper",
                            "gripper.urdf")
GRIPPER = planner.Gripper(finger_thickness=0.010, finger_width=0.020, max_opening=0.100)


@dataclass(frozen=True)
class Layout:
    """Where things are (metres): the bin's inside is a square of side ``bin_inner`` around
    the origin, the drop box's a square of side ``box_inner`` centred at ``box_centre``; the
    camera looks down from ``camera_height`` above the bin's centre; parts are dropped around
    the middle (standard deviation ``drop_spread``) so that they pile up; loaded, the gripper
    travels at ``carry_height``; it waits out of the camera's view at ``park``."""

    bin_inner: float
    box_inner: float
    box_centre: tuple
    camera_height: float
    drop_spread: float
    carry_height: float
    park: tuple


# The bin is 2.5 times the part's largest extent, at most BIN_LARGEST: larger parts would not
# make a heap in it (``size_problem``).
BIN_PER_EXTENT = 2.5
BIN_LARGEST = 0.90
# The planner finds graspable regions on its height map: a part must span a few of its cells.
PART_CELLS = 4


def layout_for(extent):
    """The layout for a part whose largest extent is ``extent`` metres: a 0.30 m bin and a
    0.18 m drop box for parts up to 12 cm, larger ones for larger parts (2.5 and 1.5 times
    the extent, at most 0.9 and 0.54 m)."""
    bin_inner = float(np.clip(BIN_PER_EXTENT * extent, 0.30, BIN_LARGEST))
    box_inner = float(np.clip(1.5 * extent, 0.18, 0.54))
    camera_height = (bin_inner / 2 + 0.02) / math.tan(math.radians(CAMERA_FOV / 2))
    return Layout(
        bin_inner=bin_inner, box_inner=box_inner,
        box_centre=(bin_inner / 2 + 2 * WALL_THICKNESS + 0.04 + box_inner / 2, 0.0),
        camera_height=camera_height, drop_spread=bin_inner / 6,
        carry_height=max(0.22, BIN_WALL_HEIGHT + extent + 0.04),
        park=(-(bin_inner / 2 + 0.4), 0.0, 0.4),
    )


def has_pybullet():
    """True when pybullet imports and a DIRECT client really starts."""
    try:
        import pybullet
        cid = pybullet.connect(pybullet.DIRECT)
        if cid < 0:
            return False
        pybullet.disconnect(physicsClientId=cid)
        return True
    except Exception:  # noqa: BLE001 - any failure means "not usable here"
        return False


# What each fidelity setting may be: ("count", least), ("positive",) or ("min", least). The R
# side checks the same rules (grasp_fidelity_rules) before it starts Python; a caller of this
# package gets them here, before a world is built.
FIDELITY_RULES = {
    "solver_iterations": ("count", 1),
    "heap_size": ("count", 1),
    "image_size": ("count", 1),
    "vhacd_resolution": ("count", 1),
    "vhacd_max_vertices": ("count", 4),
    "settle_steps": ("count", 1),
    "time_step": ("positive",),
    "settle_time_step": ("positive",),
    "speed": ("positive",),
    "cell": ("min", 0),
    "vhacd_concavity": ("min", 0),
}


def fidelity(**settings):
    """The default fidelity updated with ``settings`` (``None`` keeps a default); unknown
    names, and values ``FIDELITY_RULES`` refuses, are a ``ValueError``."""
    unknown = sorted(set(settings) - set(FIDELITY))
    if unknown:
        raise ValueError("unknown fidelity settings: " + ", ".join(unknown))
    out = dict(FIDELITY)
    out.update({k: fidelity_value(k, v) for k, v in settings.items() if v is not None})
    return out


# The most a count may be: R's integer range, where the R side checks counts.
FIDELITY_COUNT_MAX = 2 ** 31 - 1


def fidelity_value(name, value):
    """``value`` of the fidelity setting ``name`` checked by its rule: an int for a count."""
    rule = FIDELITY_RULES[name]
    integral = isinstance(value, numbers.Integral)
    if (isinstance(value, bool) or not isinstance(value, numbers.Real)
            or not (integral or math.isfinite(value))):
        raise ValueError("fidelity setting %s must be a finite number, not %r" % (name, value))
    if rule[0] == "count":
        if not (integral or value == int(value)) or not rule[1] <= value <= FIDELITY_COUNT_MAX:
            raise ValueError("fidelity setting %s must be a whole number from %d to %d, not %r"
                             % (name, rule[1], FIDELITY_COUNT_MAX, value))
        return int(value)
    if integral and abs(value) > sys.float_info.max:
        raise ValueError("fidelity setting %s must be a finite number, not %r" % (name, value))
    if rule[0] == "positive" and not value > 0:
        raise ValueError("fidelity setting %s must be above 0, not %r" % (name, value))
    if rule[0] == "min" and value < rule[1]:
        raise ValueError("fidelity setting %s must be at least %g, not %r" % (name, rule[1], value))
    return float(value)


# ---------------------------------------------------------------------------------------------
# Meshes and their convex decomposition

def mesh_scale(vertices, scale="auto"):
    """The factor turning the file's units into metres (see the module docs)."""
    return scale_rule(vertices, scale)[0]


def scale_rule(vertices, scale="auto"):
    """``mesh_scale`` and how it was chosen: ``"given"`` (a number), or what ``"auto"`` read
    the file's units as, ``"metres"`` or ``"millimetres"``, or ``"rescaled"`` (to 8 cm)."""
    if scale != "auto":
        return float(scale), "given"
    extent = float((vertices.max(0) - vertices.min(0)).max())
    if 0.01 <= extent <= 0.4:
        return 1.0, "metres"
    if 10.0 <= extent <= 400.0:
        return 1e-3, "millimetres"
    return 0.08 / extent, "rescaled"


def height_map_cell(layout, settings):
    """The planner's height-map cell (metres) in ``layout``: the ``cell`` setting, but no
    finer than a pixel of the camera on the bin's floor (large bins, coarse cells)."""
    n = int(settings["image_size"])
    floor_pixel = 2.0 * layout.camera_height * math.tan(math.radians(CAMERA_FOV / 2)) / n
    return max(float(settings["cell"]), floor_pixel)


def extent_mm(extent):
    """'10 x 6 x 4': an extent in metres, written in millimetres."""
    return " x ".join("%.3g" % (1000 * e) for e in extent)


def size_problem(extent, settings):
    """Why a part of ``extent`` (metres, after scaling) can't be simulated, or None: the cell
    makes no heap of a part larger than its largest bin allows, and the planner can't see
    one that spans under ``PART_CELLS`` cells of its height map: either way every
    evaluation would score 0."""
    largest = float(max(extent))
    size = extent_mm(extent)
    if largest > BIN_LARGEST / BIN_PER_EXTENT:
        return ("at %s mm (after scaling) it is too large for the simulated cell, whose "
                "largest bin (%.2f m) holds a heap of parts up to %.0f mm" % (
                    size, BIN_LARGEST, 1000 * BIN_LARGEST / BIN_PER_EXTENT))
    cell = height_map_cell(layout_for(largest), fidelity(**settings))
    if largest < PART_CELLS * cell:
        return ("at %s mm (after scaling) it is too small for the simulated camera: the "
                "planner's height map needs a part at least %d cells of %.3g mm long" % (
                    size, PART_CELLS, 1000 * cell))
    return None


def mesh_mass_properties(vertices, faces):
    """Volume and centroid of a closed triangle mesh (signed tetrahedra, either orientation);
    the bounding-box volume and the vertex mean when that volume vanishes."""
    if len(faces):
        a, b, c = vertices[faces[:, 0]], vertices[faces[:, 1]], vertices[faces[:, 2]]
        vol = np.einsum("ij,ij->i", a, np.cross(b, c)) / 6.0
        total = vol.sum()
        if abs(total) > 1e-12:
            return abs(float(total)), (vol[:, None] * (a + b + c) / 4.0).sum(0) / total
    box = vertices.max(0) - vertices.min(0)
    return float(np.prod(box)), vertices.mean(0)


def default_cache_dir():
    if os.environ.get("DCF_CACHE_DIR"):
        return os.environ["DCF_CACHE_DIR"]
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "dcf")


@contextlib.contextmanager
def silenced():
    """Silence stdout at the file-descriptor level: V-HACD prints from C."""
    fd = os.dup(1)
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), 1)
        try:
            yield
        finally:
            os.dup2(fd, 1)
            os.close(fd)


class CacheFullError(OSError):
    """The cache's disk is full: nothing is wrong with the part."""

    def __init__(self, directory):
        super().__init__(errno.ENOSPC, "No space left on the disk of the cache directory %s"
                         % directory)
        self.directory = directory


# Below this many free bytes after V-HACD ran, its output is taken as cut short by a full disk
# (V-HACD writes without a word on failure: an empty file, or part of one).
CACHE_FREE_LEAST = 1 << 20
# A temporary file of the cache older than this and locked by no process is left over from a
# process killed while writing it (a finally block does not run on SIGKILL).
CACHE_STALE_SECONDS = 60
_CACHE_TEMP = re.compile(r"^tmp[^.]+\.(obj|json)$")


def _check_cache_space(directory):
    """Raise CacheFullError when the disk of ``directory`` has less than CACHE_FREE_LEAST
    bytes free."""
    st = os.statvfs(directory)
    if st.f_bavail * st.f_frsize < CACHE_FREE_LEAST:
        raise CacheFullError(directory)


@contextlib.contextmanager
def cache_temp(directory, suffix):
    """A temporary file in the cache ``directory``, to be renamed onto its cached name: the
    one way the cache is written, so processes may share it and no half-written file ever
    has a cached name. The file is locked while it is written (``remove_stale_temps`` leaves
    it alone), removed (and files named after it, ``<tmp>.log``) if it is still there at the
    end, and a full disk is a CacheFullError."""
    try:
        fd, tmp = tempfile.mkstemp(suffix=suffix, dir=directory)
    except OSError as e:
        _raise_if_full(e, directory)
        raise
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        yield tmp
    except OSError as e:
        _raise_if_full(e, directory)
        raise
    finally:
        _remove_temp(tmp)
        os.close(fd)


def _raise_if_full(error, directory):
    if error.errno in (errno.ENOSPC, errno.EDQUOT) and not isinstance(error, CacheFullError):
        raise CacheFullError(directory) from error


def _remove_temp(tmp):
    for f in (tmp, tmp + ".log", tmp + ".in.obj"):
        with contextlib.suppress(FileNotFoundError):
            os.remove(f)


def remove_stale_temps(directory, age=CACHE_STALE_SECONDS):
    """Remove the temporary files (``cache_temp``) in ``directory`` that a process killed
    while writing left behind: older than ``age`` seconds and locked by no live process (a
    process sharing the cache may be writing one right now)."""
    try:
        names = os.listdir(directory)
    except FileNotFoundError:
        return
    now = time.time()
    for name in names:
        if not _CACHE_TEMP.match(name):
            continue
        tmp = os.path.join(directory, name)
        try:
            if now - os.stat(tmp).st_mtime < age:
                continue
            fd = os.open(tmp, os.O_RDONLY)
        except FileNotFoundError:
            continue
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            continue
        else:
            _remove_temp(tmp)
        finally:
            os.close(fd)


def vhacd(path, cache_dir=None, resolution=100000, concavity=0.02, max_vertices=64, scale=1.0):
    """Path of the cached convex decomposition of an OBJ file that dcf wrote (see ``prepare``),
    computing it the first time, in the file's units. The cache key is the file's content and
    the settings; writing is atomic, so processes may share the cache.

    V-HACD sees the part at its simulated size, ``scale`` (file units to metres) times the
    file: pybullet writes its hulls with 6 decimals, which in the file's units of a part in
    tiny units (1e-4 m per unit and less) quantise them to a few steps, or to a point (every
    grasp then misses); in metres they are within a micrometre. The hulls are written back in
    the file's units (9 significant digits), so the same part decomposes alike whatever its
    units."""
    import pybullet
    cache_dir = os.path.join(cache_dir or default_cache_dir(), "vhacd")
    os.makedirs(cache_dir, exist_ok=True)
    scale = float(scale)
    settings = "%d %.6g" % (int(resolution), float(concavity))
    if int(max_vertices) != 64:  # (the key of V-HACD's default stays as it was)
        settings += " %d" % int(max_vertices)
    if scale != 1.0:  # (and so does that of a part in metres)
        settings += " scale %r" % scale
    with open(path, "rb") as f:
        key = hashlib.sha1(f.read() + settings.encode()).hexdigest()[:20]
    out = os.path.join(cache_dir, key + ".obj")
    if os.path.exists(out):
        return out
    with cache_temp(cache_dir, ".obj") as tmp:
        source = path
        rotate = _vhacd_needs_rotation(path)
        if scale != 1.0 or rotate:
            source = tmp + ".in.obj"
            _scale_obj(path, source, scale)
            if rotate:
                _rotate_obj(source, source, 1)
        with silenced():
            pybullet.vhacd(source, tmp, tmp + ".log", resolution=int(resolution),
                           concavity=float(concavity), maxNumVerticesPerCH=int(max_vertices))
        _check_cache_space(cache_dir)
        if os.path.getsize(tmp) == 0:
            raise mesh.MeshError("V-HACD found no convex hull in it")
        if rotate:
            _rotate_obj(tmp, tmp, -1)
        if scale != 1.0:
            _scale_obj(tmp, tmp, 1.0 / scale)
        os.replace(tmp, out)
    return out


def _scale_obj(path, out, factor):
    """Rewrite an OBJ file with its vertices multiplied by ``factor`` (9 significant digits,
    as ``dcf.mesh.write_obj`` writes them); a factor of 1 copies the file as it is."""
    with open(path) as f:
        lines = f.readlines()
    with open(out, "w") as f:
        for line in lines:
            if factor != 1.0 and line.startswith("v "):
                xyz = [float(x) * factor for x in line.split()[1:4]]
                line = "v %.9g %.9g %.9g\n" % tuple(xyz)
            f.write(line)


def _obj_extent(path):
    """Extent of an OBJ file's vertices along x, y and z."""
    with open(path) as f:
        v = np.array([line.split()[1:4] for line in f if line.startswith("v ")], dtype=float)
    return np.ptp(v, axis=0)


def _vhacd_needs_rotation(path, tolerance=1e-9):
    """Whether V-HACD would size its voxel grid from the wrong axis. It scales the grid to its
    longest axis, and when x and y tie for the longest (a square plate, a square tray) it takes
    z, however short: the grid then grows by the square of the part's aspect ratio, and a
    100 x 100 x 0.5 mm plate takes many gigabytes and minutes (Extras/VHACD's
    Volume::Voxelize). A rotation of the axes (x, y, z) -> (z, x, y) puts a longest axis on z."""
    d = _obj_extent(path)
    return abs(d[0] - d[1]) <= tolerance * d.max() and d[2] < d[0]


def _rotate_obj(path, out, direction):
    """Rewrite an OBJ file with its vertices' axes rotated: direction 1 maps (x, y, z) to
    (z, x, y), -1 back. A rotation keeps the faces' winding, and convex hulls stay convex."""
    order = [2, 0, 1] if direction == 1 else [1, 2, 0]
    with open(path) as f:
        lines = f.readlines()
    with open(out, "w") as f:
        for line in lines:
            if line.startswith("v "):
                xyz = line.split()[1:4]
                line = "v %s %s %s\n" % tuple(xyz[i] for i in order)
            f.write(line)


def hull_count(path):
    """Number of convex hulls (objects) in a V-HACD output file."""
    with open(path) as f:
        return sum(1 for line in f if line.startswith("o "))


# V-HACD may return a part with a hole or a pocket (a torus, a plate with holes) as one convex
# hull: the collision shape is then solid where the camera sees the hole. It merges hulls
# whose concavity is within its voxels' error, so a finer grid splits them. A decomposition
# whose hulls hold more than HULL_FILL_LIMIT times the part's volume (``hull_fill``) is tried
# again at these multiples of the resolution, up to the first within the limit. Only a
# single hull is: the library's tubes and mugs have their bores and cavities filled by each
# of their hulls (up to 1.7 times their volume), which no resolution changes, and their
# shipped results stand on those hulls. Their single-hull parts, the bottles, hold 1.09 and
# 1.12; a torus 1.24, a pocketed plate 1.5.
HULL_FILL_LIMIT = 1.2
VHACD_RETRIES = (4, 16)
# Points sampled on the surface to measure ``hull_fill`` (beside the vertices), from a fixed
# seed: the measure decides which decomposition is cached, so it must not vary.
HULL_FILL_SAMPLES = 20000


def separate_bodies(vertices, faces, chunk=512):
    """How many bodies a mesh holds that neither touch nor nest: its pieces (triangles
    connected through shared vertices), grouped while their bounding boxes meet. A hammer's
    head and handle, a cavity inside its shell, pieces side by side make one body; an
    assembly or a print plate exported as one file, several."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    n = len(vertices)
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]]])
    graph = coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    k, label = connected_components(graph, directed=False)
    if k == 1:
        return 1
    lo, hi = np.full((k, 3), np.inf), np.full((k, 3), -np.inf)
    np.minimum.at(lo, label, vertices)
    np.maximum.at(hi, label, vertices)
    gap = 1e-6 * float(np.ptp(vertices, axis=0).max())  # faces side by side, unwelded
    pairs = []
    for start in range(0, k, chunk):
        i = np.arange(start, min(start + chunk, k))
        meet = ((lo[i, None] <= hi[None] + gap) & (hi[i, None] >= lo[None] - gap)).all(2)
        a, b = np.nonzero(meet)
        pairs.append(np.column_stack([i[a], b]))
    pairs = np.concatenate(pairs)
    boxes = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(k, k))
    return int(connected_components(boxes, directed=False)[0])


def hull_vertices(path):
    """The vertices of each convex hull of a V-HACD output file, as arrays (k, 3)."""
    hulls, current = [], []
    with open(path) as f:
        for line in f:
            if line.startswith("o ") and current:
                hulls.append(np.array(current, dtype=float))
                current = []
            elif line.startswith("v "):
                current.append([float(x) for x in line.split()[1:4]])
    if current:
        hulls.append(np.array(current, dtype=float))
    return hulls


def hull_fill(vertices, faces, hulls_path):
    """How many times the part's volume its convex decomposition holds, without V-HACD's
    voxels: each hull is measured as the convex hull of the part's surface inside it (its
    vertices and points sampled on its faces). V-HACD's hulls wrap voxels, which thicken thin
    walls (a 0.5 mm plate's hull holds twice its volume), so their own volume would say as
    much about the voxels as about holes. One hull holds the part's convex hull: a convex part
    gives 1, a torus 1.24."""
    from scipy.spatial import ConvexHull, QhullError
    # Measured in units of the part's largest extent: a part in tiny file units has volumes
    # under mesh_mass_properties' cut-off, and Qhull works best near 1, whatever the units.
    size = float(np.ptp(vertices, axis=0).max())
    vertices = np.asarray(vertices, dtype=np.float64) / size
    volume, _ = mesh_mass_properties(vertices, faces)
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    rs = np.random.RandomState(0)
    tri = rs.choice(len(faces), HULL_FILL_SAMPLES, p=area / area.sum())
    r1, r2 = np.sqrt(rs.rand(HULL_FILL_SAMPLES)), rs.rand(HULL_FILL_SAMPLES)
    points = np.vstack([vertices, (1 - r1)[:, None] * a[tri] + (r1 * (1 - r2))[:, None] * b[tri]
                        + (r1 * r2)[:, None] * c[tri]])
    held = 0.0
    for hull in hull_vertices(hulls_path):
        hull = hull / size
        try:
            planes = ConvexHull(hull).equations
            inside = points[(points @ planes[:, :3].T + planes[:, 3]
                             <= 1e-6 * np.ptp(hull, axis=0).max()).all(1)]
            held += ConvexHull(inside).volume if len(inside) >= 4 else 0.0
        except QhullError:  # a flat hull, or flat points in it: no volume
            continue
    return held / volume


def decompose(clean, vertices, faces, cache_dir=None, resolution=100000, concavity=0.02,
              max_vertices=64, scale=1.0):
    """The convex decomposition of a clean part file (``vhacd``), its ``hull_fill`` (None for
    several hulls at the given resolution: not measured) and the resolution it was made at:
    the given one, or when that gives one hull holding more than HULL_FILL_LIMIT times the
    part, the first of VHACD_RETRIES' multiples that holds no more, else the one holding
    least. Each is cached as ``vhacd`` caches it, so a part is decomposed once per
    resolution. ``scale`` is the part's (see ``vhacd``)."""
    hulls = vhacd(clean, cache_dir, resolution, concavity, max_vertices, scale)
    if hull_count(hulls) > 1:
        return hulls, None, int(resolution)
    best = (hull_fill(vertices, faces, hulls), hulls, int(resolution))
    for factor in VHACD_RETRIES:
        if best[0] <= HULL_FILL_LIMIT:
            break
        finer = int(resolution) * factor
        tried = vhacd(clean, cache_dir, finer, concavity, max_vertices, scale)
        best = min(best, (hull_fill(vertices, faces, tried), tried, finer))
    return best[1], best[0], best[2]


@dataclass(frozen=True)
class Part:
    """A part ready for the simulation: ``clean`` is the plain triangulated OBJ that dcf wrote
    from the user's file (V-HACD and the visual shape read it, never the user's file),
    ``hulls`` its cached convex decomposition; ``scale`` turns file units into metres;
    ``extent`` (metres), ``mass`` (kg) and ``com`` (centre of mass, metres, in the clean file's
    frame, whose origin is the centre of the part's bounding box) follow. What the user may
    want to know: ``scale_rule`` (how ``scale`` was chosen, see ``scale_rule``),
    ``file_extent`` (in the file's units), ``repairs`` (sentences: how the file's faces
    were turned outward, see ``dcf.mesh.orient``), ``hull_fill`` (how many times the part's
    volume its hulls hold, see ``decompose``: None when not measured) and
    ``vhacd_resolution`` (the resolution the hulls were made at) and ``bodies`` (how many
    bodies apart it holds, see ``separate_bodies``: all move as one)."""

    source: str
    clean: str
    hulls: str
    n_hulls: int
    scale: float
    extent: tuple
    mass: float
    com: tuple
    vertices: int
    faces: int
    open_edges: int
    scale_rule: str = "given"
    file_extent: tuple = ()
    repairs: tuple = ()
    visual: str = ""
    hull_fill: float = None
    vhacd_resolution: int = 0
    bodies: int = 1


_PARTS = {}


def prepare(path, scale="auto", cache_dir=None, **settings):
    """Read, check and decompose a part once (then remembered by this process), with the
    decomposition's fidelity ``settings`` (``vhacd_*``). Raises ``dcf.mesh.MeshError`` saying
    why a file can't be simulated. A crash inside V-HACD kills the process: dcf calls this in
    a worker process (R/grasp-worker.R)."""
    s = fidelity(**settings)
    decomposition = (int(s["vhacd_resolution"]), float(s["vhacd_concavity"]),
                     int(s["vhacd_max_vertices"]))
    stat = os.stat(path)
    key = (os.path.abspath(path), stat.st_mtime_ns, stat.st_size, str(scale), decomposition,
           cache_dir)
    # The files of a remembered part may have gone with the cache (deleted during a run):
    # they are made again.
    if key in _PARTS and _part_files_exist(_PARTS[key]):
        return _PARTS[key]
    repairs = []
    verts, faces = mesh.read_mesh(path, repairs)
    problem = mesh.check_mesh(verts, faces)
    if problem:
        raise mesh.MeshError("%s can't be simulated: %s" % (path, problem))
    k, rule = scale_rule(verts, scale)
    # The clean file is centred on the part's bounding box: CAD files often put their origin
    # far from the part, and the simulation places and drops parts by their frame's origin.
    verts = verts - 0.5 * (verts.min(0) + verts.max(0))
    cache_root = cache_dir or default_cache_dir()
    parts_dir = os.path.join(cache_root, "parts")
    os.makedirs(parts_dir, exist_ok=True)
    digest = hashlib.sha1(verts.tobytes() + faces.tobytes()).hexdigest()[:20]
    clean = os.path.join(parts_dir, digest + ".obj")
    for sub in ("parts", "vhacd", "views"):
        remove_stale_temps(os.path.join(cache_root, sub))
    if not os.path.exists(clean):
        with cache_temp(parts_dir, ".obj") as tmp:
            mesh.write_obj(tmp, verts, faces, comment="written by dcf from %s" % path)
            os.replace(tmp, clean)
    hulls, fill, resolution = decompose(clean, verts, faces, cache_root, *decomposition,
                                        scale=k)
    visual = visual_mesh(clean, verts, faces, k)
    volume, centroid = mesh_mass_properties(verts * k, faces)
    part = Part(source=path, clean=clean, hulls=hulls, n_hulls=hull_count(hulls), scale=k,
                extent=tuple(float(e) for e in np.ptp(verts, axis=0) * k),
                mass=float(np.clip(volume * DENSITY, 0.02, 0.5)),
                com=tuple(float(c) for c in centroid), vertices=len(verts), faces=len(faces),
                open_edges=mesh.open_edges(faces)[0], scale_rule=rule,
                file_extent=tuple(float(e) for e in np.ptp(verts, axis=0)),
                repairs=tuple(repairs), visual=visual, hull_fill=fill,
                vhacd_resolution=resolution, bodies=separate_bodies(verts, faces))
    _PARTS[key] = part
    return part


def _part_files_exist(part):
    return all(os.path.exists(f) for f in (part.clean, part.hulls, part.visual or part.clean))


def visual_mesh(clean, verts, faces, scale):
    """The file the camera sees the part through: the clean file itself, or for a part of more
    than VISUAL_FACES triangles a copy beside it with its vertices welded on a grid of
    VISUAL_CELL (a quarter of a pixel), written once per cell in the file's units: the clean
    file doesn't depend on the scale, and a copy welded for another scale would be seen 4
    times too coarse, or too fine."""
    if len(faces) <= VISUAL_FACES:
        return clean
    cell = VISUAL_CELL / scale  # in the file's units
    out = "%s.visual-%s.obj" % (clean[:-len(".obj")],
                                hashlib.sha1(repr(float(cell)).encode()).hexdigest()[:8])
    if not os.path.exists(out):
        extent = float(np.ptp(verts, axis=0).max())
        v, f = mesh.weld(verts, faces, tolerance=cell / extent)
        with cache_temp(os.path.dirname(clean), ".obj") as tmp:
            mesh.write_obj(tmp, v, f, comment="dcf's visual copy of %s" % os.path.basename(clean))
            os.replace(tmp, out)
    return out


# ---------------------------------------------------------------------------------------------
# What the planner can see of a part

# The planner turns down every region under p7 x 4 mm^2 (120 mm^2 at the bottom of p7's
# range) once edges are cut away: a part of 8 to 15 mm spans enough cells for
# ``size_problem`` and may still show no such region. Whether it does depends on its shape (a
# flat ring loses no cell to edges, a small tube nearly all), which no bound on the extent
# gets right, so the part is looked at as an evaluation sees it: copies dropped apart in the
# bin, one in each orientation below (first each axis of its bounding box up, both ways, as
# CAD parts rest on their faces; then VIEW_RANDOM_POSES drawn from VIEW_SEED, as parts fall),
# each seen VIEW_ROUNDS times, moved to other spots and turned about the vertical in between:
# the region a part shows grows by up to a third from the bin's centre to its side (the
# camera sees its flanks) and changes with how its edges fall on the height map's cells.
VIEW_RANDOM_POSES = 4
VIEW_SEED = 0
VIEW_ROUNDS = 4
# In a heap, two parts touching or lying on one another can make one region, which the
# planner takes and then sometimes grasps one of them from: library parts scaled so that one
# part showed no more than 88 mm^2 still scored a few per cent in real evaluations
# (bench/grasp-small.py, bench/results/grasp.md). So a part is refused only when its largest
# region is under VIEW_TOUCHING of the least the planner takes (two of them could not make
# one either), and between that and the least it is warned about.
VIEW_TOUCHING = 0.5
# Part of the key of cached looks: change it when the look or the planner's regions change.
VIEW_VERSION = 1
# Most looks at larger scales that a refusal or a warning makes to find the scale it
# suggests.
VIEW_SCALE_ROUNDS = 3
_VIEWS = {}


def view_orientations():
    """The orientations (quaternions x, y, z, w) that ``largest_view`` drops a part in."""
    h = math.sqrt(0.5)
    axes = [(0, 0, 0, 1), (1, 0, 0, 0), (0, h, 0, h), (0, -h, 0, h), (h, 0, 0, h), (-h, 0, 0, h)]
    drawn = np.random.RandomState(VIEW_SEED).normal(size=(VIEW_RANDOM_POSES, 4))
    return [np.array(q, dtype=float) for q in axes] + [q / np.linalg.norm(q) for q in drawn]


def largest_view(path, scale="auto", cache_dir=None, **settings):
    """What the planner sees of one part in the bin, under the most permissive parameters of
    its ranges (``planner.permissive_params``). A dict: ``largest_mm2`` (the largest
    candidate region one part showed), ``footprint_mm2`` (that part's cells on the height
    map), ``least_mm2`` (what a region needs), ``cell_mm`` (the height map's cell) and
    ``views`` (how many parts were seen: the look ends at the first large enough region).
    Deterministic; remembered by the process and cached in ``cache_dir`` (``views/``) beside
    the part's decomposition."""
    s = fidelity(**settings)
    part = prepare(path, scale, cache_dir, **s)
    # The look drops its own copies in an empty bin: one view for any heap size.
    key = hashlib.sha1(json.dumps([
        VIEW_VERSION, os.path.basename(part.hulls), os.path.basename(part.visual or part.clean),
        repr(part.scale), sorted(dict(s, heap_size=0).items())]).encode()).hexdigest()[:20]
    views_dir = os.path.join(cache_dir or default_cache_dir(), "views")
    file = os.path.join(views_dir, key + ".json")
    if file not in _VIEWS:
        os.makedirs(views_dir, exist_ok=True)
        if os.path.exists(file):
            with open(file) as f:
                _VIEWS[file] = json.load(f)
        else:
            _VIEWS[file] = _look(path, scale, cache_dir, s)
            with cache_temp(views_dir, ".json") as tmp:
                with open(tmp, "w") as f:
                    json.dump(_VIEWS[file], f)
                os.replace(tmp, file)
    return dict(_VIEWS[file])


def _look(path, scale, cache_dir, settings):
    """``largest_view`` computed: the first orientation alone (a part of a usual size shows
    a large enough region at once), then the others, as many copies at a time as the bin
    holds apart; each batch seen, moved and seen again."""
    params = planner.permissive_params()
    least = planner.least_area_mm2(params)
    best = {"largest_mm2": 0.0, "footprint_mm2": 0.0, "views": 0}
    sim = BinPicking(path, scale=scale, cache_dir=cache_dir, heap=False, **settings)
    try:
        spots = _view_spots(sim)
        orientations = view_orientations()
        batches = [orientations[:1]] + [orientations[i:i + len(spots)]
                                        for i in range(1, len(orientations), len(spots))]
        for batch in batches:
            bodies = [sim.drop_at(x, y, q) for (x, y), q in zip(spots, batch)]
            rests = [sim.c.getBasePositionAndOrientation(b) for b in bodies]
            for r in range(VIEW_ROUNDS):
                _move_copies(sim, bodies, rests, spots, r)
                depth, _, _ = sim.image()
                hmap = planner.HeightMap(depth, sim.camera, sim.bin, cell=sim.cell)
                for area, footprint in _part_regions(hmap, params):
                    best["views"] += 1
                    if area > best["largest_mm2"]:
                        best.update(largest_mm2=area, footprint_mm2=footprint)
                if best["largest_mm2"] >= least:
                    break
            for b in bodies:
                sim.remove(b)
            if best["largest_mm2"] >= least:
                break
    finally:
        sim.close()
    best.update(least_mm2=least, cell_mm=sim.cell * 1000.0)
    return best


def _view_spots(sim):
    """Where copies of the part lie apart in the bin: a square grid, the centre first, no two
    closer than the part's bounding sphere and a few cells allow in any orientation."""
    radius = 0.5 * float(np.linalg.norm(sim.part_extent))
    spacing = 2.0 * radius + 3.0 * sim.cell
    room = sim.layout.bin_inner / 2.0 - radius - sim.cell
    n = int(room // spacing) if room > 0 else 0
    grid = [(i * spacing, j * spacing) for i in range(-n, n + 1) for j in range(-n, n + 1)]
    return sorted(grid, key=lambda p: (p[0] ** 2 + p[1] ** 2, p))


def _move_copies(sim, bodies, rests, spots, r):
    """Round ``r`` of a look: each copy as it came to rest, put at another spot (a stride
    along the grid, so copies seen at the centre are seen at the side next), turned about the
    vertical by a fraction of a quarter turn and shifted by a fraction of a cell."""
    c = sim.c
    stride = max(1, len(spots) // VIEW_ROUNDS)
    yaw = c.getQuaternionFromEuler([0.0, 0.0, r * 0.5 * math.pi / VIEW_ROUNDS])
    shift = (r * 0.37 % 1.0 * sim.cell, r * 0.71 % 1.0 * sim.cell)
    for i, (body, (pos, orn)) in enumerate(zip(bodies, rests)):
        x, y = spots[(i + r * stride) % len(spots)]
        turned = c.multiplyTransforms([0, 0, 0], yaw, [0, 0, 0], orn)[1]
        c.resetBasePositionAndOrientation(body, [x + shift[0], y + shift[1], pos[2]], turned)


def _part_regions(hmap, params):
    """(largest candidate region, footprint), in mm^2, of each part on a height map whose
    parts lie apart, each part's regions found as if it were alone (its own top layer)."""
    cell_mm = hmap.cell * 1000.0
    parts, _ = ndimage.label(hmap.h > planner.FLOOR_TOLERANCE_MM)
    out = []
    for i, window in enumerate(ndimage.find_objects(parts), 1):
        window = tuple(slice(max(w.start - 1, 0), w.stop + 1) for w in window)
        h = np.where(parts[window] == i, hmap.h[window], 0.0)
        out.append((planner.largest_region_mm2(h, cell_mm, params),
                    np.count_nonzero(parts[window] == i) * cell_mm ** 2))
    return out


def view_problem(path, part, scale="auto", cache_dir=None, **settings):
    """What the look at a prepared ``part`` (``largest_view``) found wrong, or None when one
    part shows the planner a large enough region: a dict with ``refused`` (True when not even
    two parts touching could make one: every trial would score 0), ``problem`` (a sentence:
    what was found) and ``hint`` (what to do: the scale to give)."""
    view = largest_view(path, scale, cache_dir, **settings)
    least = view["least_mm2"]
    if view["largest_mm2"] >= least:
        return None
    found = ("at %s mm (after scaling) no resting pose shows the planner a candidate region "
             "of at least %.0f mm^2, the least its area threshold (p7) allows: the largest of "
             "%d views of one part in the bin is %.0f mm^2 of the %.3g mm height map, once "
             "edges are cut away" % (extent_mm(part.extent), least, view["views"],
                                     view["largest_mm2"], view["cell_mm"]))
    refused = view["largest_mm2"] < VIEW_TOUCHING * least
    if refused:
        found += (", under half of it: not even two parts touching would make one, so every "
                  "trial would be turned down as too small")
    else:
        found += (": only parts touching or lying on one another make one, so most trials "
                  "will be turned down as too small and score 0")
    bigger, passed = suggested_scale(path, part, view, cache_dir, **settings)
    if bigger is None:
        return {"refused": refused, "problem": found, "hint": _no_scale_hint(path, part,
                                                                             cache_dir, settings)}
    grown = extent_mm(np.array(part.extent) * bigger / part.scale)
    if passed and bigger >= largest_scale(part):  # "or more" would be too large
        hint = ("Give scale = %.2g, the largest the cell holds: at %s mm one part shows a "
                "large enough region." % (bigger, grown))
    elif passed:
        hint = ("Give scale = %.2g or more: at %s mm one part shows a large enough region."
                % (bigger, grown))
    else:
        hint = "Give a scale of at least %.2g (a part of at least %s mm)." % (bigger, grown)
    return {"refused": refused, "problem": found, "hint": hint}


def suggested_scale(path, part, view, cache_dir=None, **settings):
    """The scale that ``view_problem`` suggests, and whether a look at it passed. Each round
    guesses it from the best pose seen (a square footprint that loses a fixed border to
    edges), rounded up to two significant digits, and looks at the part at that scale; at
    most VIEW_SCALE_ROUNDS rounds. Never a scale that ``size_problem`` refuses as too large:
    a guess beyond the largest it holds (``largest_scale``) is looked at there, and when
    even that shows no region, the scale is None (no scale works)."""
    scale, largest = part.scale, largest_scale(part)
    for _ in range(VIEW_SCALE_ROUNDS):
        side = math.sqrt(max(view["footprint_mm2"], view["cell_mm"] ** 2))
        border = side - math.sqrt(view["largest_mm2"])
        factor = max((math.sqrt(view["least_mm2"]) + border) / side, 1.05)
        scale = min(_round_up(scale * factor), largest)
        view = largest_view(path, scale, cache_dir, **settings)
        if view["largest_mm2"] >= view["least_mm2"]:
            return scale, True
        if scale >= largest:
            return None, False
    return scale, False


def largest_scale(part):
    """The largest scale (two significant digits) at which ``size_problem`` holds the part."""
    x = part.scale * (BIN_LARGEST / BIN_PER_EXTENT) / float(max(part.extent))
    unit = 10.0 ** (math.floor(math.log10(x)) - 1)
    x = math.floor(x / unit + 1e-9) * unit
    largest = float(max(part.extent)) / part.scale
    if largest * x > BIN_LARGEST / BIN_PER_EXTENT:  # rounding: 0.1 * 3.6 is over 0.36
        x -= unit
    return x


def _no_scale_hint(path, part, cache_dir, settings):
    """What ``view_problem`` says when no scale the cell holds makes the part show a region:
    the largest it holds, and why, for a part too thin to stand out of the height map's
    floor (a plate lying flat)."""
    scale = largest_scale(part)
    extent = np.array(part.extent) * scale / part.scale
    view = largest_view(path, scale, cache_dir, **settings)
    hint = ("No scale within the cell's limit works: even at %s mm (scale = %.2g), the "
            "largest part the cell holds (%.0f mm), one part shows no large enough region"
            % (extent_mm(extent), scale, 1000 * BIN_LARGEST / BIN_PER_EXTENT))
    thinnest = 1000 * float(extent.min())
    if thinnest < planner.FLOOR_TOLERANCE_MM + view["cell_mm"]:
        hint += (": it is too thin for the planner's height map, %.2g mm thick where the "
                 "map's cells are %.3g mm and a part must stand %.3g mm above the floor to "
                 "count" % (thinnest, view["cell_mm"], planner.FLOOR_TOLERANCE_MM))
    return hint + "."


def _round_up(x, digits=2):
    """``x`` rounded up to ``digits`` significant digits."""
    unit = 10.0 ** (math.floor(math.log10(x)) - digits + 1)
    return math.ceil(x / unit - 1e-9) * unit


def narrowest_width(points, samples=2000, refine=40):
    """The least width of a point cloud over all directions (metres in, metres out): the
    least spread of the points along a direction, sampled on a half sphere and refined
    about the best samples. An estimate from above, within a fraction of a millimetre."""
    n = np.arange(samples) + 0.5
    z = n / samples  # a Fibonacci half sphere: widths along d and -d are the same
    phi = math.pi * (1 + 5 ** 0.5) * n
    r = np.sqrt(1 - z ** 2)
    dirs = np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)
    widths = np.ptp(points @ dirs.T, axis=0)
    best = widths.min()
    step = math.sqrt(4 * math.pi / samples)
    for d in dirs[np.argsort(widths)[:5]]:
        w = float(np.ptp(points @ d))
        for _ in range(refine):
            trials = d + step * np.random.RandomState(len(points)).normal(size=(24, 3))
            trials /= np.linalg.norm(trials, axis=1, keepdims=True)
            tw = np.ptp(points @ trials.T, axis=0)
            if tw.min() < w:
                d, w = trials[tw.argmin()], float(tw.min())
            else:
                step *= 0.6
        best = min(best, w)
    return float(best)


def width_warning(part):
    """Why no grasp can close on the part, or None: the jaws open at most
    ``GRIPPER.max_opening``, and a part wider than that in every direction (its convex
    decomposition's least width) fits between them whichever way it lies: every trial
    scores 0. With a hint, the scale at which it fits."""
    with open(part.hulls) as f:
        points = np.array([[float(t) for t in line.split()[1:4]] for line in f
                           if line.startswith("v ")])
    if len(points) < 4:
        return None
    width = narrowest_width(points * part.scale)
    if width <= GRIPPER.max_opening:
        return None
    fits = 0.9 * GRIPPER.max_opening / width
    found = ("At %s mm (after scaling) it is %.0f mm across at its narrowest, wider than the "
             "gripper's jaws open (%.0f mm, p3's largest): no grasp can close on it, whichever "
             "way it lies, and every trial would score 0" % (
                 extent_mm(part.extent), 1000 * width, 1000 * GRIPPER.max_opening))
    hint = ("Give scale = %.2g or less: at %s mm it is %.0f mm across at its narrowest." % (
        part.scale * fits, extent_mm(np.array(part.extent) * fits), 1000 * width * fits))
    return {"warning": found, "hint": hint}


def hulls_warning(part):
    """The sentence that tells the user a part's collision shape fills its holes, or None:
    even at the finest resolution ``decompose`` tried, its hulls hold more than
    HULL_FILL_LIMIT times its volume."""
    if part.hull_fill is None or part.hull_fill <= HULL_FILL_LIMIT:
        return None
    return ("Its collision shape (%s at vhacd_resolution = %.3g) holds %.2f times its volume, "
            "over the %.2g that a decomposition may: holes and pockets are solid in the "
            "simulation, though the camera sees them" % (
                "one convex hull" if part.n_hulls == 1 else "%d convex hulls" % part.n_hulls,
                part.vhacd_resolution, part.hull_fill, HULL_FILL_LIMIT))


def check_part(path, scale="auto", cache_dir=None, **settings):
    """What R's grasp_objective() asks the worker before any evaluation: is pybullet there, and
    can the part be simulated? A dict: ``pybullet`` (bool), ``part`` (the prepared ``Part`` as
    a dict, or None), ``problem`` (why the mesh can't be used, a sentence that doesn't name
    the file, as R's message does: ``dcf.mesh.reason``; or None), ``warning`` (why most
    trials will score 0, or None), ``hint`` (what to do about either, or None) and
    ``hulls_warning`` (``hulls_warning``: its collision shape fills its holes) and
    ``bodies_warning`` (it holds several bodies apart, see ``separate_bodies``) and
    ``width_warning`` (the jaws can't close on it: ``width_warning``, a dict with its
    ``warning`` and ``hint``). A part too
    large or too small for the simulated cell (``size_problem``) is a problem too, and so is
    one that shows the planner no region it takes even when two parts touch
    (``view_problem``); one that shows it one only then is a warning. A full disk of the
    cache is no problem of the part's: ``cache_full`` (the cache directory) says so instead.
    A crash inside V-HACD ends the worker instead: R reports it as a mesh problem."""
    out = {"pybullet": has_pybullet(), "part": None, "problem": None, "warning": None,
           "hint": None, "hulls_warning": None, "bodies_warning": None, "width_warning": None}
    if not out["pybullet"]:
        return out
    try:
        return _check_prepared(out, path, scale, cache_dir, settings)
    except CacheFullError as e:
        return dict(out, cache_full=e.directory)


def _check_prepared(out, path, scale, cache_dir, settings):
    try:
        part = prepare(path, scale, cache_dir, **settings)
    except mesh.MeshError as e:
        return dict(out, problem=mesh.reason(str(e), path))
    out["part"] = dict(part.__dict__)
    out["hulls_warning"] = hulls_warning(part)
    if part.bodies > 1:
        out["bodies_warning"] = (
            "It holds %d separate bodies, pieces that neither touch nor nest (their bounding "
            "boxes are apart): the simulation moves them together, as one rigid part, and a "
            "grasp on one carries the others" % part.bodies)
    problem = size_problem(part.extent, settings)
    if problem is None:
        out["width_warning"] = width_warning(part)
        view = view_problem(path, part, scale, cache_dir, **settings)
        if view is not None and not view["refused"]:
            found = view["problem"]
            return dict(out, warning=found[0].upper() + found[1:] + ".", hint=view["hint"])
        if view is not None:
            problem, out["hint"] = view["problem"], view["hint"]
    if problem:
        out["problem"] = mesh.reason(problem, path)
    return out


# ---------------------------------------------------------------------------------------------
# The world

class Client:
    """pybullet functions bound to one DIRECT client (no global client, safe per process)."""

    def __init__(self):
        import pybullet
        self.pb = pybullet
        self.id = pybullet.connect(pybullet.DIRECT)
        if self.id < 0:
            raise RuntimeError("pybullet could not start a DIRECT client")

    def __getattr__(self, name):
        fn = getattr(self.pb, name)
        if not callable(fn):
            return fn

        def bound(*args, **kwargs):
            kwargs.setdefault("physicsClientId", self.id)
            return fn(*args, **kwargs)
        return bound

    def close(self):
        with contextlib.suppress(Exception):
            self.pb.disconnect(physicsClientId=self.id)


class BinPicking:
    """One bin-picking world: bin, drop box, camera, gripper and a heap of one part.

    The layout is sized for the part (``layout_for``): a 0.30 m bin with 0.08 m walls and a
    0.18 m drop box beside it along +x for parts up to 12 cm.

    ``object_path`` is a Wavefront OBJ file; ``seed`` drives everything random (drop poses);
    ``settings`` are fidelity settings (see ``FIDELITY``). ``heap=False`` leaves the bin
    empty (``largest_view`` drops its own copies of the part).
    """

    def __init__(self, object_path, seed=0, scale="auto", cache_dir=None, heap=True,
                 **settings):
        self.settings = fidelity(**settings)
        self.heap = heap
        self.rs = np.random.RandomState(int(seed) % (2 ** 32))
        self.c = Client()
        self.steps = 0
        # Where the CPU and the steps go (bench/grasp.py --profile): phase -> [seconds, steps].
        self.profile = {}
        self.phase = None
        try:
            self._build(object_path, scale, cache_dir)
        except Exception:
            self.c.close()
            raise

    # -- construction -------------------------------------------------------------------------
    def _build(self, object_path, scale, cache_dir):
        c, s = self.c, self.settings
        c.setGravity(0, 0, -9.81)
        c.setTimeStep(s["time_step"])
        c.setPhysicsEngineParameter(numSolverIterations=int(s["solver_iterations"]),
                                    deterministicOverlappingPairs=1)
        plane = c.createCollisionShape(c.pb.GEOM_PLANE)
        self.ground = c.createMultiBody(0, plane, useMaximalCoordinates=True)
        self._load_part(object_path, scale, cache_dir)
        self.layout = lay = layout_for(float(self.part_extent.max()))
        half = lay.bin_inner / 2
        self.bin = planner.Bin(-half, half, -half, half, 0.0)
        self.bin_walls = self._tray((0.0, 0.0), lay.bin_inner, BIN_WALL_HEIGHT,
                                    (0.55, 0.55, 0.6, 1))
        self.box_walls = self._tray(lay.box_centre, lay.box_inner, BOX_WALL_HEIGHT,
                                    (0.3, 0.5, 0.3, 1))
        bx, by = lay.box_centre
        half = lay.box_inner / 2
        self.box_aabb = ((bx - half, by - half, -0.01), (bx + half, by + half, BOX_WALL_HEIGHT))
        self._load_gripper()
        n = int(s["image_size"])
        h = lay.camera_height
        self.camera = planner.Camera(width=n, height=n, fov=CAMERA_FOV, eye=(0.0, 0.0, h),
                                     near=0.1, far=h + 0.1)
        self.view = c.computeViewMatrix([0, 0, h], [0, 0, 0], [0, 1, 0])
        self.proj = c.computeProjectionMatrixFOV(CAMERA_FOV, 1.0, self.camera.near,
                                                 self.camera.far)
        self.cell = height_map_cell(lay, s)
        self.parts = []
        with self.timed("heap"):
            self.refill()
        # Contact points in the settled heap: what the hulls cost per step once awake.
        self.heap_contacts = len(c.getContactPoints())

    def _tray(self, centre, inner, height, colour):
        """A floorless box of four static walls around ``centre``."""
        c = self.c
        t = WALL_THICKNESS
        ids = []
        for dx, dy, sx, sy in ((0, 1, inner + 2 * t, t), (0, -1, inner + 2 * t, t),
                               (1, 0, t, inner), (-1, 0, t, inner)):
            ext = [sx / 2, sy / 2, height / 2]
            col = c.createCollisionShape(c.pb.GEOM_BOX, halfExtents=ext)
            vis = c.createVisualShape(c.pb.GEOM_BOX, halfExtents=ext, rgbaColor=colour)
            pos = [centre[0] + dx * (inner + t) / 2, centre[1] + dy * (inner + t) / 2, height / 2]
            body = c.createMultiBody(0, col, vis, pos, useMaximalCoordinates=True)
            c.changeDynamics(body, -1, lateralFriction=0.5)
            ids.append(body)
        return ids

    def _load_part(self, path, scale, cache_dir):
        c = self.c
        part = prepare(path, scale, cache_dir, **self.settings)
        k = part.scale
        self.part = part
        self.part_mass = part.mass
        self.part_extent = np.array(part.extent)
        self.part_col = c.createCollisionShape(c.pb.GEOM_MESH, fileName=part.hulls,
                                               meshScale=[k] * 3)
        self.part_vis = c.createVisualShape(c.pb.GEOM_MESH, fileName=part.visual or part.clean,
                                            meshScale=[k] * 3, rgbaColor=[0.8, 0.75, 0.2, 1])
        self.part_com = list(part.com)
        # Corners of the part's bounding box in its own frame (centred on it, see ``prepare``).
        half = 0.5 * self.part_extent
        self.part_corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1)
                                      for sz in (-1, 1)]) * half

    def _load_gripper(self):
        c = self.c
        park = self.layout.park
        self.gripper = c.loadURDF(os.path.abspath(GRIPPER_URDF), park, useFixedBase=False)
        self.fingers = (0, 1)
        self.com_offset = np.array(c.getDynamicsInfo(self.gripper, -1)[3])
        for link in (-1, 0, 1):
            c.changeDynamics(self.gripper, link, lateralFriction=FRICTION,
                             spinningFriction=0.002, rollingFriction=0.0001)
        # The fingers close with equal targets, speeds and forces, so they meet in the middle.
        # (A gear constraint between them drifted under load: one finger closed, the other
        # opened.)
        self.hold = c.createConstraint(self.gripper, -1, -1, -1, c.pb.JOINT_FIXED, [0, 0, 0],
                                       (-self.com_offset).tolist(), park)
        self.park()

    # -- heap ---------------------------------------------------------------------------------
    def drop_part(self):
        """Drop one part with a random pose from just above the heap and let it settle."""
        c, rs = self.c, self.rs
        # Drop around the middle so that parts pile up, touch and cover each other.
        lay = self.layout
        extent = float(self.part_extent.max())
        margin = 0.5 * min(extent, lay.bin_inner / 2) + 0.01
        room = max(lay.bin_inner / 2 - margin, 0.005)
        x = float(np.clip(rs.normal(0.0, lay.drop_spread), -room, room))
        y = float(np.clip(rs.normal(0.0, lay.drop_spread), -room, room))
        q = rs.normal(size=4)
        q /= np.linalg.norm(q)
        return self.drop_at(x, y, q)

    def drop_at(self, x, y, q):
        """Drop one part with orientation ``q`` (a quaternion x, y, z, w) over (``x``, ``y``)
        and let it settle; returns its body."""
        c = self.c
        q = np.asarray(q, dtype=float)
        # Released 1 cm above whatever lies under it: a long fall only adds steps in which the
        # whole heap is awake, which is most of the cost of a refill.
        rotation = np.reshape(self.c.getMatrixFromQuaternion(q.tolist()), (3, 3))
        corners = self.part_corners @ rotation.T
        footprint = float(np.linalg.norm(corners[:, :2], axis=1).max())
        pos = [x, y, self.surface_below(x, y, footprint) - float(corners[:, 2].min()) + 0.01]
        # Parts are single rigid bodies (maximal coordinates): Bullet's multibody form, the
        # default of createMultiBody, costs twice the CPU per step for the same free body.
        body = c.createMultiBody(self.part_mass, self.part_col, self.part_vis, pos, q.tolist(),
                                 baseInertialFramePosition=self.part_com,
                                 useMaximalCoordinates=True)
        # Parts at rest may sleep: a still heap then costs almost nothing per step. Contacts
        # with moving bodies wake them.
        c.changeDynamics(body, -1, lateralFriction=FRICTION, spinningFriction=0.002,
                         rollingFriction=0.0001, restitution=0.0,
                         activationState=c.pb.ACTIVATION_STATE_ENABLE_SLEEPING)
        self.parts.append(body)
        self.settle()
        return body

    def surface_below(self, x, y, radius):
        """Highest point of the heap (or the floor) under a disc of ``radius`` around
        (``x``, ``y``), from vertical rays."""
        top = BIN_WALL_HEIGHT + 2.0 * radius + 0.5
        angles = np.linspace(0.0, 2.0 * math.pi, 8, endpoint=False)
        xs = np.concatenate([[x], x + radius * np.cos(angles), x + 0.5 * radius * np.cos(angles)])
        ys = np.concatenate([[y], y + radius * np.sin(angles), y + 0.5 * radius * np.sin(angles)])
        hits = self.c.rayTestBatch([[a, b, top] for a, b in zip(xs, ys)],
                                   [[a, b, -0.01] for a, b in zip(xs, ys)])
        heap = set(self.parts)
        z = [h[3][2] for h in hits if h[0] in heap]
        return max(z) if z else 0.0

    def settle(self):
        """Step until every part is still or ``settle_steps`` ran out, then let them sleep."""
        s = self.settings
        limit = int(s["settle_steps"])
        done = 0
        self.c.setTimeStep(s["settle_time_step"])
        try:
            while done < limit:
                self.step(5)
                done += 5
                if all(self.still(b) for b in self.parts):
                    break
        finally:
            self.c.setTimeStep(s["time_step"])
        self.rest()

    def still(self, body):
        v, w = self.c.getBaseVelocity(body)
        return np.linalg.norm(v) < 0.01 and np.linalg.norm(w) < 0.2

    def rest(self):
        """Put the parts that are still to sleep now: Bullet would wait 2 s of simulated time,
        and a sleeping heap costs almost nothing per step. Any contact wakes them."""
        for b in self.parts:
            if self.still(b):
                self.c.changeDynamics(b, -1, activationState=self.c.pb.ACTIVATION_STATE_SLEEP)

    def in_bin(self, body):
        x, y, z = self.c.getBasePositionAndOrientation(body)[0]
        h = self.layout.bin_inner / 2
        return -h <= x <= h and -h <= y <= h and -0.01 <= z <= BIN_WALL_HEIGHT + 0.1

    def refill(self):
        """Remove parts that left the bin, then drop new ones until the heap is full."""
        for body in [b for b in self.parts if not self.in_bin(b)]:
            self.remove(body)
        while self.heap and len(self.parts) < int(self.settings["heap_size"]):
            self.drop_part()
        for body in [b for b in self.parts if not self.in_bin(b)]:
            self.remove(body)

    def remove(self, body):
        """Take a part out of the world and wake the others: one may have rested on it."""
        self.c.removeBody(body)
        self.parts.remove(body)
        for b in self.parts:
            self.c.changeDynamics(b, -1, activationState=self.c.pb.ACTIVATION_STATE_WAKE_UP)

    def stir(self):
        """Pick a random part up and drop it again: what an operator (or a bin shaker) does
        when a pick failed, so that later trials see a changed heap."""
        if self.parts:
            self.remove(self.parts[self.rs.randint(len(self.parts))])
        self.refill()

    def step(self, n=1):
        for _ in range(int(n)):
            self.c.stepSimulation()
        self.steps += int(n)
        if self.phase is not None:
            self.profile[self.phase][1] += int(n)

    @contextlib.contextmanager
    def timed(self, phase):
        """Count the CPU time and the steps inside the block as ``phase`` (nested blocks
        count as theirs only)."""
        outer, start = self.phase, time.process_time()
        if outer is not None:
            self.profile[outer][0] += start
        self.profile.setdefault(phase, [0.0, 0])
        self.phase = phase
        self.profile[phase][0] -= start
        try:
            yield
        finally:
            now = time.process_time()
            self.profile[phase][0] += now
            self.phase = outer
            if outer is not None:
                self.profile[outer][0] -= now

    # -- camera -------------------------------------------------------------------------------
    def image(self):
        """Metric depth (metres along the optical axis), segmentation (body ids) and RGB."""
        cam = self.camera
        w, h, rgb, zbuf, seg = self.c.getCameraImage(cam.width, cam.height, self.view, self.proj,
                                                      renderer=self.c.pb.ER_TINY_RENDERER)
        zbuf = np.reshape(np.asarray(zbuf, dtype=float), (h, w))
        near, far = cam.near, cam.far
        depth = far * near / (far - (far - near) * zbuf)
        rgb = np.reshape(np.asarray(rgb, dtype=np.uint8), (h, w, 4))[:, :, :3]
        return depth, np.reshape(np.asarray(seg), (h, w)), rgb

    def plan(self, params):
        depth, seg, _ = self.image()
        return planner.plan(depth, self.camera, self.bin, params, GRIPPER, segmentation=seg,
                            cell=self.cell)

    # -- gripper ------------------------------------------------------------------------------
    def orientation(self, yaw):
        return self.c.getQuaternionFromEuler([0, 0, yaw])

    def teleport(self, tcp, yaw, half_opening):
        """Put the gripper somewhere free at once (its tool centre point at ``tcp``)."""
        c = self.c
        orn = self.orientation(yaw)
        rot = np.array(c.getMatrixFromQuaternion(orn)).reshape(3, 3)
        c.resetBasePositionAndOrientation(self.gripper, (np.array(tcp) + rot @ self.com_offset)
                                          .tolist(), orn)
        c.resetBaseVelocity(self.gripper, [0, 0, 0], [0, 0, 0])
        for j in self.fingers:
            c.resetJointState(self.gripper, j, half_opening, 0.0)
        self.target = (np.array(tcp, dtype=float), orn)
        c.changeConstraint(self.hold, list(tcp), jointChildFrameOrientation=orn,
                           maxForce=GRIPPER_FORCE)
        self.command_fingers(half_opening)

    def command_fingers(self, half_opening, force=FINGER_FORCE):
        for j in self.fingers:
            self.c.setJointMotorControl2(self.gripper, j, self.c.pb.POSITION_CONTROL,
                                         targetPosition=half_opening, force=force,
                                         maxVelocity=0.2)

    def tcp(self):
        pos, orn = self.c.getBasePositionAndOrientation(self.gripper)
        rot = np.array(self.c.getMatrixFromQuaternion(orn)).reshape(3, 3)
        return np.array(pos) - rot @ self.com_offset

    def move(self, goal, speed=None, stop_on_collision=False):
        """Move the tool centre point in a straight line at ``speed`` (default: the fidelity
        setting). With ``stop_on_collision``, stop where the gripper falls 1 cm behind its
        target (it hit something; in free motion it trails by about 16 ms): returns False
        then, like an industrial arm's collision detection."""
        start, orn = self.target
        goal = np.asarray(goal, dtype=float)
        dist = float(np.linalg.norm(goal - start))
        speed = speed or self.settings["speed"]
        n = max(1, int(math.ceil(dist / (speed * self.settings["time_step"]))))
        for i in range(1, n + 1):
            point = start + (goal - start) * i / n
            self.c.changeConstraint(self.hold, point.tolist(), jointChildFrameOrientation=orn,
                                    maxForce=GRIPPER_FORCE)
            self.target = (point, orn)
            self.step()
            if stop_on_collision and np.linalg.norm(self.tcp() - point) > 0.01:
                here = self.tcp()
                self.c.changeConstraint(self.hold, here.tolist(), jointChildFrameOrientation=orn,
                                        maxForce=GRIPPER_FORCE)
                self.target = (here, orn)
                return False
        return True

    def wait(self, n):
        self.step(n)

    def wait_until(self, done, seconds, every=6):
        """Step until ``done()`` holds (checked every few steps) or ``seconds`` of simulated
        time passed; simulated time only, never the wall clock."""
        limit = int(round(seconds / self.settings["time_step"]))
        waited = 0
        while waited < limit:
            self.step(every)
            waited += every
            if done():
                return True
        return False

    def fingers_stopped(self):
        return all(abs(self.c.getJointState(self.gripper, j)[1]) < 1e-3 for j in self.fingers)

    def finger_contacts(self, finger):
        return {pt[2] for pt in self.c.getContactPoints(bodyA=self.gripper, linkIndexA=finger)}

    def jaws_shut(self):
        return sum(self.c.getJointState(self.gripper, j)[0] for j in self.fingers) < 0.002

    def held_part(self):
        """The part both fingers touch while the jaws are not fully closed, or None."""
        if self.jaws_shut():
            return None
        both = self.finger_contacts(0) & self.finger_contacts(1) & set(self.parts)
        return min(both) if both else None

    def in_box(self, body):
        pos = self.c.getBasePositionAndOrientation(body)[0]
        lo, hi = self.box_aabb
        return all(lo[i] <= pos[i] <= hi[i] for i in range(3))

    # -- one trial ----------------------------------------------------------------------------
    def execute(self, grasp):
        """Carry out a grasp (dict with x, y, z, angle, opening; metres and radians): approach
        from above the heap, go down (stopping on a collision), close, lift, carry over the
        drop box and open. Returns (score, stage, held part or None), stage one of
        'collision', 'missed', 'slipped', 'delivered'."""
        yaw = grasp["angle"] - math.pi / 2.0
        half = min(grasp["opening"], GRIPPER.max_opening) / 2.0
        above = max(self.heap_top() + 0.01, grasp["z"] + 0.02)
        with self.timed("approach"):
            self.teleport((grasp["x"], grasp["y"], above), yaw, half)
            self.wait(5)
            reached = self.move((grasp["x"], grasp["y"], grasp["z"]), speed=0.25,
                                stop_on_collision=True)
        with self.timed("close"):
            self.command_fingers(0.0)
            self.wait_until(self.fingers_stopped, 0.4)
        if self.jaws_shut():
            # Nothing between the fingers: lifting could not make it a grasp (held_part needs
            # open jaws), so the trial's outcome is known now.
            self.park()
            return 0.0, "missed" if reached else "collision", None
        with self.timed("lift"):
            lift = self.target[0].copy()
            lift[2] = self.layout.carry_height
            self.move(lift)
            self.wait(10)
            body = self.held_part()
        if body is None:
            stage = "missed" if reached else "collision"
            self.park()
            return 0.0, stage, None
        with self.timed("carry"):
            self.rest()
            self.move((*self.layout.box_centre, self.layout.carry_height))
            self.wait(10)
            self.command_fingers(half)
            if self.wait_until(lambda: self.in_box(body), 0.5):
                self.wait(24)  # time to bounce out, if it does
        self.park()
        if self.in_box(body):
            return 1.0, "delivered", body
        return 0.5, "slipped", body

    def park(self):
        self.teleport(self.layout.park, 0.0, 0.05)

    def heap_top(self):
        tops = [self.c.getAABB(b)[1][2] for b in self.parts]
        return max(tops) if tops else 0.0

    def trial(self, params):
        """Plan on the current image, execute, tidy the bin. A dict describing the outcome."""
        with self.timed("plan"):
            result = self.plan(params)
        if result.grasp is None:
            with self.timed("refill"):
                self.stir()
            return {"score": 0.0, "stage": "no grasp", "reason": result.reason}
        g = result.grasp
        score, stage, body = self.execute(g)
        with self.timed("refill"):
            for b in list(self.parts):
                if self.in_box(b):
                    self.remove(b)
            if score == 0.0:
                # A failed pick mostly leaves the heap as it was; without a stir the next trial
                # would repeat the same failure.
                self.stir()
            self.refill()
        return {"score": score, "stage": stage, "reason": result.reason,
                "x": g["x"], "y": g["y"], "z": g["z"], "angle": g["angle"],
                "opening": g["opening"], "target": g["target"], "held": body}

    def close(self):
        self.c.close()


def evaluate(object_path, params, trials=15, seed=0, scale="auto", cache_dir=None, **settings):
    """Score one parameter vector: ``trials`` pick-and-place trials on a heap built from
    ``seed``. Returns a dict: ``score`` (percent), ``trials`` (one dict per trial: score, stage,
    reason, grasp pose), ``steps`` (physics steps), ``cpu_seconds`` (informative only) and
    ``profile`` (phase -> [CPU seconds, steps]: heap, plan, approach, close, lift, carry,
    refill)."""
    p = planner.as_params(params)
    start = time.process_time()
    sim = BinPicking(object_path, seed=seed, scale=scale, cache_dir=cache_dir, **settings)
    try:
        outcomes = [sim.trial(p) for _ in range(int(trials))]
        steps = sim.steps
    finally:
        sim.close()
    scores = [o["score"] for o in outcomes]
    return {"score": 100.0 * float(np.mean(scores)) if scores else 0.0, "trials": outcomes,
            "steps": steps, "cpu_seconds": time.process_time() - start,
            "profile": sim.profile, "heap_contacts": sim.heap_contacts}


def snapshot(object_path, params, seed=0, file=None, scale="auto", cache_dir=None,
             height=None, **settings):
    """What the robot sees and chooses on the first trial of an evaluation with ``seed``: the
    camera view with the planned grasp drawn, beside the planner's height map and candidate
    regions (see ``dcf.picture``). Returns the (h, 2h, 3) uint8 RGB array, ``h`` = ``height``
    (by default the camera's ``image_size``); writes it as a PNG to ``file`` when given. The
    camera and the planner see what they see in an evaluation with the same settings: a
    taller picture is the same image enlarged, so it shows the grasp the trial executes."""
    p = planner.as_params(params)
    sim = BinPicking(object_path, seed=seed, scale=scale, cache_dir=cache_dir, **settings)
    try:
        depth, seg, rgb = sim.image()
        result = planner.plan(depth, sim.camera, sim.bin, p, GRIPPER, segmentation=seg,
                              cell=sim.cell)
    finally:
        sim.close()
    img = picture.plan_picture(rgb, sim.camera, sim.bin, result, GRIPPER,
                               size=None if height is None else int(height))
    if file is not None:
        picture.write_png(file, img)
    return img


def snapshot_file(object_path, params, seed=0, file=None, scale="auto", cache_dir=None,
                  height=None, **settings):
    """``snapshot`` writing the PNG only: what R's grasp_snapshot() asks the worker for (the
    image itself need not travel back)."""
    snapshot(object_path, params, seed=seed, file=file, scale=scale, cache_dir=cache_dir,
             height=height, **settings)
    return file
