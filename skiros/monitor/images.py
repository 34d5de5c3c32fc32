"""The latest camera images of a run, kept as arrays and encoded to PNG when a page asks.

The primitive feed hands over each :class:`~skiros.primitive.feed.CameraImage` (overlays
drawn); :meth:`ImageStore.put` keeps a reference (no copy: the primitive drew on its own copy)
and returns the metadata the page gets (camera, channel, version, caption, stamp, size,
intrinsics, pose). :meth:`ImageStore.png` encodes the latest image of a camera's channel once
per version (Pillow, fast compression) for ``GET /api/image/CAMERA/CHANNEL.png``.
"""

from __future__ import annotations

import io
import threading
from dataclasses import dataclass
from typing import Any

import numpy as np

from skiros.primitive.feed import CameraImage


@dataclass
class _Kept:
    image: CameraImage
    version: int
    png: bytes | None = None


class ImageStore:
    """Latest image per (camera, channel), thread-safe."""

    def __init__(self) -> None:
        self._kept: dict[tuple[str, str], _Kept] = {}
        self._lock = threading.Lock()
        self._version = 0

    def put(self, image: CameraImage) -> dict[str, Any]:
        with self._lock:
            self._version += 1
            self._kept[(image.camera, image.channel)] = _Kept(image, self._version)
            version = self._version
        h, w = image.image.shape[:2]
        return {
            "camera": image.camera,
            "channel": image.channel,
            "version": version,
            "caption": image.caption,
            "stamp": image.stamp,
            "width": int(w),
            "height": int(h),
            "intrinsics": list(image.intrinsics) if image.intrinsics else None,
            "pose": list(image.pose) if image.pose else None,
        }

    def cameras(self) -> list[tuple[str, str]]:
        with self._lock:
            return sorted(self._kept)

    def png(self, camera: str, channel: str) -> bytes | None:
        """The PNG of the latest image (None if that camera's channel has none)."""
        with self._lock:
            kept = self._kept.get((camera, channel))
        if kept is None:
            return None
        if kept.png is None:
            from PIL import Image

            buffer = io.BytesIO()
            Image.fromarray(np.ascontiguousarray(kept.image.image, dtype=np.uint8)).save(
                buffer, format="PNG", compress_level=1
            )
            kept.png = buffer.getvalue()
        return kept.png
