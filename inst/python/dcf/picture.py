"""Pictures of what the grasp planner sees and chooses, and a PNG writer (numpy and zlib only).

``plan_picture`` puts two panels side by side: the camera's RGB view with the chosen grasp drawn
on it (the fingers' footprints in orange, the closing line in red), and the planner's height map
with its candidate regions (accepted in green, rejected in red, the chosen one in yellow).
"""

import math
import struct
import zlib

import numpy as np

ORANGE = (255, 140, 20)
RED = (230, 30, 30)
GREEN = (40, 190, 70)
YELLOW = (250, 230, 40)


def write_png(path, rgb):
    """Write an (h, w, 3) uint8 array as an 8-bit RGB PNG."""
    rgb = np.ascontiguousarray(np.asarray(rgb, dtype=np.uint8)[:, :, :3])
    h, w, _ = rgb.shape
    raw = b"".join(b"\x00" + rgb[i].tobytes() for i in range(h))

    def chunk(kind, data):
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    png = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
           + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))
    with open(path, "wb") as f:
        f.write(png)
    return path


def draw_line(img, p0, p1, colour, width=1):
    """Draw a segment between two (column, row) points, clipped to the image."""
    h, w, _ = img.shape
    n = int(max(abs(p1[0] - p0[0]), abs(p1[1] - p0[1]), 1) * 2) + 1
    t = np.linspace(0.0, 1.0, n)
    u = p0[0] + (p1[0] - p0[0]) * t
    v = p0[1] + (p1[1] - p0[1]) * t
    r = (width - 1) // 2
    for du in range(-r, r + 1):
        for dv in range(-r, r + 1):
            uu = np.round(u + du).astype(int)
            vv = np.round(v + dv).astype(int)
            ok = (uu >= 0) & (uu < w) & (vv >= 0) & (vv < h)
            img[vv[ok], uu[ok]] = colour


def draw_polygon(img, points, colour, width=1):
    for a, b in zip(points, points[1:] + points[:1]):
        draw_line(img, a, b, colour, width)


def draw_grasp(img, to_pixel, grasp, gripper, width=2):
    """Draw a grasp; ``to_pixel(x, y)`` maps world metres to (column, row)."""
    x, y, a = grasp["x"], grasp["y"], grasp["angle"]
    ca, sa = math.cos(a), math.sin(a)
    half = grasp["opening"] / 2.0
    t, fw = gripper.finger_thickness, gripper.finger_width / 2.0
    for sign in (-1.0, 1.0):
        corners = []
        for along, across in ((half, -fw), (half + t, -fw), (half + t, fw), (half, fw)):
            u = sign * along
            corners.append(to_pixel(x + u * ca - across * sa, y + u * sa + across * ca))
        draw_polygon(img, corners, ORANGE, width)
    draw_line(img, to_pixel(x - half * ca, y - half * sa), to_pixel(x + half * ca, y + half * sa),
              RED, width)


def height_panel(result, bin, size):
    """The planner's height map as grey levels, regions tinted, resized to ``size`` pixels
    and turned so that +y is up, like the camera image."""
    h = result.heights
    top = max(float(h.max()), 1.0)
    grey = np.clip(h / top, 0.0, 1.0) * 200.0 + 30.0
    img = np.repeat(grey[:, :, None], 3, axis=2)
    if result.labels is not None:
        status = {c["region"]: c["status"] for c in result.candidates}
        chosen = result.grasp["region"] if result.grasp else None
        for region, st in status.items():
            mask = result.labels == region
            colour = YELLOW if region == chosen else GREEN if st == "accepted" else RED
            img[mask] = 0.5 * img[mask] + 0.5 * np.array(colour)
    img = img[::-1].astype(np.uint8)
    ny, nx = h.shape
    rows = np.minimum((np.arange(size) * ny / size).astype(int), ny - 1)
    cols = np.minimum((np.arange(size) * nx / size).astype(int), nx - 1)
    return img[rows][:, cols].copy()


def enlarged(img, size):
    """``img`` resized to ``size`` rows (nearest pixel, the aspect kept)."""
    ny, nx = img.shape[:2]
    rows = np.minimum((np.arange(size) * ny / size).astype(int), ny - 1)
    cols = np.minimum((np.arange(round(size * nx / ny)) * ny / size).astype(int), nx - 1)
    return img[rows][:, cols].copy()


def plan_picture(rgb, camera, bin, result, gripper, size=None):
    """Camera view with the chosen grasp | height map with the candidates. (h, 2w, 3) uint8.

    ``size``: the picture's height in pixels, by default the camera's. The camera image is
    enlarged to it rather than taken larger, so the picture shows the grasp planned on the
    image an evaluation sees; the grasp is drawn at the picture's resolution."""
    view = np.array(rgb, dtype=np.uint8)[:, :, :3]
    zoom = 1.0 if size is None else size / view.shape[0]
    view = view.copy() if size is None else enlarged(view, int(size))
    size = view.shape[0]
    panel = height_panel(result, bin, size)
    if result.grasp is not None:
        z = result.grasp["top"]

        def to_pixel(x, y):
            column, row = camera.project(x, y, z)
            return column * zoom, row * zoom

        draw_grasp(view, to_pixel, result.grasp, gripper)
        ny, nx = result.heights.shape
        sx = size / (bin.x_max - bin.x_min)
        sy = size / (bin.y_max - bin.y_min)
        draw_grasp(panel, lambda x, y: ((x - bin.x_min) * sx, (bin.y_max - y) * sy),
                   result.grasp, gripper)
    return np.concatenate([view, panel], axis=1)
