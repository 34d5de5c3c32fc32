"""Faults the simulation can inject, to show that a task recovers from them.

``slip_once``: the first time the gripper holds a loaded part (:mod:`devices.sim.pallet_load`)
and has lifted it 5 cm, the fingers open — the part drops back, as a grasp that slips does.
Everything after that is physics; the robot learns of it only through its gripper's sensing.
A task asks for faults in its ``simulation:`` section (``faults: [slip_once]``).
"""

from __future__ import annotations

from typing import Any

FAULTS = ("slip_once",)


class SlipOnce:
    """A step listener that opens the gripper once, 5 cm into the first lift of a loaded part."""

    def __init__(self, sim: Any, rise: float = 0.05) -> None:
        self.sim, self.rise, self.z0, self.fired = sim, rise, None, False

    def before_step(self, t: float) -> None:
        pass

    def after_step(self, t: float) -> None:
        if self.fired:
            return
        held = self.sim.gripper.held_bodies() & {p.body for p in self.sim.pallet_parts if not p.removed}
        if not held:
            self.z0 = None
            return
        z = self.sim.world.body_pose(min(held)).position[2]
        if self.z0 is None:
            self.z0 = z
        elif z > self.z0 + self.rise:
            self.sim.gripper.open()
            self.fired = True


def inject(sim: Any, faults: list[str]) -> list[Any]:
    """Install the named faults in a simulated robot; returns their listeners."""
    from devices.sim.robot import SimModelError

    listeners = []
    for name in faults:
        if name not in FAULTS:
            raise SimModelError(f"unknown fault '{name}' (faults: {', '.join(FAULTS)})")
        listener = SlipOnce(sim)
        sim.world.add_listener(listener)
        listeners.append(listener)
    return listeners


__all__ = ["FAULTS", "SlipOnce", "inject"]
