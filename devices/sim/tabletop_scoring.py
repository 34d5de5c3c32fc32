"""Ground truth of the tabletop: the outcome predicates of the three tasks (scoring only).

Pure functions of poses and sizes, so that a benchmark scores the world (true poses from
:class:`devices.sim.tabletop.TabletopWorld`) and the robot's twin (its own simulated poses, to
score the image checker, Table 4.5) with the same definitions. No skill or primitive uses them.
"""

from __future__ import annotations

import numpy as np

from skiros.world.pose import Pose


def inside(obj: Pose, container: Pose, container_size: tuple[float, float, float], *, wall: float = 0.006) -> bool:
    """The object's centre within the container's inner footprint and below its rim."""
    local = np.asarray(container.inverse().transform_point(obj.position))
    half = np.asarray(container_size) / 2
    return bool(abs(local[0]) < half[0] - wall and abs(local[1]) < half[1] - wall and -half[2] < local[2] < half[2])


def resting_on(obj: Pose, obj_half_height: float, support: Pose, support_size: tuple[float, float, float]) -> bool:
    """The object's centre over the support's top face, at its half height above it (± 1.5 cm),
    and the support resting on a face (whichever of its axes is vertical)."""
    m = support.as_matrix()
    k = int(np.abs(m[2, :3]).argmax())
    if abs(m[2, k]) < 0.95:
        return False
    local = np.asarray(support.inverse().transform_point(obj.position))
    half = np.asarray(support_size) / 2
    sides = [i for i in range(3) if i != k]
    over = all(abs(local[i]) < half[i] for i in sides)
    height = abs(local[k] * np.sign(m[2, k]) - half[k] - obj_half_height) < 0.015
    return bool(over and height)


def upside_down(obj: Pose, *, cos_tolerance: float = 0.95) -> bool:
    """The object's +z (a cup's opening) points down."""
    return bool(float(obj.as_matrix()[2, 2]) < -cos_tolerance)


def flat(obj: Pose, *, cos_tolerance: float = 0.95) -> bool:
    """A cube resting on a face: one of its axes vertical."""
    return bool(np.abs(obj.as_matrix()[2, :3]).max() > cos_tolerance)


def task_success(
    task: str,
    moved: Pose,
    target: Pose,
    moved_size: tuple[float, float, float],
    target_size: tuple[float, float, float],
) -> bool:
    """The outcome predicate of ``task`` (banana, stack, cup) for poses and bounding-box sizes."""
    if task == "banana":
        return inside(moved, target, target_size)
    if task == "stack":
        half = float(np.abs(moved.as_matrix()[2, :3]) @ np.asarray(moved_size)) / 2
        return flat(moved) and resting_on(moved, half, target, target_size)
    if task == "cup":
        return upside_down(moved) and resting_on(moved, moved_size[2] / 2, target, target_size)
    raise KeyError(f"unknown task '{task}' (banana, stack, cup)")


__all__ = ["flat", "inside", "resting_on", "task_success", "upside_down"]
