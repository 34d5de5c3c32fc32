"""Camera viewpoints around a plant: an optical frame (x right, y down, z forward) looking at a point."""

from __future__ import annotations

import math

import numpy as np

from skiros.world import WorldModel
from skiros.world.pose import Pose


def camera_looking_at(frame: Pose, eye: tuple[float, float, float], target: tuple[float, float, float]) -> Pose:
    """World pose of a camera at ``eye`` looking at ``target`` (both in ``frame``), image up = frame z."""
    e, t = np.asarray(eye, dtype=float), np.asarray(target, dtype=float)
    z = t - e
    if np.linalg.norm(z) < 1e-9:
        raise ValueError(f"camera_looking_at: eye {eye} and target {target} coincide")
    z /= np.linalg.norm(z)
    x = np.cross(z, (0.0, 0.0, 1.0))
    if np.linalg.norm(x) < 1e-9:
        raise ValueError(f"camera_looking_at: looking straight along the vertical from {eye}")
    x /= np.linalg.norm(x)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, np.cross(z, x), z, e
    return frame * Pose.from_matrix(m)


def facing_azimuth(wm: WorldModel, plant: str, arm: str) -> float:
    """Azimuth (plant frame, about z) of the arm's base seen from the stem: the robot's side."""
    x, y, _ = wm.pose_of(arm, plant).position
    if math.hypot(x, y) < 1e-6:
        raise ValueError(f"{wm.ns.compact(arm)} stands on the stem axis of {wm.ns.compact(plant)}")
    return math.atan2(y, x)
