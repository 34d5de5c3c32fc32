"""Grip faults: what happens to a part in the fingers, injected in the gripper and the arm.

- :class:`SlipOnce`: the first time the gripper holds a loaded part (:mod:`devices.sim.pallet_load`)
  and has lifted it 5 cm, the fingers open — the part drops back, as a grasp that slips does.
- :class:`StopCarryOnce`: the first time the gripper has carried a loaded part 30 cm (horizontally)
  from where it closed on it, the arm stops, as a protective stop does: the move fails with the
  part in the fingers.
- :class:`JamReleaseOnce`: the first time the gripper opens on a loaded part it has carried 30 cm
  (horizontally), the fingers stay where they are, as fingers do that a part has caught on: the
  opening fails as blocked, the part still between the pads.
"""

from __future__ import annotations

import math
from typing import Any


class _OnceWhileHolding:
    """A step listener that fires once, while the gripper holds a loaded part, when the part has
    moved far enough from where the gripper closed on it (``moved`` says)."""

    def __init__(self, sim: Any) -> None:
        self.sim, self.start, self.fired = sim, None, False

    def before_step(self, t: float) -> None:
        pass

    def after_step(self, t: float) -> None:
        if self.fired:
            return
        held = self.sim.gripper.held_bodies() & {p.body for p in self.sim.pallet_parts if not p.removed}
        if not held:
            self.start = None
            return
        position = self.sim.world.body_pose(min(held)).position
        if self.start is None:
            self.start = position
        elif self.moved(self.start, position):
            self.fire()
            self.fired = True

    def moved(self, start: Any, position: Any) -> bool:
        raise NotImplementedError

    def fire(self) -> None:
        raise NotImplementedError


class SlipOnce(_OnceWhileHolding):
    """Opens the gripper once, ``rise`` metres into the first lift of a loaded part."""

    def __init__(self, sim: Any, rise: float = 0.05) -> None:
        super().__init__(sim)
        self.rise = rise

    def moved(self, start: Any, position: Any) -> bool:
        return position[2] > start[2] + self.rise

    def fire(self) -> None:
        self.sim.gripper.open()


class StopCarryOnce(_OnceWhileHolding):
    """Stops the arm once, when a held loaded part has been carried ``distance`` metres
    (horizontally) from where the gripper closed on it."""

    def __init__(self, sim: Any, distance: float = 0.3) -> None:
        super().__init__(sim)
        self.distance = distance

    def moved(self, start: Any, position: Any) -> bool:
        return math.dist(position[:2], start[:2]) > self.distance

    def fire(self) -> None:
        self.sim.arm.stop()


class JamReleaseOnce(StopCarryOnce):
    """Once a held loaded part has been carried ``distance`` metres, the next opening of the
    gripper is held still until it ends (the gripper's own stall check calls it blocked)."""

    def __init__(self, sim: Any, distance: float = 0.3) -> None:
        super().__init__(sim, distance)
        self.armed = self.jammed = False

    def after_step(self, t: float) -> None:
        if not self.fired:
            super().after_step(t)
        elif self.armed and self.sim.gripper.opening():
            self.sim.gripper.hold_fingers()
            self.jammed = True
        elif self.jammed:  # the jammed opening has ended
            self.armed = False

    def fire(self) -> None:
        self.armed = True


__all__ = ["JamReleaseOnce", "SlipOnce", "StopCarryOnce"]
