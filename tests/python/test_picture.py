"""Pictures of a plan and the PNG writer (numpy and zlib only)."""

import struct
import zlib

import numpy as np

from synthetic import BIN, CAMERA, depth_image
from dcf import picture, planner

PARAMS = {"p1": 0.0, "p2": 10.0, "p3": 50.0, "p4": 15.0, "p5": 10.0, "p6": 20.0, "p7": 50.0,
          "p8": 12.0, "p9": 3.0}


def read_png(path):
    """Decode an 8-bit RGB PNG without filters, as write_png makes it."""
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, chunks = 8, {}
    while pos < len(data):
        n = struct.unpack(">I", data[pos:pos + 4])[0]
        kind = data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + n]
        crc = struct.unpack(">I", data[pos + 8 + n:pos + 12 + n])[0]
        assert crc == zlib.crc32(kind + body)
        chunks[kind] = chunks.get(kind, b"") + body
        pos += 12 + n
    w, h, depth, colour = struct.unpack(">IIBB", chunks[b"IHDR"][:10])
    assert (depth, colour) == (8, 2)
    raw = zlib.decompress(chunks[b"IDAT"])
    rows = [raw[i * (3 * w + 1):(i + 1) * (3 * w + 1)] for i in range(h)]
    assert all(r[0] == 0 for r in rows)
    return np.frombuffer(b"".join(r[1:] for r in rows), dtype=np.uint8).reshape(h, w, 3)


def test_png_round_trip(tmp_path):
    rng = np.random.RandomState(1)
    img = rng.randint(0, 256, size=(7, 5, 3)).astype(np.uint8)
    path = picture.write_png(str(tmp_path / "x.png"), img)
    assert np.array_equal(read_png(path), img)


def test_plan_picture_shows_the_grasp():
    depth = depth_image([("box", (0.0, 0.0, 0.06, 0.03, 0.03, 0.3))])
    rgb = np.full(depth.shape + (3,), 128, dtype=np.uint8)
    result = planner.plan(depth, CAMERA, BIN, PARAMS)
    img = picture.plan_picture(rgb, CAMERA, BIN, result, planner.Gripper())
    assert img.shape == (CAMERA.height, 2 * CAMERA.width, 3) and img.dtype == np.uint8
    view = img[:, :CAMERA.width]
    assert (view == picture.ORANGE).all(axis=2).sum() > 20
    assert (view == picture.RED).all(axis=2).sum() > 20
    empty = planner.plan(depth_image([]), CAMERA, BIN, PARAMS)
    blank = picture.plan_picture(rgb, CAMERA, BIN, empty, planner.Gripper())
    assert not (blank == picture.ORANGE).all(axis=2).any()


def test_a_taller_picture_enlarges_the_image_planned_on():
    # grasp_snapshot()'s picture is taller than the camera's image: the same image and grasp,
    # enlarged, not a sharper camera that would make the planner choose another grasp.
    depth = depth_image([("box", (0.0, 0.0, 0.06, 0.03, 0.03, 0.3))])
    rgb = np.full(depth.shape + (3,), 128, dtype=np.uint8)
    result = planner.plan(depth, CAMERA, BIN, PARAMS)
    small = picture.plan_picture(rgb, CAMERA, BIN, result, planner.Gripper())
    big = picture.plan_picture(rgb, CAMERA, BIN, result, planner.Gripper(),
                               size=2 * CAMERA.height)
    assert big.shape == (2 * CAMERA.height, 4 * CAMERA.width, 3)

    def centre(img, colour):
        rows, cols = np.nonzero((img[:, :img.shape[1] // 2] == colour).all(axis=2))
        return np.array([rows.mean(), cols.mean()])

    for colour in (picture.RED, picture.ORANGE):
        assert np.allclose(centre(big, colour), 2 * centre(small, colour), atol=2.0)
