"""What a simulator gives the framework, and how a plugin offers one.

A :class:`Simulation` is a simulated robot and its world: the clock that drives the skill
manager's ticks (advancing it steps the physics), the devices the primitives drive, what the
trace records about it (:meth:`Simulation.info`), and :meth:`Simulation.close`. A list of
devices alone cannot be that: the clock must reach the skill manager.

A simulation of several robots in one world may split its devices per robot with a method
``robot_devices() -> Mapping[str, DeviceManager]`` (robot name → its devices): a served simulation
(``skiros sim serve``) then names each robot's devices under its own key; without it, all devices
are the task's robot's.

A plugin offers simulators under backend names through the ``skiros_simulators`` hook
(``{"pybullet": SimulatorFactory(...)}``); a task file picks one with
``simulation: {backend: pybullet, ...}``. The framework knows only this protocol.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

from skiros.core.clock import SimClock
from skiros.device.manager import DeviceManager

if TYPE_CHECKING:
    from skiros.world.world_model import WorldModel


class Simulation(Protocol):
    """A simulated robot and its world, as the task layer uses it."""

    @property
    def clock(self) -> SimClock:
        """The simulated clock: the skill manager ticks on it, and advancing it steps the simulation."""
        ...

    @property
    def devices(self) -> DeviceManager:
        """The simulated devices, for the primitives."""
        ...

    def info(self) -> dict[str, Any]:
        """What is simulated, for the trace's ``simulation`` field (JSON values: robot, seed...)."""
        ...

    def close(self) -> None:
        """Release the simulation (idempotent)."""
        ...


class SimulationBuilder(Protocol):
    """``build(wm, seed=..., **options)``: the simulation of a world model's scene and robot."""

    def __call__(self, wm: WorldModel, *, seed: int, **options: Any) -> Simulation: ...


@dataclass(frozen=True)
class SimulatorFactory:
    """A simulator backend: how to build a simulation and which options it takes.

    ``options`` is the JSON schema (2020-12) of the options a task file's ``simulation:``
    section may give beside ``backend`` and ``seed`` (an object schema, checked before
    ``build`` is called, errors at the option's line). ``build`` raises ``ValueError``,
    ``KeyError``, ``OSError`` or ``RuntimeError`` for a scene or option it cannot simulate.
    """

    build: SimulationBuilder
    options: Mapping[str, Any] = field(default_factory=lambda: {"type": "object"})
    description: str = ""
