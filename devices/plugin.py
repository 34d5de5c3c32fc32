"""Entry point of the ``devices`` plugin library: the PyBullet simulator backend.

No ``skiros_devices`` hook is implemented: a simulation is more than devices — its
:class:`devices.sim.PhysicsClock` must drive the skill manager's ticks, which a device list
cannot hand over. The ``skiros_simulators`` hook offers the ``pybullet`` backend instead: a
task file's ``simulation:`` section (``backend: pybullet`` is the default) is checked against
:data:`PYBULLET_OPTIONS` and built with :func:`devices.sim.build_sim` (``sim.devices`` is the
DeviceManager, ``sim.clock`` the PhysicsClock). Python callers build one directly::

    from devices.sim import build_sim

    sim = build_sim(wm)

:mod:`devices.sim` (and PyBullet) is imported only when a simulation is built, so loading
the plugins stays cheap for commands that simulate nothing.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from skiros.device.simulation import Simulation, SimulatorFactory
from skiros.plugins import hookimpl

if TYPE_CHECKING:
    from skiros.world import WorldModel

#: the options of a ``simulation:`` section with the pybullet backend (JSON schema 2020-12)
PYBULLET_OPTIONS: dict[str, Any] = {
    "title": "pybullet simulation",
    "type": "object",
    "properties": {
        "robot": {"type": "string", "minLength": 1},
        "grasp_mode": {"enum": ["friction", "weld"]},
        "cameras": {"type": "boolean"},
        "plant": {"type": "object", "additionalProperties": {"type": ["string", "number"]}},
        "pallet_load": {
            "type": "array",
            "minItems": 1,
            "items": {
                "title": "pallet load",
                "type": "object",
                "properties": {
                    "template": {"type": "string", "minLength": 1},
                    "count": {"type": "integer", "minimum": 1},
                    "right": {"type": "boolean"},
                    "pallet": {"type": "string", "minLength": 1},
                },
                "required": ["template"],
                "additionalProperties": False,
            },
        },
        "operator": {"enum": ["auto", "console", "web"]},
        "faults": {"type": "array", "items": {"enum": ["slip_once"]}},
    },
    "additionalProperties": False,
}


def build_pybullet(wm: WorldModel, *, seed: int, **options: Any) -> Simulation:
    """The PyBullet simulation of ``wm``: ``robot`` (default: the arm element's model) and the
    other options go to :func:`devices.sim.build_sim`."""
    from devices.sim import build_sim

    robot = options.pop("robot", None)
    return build_sim(wm, robot, seed=seed, **options)


@hookimpl
def skiros_mesh_dirs() -> list[Path]:
    """The stand-in part meshes (``skiros:meshUri "parts/alternator.obj"``), without importing pybullet."""
    return [Path(__file__).resolve().parent / "sim" / "models"]


@hookimpl
def skiros_simulators() -> dict[str, SimulatorFactory]:
    return {
        "pybullet": SimulatorFactory(
            build_pybullet, PYBULLET_OPTIONS, "PyBullet in DIRECT mode: the digital twin of the scene and the robot"
        )
    }
