"""The fault catalogue of the simulation: faults a task asks for by name, to show it recovers.

A task asks for faults in its ``simulation:`` section (``faults: [slip_once, black_frame_once]``;
the task-file schema lists the names :data:`FAULTS` accepts, a wrong one is refused at its line);
tests and benchmarks call :func:`inject`. Every fault is injected where a real robot would meet
it — in what a device returns or does, or in the physical scene — never in the world model; the
robot learns of it only through its sensing (frames, the gripper's width and force, the arm's
motion status) and either recovers (retry, re-plan, re-detect) or reports a typed failure.

======================  ====================================================================
name                    what happens (once per run)
======================  ====================================================================
``black_frame_once``    the second camera frame is all zeros (RGB and depth)
``dropped_frame_once``  the second camera frame never arrives (``TimeoutError``)
``nan_depth_once``      the second camera frame's depth is NaN everywhere
``arm_silent_once``     the second arm trajectory is swallowed: no motion, no answer
``tracking_error_once`` the arm's shoulder and elbow lose torque a third into a motion
``skill_exception_once`` the second arm trajectory raises ``RuntimeError`` in the driver
``slip_once``           the first lifted part slips out of the fingers 5 cm up
``stop_carry_once``     the arm stops 30 cm into carrying a part
``jam_release_once``    the fingers stick when they first let a carried part go
``missed_grasp_once``   the first part the fingers close on has slid out from between them
``part_knocked_off_once`` the first part the open gripper comes near falls off the pallet
``obstacle_on_path_once`` a box drops onto the first library route, ahead of the tool
======================  ====================================================================

The camera faults are in :mod:`devices.sim.camera_faults`, the arm's in
:mod:`devices.sim.arm_faults`, the grip faults in :mod:`devices.sim.grip_faults`, the scene's in
:mod:`devices.sim.scene_faults`. :func:`devices.sim.agreement.disagreements` checks afterwards that
the world model agrees with the simulator on what the robot holds and where the parts are.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from devices.sim.arm_faults import ArmSilentOnce, DriverErrorOnce, TrackingErrorOnce
from devices.sim.camera_faults import BlackFrameOnce, DroppedFrameOnce, NanDepthOnce
from devices.sim.grip_faults import JamReleaseOnce, SlipOnce, StopCarryOnce
from devices.sim.scene_faults import MissedGraspOnce, ObstacleOnPathOnce, PartKnockedOffOnce


@dataclass(frozen=True)
class Fault:
    """One fault of the catalogue: its ``name``, what installs it in a simulated robot, what it
    does, and whether it needs parts loaded on a pallet (the kitting task) to mean anything."""

    name: str
    install: Callable[[Any], Any]
    summary: str
    needs_parts: bool = False


CATALOGUE: dict[str, Fault] = {
    f.name: f
    for f in (
        Fault("black_frame_once", BlackFrameOnce, "the second camera frame is all zeros (RGB and depth)"),
        Fault("dropped_frame_once", DroppedFrameOnce, "the second camera frame never arrives"),
        Fault("nan_depth_once", NanDepthOnce, "the second camera frame's depth is NaN everywhere"),
        Fault("arm_silent_once", ArmSilentOnce, "the second arm trajectory is swallowed: no motion, no answer"),
        Fault("tracking_error_once", TrackingErrorOnce, "shoulder and elbow lose torque a third into a motion"),
        Fault("skill_exception_once", DriverErrorOnce, "the second arm trajectory raises RuntimeError in the driver"),
        Fault("slip_once", SlipOnce, "the first lifted part slips out of the fingers 5 cm up", True),
        Fault("stop_carry_once", StopCarryOnce, "the arm stops 30 cm into carrying a part", True),
        Fault("jam_release_once", JamReleaseOnce, "the fingers stick when they first let a carried part go", True),
        Fault("missed_grasp_once", MissedGraspOnce, "the first part the fingers close on has slid out of them", True),
        Fault("part_knocked_off_once", PartKnockedOffOnce, "the first part the gripper comes near falls off", True),
        Fault("obstacle_on_path_once", ObstacleOnPathOnce, "a box drops onto the first library route", True),
    )
}
#: the names a task file's ``simulation: faults:`` accepts
FAULTS = tuple(CATALOGUE)


def inject(sim: Any, faults: list[str]) -> list[Any]:
    """Install the named faults in a simulated robot; returns their listeners (each has ``fired``)."""
    from devices.sim.robot import SimModelError

    listeners = []
    for name in faults:
        if name not in CATALOGUE:
            raise SimModelError(f"unknown fault '{name}' (faults: {', '.join(FAULTS)})")
        listener = CATALOGUE[name].install(sim)
        sim.world.add_listener(listener)
        listeners.append(listener)
    return listeners


__all__ = [
    "CATALOGUE",
    "FAULTS",
    "Fault",
    "JamReleaseOnce",
    "SlipOnce",
    "StopCarryOnce",
    "inject",
]
