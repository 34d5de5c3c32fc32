"""Where a robot believes its camera is, against where it is: hand-eye calibration error and jitter.

A real eye-in-hand camera's pose comes from the arm's forward kinematics and a hand-eye
calibration, and neither is exact: a calibration is typically off by a few millimetres and a few
tenths of a degree (Tsai-Lenz and its successors report 1-3 mm and 0.1-0.5° on industrial arms),
constantly for a whole session, and each capture adds a little more (joint-encoder resolution,
the image and joint-state stamps not quite matching, the arm still settling). :class:`PoseNoise`
models both: a **calibration** error drawn once per camera, and a **jitter** drawn per capture; the
camera renders from the true pose and reports ``truth · calibration · jitter`` as the frame's
``camera_pose``, which is all perception gets.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from skiros.world.pose import Pose


def _small_pose(rng: np.random.Generator, sigma_m: float, sigma_rad: float) -> Pose:
    """A pose with each translation component ~ N(0, σ_m²) and a rotation vector ~ N(0, σ_rad²) per axis."""
    t = rng.normal(0.0, sigma_m, 3) if sigma_m > 0 else np.zeros(3)
    rv = rng.normal(0.0, sigma_rad, 3) if sigma_rad > 0 else np.zeros(3)
    angle = float(np.linalg.norm(rv))
    if angle < 1e-12:
        q = (0.0, 0.0, 0.0, 1.0)
    else:
        axis = rv / angle
        s = math.sin(angle / 2.0)
        q = (float(axis[0] * s), float(axis[1] * s), float(axis[2] * s), math.cos(angle / 2.0))
    return Pose((float(t[0]), float(t[1]), float(t[2])), q)


@dataclass(frozen=True)
class PoseNoise:
    """σ per axis of the calibration error (fixed per camera) and of the per-capture jitter (m, rad)."""

    calibration_m: float = 0.002
    calibration_rad: float = math.radians(0.3)
    jitter_m: float = 0.0005
    jitter_rad: float = math.radians(0.1)

    def __post_init__(self) -> None:
        for name in ("calibration_m", "calibration_rad", "jitter_m", "jitter_rad"):
            value = getattr(self, name)
            if not math.isfinite(value) or value < 0:
                raise ValueError(f"PoseNoise.{name} must be a finite σ ≥ 0, got {value}")

    def calibration_error(self, rng: np.random.Generator) -> Pose:
        """One camera's calibration error (applied in the camera's own frame)."""
        return _small_pose(rng, self.calibration_m, self.calibration_rad)

    def belief(self, truth: Pose, calibration: Pose, rng: np.random.Generator) -> Pose:
        """The pose the robot believes a capture was taken from."""
        return truth * calibration * _small_pose(rng, self.jitter_m, self.jitter_rad)


__all__ = ["PoseNoise"]
