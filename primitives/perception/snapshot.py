"""PNG snapshots of camera images with overlays, for humans (logs, reports, debugging).

Pure numpy + zlib: :func:`write_png` writes 8-bit RGB or grey PNGs (signature, IHDR, one zlib
IDAT, IEND; CRCs from ``zlib.crc32``), and :class:`Snapshot` draws on a copy of the image —
points projected back through the intrinsics, bounding rectangles, and labels in a built-in
3×5 pixel font — so perception can show what it found without matplotlib or a display.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from primitives.perception.clusters import Cluster
from skiros.device.interfaces import CameraIntrinsics
from skiros.world.pose import Pose

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

#: Distinct overlay colours (RGB), cycled per cluster.
PALETTE: tuple[tuple[int, int, int], ...] = (
    (230, 25, 75),
    (60, 180, 75),
    (255, 225, 25),
    (0, 130, 200),
    (245, 130, 48),
    (145, 30, 180),
    (70, 240, 240),
    (240, 50, 230),
)

# 3×5 glyphs, rows top to bottom, '1' = ink; lower case is drawn as upper case.
_GLYPHS: dict[str, str] = {
    "A": "010101111101101", "B": "110101110101110", "C": "011100100100011", "D": "110101101101110",
    "E": "111100110100111", "F": "111100110100100", "G": "011100101101011", "H": "101101111101101",
    "I": "111010010010111", "J": "001001001101010", "K": "101101110101101", "L": "100100100100111",
    "M": "101111111101101", "N": "110101101101101", "O": "010101101101010", "P": "110101110100100",
    "Q": "010101101110011", "R": "110101110101101", "S": "011100010001110", "T": "111010010010010",
    "U": "101101101101111", "V": "101101101101010", "W": "101101111111101", "X": "101101010101101",
    "Y": "101101010010010", "Z": "111001010100111", "0": "111101101101111", "1": "010110010010111",
    "2": "110001010100111", "3": "110001010001110", "4": "101101111001001", "5": "111100110001110",
    "6": "011100111101111", "7": "111001010010010", "8": "111101111101111", "9": "111101111001110",
    " ": "000000000000000", ".": "000000000000010", ":": "000010000010000", "-": "000000111000000",
    "_": "000000000000111", "/": "001001010100100", "#": "101111101111101", "=": "000111000111000",
    "%": "101001010100101", "(": "010100100100010", ")": "010001001001010", "?": "111001010000010",
}  # fmt: skip
_FONT = {c: np.array([int(b) for b in bits], dtype=bool).reshape(5, 3) for c, bits in _GLYPHS.items()}


def write_png(path: str | Path, image: np.ndarray) -> Path:
    """Write an (H, W, 3) RGB or (H, W) grey uint8 image as a PNG; returns the path."""
    img = np.asarray(image)
    if img.dtype != np.uint8:
        raise ValueError(f"PNG images must be uint8, got {img.dtype}")
    if img.ndim == 2:
        color_type = 0
    elif img.ndim == 3 and img.shape[2] == 3:
        color_type = 2
    else:
        raise ValueError(f"PNG images must be (H, W) or (H, W, 3), got shape {img.shape}")
    h, w = img.shape[:2]
    rows = np.ascontiguousarray(img).reshape(h, -1)
    raw = np.hstack([np.zeros((h, 1), dtype=np.uint8), rows]).tobytes()  # filter type 0 per row

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    ihdr = struct.pack(">IIBBBBB", w, h, 8, color_type, 0, 0, 0)
    out = Path(path)
    out.write_bytes(PNG_SIGNATURE + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))
    return out


def depth_image(depth: np.ndarray, near: float | None = None, far: float | None = None) -> np.ndarray:
    """An RGB rendering of a depth image: near is warm, far is cool, missing (NaN) is black."""
    d = np.asarray(depth, dtype=np.float64)
    finite = np.isfinite(d)
    if not finite.any():
        return np.zeros((*d.shape, 3), dtype=np.uint8)
    lo = float(np.min(d[finite])) if near is None else near
    hi = float(np.max(d[finite])) if far is None else far
    t = np.clip((np.where(finite, d, lo) - lo) / max(hi - lo, 1e-9), 0.0, 1.0)
    stops = np.array([[255, 60, 30], [255, 200, 40], [80, 220, 120], [40, 120, 230], [40, 30, 120]], dtype=np.float64)
    x = t * (len(stops) - 1)
    i = np.minimum(x.astype(int), len(stops) - 2)
    f = (x - i)[..., None]
    rgb = stops[i] * (1 - f) + stops[i + 1] * f
    rgb[~finite] = 0
    return rgb.astype(np.uint8)


def project_points(points: np.ndarray, intrinsics: CameraIntrinsics) -> np.ndarray:
    """Pixel coordinates (N, 2) of optical-frame points (N, 3) in front of the camera (NaN for
    the others)."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(pts[:, 2] > 1e-6, pts[:, 2], np.nan)
        return np.stack(
            [intrinsics.fx * pts[:, 0] / z + intrinsics.cx, intrinsics.fy * pts[:, 1] / z + intrinsics.cy], 1
        )


class Snapshot:
    """Overlays on a copy of an RGB (H, W, 3), grey (H, W) uint8 or depth (H, W) float image."""

    def __init__(self, image: np.ndarray) -> None:
        img = np.asarray(image)
        if img.ndim == 2 and img.dtype.kind == "f":
            img = depth_image(img)
        elif img.ndim == 2:
            img = np.repeat(img[..., None], 3, axis=2)
        if img.ndim != 3 or img.shape[2] < 3:
            raise ValueError(f"snapshot needs an (H, W, 3) or (H, W) image, got shape {img.shape}")
        self.image = np.ascontiguousarray(img[..., :3], dtype=np.uint8).copy()

    @property
    def height(self) -> int:
        return self.image.shape[0]

    @property
    def width(self) -> int:
        return self.image.shape[1]

    def points(self, uv: np.ndarray, color: Sequence[int] = PALETTE[0], *, radius: int = 0) -> Snapshot:
        """Mark pixels (N, 2) (u, v); NaN and out-of-image ones are skipped."""
        uv = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
        uv = uv[np.isfinite(uv).all(axis=1)]
        u = np.rint(uv[:, 0]).astype(int)
        v = np.rint(uv[:, 1]).astype(int)
        for du in range(-radius, radius + 1):
            for dv in range(-radius, radius + 1):
                uu, vv = u + du, v + dv
                ok = (uu >= 0) & (uu < self.width) & (vv >= 0) & (vv < self.height)
                self.image[vv[ok], uu[ok]] = color
        return self

    def box(
        self, u0: float, v0: float, u1: float, v1: float, color: Sequence[int] = PALETTE[0], *, thickness: int = 2
    ) -> Snapshot:
        """A rectangle outline between pixel corners (u0, v0) and (u1, v1), clipped to the image."""
        h, w = self.height, self.width
        a0, a1 = sorted((round(u0), round(u1)))
        b0, b1 = sorted((round(v0), round(v1)))
        a0, a1, b0, b1 = max(a0, 0), min(a1, w - 1), max(b0, 0), min(b1, h - 1)
        if a0 > a1 or b0 > b1:
            return self
        t = max(thickness, 1)
        self.image[b0 : min(b0 + t, b1 + 1), a0 : a1 + 1] = color
        self.image[max(b1 - t + 1, b0) : b1 + 1, a0 : a1 + 1] = color
        self.image[b0 : b1 + 1, a0 : min(a0 + t, a1 + 1)] = color
        self.image[b0 : b1 + 1, max(a1 - t + 1, a0) : a1 + 1] = color
        return self

    def text(
        self, u: float, v: float, label: str, color: Sequence[int] = (255, 255, 255), *, scale: int = 2
    ) -> Snapshot:
        """Write ``label`` with its top-left corner at (u, v) on a dark backing, in a 3×5 font."""
        s = max(int(scale), 1)
        chars = [_FONT.get(c.upper(), _FONT["?"]) for c in label]
        if not chars:
            return self
        mask = np.zeros((7, 4 * len(chars) + 1), dtype=bool)
        for i, glyph in enumerate(chars):
            mask[1:6, 1 + 4 * i : 4 + 4 * i] = glyph
        mask = np.kron(mask, np.ones((s, s), dtype=bool))
        u0, v0 = round(u), round(v)
        hh, ww = mask.shape
        # clip to the image
        a0, b0 = max(u0, 0), max(v0, 0)
        a1, b1 = min(u0 + ww, self.width), min(v0 + hh, self.height)
        if a0 >= a1 or b0 >= b1:
            return self
        region = self.image[b0:b1, a0:a1]
        sub = mask[b0 - v0 : b1 - v0, a0 - u0 : a1 - u0]
        region[:] = (region * 0.35).astype(np.uint8)
        region[sub] = color
        return self

    def cluster(
        self,
        points: np.ndarray | Cluster,
        intrinsics: CameraIntrinsics,
        *,
        pose: Pose | None = None,
        color: Sequence[int] = PALETTE[0],
        label: str | None = None,
    ) -> Snapshot:
        """Project a cluster's points (optical frame, or mapped into it by ``pose``, the pose of the
        points' frame in the optical frame) and draw them, their bounding rectangle and a label."""
        pts = points.points if isinstance(points, Cluster) else np.asarray(points, dtype=np.float64)
        if pose is not None:
            m = pose.as_matrix()
            pts = pts @ m[:3, :3].T + m[:3, 3]
        uv = project_points(pts, intrinsics)
        uv = uv[np.isfinite(uv).all(axis=1)]
        if len(uv) == 0:
            return self
        self.points(uv, color)
        (u0, v0), (u1, v1) = uv.min(axis=0), uv.max(axis=0)
        self.box(u0 - 2, v0 - 2, u1 + 2, v1 + 2, color)
        if label:
            self.text(u0 - 2, max(v0 - 18, 0), label, color)
        return self

    def save(self, path: str | Path) -> Path:
        return write_png(path, self.image)


def save_snapshot(
    path: str | Path,
    image: np.ndarray,
    intrinsics: CameraIntrinsics,
    clusters: Sequence[np.ndarray | Cluster] = (),
    *,
    pose: Pose | None = None,
    labels: Sequence[str] | None = None,
    title: str | None = None,
) -> Path:
    """Write ``image`` with each cluster projected, boxed and labelled (default labels ``#i``) to
    a PNG. ``pose`` maps the clusters' frame into the optical frame (e.g. ``frame.camera_pose
    .inverse()`` for world-frame clusters)."""
    snap = Snapshot(image)
    for i, c in enumerate(clusters):
        label = labels[i] if labels is not None and i < len(labels) else f"#{i}"
        snap.cluster(c, intrinsics, pose=pose, color=PALETTE[i % len(PALETTE)], label=label)
    if title:
        snap.text(4, 4, title)
    return snap.save(path)
