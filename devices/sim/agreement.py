"""Does the world model agree with the simulator? Ground truth, for tests and benchmarks only.

After a fault (:mod:`devices.sim.faults`) the robot must either have recovered or reported a
typed failure, and in both cases its world model must still say what is true of the things it
claims to know: :func:`disagreements` lists every claim the simulator contradicts —

- what the robot holds: the world model has a part in a gripper exactly when the simulated
  gripper holds a loaded part;
- what is in the kit: each compartment holds as many parts in the world model as loaded parts
  really lie in it;
- where perceived parts are: every part the robot perceived on a pallet (``skiros:fromPerception``)
  has a loaded part within ``tolerance`` (horizontally) of where the world model puts it.

What the world model does not claim (a part it never saw, one knocked off the pallet after it was
last seen and not yet looked for) is no disagreement. Skills never call this.
"""

from __future__ import annotations

import math
from typing import Any

from devices.sim.pallet_load import on_pallet, part_inside, true_part_pose
from devices.sim.world import COMPARTMENT, FROM_PERCEPTION, PART
from skiros.world import namespaces as ns

GRIPPER = ns.SKIROS + "Gripper"
PALLET = "http://skiros.dev/ontology/kitting.owl#Pallet"
#: how far (m, horizontally) a perceived part may be from the real one and still be it
TOLERANCE = 0.05
#: how far (m) a part may stick out of a compartment and still be in it
KIT_TOLERANCE = 0.02


def _parts_in(wm: Any, element: str) -> list[str]:
    return [c for c in wm.children_of(element) if wm.is_a(c, PART)]


def disagreements(sim: Any, wm: Any, *, tolerance: float = TOLERANCE) -> list[str]:
    """What the world model ``wm`` claims that the simulated robot ``sim`` contradicts (empty: they agree)."""
    world, parts = sim.world, [p for p in sim.pallet_parts if not p.removed]
    found: list[str] = []
    held_true = sim.gripper.held_bodies() & {p.body for p in parts}
    held_claimed = [p for g in wm.instances_of(GRIPPER) for p in _parts_in(wm, g)]
    if held_claimed and not held_true:
        found.append(
            f"the world model has {', '.join(map(wm.ns.compact, held_claimed))} in the gripper; it holds nothing"
        )
    elif held_true and not held_claimed:
        name = next(p.name for p in parts if p.body in held_true)
        found.append(f"the gripper holds {name}; the world model has nothing in it")
    for compartment in sorted(wm.instances_of(COMPARTMENT)):
        if not all(isinstance(wm.property(compartment, k), int | float) for k in (ns.SIZE_X, ns.SIZE_Y, ns.SIZE_Z)):
            continue
        claimed = len(_parts_in(wm, compartment))
        true = sum(1 for p in parts if part_inside(world, p, compartment, tolerance=KIT_TOLERANCE))
        if claimed != true:
            found.append(f"{wm.ns.compact(compartment)} holds {true} parts; the world model says {claimed}")
    for pallet in sorted(wm.instances_of(PALLET)):
        there = on_pallet(world, parts, pallet)
        for element in _parts_in(wm, pallet):
            if wm.property(element, FROM_PERCEPTION) is not True:
                continue  # announced by a logistics system, not seen: no place claimed
            x, y, _ = wm.pose_of(element).position
            near = [math.dist((x, y), true_part_pose(world, p).position[:2]) for p in there]
            if not near or min(near) > tolerance:
                gap = f"the nearest is {min(near):.2f} m away" if near else "there is none on it"
                found.append(f"{wm.ns.compact(element)} is on {wm.ns.compact(pallet)} by the world model; {gap}")
    return found


__all__ = ["TOLERANCE", "disagreements"]
