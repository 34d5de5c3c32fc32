"""Camera faults: frames a real RGB-D driver sometimes delivers, injected in the cameras' output.

Each fault spoils one capture, the ``nth`` (default the second) of any of the robot's cameras,
counted from when it is installed; the other captures are the camera's own.

- :class:`BlackFrameOnce`: a frame of zeros — RGB black and depth 0 (the "no measurement" value
  of many depth drivers, not NaN), as an exposure or transfer failure gives.
- :class:`DroppedFrameOnce`: no frame at all — the capture raises ``TimeoutError`` after waiting,
  as a driver whose frame never arrived does.
- :class:`NanDepthOnce`: the RGB image is right, the depth is NaN everywhere (the projector off,
  the sensor saturated).

The perception above learns of it only from the frame (or from its absence).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from skiros.device.interfaces import RGBDFrame


class _SpoilNthCapture:
    """Wraps the ``capture`` of every camera of ``sim``; the ``nth`` capture (of any camera)
    goes through :meth:`spoil` instead of being returned as it is."""

    def __init__(self, sim: Any, nth: int = 2) -> None:
        self.sim, self.nth, self.count, self.fired = sim, nth, 0, False
        self.camera: str | None = None
        for camera in sim.cameras.values():
            camera.capture = self._wrap(camera, camera.capture)

    def _wrap(self, camera: Any, capture: Any) -> Any:
        def faulty_capture() -> RGBDFrame:
            self.count += 1
            if self.fired or self.count != self.nth:
                return capture()
            self.fired, self.camera = True, camera.name
            return self.spoil(camera, capture)

        return faulty_capture

    def spoil(self, camera: Any, capture: Any) -> RGBDFrame:
        raise NotImplementedError

    def before_step(self, t: float) -> None:
        pass

    def after_step(self, t: float) -> None:
        pass


class BlackFrameOnce(_SpoilNthCapture):
    """The ``nth`` capture is all zeros: RGB black, depth 0 m."""

    def spoil(self, camera: Any, capture: Any) -> RGBDFrame:
        frame = capture()
        frame.rgb = np.zeros_like(frame.rgb)
        frame.depth = np.zeros_like(frame.depth)
        frame.info = {**frame.info, "fault": "black_frame"}
        return frame


class DroppedFrameOnce(_SpoilNthCapture):
    """The ``nth`` capture never comes: ``TimeoutError``."""

    def spoil(self, camera: Any, capture: Any) -> RGBDFrame:
        raise TimeoutError(f"camera {camera.name}: no frame arrived within 1.0 s (frame dropped)")


class NanDepthOnce(_SpoilNthCapture):
    """The ``nth`` capture's depth is NaN everywhere (its RGB is the camera's)."""

    def spoil(self, camera: Any, capture: Any) -> RGBDFrame:
        frame = capture()
        frame.depth = np.full_like(frame.depth, np.nan)
        frame.info = {**frame.info, "fault": "nan_depth"}
        return frame


__all__ = ["BlackFrameOnce", "DroppedFrameOnce", "NanDepthOnce"]
