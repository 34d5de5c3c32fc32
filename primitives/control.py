"""Gripper, base and camera primitives: thin pass-throughs to the devices of those kinds.

A skill asks ``ctx.primitives.get("gripper_control")`` / ``get("base_control")`` /
``get("camera_capture")`` and names the
device by its world-model element's local name (``gripper``, ``mobile_base``); with one
device of the kind the name may be left out.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from skiros.device.interfaces import (
    CameraIntrinsics,
    Gripper,
    MobileBase,
    Motion,
    Operator,
    OperatorReport,
    RGBDCamera,
    RGBDFrame,
)
from skiros.primitive.feed import OperatorExchange
from skiros.primitive.manager import Primitive, PrimitiveError
from skiros.world.pose import Pose


class DevicePrimitive(Primitive):
    """A primitive over the devices of one kind (``kind``, ``interface``), found by name."""

    kind = ""
    interface: type = object

    def device(self, name: str | None = None) -> Any:  # a Gripper, a MobileBase, a camera...
        """The device of this kind named ``name`` (the element's local name), else the only one."""
        found = [d for d in self.devices.of_kind(self.kind) if isinstance(d, self.interface)]
        for device in found:
            if name is not None and device.name == name:
                return device
        if len(found) == 1:
            return found[0]
        raise PrimitiveError(
            f"primitive '{self.name}': the robot has {len(found)} {self.kind} devices, none named {name!r}"
        )


class GripperControl(DevicePrimitive):
    """Open and close a gripper, read what it senses."""

    name = "gripper_control"
    kind = "gripper"
    interface = Gripper

    def open(self, name: str | None = None, width: float | None = None) -> Motion:
        return self.device(name).open(width)

    def close(self, name: str | None = None, force: float = 40.0) -> Motion:
        return self.device(name).close(force)

    def sensing(self, name: str | None = None) -> tuple[bool, float]:
        """(grasp detected, finger width in metres)."""
        device = self.device(name)
        return bool(device.grasp_detected()), float(device.width())


class BaseControl(DevicePrimitive):
    """Drive a mobile base to a pose; read its measured pose."""

    name = "base_control"
    kind = "base"
    interface = MobileBase

    def go_to(self, pose: Pose, name: str | None = None) -> Motion:
        return self.device(name).go_to(pose)

    def pose(self, name: str | None = None) -> Pose:
        return self.device(name).pose()

    def stop(self, name: str | None = None) -> None:
        self.device(name).stop()


class CameraCapture(DevicePrimitive):
    """Capture an RGB-D frame (RGB, metric depth, the optical frame's world pose) from a camera."""

    name = "camera_capture"
    kind = "camera"
    interface = RGBDCamera

    def capture(self, name: str | None = None) -> RGBDFrame:
        device = self.device(name)
        frame = device.capture()
        if self.feed is not None and self.feed.watched:
            from primitives.perception.frame_feed import publish_frame

            publish_frame(self.feed, device.name, frame, device.intrinsics, caption="capture")
        return frame

    def intrinsics(self, name: str | None = None) -> CameraIntrinsics:
        return self.device(name).intrinsics

    def snapshot(
        self, name: str | None, path: str, *, boxes: Sequence[tuple[str, Any]] = (), title: str | None = None
    ) -> str:
        """Capture and write a PNG for humans: the RGB image with each (label, world points
        (N, 3)) of ``boxes`` projected, outlined and labelled. Returns the path written."""
        from primitives.perception.snapshot import save_snapshot

        device = self.device(name)
        frame = device.capture()
        labels = [label for label, _ in boxes]
        clusters = [points for _, points in boxes]
        out = save_snapshot(
            path, frame.rgb, device.intrinsics, clusters, pose=frame.camera_pose.inverse(), labels=labels, title=title
        )
        if self.feed is not None and self.feed.watched:
            from primitives.perception.frame_feed import publish_frame

            publish_frame(self.feed, device.name, frame, device.intrinsics, list(boxes), title or "snapshot")
        return str(out)


class OperatorDialog(DevicePrimitive):
    """Report to the operator and wait for the answer (``continue`` or ``abort``)."""

    name = "operator_dialog"
    kind = "operator"
    interface = Operator

    def ask(
        self, kind: str, message: str, *, element: str | None = None, position: tuple[float, float, float] | None = None
    ) -> str:
        operator = self.device(None)
        if self.feed is not None:
            self.feed.publish(OperatorExchange(kind, message, element, position, None, {"operator": operator.name}))
        answer = operator.ask(OperatorReport(kind, message, element, position))
        if self.feed is not None:
            self.feed.publish(OperatorExchange(kind, message, element, position, answer, {"operator": operator.name}))
        return answer

    def available(self) -> bool:
        return any(isinstance(d, Operator) for d in self.devices.of_kind(self.kind))


CONTROL_PRIMITIVES: tuple[type[Primitive], ...] = (GripperControl, BaseControl, CameraCapture, OperatorDialog)

__all__ = ["CONTROL_PRIMITIVES", "BaseControl", "CameraCapture", "DevicePrimitive", "GripperControl", "OperatorDialog"]
