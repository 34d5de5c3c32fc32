"""PNG snapshots: a valid file (checked by an independent decoder) with the overlays drawn."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np
import open3d as o3d
import pytest

from devices.sim.noise import DepthNoise
from primitives.perception import (
    PALETTE,
    Snapshot,
    depth_to_cloud,
    euclidean_clusters,
    horizontal_planes,
    points_above,
    project_points,
    save_snapshot,
    transform_cloud,
    voxel_downsample,
    write_png,
)
from tests.primitives.perception.scene import INTRINSICS, TableScene


def read_png(path: Path) -> tuple[int, int, int, np.ndarray]:
    """Minimal decoder for what write_png writes (8-bit, filter 0): width, height, colour type, pixels."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, header = 8, b"", None
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        kind, body = data[pos + 4 : pos + 8], data[pos + 8 : pos + 8 + length]
        (crc,) = struct.unpack(">I", data[pos + 8 + length : pos + 12 + length])
        assert crc == zlib.crc32(kind + body) & 0xFFFFFFFF
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    assert header is not None and kind == b"IEND"
    w, h, depth, ctype = header[:4]
    assert depth == 8
    channels = 3 if ctype == 2 else 1
    raw = np.frombuffer(zlib.decompress(idat), np.uint8).reshape(h, 1 + w * channels)
    assert (raw[:, 0] == 0).all()
    return w, h, ctype, raw[:, 1:].reshape(h, w, channels).squeeze()


def test_write_png_round_trip(tmp_path: Path) -> None:
    rgb = np.random.default_rng(0).integers(0, 256, (37, 53, 3), dtype=np.uint8)
    w, h, ctype, pixels = read_png(write_png(tmp_path / "rgb.png", rgb))
    assert (w, h, ctype) == (53, 37, 2)
    np.testing.assert_array_equal(pixels, rgb)
    grey = rgb[..., 0]
    assert read_png(write_png(tmp_path / "grey.png", grey))[2] == 0
    # and an independent decoder agrees
    np.testing.assert_array_equal(np.asarray(o3d.io.read_image(str(tmp_path / "rgb.png"))), rgb)
    with pytest.raises(ValueError, match="uint8"):
        write_png(tmp_path / "x.png", rgb.astype(np.float32))
    with pytest.raises(ValueError, match="shape"):
        write_png(tmp_path / "x.png", np.zeros((4, 4, 4), np.uint8))


def test_overlays() -> None:
    snap = Snapshot(np.zeros((60, 80), np.uint8))
    snap.box(10, 10, 30, 20, (255, 0, 0), thickness=1).text(40, 30, "A1", (0, 255, 0), scale=1)
    img = snap.image
    assert (img[10, 10:31] == (255, 0, 0)).all() and (img[20, 10:31] == (255, 0, 0)).all()
    assert (img[15, 15] == 0).all()  # outline only
    assert ((img[30:37, 40:49] == (0, 255, 0)).all(axis=-1)).sum() > 10
    snap.box(-50, -50, 500, 500).text(-5, -5, "clipped").text(1000, 1000, "off")  # no error
    depth = np.linspace(0.5, 2.0, 80 * 60, dtype=np.float32).reshape(60, 80)
    depth[0, 0] = np.nan
    d = Snapshot(depth).image
    assert d.shape == (60, 80, 3) and (d[0, 0] == 0).all() and not (d[0, 0] == d[59, 79]).all()
    uv = project_points(np.array([[0.0, 0.0, 1.0], [0.1, -0.1, 2.0], [0.0, 0.0, -1.0]]), INTRINSICS)
    np.testing.assert_allclose(uv[:2], [[INTRINSICS.cx, INTRINSICS.cy], [INTRINSICS.cx + 29, INTRINSICS.cy - 29]])
    assert np.isnan(uv[2]).all()


def test_snapshot_of_a_capture_with_clusters(table_scene: TableScene, tmp_path: Path) -> None:
    frame = table_scene.capture(DepthNoise.kinect_v1(), seed=1)
    world = voxel_downsample(transform_cloud(depth_to_cloud(frame.depth, INTRINSICS), frame.camera_pose), 0.005)
    top = horizontal_planes(world, distance=0.008, min_inliers=500, max_planes=2)[0]
    clusters = euclidean_clusters(points_above(world, top, min_height=0.01), tolerance=0.02)
    out = save_snapshot(
        tmp_path / "snap.png",
        frame.rgb,
        INTRINSICS,
        clusters,
        pose=frame.camera_pose.inverse(),
        labels=["box A", "box B"],
        title="table top",
    )
    w, h, ctype, pixels = read_png(out)
    assert (w, h, ctype) == (640, 480, 2)
    for i in range(len(clusters)):
        assert (pixels == PALETTE[i]).all(axis=-1).sum() > 100  # points and boxes drawn
    assert out.stat().st_size > 1000
