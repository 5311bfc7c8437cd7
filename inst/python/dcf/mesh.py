"""dcf's one mesh reader: the parts that the simulation picks, that PointNet samples and that
the memory registers all come through ``read_mesh``.

Formats, as CAD parts and public models arrive:

* Wavefront OBJ: triangles, quads and n-gons (convex ones fanned, concave ones ear-clipped,
  ones whose outline crosses itself refused), ``v``, ``v/vt``, ``v//vn`` and ``v/vt/vn``
  indices, negative (relative) indices, several objects and groups (one mesh), vertex
  colours after x y z (ignored), line continuations;
  texture coordinates, normals, materials, lines and points are ignored. Texture and normal
  counts need not match the vertex count (a maintained reader, meshio, fails on such files).
* STL, binary and ASCII (told apart by the binary header's triangle count and by bytes that
  no text holds, not by the word ``solid``, which many binary files also start with).
* PLY, ASCII and binary (little- and big-endian), with any vertex and face properties;
  polygon faces as OBJ's, and triangle strips (``element tristrips``, strips split by -1).
  ASCII rows may be wrapped over lines, or several to a line (PLY's data are a stream of
  words), or hold more values than declared, one row a line (as MeshLab writes them).

A UTF-8 byte-order mark before the first line of an OBJ, ASCII STL or PLY header is ignored.

The result is a triangle mesh: float64 vertices (n, 3) and int64 faces (m, 3), with
coincident vertices welded (STL files and unwelded OBJ exports repeat each corner per
triangle), degenerate triangles dropped and faces turned outward (``orient``: mirrored CAD
bodies come inside out, and STL files from mixed tools wind some triangles one way, some the
other). ``check_mesh`` says what, if anything, makes a mesh unfit for simulation;
``write_obj`` writes the plain triangulated OBJ that V-HACD is given.
"""

import itertools
import os
import re
import struct
import warnings

import numpy as np


class MeshError(ValueError):
    """A mesh file that cannot be used: unreadable, empty, or not a closed surface."""


# Beyond any part in any unit (1e30 mm is 1e14 light years), and far below where the fourth
# powers of coordinates that areas and volumes take overflow (about 1e77).
MAX_COORDINATE = 1e30

_BOM = b"\xef\xbb\xbf"


def _decimal_comma(words, where):
    """Raise a ``MeshError`` (``where``: file and line) when one of the ``words`` that should
    be numbers holds a comma: a decimal comma (an exporter in a locale that writes 1.5 as
    1,5), or commas between numbers. Commas are not read as points: in "1,5,2" they can't be
    told from separators."""
    for word in words:
        if "," not in word or not re.fullmatch(r"[0-9.,eE+-]*[0-9][0-9.,eE+-]*", word):
            continue
        if re.fullmatch(r"[+-]?[0-9]*,[0-9]+(?:[eE][+-]?[0-9]+)?", word):
            raise MeshError("%s: %r is written with a decimal comma: re-export the file with a "
                            "point as the decimal separator (1.5, not 1,5)" % (where, word))
        raise MeshError("%s: %r holds commas: decimal commas and commas between numbers can't "
                        "be told apart; re-export the file with a point as the decimal "
                        "separator and spaces between numbers" % (where, word))


def reason(message, path):
    """A mesh error's ``message`` as a sentence without the file's ``path`` that starts it,
    for a caller whose own message names the file (R's grasp_objective(): "'part.stl' can't
    be simulated."), which would otherwise name it twice: "/x/part.stl can't be simulated:
    it is not a closed surface" gives "It is not a closed surface.", "/x/part.stl holds no
    faces" "It holds no faces.", "/x/part.obj line 3: ..." "Line 3: ...". Other messages
    are kept, as sentences."""
    for prefix in (path + " can't be simulated: ", path + ": ", path + " "):
        if path and message.startswith(prefix):
            message = message[len(prefix):]
            if prefix == path + " " and not message.startswith("line "):
                message = "it " + message
            break
    message = message[:1].upper() + message[1:]
    return message if message.endswith(".") else message + "."


def _plural(n, one, many):
    """The word that goes with a count of ``n`` in a message: ``one`` for 1, ``many`` for any
    other ("1 face was", "2 faces were")."""
    return one if n == 1 else many


def read_mesh(path, repairs=None):
    """Vertices (n, 3) and triangles (m, 3) of an OBJ, STL or PLY file, welded and turned
    outward (``orient``). Raises ``MeshError`` with the reason when the file cannot be read or
    holds no triangle. ``repairs``, a list, receives a sentence for each repair of the file's
    face orientation (none for a well-wound file)."""
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise MeshError("%s is not a file" % path)
    ext = os.path.splitext(path)[1].lower()
    readers = {".obj": _read_obj, ".stl": _read_stl, ".ply": _read_ply}
    if ext not in readers:
        raise MeshError("%s: unknown mesh format %r (OBJ, STL or PLY)" % (path, ext))
    try:
        vertices, faces = readers[ext](path)
    except Exception as e:  # noqa: BLE001 - whatever a malformed file trips is a reading error
        if isinstance(e, MeshError) and str(e).startswith(path):
            raise
        raise MeshError("%s can't be read as %s: %s" % (path, ext[1:].upper(),
                                                         str(e) or type(e).__name__)) from e
    vertices = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(faces) == 0:
        raise MeshError("%s holds no faces" % path)
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise MeshError("%s has faces that refer to missing vertices" % path)
    if not np.isfinite(vertices).all():
        raise MeshError("%s has vertices that are not finite numbers" % path)
    largest = float(np.abs(vertices).max()) if len(vertices) else 0.0
    if largest > MAX_COORDINATE:
        raise MeshError("%s has coordinates as large as %.3g, beyond %.0e: no unit makes "
                        "that a part" % (path, largest, MAX_COORDINATE))
    n_triangles = len(faces)
    vertices, faces = weld(vertices, faces)
    if len(faces) == 0:  # nothing is left to measure or orient
        raise MeshError("%s holds no faces: all its %d %s degenerate (two equal corners)"
                        % (path, n_triangles, _plural(n_triangles, "triangle is",
                                                      "triangles are")))
    oriented, repaired = orient(vertices, faces)
    if not _encloses_volume(vertices, oriented):
        # Only then are reversed twin faces dropped: a solid that encloses its volume with a
        # few of them (a wall between two bodies) keeps them.
        single, dropped = drop_reversed_twins(faces)
        if dropped:
            oriented, repaired = orient(vertices, single)
            repaired = dropped + repaired
    if repairs is not None:
        repairs.extend(repaired)
    return vertices, oriented


def _encloses_volume(vertices, faces):
    """Whether outward faces enclose a volume (positive, and not flat), as ``check_mesh``
    wants."""
    volume, flat = _enclosed_volume(vertices, faces)
    return volume > flat


def _enclosed_volume(vertices, faces):
    """The signed volume the faces enclose, about the mesh's centre (an open surface's volume
    depends on the point, and a part far from its file's origin would lose it to rounding
    about that origin), and the volume under which a mesh counts as flat."""
    centred = vertices - 0.5 * (vertices.min(0) + vertices.max(0))
    flat = 1e-9 * float(np.ptp(vertices, axis=0).max()) ** 3
    return float(_signed_volumes(centred, faces).sum()), flat


def drop_reversed_twins(faces):
    """Faces without the second of each pair of reversed twins (the same three vertices wound
    the other way), and the repair made, as a sentence (none when there is no such pair).

    Double-sided exports give each face twice, once each way: such a surface is closed twice
    over and encloses no volume, however it is oriented. Kept once, the faces form the
    single-sided surface, which ``orient`` then turns outward. Faces repeated the same way are
    left alone; a face's first appearance in the file is the one kept. ``read_mesh`` drops
    twins only from a mesh that encloses no volume with them."""
    faces = np.asarray(faces, dtype=np.int64)
    if len(faces) == 0:
        return faces, []
    ordered = np.sort(faces, axis=1)
    # The winding relative to the sorted corners: an even rotation of them, or an odd one.
    even = ((faces == ordered).all(1) | (faces == np.roll(ordered, 1, axis=1)).all(1)
            | (faces == np.roll(ordered, -1, axis=1)).all(1))
    _, group = np.unique(ordered, axis=0, return_inverse=True)
    group = group.reshape(-1)
    # Pair the k-th face of a triangle wound one way with its k-th face wound the other way.
    order = np.lexsort((np.arange(len(faces)), even, group))
    run = np.r_[True, (group[order][1:] != group[order][:-1])
                | (even[order][1:] != even[order][:-1])]
    start = np.flatnonzero(run)
    rank = np.empty(len(faces), dtype=np.int64)
    rank[order] = np.arange(len(faces)) - np.repeat(start, np.diff(np.r_[start, len(faces)]))
    ways = np.zeros((group.max() + 1, 2), dtype=np.int64)
    np.add.at(ways, (group, even.astype(np.int64)), 1)
    paired = rank < ways[group].min(1)
    if not paired.any():
        return faces, []
    # Of each pair, the face that comes later in the file is dropped.
    twin = np.full((group.max() + 1, 2, int(ways.min(1).max())), -1, dtype=np.int64)
    twin[group[paired], even[paired].astype(np.int64), rank[paired]] = np.flatnonzero(paired)
    other = twin[group[paired], 1 - even[paired].astype(np.int64), rank[paired]]
    drop = np.zeros(len(faces), dtype=bool)
    drop[np.flatnonzero(paired)[np.flatnonzero(paired) > other]] = True
    n = int(drop.sum())
    return faces[~drop], ["Its faces were given twice, once each way (a double-sided "
                          "surface): %d of its %d faces %s dropped, one of each pair"
                          % (n, len(faces), _plural(n, "was", "were"))]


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


def orient(vertices, faces):
    """Faces wound consistently over each closed piece and turned outward, and the repairs
    made, as sentences (none for a well-wound mesh, which comes back as it was).

    A piece is a set of triangles connected through edges that two triangles share; it is
    closed when each of its edges belongs to two of its triangles. Orientation spreads over
    the shared edges from each piece's first triangle, then a piece whose signed volume has
    the wrong sign is turned over: outward, or inward for a cavity (a piece inside an odd
    number of others). Open pieces and pieces that can't be oriented (a Moebius strip) keep
    their winding: the orientation of such a surface is not defined. Except when the mesh as
    a whole still encloses a negative volume and they are each wound alike: a nearly closed
    surface (a triangle missing, or doubled) inside out, whose faces are all turned."""
    faces = np.asarray(faces, dtype=np.int64)
    if len(faces) == 0:
        return faces, []
    directed, key = _edges(faces)
    label, against, conflict = _orientation_spread(directed, key)
    # Wound alike from its first triangle on: an open piece may still be inside out.
    consistent = ~conflict & (np.bincount(label, weights=against) == 0)
    repairable = _closed_pieces(key, label) & ~conflict
    against &= repairable[label]
    spread = np.where(against[:, None], faces[:, ::-1], faces)
    # About the mesh's centre: a closed piece's volume is the same about any point, and a
    # part far from its file's origin would lose it to rounding about that origin.
    centred = vertices - 0.5 * (vertices.min(0) + vertices.max(0))
    tetra = _signed_volumes(centred, spread)
    volume = np.bincount(label, weights=tetra, minlength=len(repairable))
    extent = float(np.ptp(vertices, axis=0).max())
    solid = repairable & (np.abs(volume) > 1e-9 * extent ** 3)  # not flat (as check_mesh)
    cavity = _nesting_depth(vertices, spread, label, solid) % 2 == 1
    turn = solid & ((volume > 0) == cavity)
    flipped = against ^ turn[label]
    rest = _inside_out_rest(label, np.where(turn[label], -tetra, tetra), solid, consistent,
                            1e-9 * extent ** 3)
    flipped ^= rest
    if not flipped.any():
        return faces, []
    if rest.any():  # the rest, turned as a whole, is told as one more closed piece
        label, repairable = label.copy(), repairable.copy()
        repairable[label[rest]] = False
        label[rest] = label[rest][0]
        repairable[label[rest][0]] = True
    return np.where(flipped[:, None], faces[:, ::-1], faces), \
        [_orientation_repair(label, flipped, repairable)]


def _inside_out_rest(label, tetra, solid, consistent, flat):
    """Which faces to turn over beside the solid pieces' (whose signed volumes, ``tetra``
    per face, are already outward): all faces of the other pieces (open, or cut apart at
    non-manifold edges: a triangle missing or doubled) when the whole mesh still encloses a
    negative volume and those pieces are each wound alike. Such a nearly closed surface is
    inside out as a whole; turned, the mesh's volume is positive (the solid pieces' is not
    negative: a cavity lies inside its shell)."""
    rest = ~solid[label]
    total = tetra.sum()
    if not (rest.any() and total < -flat and consistent[label[rest]].all()):
        return np.zeros(len(label), dtype=bool)
    return rest


def _orientation_repair(label, flipped, repairable):
    """The sentence that says how a mesh's faces were turned."""
    pieces = np.bincount(label, minlength=len(repairable))
    turned = np.bincount(label, weights=flipped.astype(float), minlength=len(repairable))
    if np.all((turned == 0) | (turned == pieces)):
        where = "" if repairable.sum() == 1 else " in %d of its %d closed pieces" % (
            int((turned > 0).sum()), int(repairable.sum()))
        if turned.sum() == 1:  # a mesh of one triangle
            return "Its face was wound inward (inside out)%s: it was turned outward" % where
        return "Its faces were wound inward (inside out)%s: all %d were turned outward" % (
            where, int(turned.sum()))
    n = int(flipped.sum())
    if 2 * n > len(flipped):  # "like the others" would name the few that were right
        return ("Its faces were wound inconsistently, most of them inward: %d of its %d "
                "faces %s turned to face outward" % (n, len(flipped),
                                                     _plural(n, "was", "were")))
    return ("Its faces were wound inconsistently: %d of its %d faces %s turned to face "
            "outward like the others" % (n, len(flipped), _plural(n, "was", "were")))


def _signed_volumes(vertices, faces):
    """The signed volume of the tetrahedron of each triangle and the origin."""
    a, b, c = vertices[faces[:, 0]], vertices[faces[:, 1]], vertices[faces[:, 2]]
    return np.einsum("ij,ij->i", a, np.cross(b, c)) / 6.0


def _edges(faces):
    """The three directed edges of each triangle, (3m, 2) (all first edges, then all second
    ones, ...), and the number of each edge's undirected key (0, 1, ...)."""
    directed = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    ends = np.sort(directed, axis=1)
    # One integer per edge: a one-dimensional unique is many times faster than rows'.
    _, key = np.unique(ends[:, 0] * (int(faces.max()) + 1) + ends[:, 1], return_inverse=True)
    return directed, key.reshape(-1)


def _orientation_spread(directed, key):
    """Each triangle's piece (a label), whether it runs against its piece's first triangle,
    and which pieces hold a conflict (can't be oriented), from the triangles' edges
    (``_edges``). Pieces connect through manifold edges only (two triangles): at a
    non-manifold edge the right pairing is unknown."""
    m = len(directed) // 3
    owner = np.tile(np.arange(m), 3)
    order = np.argsort(key, kind="stable")
    shared = np.bincount(key)[key[order]] == 2
    pairs = order[shared].reshape(-1, 2)  # the two half-edges of each manifold edge
    first, second = pairs[:, 0], pairs[:, 1]
    # Two consistently wound triangles run their shared edge in opposite directions.
    same_way = directed[first, 0] == directed[second, 0]
    a = np.concatenate([owner[first], owner[second]])
    b = np.concatenate([owner[second], owner[first]])
    parity = np.concatenate([same_way, same_way])
    by = np.argsort(a, kind="stable")
    start = np.searchsorted(a[by], np.arange(m + 1)).tolist()
    neighbour, parity = b[by].tolist(), parity[by].tolist()
    label, against, conflict = [-1] * m, [False] * m, []
    for seed in range(m):
        if label[seed] >= 0:
            continue
        piece = len(conflict)
        conflict.append(False)
        label[seed] = piece
        stack = [seed]
        while stack:
            i = stack.pop()
            for k in range(start[i], start[i + 1]):
                j, want = neighbour[k], against[i] != parity[k]
                if label[j] < 0:
                    label[j], against[j] = piece, want
                    stack.append(j)
                elif against[j] != want:
                    conflict[piece] = True
    return np.array(label), np.array(against), np.array(conflict)


def _closed_pieces(key, label):
    """Whether each piece is closed: each of its edges (``key``, from ``_edges``) belongs to
    two of its triangles."""
    piece = np.tile(label, 3)
    uses, counts = np.unique(piece * (int(key.max()) + 1) + key, return_counts=True)
    open_piece = np.zeros(label.max() + 1, dtype=bool)
    open_piece[uses[counts != 2] // (int(key.max()) + 1)] = True
    return ~open_piece


def _nesting_depth(vertices, faces, label, solid, samples=32):
    """How many other solid pieces enclose each solid piece (0 for the others): a piece is
    inside another when its bounding box is and so are (by winding number) up to ``samples``
    of its vertices, all of them. Pieces that cross each other (a hammer's head and handle)
    are not nested."""
    depth = np.zeros(len(solid), dtype=np.int64)
    pieces = np.flatnonzero(solid)
    if len(pieces) < 2:
        return depth
    # Each piece's triangles, in the mesh's order, without a pass over all faces per piece.
    order = np.argsort(label, kind="stable")
    start = np.searchsorted(label[order], np.arange(len(solid) + 1))
    own = [order[start[p]:start[p + 1]] for p in pieces]
    corners = vertices[faces]
    lo = np.array([corners[t].reshape(-1, 3).min(0) for t in own])
    hi = np.array([corners[t].reshape(-1, 3).max(0) for t in own])
    for i, j in _boxes_within(lo, hi):
        inner = np.unique(faces[own[i]])
        points = vertices[inner[np.linspace(0, len(inner) - 1, min(samples, len(inner)))
                                .astype(np.int64)]]
        winding = _winding_numbers(points, corners[own[j]])
        depth[pieces[i]] += bool(np.all(np.abs(winding) > 0.5))
    return depth


def _boxes_within(lo, hi, chunk=1 << 20):
    """The pairs (i, j), i != j, of boxes with box i inside box j, in the order of i then j.
    Not all pairs of boxes are compared: i's lowest corner must lie in j, so along one axis
    only the boxes whose lowest coordinate lies in j's span are candidates (a run of them,
    sorted), and the axis that gives the fewest is taken: for many separate parts a small
    multiple of their number, where all pairs would be their number squared."""
    runs = []
    for axis in range(3):
        by = np.argsort(lo[:, axis], kind="stable")
        first = np.searchsorted(lo[by, axis], lo[:, axis], side="left")
        last = np.searchsorted(lo[by, axis], hi[:, axis], side="right")
        runs.append((int((last - first).sum()), by, first, last))
    _, by, first, last = min(runs, key=lambda r: r[0])
    step = max(1, chunk // max(1, int((last - first).max())))  # candidates held at once
    pairs = []
    for j0 in range(0, len(lo), step):
        j = np.arange(j0, min(j0 + step, len(lo)))
        count = last[j] - first[j]
        owner = np.repeat(j, count)
        i = by[np.repeat(first[j] - np.cumsum(count) + count, count) + np.arange(count.sum())]
        inside = (lo[i] >= lo[owner]).all(1) & (hi[i] <= hi[owner]).all(1) & (i != owner)
        pairs.append(np.column_stack([i[inside], owner[inside]]))
    pairs = np.concatenate(pairs)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))].tolist()


def _winding_numbers(points, triangles):
    """How often a closed surface of ``triangles`` (k, 3, 3) winds around each point: +-1
    inside, 0 outside (solid angles, van Oosterom and Strackee 1983)."""
    out = np.empty(len(points))
    for n, p in enumerate(points):
        a, b, c = (triangles[:, i] - p for i in range(3))
        la, lb, lc = (np.linalg.norm(x, axis=1) for x in (a, b, c))
        num = np.einsum("ij,ij->i", a, np.cross(b, c))
        den = (la * lb * lc + np.einsum("ij,ij->i", a, b) * lc
               + np.einsum("ij,ij->i", a, c) * lb + np.einsum("ij,ij->i", b, c) * la)
        out[n] = np.arctan2(num, den).sum() / (2.0 * np.pi)
    return out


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
    volume with faces turned outward and be closed up to a few open edges (at most
    ``max_open`` of them)."""
    if len(faces) == 0:
        return "it has no faces"
    extent = np.ptp(vertices, axis=0)
    if not extent.max() > 0:
        return "its vertices all coincide"
    n_open, n_edges = open_edges(faces)
    if n_open > max_open * n_edges:
        return ("it is not a closed surface: %d of its %d edges %s to one triangle only "
                "(holes or unconnected pieces)"
                % (n_open, n_edges, _plural(n_open, "belongs", "belong")))
    volume, flat = _enclosed_volume(vertices, faces)
    if volume < -flat:
        # orient turns what it can; what is left inside out would be simulated inside out.
        return ("its faces are wound inward (inside out) and can't be turned outward: it is "
                "not closed and its faces are wound inconsistently")
    if not abs(volume) > flat:
        return "it encloses no volume (a flat surface, or faces that can't be oriented)"
    return None


def write_obj(path, vertices, faces, comment=None, vertex_format="%.9g"):
    """Write a plain Wavefront OBJ file: ``v`` lines and triangular ``f`` lines (1-based).

    ``vertex_format`` is each coordinate's: 9 significant digits keep a part's shape at any
    scale; the shipped object library was written with ``"%.6f"`` (micrometres), which its
    script still gives so that it rebuilds the same files.
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    with open(path, "w", encoding="utf-8") as fh:
        if comment:
            for line in str(comment).splitlines():
                fh.write("# %s\n" % line)
        line = "v %s %s %s\n" % ((vertex_format,) * 3)
        fh.write("".join(line % tuple(v) for v in vertices))
        fh.write("".join("f %d %d %d\n" % tuple(t) for t in faces + 1))
    return path


def _fan(idx):
    return [(idx[0], idx[j], idx[j + 1]) for j in range(1, len(idx) - 1)]


def _ragged(polygons):
    """Faces given as lists of vertex indices as two arrays: each face's number of corners
    and all corners, face after face."""
    counts = np.fromiter(map(len, polygons), dtype=np.int64, count=len(polygons))
    corners = np.fromiter(itertools.chain.from_iterable(polygons), dtype=np.int64,
                          count=int(counts.sum()))
    return counts, corners


def _triangles(vertices, counts, corners, where=None):
    """The triangles (t, 3) of faces given by their numbers of corners and their corners, face
    after face (``_ragged``), in the faces' order: a convex polygon fanned from its first
    vertex (as always, so that files read before give the same triangles, clean files and
    caches), a concave one by ear clipping (a fan would cover its notches: an L-shaped cap
    would close the L). A face of fewer than three corners gives no triangle.

    A polygon whose outline crosses itself (a bow-tie: a quad given as 1 2 4 3) is refused
    with a ``MeshError`` naming it, ``where(n)`` naming the n-th face (its line in the file),
    else by its number. Such an outline has no inside that the file defines, so any
    triangles made of it, a fan's, an ear clipping's or ones cut at the crossing, would be
    a guess at the surface meant, and the part's volume, mass, centre of mass and collision
    shape, which the simulation trusts, would follow that guess without a word. Its corners
    are nearly always out of order: a CAD user would rather fix one face, or the export,
    than have grasps planned on a part that isn't theirs."""
    counts = np.asarray(counts, dtype=np.int64)
    corners = np.asarray(corners, dtype=np.int64)
    if (counts == 3).all():
        return corners.reshape(-1, 3)
    vertices = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    first = np.cumsum(counts) - counts  # each face's first corner in ``corners``
    concave, crossing = _polygon_shapes(vertices, counts, corners, first)
    if crossing:
        raise _crossing_error(crossing, counts, where)
    n_tri = np.maximum(counts - 2, 0)  # a polygon's fan, or its ear clipping: k - 2 triangles
    face = np.repeat(np.arange(len(counts)), n_tri)
    tri_first = np.cumsum(n_tri) - n_tri
    at = first[face] + np.arange(len(face)) - tri_first[face] + 1  # the fan's j-th corner
    out = np.column_stack([corners[first[face]], corners[at], corners[at + 1]])
    for n in concave:
        idx = corners[first[n]:first[n] + counts[n]].tolist()
        out[tri_first[n]:tri_first[n] + n_tri[n]] = _ear_clip(vertices, idx)
    return out


def _crossing_error(crossing, counts, where):
    """The ``MeshError`` for the faces that cross themselves (``_polygon_shapes``): the first
    one named, the others counted."""
    n = min(crossing)
    k, (i, j) = int(counts[n]), crossing[n]
    face = ("%s: a face of %d corners" % (where(n), k) if where
            else "face %d (of %d corners)" % (n + 1, k))
    more = len(crossing) - 1
    return MeshError("%s crosses itself: its edge from corner %d to %d crosses the one from "
                     "corner %d to %d, so it has no inside to fill: put its corners in order "
                     "around its outline, or re-export the part%s"
                     % (face, i + 1, (i + 1) % k + 1, j + 1, (j + 1) % k + 1,
                        " (%d more %s)" % (more, _plural(more, "face crosses itself",
                                                         "faces cross themselves"))
                        if more else ""))


def _polygon_shapes(vertices, counts, corners, first):
    """Which polygons (faces of four corners or more) are concave, and which cross themselves,
    all polygons of one size at once: the sorted positions of those that turn right somewhere
    about their normal (Newell's: that of a non-planar polygon's best-fit plane), and a dict
    from the position of each that crosses itself to the two edges that cross (their first
    corners, 0-based). Polygons with missing vertices or coordinates that are no finite
    numbers (``read_mesh`` says so) count as convex, and so do collapsed ones (no normal)
    that don't cross."""
    concave, crossing = [], {}
    for size in np.unique(counts[counts > 3]).tolist():
        where = np.flatnonzero(counts == size)
        idx = corners[first[where][:, None] + np.arange(size)]
        ok = (idx >= 0).all(1) & (idx < len(vertices)).all(1)
        where, idx = where[ok], idx[ok]
        points = vertices[idx]
        finite = np.isfinite(points).all((1, 2))
        if not finite.all():
            where, points = where[finite], points[finite]
        if len(points) == 0:
            continue
        points = points - points.mean(1, keepdims=True)  # far from the origin, no rounding
        edges = np.roll(points, -1, axis=1) - points
        normal = np.cross(points, np.roll(points, -1, axis=1)).sum(1)
        turn = np.einsum("pkj,pj->pk", np.cross(np.roll(edges, 1, axis=1), edges), normal)
        # Relative to the edges and normal: a straight corner (sine 0) is not a reflex one.
        length = np.linalg.norm(normal, axis=1)
        edge_length = np.linalg.norm(edges, axis=2)
        scale = np.roll(edge_length, 1, axis=1) * edge_length * length[:, None]
        reflex = (turn < -1e-9 * scale).any(1)
        # Only some need their edges compared: a polygon that turns left at every corner, once
        # around, is convex and simple, and a quad that turns left at every corner can't go
        # around twice (a five-pointed star does). The others: concave ones, and those whose
        # normal is too short to tell left from right (a bow-tie's halves cancel).
        weak = ~(length > 1e-9 * edge_length.max(1) ** 2)
        check = reflex | weak
        if size > 4:
            angle = np.arctan2(turn / np.where(weak, 1.0, length)[:, None],
                               np.einsum("pkj,pkj->pk", np.roll(edges, 1, axis=1), edges))
            check |= np.abs(angle.sum(1) / (2 * np.pi) - 1) > 0.5
        check = np.flatnonzero(check)
        if len(check):
            edge_pair = _crossing_edges(points[check], normal[check])
            crosses = edge_pair[:, 0] >= 0
            crossing.update(zip(where[check[crosses]].tolist(),
                                map(tuple, edge_pair[crosses].tolist())))
        concave.extend(where[reflex & (length > 0)].tolist())
    return sorted(concave), crossing


def _crossing_edges(points, normal, tolerance=1e-6):
    """The first two edges (by their first corners) that cross each other in each polygon's
    outline (``points``, (p, k, 3), about its centre), seen along its ``normal`` (or along
    the normal of its corners' best-fit plane where that is too short to go by), or (-1, -1)
    for an outline that doesn't cross itself. Crossing means properly, each edge's ends on
    either side of the other's line by more than ``tolerance`` times the polygon's ``span``:
    edges that touch or run along each other (a polygon that runs to a hole and back) don't
    cross, nor do rounding's crossings."""
    span = np.ptp(points, axis=1).max(1)
    normal = normal.copy()
    weak = ~(np.linalg.norm(normal, axis=1) > 1e-9 * span ** 2)
    if weak.any():
        spread = np.einsum("pki,pkj->pij", points[weak], points[weak])
        normal[weak] = np.linalg.eigh(spread)[1][:, :, 0]  # the least spread direction
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    u = np.cross(normal, np.eye(3)[np.argmin(np.abs(normal), axis=1)])
    u /= np.linalg.norm(u, axis=1)[:, None]
    v = np.cross(normal, u)
    a = np.stack([np.einsum("pkj,pj->pk", points, u), np.einsum("pkj,pj->pk", points, v)], -1)
    b = np.roll(a, -1, axis=1)
    length = np.maximum(np.linalg.norm(b - a, axis=2), 1e-300)
    tol = tolerance * span[:, None]

    def side(p, q, r, pq):  # the signed distance of r from the line p -> q
        return ((q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1])
                - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0])) / pq

    def apart(s, t):
        return ((s > tol) & (t < -tol)) | ((s < -tol) & (t > tol))

    found = np.full((len(points), 2), -1, dtype=np.int64)
    k = points.shape[1]
    for d in range(2, k // 2 + 1):  # edge i against edge i + d: all pairs not adjacent
        c, e, ce = np.roll(a, -d, axis=1), np.roll(b, -d, axis=1), np.roll(length, -d, axis=1)
        cross = apart(side(a, b, c, length), side(a, b, e, length)) & \
            apart(side(c, e, a, ce), side(c, e, b, ce))
        new = cross.any(1) & (found[:, 0] < 0)
        i = np.argmax(cross[new], axis=1)
        found[new] = np.sort(np.column_stack([i, (i + d) % k]), axis=1)
    return found


def _ear_clip(vertices, idx):
    """Triangles of a simple polygon (vertex indices ``idx``), concave or not, by ear clipping
    on its projection onto the plane of its normal. A polygon that has no ear (one that crosses
    itself too slightly for ``_triangles`` to refuse it) has its rest fanned."""
    points = _projected(vertices[np.asarray(idx)])
    ring, tris, i, misses = list(range(len(idx))), [], 0, 0
    while len(ring) > 3 and misses < len(ring):
        k = len(ring)
        a, b, c = ring[(i - 1) % k], ring[i % k], ring[(i + 1) % k]
        if _is_ear(points, ring, a, b, c):
            tris.append((a, b, c))
            del ring[i % k]
            misses = 0
        else:
            i, misses = i + 1, misses + 1
    tris.extend(_fan(ring))
    return [(idx[a], idx[b], idx[c]) for a, b, c in tris]


def _projected(points):
    """2-D coordinates of a polygon's corners in the plane of its (Newell) normal, turning
    counter-clockwise as the polygon does about that normal."""
    points = points - points.mean(0)
    normal = np.cross(points, np.roll(points, -1, axis=0)).sum(0)
    normal /= np.linalg.norm(normal)
    u = np.cross(normal, np.eye(3)[np.argmin(np.abs(normal))])
    u /= np.linalg.norm(u)
    return np.column_stack([points @ u, points @ np.cross(normal, u)])


def _is_ear(points, ring, a, b, c):
    """Whether the corner b (between a and c) of the polygon ``ring`` turns left and no other
    corner lies in or on its triangle: then the triangle can be cut off. Corners at the
    triangle's own places (a polygon that runs to a hole and back) don't count."""
    pa, pb, pc = points[a], points[b], points[c]

    def side(p, q, r):  # > 0: r is left of p -> q
        return (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - \
            (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0])

    size = max(float(np.ptp(points, axis=0).max()), 1e-300)
    if not side(pa, pb, pc) > 1e-12 * size ** 2:
        return False
    others = points[[m for m in ring if m not in (a, b, c)]]
    others = others[~((others == pa).all(1) | (others == pb).all(1) | (others == pc).all(1))]
    inside = (side(pa, pb, others) >= 0) & (side(pb, pc, others) >= 0) & \
        (side(pc, pa, others) >= 0)
    return not inside.any()


# -- OBJ ---------------------------------------------------------------------------------------

def _obj_lines(fh):
    """Lines of an OBJ file with backslash continuations joined, each with the number of the
    file's line that it starts on."""
    pending, first = "", None
    for number, line in enumerate(fh, start=1):
        line = line.rstrip("\r\n")
        if line.endswith("\\"):
            pending += line[:-1] + " "
            first = first or number
            continue
        yield first or number, pending + line
        pending, first = "", None
    if pending:
        yield first, pending


def _read_obj(path):
    verts, faces, face_lines = [], [], []
    # utf-8-sig: a byte-order mark would make the first keyword unknown (and drop a vertex).
    with open(path, "r", encoding="utf-8-sig", errors="replace") as fh:
        for number, line in _obj_lines(fh):
            parts = line.split("#", 1)[0].split()
            if not parts:
                continue
            if parts[0] == "v":
                if len(parts) < 4:
                    _decimal_comma(parts[1:], "%s line %d" % (path, number))
                    raise MeshError("%s line %d: a vertex needs three coordinates"
                                    % (path, number))
                try:
                    verts.append([float(x) for x in parts[1:4]])
                except ValueError:
                    _decimal_comma(parts[1:4], "%s line %d" % (path, number))
                    raise
            elif parts[0] == "f":
                idx = []
                for token in parts[1:]:
                    i = int(token.split("/")[0])
                    if i == 0:
                        raise MeshError("%s line %d: vertex index 0" % (path, number))
                    idx.append(i - 1 if i > 0 else len(verts) + i)
                if len(idx) < 3:
                    raise MeshError("%s line %d: a face needs three vertices" % (path, number))
                faces.append(idx)
                face_lines.append(number)
    return verts, _triangles(verts, *_ragged(faces), where=lambda n: "line %d" % face_lines[n])


# -- STL ---------------------------------------------------------------------------------------

def _read_stl(path):
    with open(path, "rb") as fh:
        data = fh.read()
    n = _stl_binary_count(data)
    if n == 0 and len(data) > 84:
        raise MeshError("%s: its binary header counts 0 triangles, yet %d %s"
                        % (path, len(data) - 84, _plural(len(data) - 84, "byte follows",
                                                         "bytes follow")))
    if n is not None:
        extra = _stl_uncounted_triangles(data, n)
        if extra:
            raise MeshError("%s: its binary header counts %d %s, yet %d more whole %s "
                            "follow them: the count is wrong, and reading only the counted "
                            "ones would lose part of the shape"
                            % (path, n, _plural(n, "triangle", "triangles"), extra,
                               _plural(extra, "triangle", "triangles")))
        return _stl_binary(data, n)
    text = data[len(_BOM):] if data.startswith(_BOM) else data
    # A truncated binary file whose header starts with 'solid' is no ASCII STL either: its
    # count and coordinates hold bytes that no text holds.
    if text.lstrip()[:5].lower() == b"solid" and not _binary_content(data):
        return _stl_ascii(text.decode("utf-8", errors="replace"), path)
    raise MeshError("%s is neither a binary STL (size does not match its triangle count) nor "
                    "an ASCII STL" % path)


# Bytes of text: control characters other than white space are not (UTF-8's bytes are).
_TEXT_BYTES = bytes(range(32, 256)) + b"\t\n\r\f\v"


def _binary_content(data):
    """Whether the bytes after a binary STL's 80-byte header hold a byte that text doesn't
    (NUL padding at the end aside, which some tools add to text files)."""
    return len(data[80:].rstrip(b"\0").translate(None, _TEXT_BYTES)) > 0


def _stl_binary_count(data):
    """The triangle count of a binary STL, or None when the file can't be one: its triangles
    must fit in it. Bytes after them are tolerated (some exporters pad files). Text can't pass
    for binary: four characters read as a count ask for gigabytes."""
    if len(data) < 84:
        return None
    (n,) = struct.unpack_from("<I", data, 80)
    return n if 84 + 50 * n <= len(data) else None


def _stl_uncounted_triangles(data, n):
    """How many whole triangles follow the `n` a binary STL counts: 0 when the bytes after
    them are padding (zeros, or not a whole number of 50-byte records)."""
    rest = data[84 + 50 * n:]
    if not rest or len(rest) % 50 or not rest.strip(b"\0"):
        return 0
    return len(rest) // 50


def _stl_binary(data, n):
    rec = np.dtype([("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
    tri = np.frombuffer(data, dtype=rec, count=n, offset=84)["v"].astype(np.float64)
    return tri.reshape(-1, 3), np.arange(3 * n).reshape(-1, 3)


def _stl_ascii(text, path="STL"):
    verts = []
    for number, line in enumerate(text.splitlines(), start=1):
        parts = line.split()
        if parts and parts[0].lower() == "vertex":
            # As the OBJ reader: a short line would otherwise be numpy's ragged-array error.
            if len(parts) < 4:
                _decimal_comma(parts[1:], "%s line %d" % (path, number))
                raise MeshError("%s line %d: a vertex needs three coordinates" % (path, number))
            try:
                verts.append([float(x) for x in parts[1:4]])
            except ValueError:
                _decimal_comma(parts[1:4], "%s line %d" % (path, number))
                raise
    if len(verts) % 3:
        raise MeshError("an ASCII STL with %d %s, not three per facet"
                        % (len(verts), _plural(len(verts), "vertex", "vertices")))
    return verts, np.arange(len(verts)).reshape(-1, 3)


# -- PLY ---------------------------------------------------------------------------------------

_PLY_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2",
              "int16": "i2", "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4",
              "uint": "u4", "uint32": "u4", "int64": "i8", "uint64": "u8", "float": "f4",
              "float32": "f4", "double": "f8", "float64": "f8"}


def _ply_type(name, path):
    if name not in _PLY_TYPES:
        raise MeshError("%s: unknown PLY property type %r (known: %s)"
                        % (path, name, ", ".join(sorted(_PLY_TYPES))))
    return _PLY_TYPES[name]


def _ply_header(fh, path):
    first = fh.readline()
    if (first[len(_BOM):] if first.startswith(_BOM) else first).strip() != b"ply":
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
            if not elements:
                raise MeshError("%s: a PLY property before any element" % path)
            if words[1] == "list":
                elements[-1][2].append((words[4], "list", _ply_type(words[2], path),
                                        _ply_type(words[3], path)))
            else:
                elements[-1][2].append((words[2], _ply_type(words[1], path), None, None))


def _read_ply(path):
    with open(path, "rb") as fh:
        fmt, elements = _ply_header(fh, path)
        header_size = fh.tell()
        body = fh.read()
        fh.seek(0)
        header_lines = fh.read(header_size).count(b"\n")  # so errors name the file's lines
    if fmt == "ascii":
        return _ply_ascii(body, elements, header_lines)
    if fmt not in ("binary_little_endian", "binary_big_endian"):
        raise MeshError("%s: unknown PLY format %r" % (path, fmt))
    return _ply_binary(body, elements, "<" if fmt == "binary_little_endian" else ">")


def _ply_vertex_columns(props, path="PLY"):
    names = [p[0] for p in props]
    if not all(a in names for a in "xyz"):
        raise MeshError("%s: the vertices have no x, y, z" % path)
    return [names.index(a) for a in "xyz"]


def _ply_ascii(body, elements, first_line=0):
    """The vertices and triangles of an ASCII PLY body (bytes; ``first_line``, the header's
    lines, so that errors name the file's lines).

    PLY's data are a stream of words, and some writers wrap a long row over lines or put
    several rows on one. Nearly all put one row a line, though, and MeshLab's VCG writes
    more values on a face row than the header declares: read as one stream, those would
    shift every later row. So a body that has a line for each row, each holding its row
    whole, is read a row a line, extra values ignored; any other is read as one stream of
    words, element after element, and must hold just the rows its header declares."""
    values, per_line, bad = _ply_words(body)
    before = np.cumsum(per_line)  # words up to the end of each line

    def at_line(word):  # the file's line of a word
        return first_line + 1 + int(np.searchsorted(before, word, side="right"))

    layout = _ply_line_layout(values, per_line, elements)
    if layout is None:
        if bad is not None:  # read as a stream, each word is a value
            word = int(np.argmax(bad))
            raise MeshError(_not_a_number(body, word, at_line(word)))
        layout = _ply_stream_layout(values, elements, at_line)
    elif bad is not None:  # a row's declared values must be numbers; its extra ones needn't
        seen = np.r_[0, np.cumsum(bad)]
        for start, end, _ in layout:
            spoilt = np.flatnonzero(seen[end] > seen[start])
            if len(spoilt):
                word = start[spoilt[0]] + np.argmax(bad[start[spoilt[0]]:end[spoilt[0]]])
                raise MeshError(_not_a_number(body, word, at_line(word)))
    verts, faces, strips = np.zeros((0, 3)), (np.zeros(0, np.int64),) * 2, []
    face_start = np.zeros(0, dtype=np.int64)
    for (name, count, props), (start, _, where) in zip(elements, layout):
        if name == "vertex":
            verts = np.column_stack([values[where[i][0]] for i in _ply_vertex_columns(props)])
        elif name in ("face", "tristrips"):
            pos, k = where[_ply_index_list(props)]
            items = np.repeat(pos + 1 - (np.cumsum(k) - k), k) + np.arange(int(k.sum()))
            idx = values[items]
            whole = (idx == np.floor(idx)) & (np.abs(idx) < 2.0 ** 62)  # nor NaN, inf
            if not whole.all():
                word = items[np.argmin(whole)]
                raise MeshError("line %d: a row of the %s element can't be read as its header "
                                "declares it: %s is no vertex index"
                                % (at_line(word), name, _number_text(values[word])))
            idx = idx.astype(np.int64)
            if name == "face":
                faces = (k, idx)
                face_start = start
            else:
                strips = [row.tolist() for row in np.split(idx, np.cumsum(k)[:-1])]
    return verts, np.vstack([_triangles(verts, *faces,
                                        where=lambda n: "line %d" % at_line(face_start[n])),
                             np.reshape(_strip_triangles(strips), (-1, 3))])


# Bytes that separate the words of an ASCII PLY body, as Python's bytes.split() splits.
_ASCII_SPACE = np.zeros(256, dtype=bool)
_ASCII_SPACE[list(b" \t\n\v\f\r")] = True


def _ply_words(body):
    """The words of an ASCII PLY body: their values (float64, NaN for a word that is no
    number), how many words each line holds, and which words are no numbers (None when all
    are). A body's words are parsed by numpy at once; word by word, as Python reads
    numbers, only when numpy stops at one."""
    b = np.frombuffer(body, dtype=np.uint8)
    space = _ASCII_SPACE[b]
    first = ~space  # a word's first byte
    first[1:] &= space[:-1]
    del space
    start = np.flatnonzero(first)
    del first
    lines = np.r_[0, np.flatnonzero(b == 10) + 1]
    lines = lines[lines < len(b)]  # where each line starts (none after a last line break)
    per_line = np.diff(np.r_[np.searchsorted(start, lines), len(start)])
    n_words = len(start)
    del start
    if n_words == 0:  # numpy reads a body of white space as [-1.0]
        return np.zeros(0), per_line, None
    with warnings.catch_warnings(record=True) as stopped:
        warnings.simplefilter("always")
        try:
            values = np.fromstring(body, dtype=np.float64, sep=" ")
        except ValueError:  # as numpy will, instead of its warning
            values = None
    if values is not None and not stopped and len(values) == n_words:
        return values, per_line, None
    values, bad = np.empty(n_words), np.zeros(n_words, dtype=bool)
    for i, word in enumerate(body.split()):
        try:
            values[i] = float(word)
        except ValueError:
            values[i], bad[i] = np.nan, True
    return values, per_line, (bad if bad.any() else None)


def _word_starts(b):
    """Where the words of a text's bytes ``b`` (a uint8 array) start."""
    space = _ASCII_SPACE[b]
    first = ~space
    first[1:] &= space[:-1]
    return np.flatnonzero(first)


def _not_a_number(body, word, number):
    """The message for the ``word``-th word of a PLY body, on line ``number``, that is no
    number (a ``MeshError`` of its own for a decimal comma)."""
    text = body[int(_word_starts(np.frombuffer(body, dtype=np.uint8))[word]):].split(None, 1)[0]
    text = text.decode("ascii", errors="replace")
    _decimal_comma([text], "line %d" % number)
    return "line %d: %r is not a number" % (number, text)


def _number_text(x):
    return "%d" % x if np.isfinite(x) and x == np.floor(x) else "%r" % float(x)


def _ply_rows(values, at, limit, props):
    """Where the values of element rows that start at the words ``at`` lie, all rows at once:
    per property, its word (a list's count) and a list's number of items (None for a
    scalar); where each row ends; and whether it fits: its lists' counts whole numbers and
    the row ending at or before ``limit`` (its own line's end, or the body's)."""
    pos = np.asarray(at, dtype=np.int64)
    fits = np.ones(len(pos), dtype=bool)
    where = []
    for _, kind, _, _ in props:
        fits &= pos < limit
        if kind == "list":
            k = values[np.minimum(pos, len(values) - 1)] if len(values) else pos * 0.0
            ok = fits & (k >= 0) & (k == np.floor(k)) & (k < limit - pos)
            fits &= ok
            k = np.where(ok, k, 0).astype(np.int64)
            where.append((pos, k))
            pos = pos + 1 + k
        else:
            where.append((pos, None))
            pos = pos + 1
    return where, pos, fits


def _ply_line_layout(values, per_line, elements):
    """Each element's rows read a row a line, as (first words, ends, ``_ply_rows``'s
    places), or None when the body isn't laid out so: a line for each row (``per_line``,
    the words on each line; lines without any don't count), holding it whole (values after
    a row's on its line are ignored)."""
    filled = per_line[per_line > 0]
    if len(filled) != sum(count for _, count, _ in elements):
        return None
    limit = np.cumsum(filled)
    first = limit - filled
    layout, row = [], 0
    for _, count, props in elements:
        start = first[row:row + count]
        where, end, fits = _ply_rows(values, start, limit[row:row + count], props)
        if not fits.all():
            return None
        layout.append((start, end, where))
        row += count
    return layout


def _ply_stream_layout(values, elements, at_line):
    """Each element's rows read from one stream of words (all numbers), as
    ``_ply_line_layout`` gives them; a ``MeshError`` when the words are not just the rows
    that the header declares."""
    n, pos, layout = len(values), 0, []
    for name, count, props in elements:
        start = _ply_stream_starts(values, pos, count, props)
        where, end, _ = _ply_rows(values, start, n, props)
        if len(start) < count:
            failed = pos if len(start) == 0 else int(end[-1])
            why = _ply_row_failure(values, failed, props)
            if why is None:
                raise MeshError("the PLY data end inside the %s element: the header declares "
                                "%s but the data end after %d"
                                % (name, _ply_count(name, count), len(start)))
            raise MeshError("line %d: a row of the %s element can't be read as its header "
                            "declares it: %s" % (at_line(failed), name, why))
        layout.append((start, end, where))
        if count:
            pos = int(end[-1])
    if pos < n:
        raise MeshError("line %d: the PLY data go on after the rows that the header declares "
                        "(%s): %d more %s" % (at_line(pos), ", ".join(
                            _ply_count(name, count) for name, count, _ in elements),
                            n - pos, _plural(n - pos, "value", "values")))
    return layout


def _ply_stream_starts(values, pos, count, props):
    """The first words of up to ``count`` rows read one after the other from word ``pos``,
    as many as the words hold whole (fewer when the data end, or a row can't be read)."""
    n = len(values)
    if count == 0:
        return np.zeros(0, dtype=np.int64)
    if not props:
        return np.full(count, pos, dtype=np.int64)
    # Mostly, all rows are as long as the first (vertices; faces of one size): all at once.
    _, end, fits = _ply_rows(values, [pos], n, props)
    if fits[0]:
        size = int(end[0]) - pos
        start = pos + size * np.arange(min(count, (n - pos) // size))
        _, end, fits = _ply_rows(values, start, n, props)
        if len(start) == count and fits.all() and (end - start == size).all():
            return start
    # Rows of different lengths: where a row that started at each word would end, then each
    # row from the end of the one before.
    first = pos
    _, end, fits = _ply_rows(values, np.arange(first, n), n, props)
    start = []
    while len(start) < count and pos < n and fits[pos - first]:
        start.append(pos)
        pos = int(end[pos - first])
    return np.array(start, dtype=np.int64)


def _ply_row_failure(values, pos, props):
    """Why the row at word ``pos`` can't be read: what is wrong with it, or None when the
    data end inside it."""
    for name, kind, _, _ in props:
        if pos >= len(values):
            return None
        if kind == "list":
            k = float(values[pos])
            if not (k >= 0 and k == np.floor(k)):
                return "its list %s counts %s items" % (name, _number_text(k))
            pos += 1 + int(min(k, len(values)))
        else:
            pos += 1
    return None


def _ply_count(name, n):
    """A count of an element's rows in words: "8 vertices", "1 face", "2 tristrips rows"."""
    nouns = {"vertex": ("vertex", "vertices"), "face": ("face", "faces")}
    one, many = nouns.get(name, (name + " row", name + " rows"))
    return "%d %s" % (n, _plural(n, one, many))


def _ply_index_list(props):
    """Which of a face (or strip) element's properties is its list of vertex indices."""
    for i, (pname, kind, _, _) in enumerate(props):
        if kind == "list" and pname in ("vertex_indices", "vertex_index"):
            return i
    raise MeshError("PLY faces have no vertex_indices")


def _strip_triangles(strips):
    """The triangles of PLY triangle strips (``element tristrips``): each list holds strips
    separated by -1; a strip's k-th triangle is its corners k, k+1, k+2, every second one
    turned so that all wind alike. Degenerate triangles (which strips use to turn corners) are
    skipped, keeping the alternation."""
    out = []
    for row in strips:
        strip = []
        for i in list(row) + [-1]:
            if i >= 0:
                strip.append(i)
                continue
            for k in range(len(strip) - 2):
                a, b, c = strip[k:k + 3]
                if a != b and b != c and a != c:
                    out.append((b, a, c) if k % 2 else (a, b, c))
            strip = []
    return out


def _ply_face_list(row, props):
    for value, (pname, kind, _, _) in zip(row, props):
        if kind == "list" and pname in ("vertex_indices", "vertex_index"):
            return [int(i) for i in value]
    raise MeshError("PLY faces have no vertex_indices")


def _ply_binary(body, elements, endian):
    pos, verts, faces, strips = 0, np.zeros((0, 3)), [], []
    for name, count, props in elements:
        if all(kind != "list" for _, kind, _, _ in props):
            dt = np.dtype([(p[0], endian + p[1]) for p in props])
            table = np.frombuffer(body, dtype=dt, count=count, offset=pos)
            pos += dt.itemsize * count
            if name == "vertex":
                _ply_vertex_columns(props)
                verts = np.column_stack([table[a].astype(np.float64) for a in "xyz"])
            continue
        # Rows with lists are read one by one, a vertex's x, y, z as the other rows' values
        # (a vertex may carry a list: texture coordinates per corner, as the ASCII reader reads).
        xyz = _ply_vertex_columns(props) if name == "vertex" else None
        rows = []
        for _ in range(count):
            row = []
            for _, kind, count_type, item_type in props:
                if kind == "list":
                    ct, it = np.dtype(endian + count_type), np.dtype(endian + item_type)
                    k = int(np.frombuffer(body, ct, 1, pos)[0])
                    pos += ct.itemsize
                    row.append(np.frombuffer(body, it, k, pos).tolist())
                    pos += it.itemsize * k
                else:
                    t = np.dtype(endian + kind)
                    row.append(float(np.frombuffer(body, t, 1, pos)[0]))
                    pos += t.itemsize
            if name == "face":
                faces.append(_ply_face_list(row, props))
            elif name == "tristrips":
                strips.append(_ply_face_list(row, props))
            elif xyz is not None:
                rows.append([row[i] for i in xyz])
        if xyz is not None:
            verts = np.array(rows, dtype=np.float64).reshape(-1, 3)
    return verts, np.vstack([_triangles(verts, *_ragged(faces)),
                             np.reshape(_strip_triangles(strips), (-1, 3))])
