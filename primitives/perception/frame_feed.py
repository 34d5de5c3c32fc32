"""Camera frames for whoever watches the robot: the RGB and depth images a primitive used, with
the overlays its snapshot PNGs draw, published to its :class:`~skiros.primitive.feed.PrimitiveFeed`.

Nothing is drawn or copied when nobody watches (``feed.watched``), so an unwatched run pays
one attribute test per capture.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from primitives.perception.snapshot import PALETTE, Snapshot
from skiros.device.interfaces import CameraIntrinsics, RGBDFrame
from skiros.primitive.feed import CameraImage, PrimitiveFeed


def publish_frame(
    feed: PrimitiveFeed | None,
    camera: str,
    frame: RGBDFrame,
    intrinsics: CameraIntrinsics,
    boxes: Sequence[tuple[str, np.ndarray]] = (),
    caption: str = "",
) -> None:
    """Publish ``frame``'s RGB and depth images with each (label, world points (N, 3)) of
    ``boxes`` projected, outlined and labelled (as :func:`~primitives.perception.snapshot.
    save_snapshot` draws them) and ``caption`` written in the corner."""
    if feed is None or not feed.watched:
        return
    to_optical = frame.camera_pose.inverse()
    intr = (intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy, intrinsics.width, intrinsics.height)
    pose = (*frame.camera_pose.position, *frame.camera_pose.orientation)
    for channel, image in (("rgb", frame.rgb), ("depth", frame.depth)):
        snap = Snapshot(image)
        for i, (label, points) in enumerate(boxes):
            if len(points):
                snap.cluster(points, intrinsics, pose=to_optical, color=PALETTE[i % len(PALETTE)], label=label)
        if caption:
            snap.text(4, 4, caption)
        feed.publish(CameraImage(camera, channel, snap.image, float(frame.stamp), caption, intr, pose))
