"""A fresh pallet load for a simulation that has cleared its last one (the soak's next pallet).

In the lab a trolley brings the next pallet; in the simulation :func:`reload_pallet` puts new
parts of ``items`` on the pallet (:func:`devices.sim.pallet_load.load_pallet`, seeded by the
world's generator) and hands them to the ground truth and the simulated operator. The parts that
left the simulation (kitted and taken away, or removed as wrong parts) are forgotten, so that a
long run keeps no record of every part it ever saw. It does not write the world model: telling it
that a new pallet has come is the logistics system's job (the soak does it).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from devices.sim.pallet_load import LoadItem, TruthPart, load_pallet


def reload_pallet(sim: Any, pallet: str, items: Sequence[LoadItem]) -> list[TruthPart]:
    """Load ``items`` onto ``pallet`` of ``sim`` (a :class:`~devices.sim.SimRobot`); returns the new parts."""
    new = load_pallet(sim.world, pallet, items)
    sim.pallet_parts[:] = [p for p in sim.pallet_parts if not p.removed] + new
    if sim.operator is not None and hasattr(sim.operator, "parts"):
        sim.operator.parts[:] = list(sim.pallet_parts)
    return new


__all__ = ["reload_pallet"]
