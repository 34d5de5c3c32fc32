"""Entry point of the ``devices`` plugin library: the PyBullet simulator backend.

It also offers the ``town`` backend: a generated town of seed 001 and a Husky-class robot
(:func:`devices.sim.town_sim.build_town_sim`, options :data:`TOWN_OPTIONS`).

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

_BAND = {"type": "array", "items": {"type": "number", "minimum": 0}, "minItems": 2, "maxItems": 2}
#: the mock tomato plant of ``simulation.plant`` (:func:`devices.sim.plant.add_mock_plant`; the names
#: are its ``PLANT_OPTIONS``, the values are checked again, with the scene, when the plant is built)
PLANT_OPTIONS: dict[str, Any] = {
    "title": "mock tomato plant",
    "type": "object",
    "properties": {
        "situation": {"type": ["string", "number"]},
        "realism": {"enum": ["clean", "realistic"]},
        "plant": {"type": "string", "minLength": 1},
        "trusses": {"type": "integer", "minimum": 1},
        "spacing": {"type": "number", "exclusiveMinimum": 0},
        "first_height": {"oneOf": [{"type": "number", "minimum": 0}, _BAND]},
        "tomatoes": {"type": "array", "items": {"type": "integer", "minimum": 1}, "minItems": 2, "maxItems": 2},
        "peduncle": {"type": "number", "minimum": 0},
        "neighbour_distance": {"type": "number", "exclusiveMinimum": 0},
        "leaves": {"type": "integer", "minimum": 0},
        "partial_leaves": {"type": "integer", "minimum": 0},
    },
    "additionalProperties": False,
}

#: the faults a ``simulation: faults:`` list may name (:data:`devices.sim.faults.FAULTS`, written here
#: so that loading the plugin imports no pybullet; a test keeps the two lists equal)
FAULT_NAMES = (
    "black_frame_once",
    "dropped_frame_once",
    "nan_depth_once",
    "arm_silent_once",
    "tracking_error_once",
    "skill_exception_once",
    "slip_once",
    "stop_carry_once",
    "jam_release_once",
    "missed_grasp_once",
    "part_knocked_off_once",
    "obstacle_on_path_once",
)

#: the options of a ``simulation:`` section with the pybullet backend (JSON schema 2020-12)
PYBULLET_OPTIONS: dict[str, Any] = {
    "title": "pybullet simulation",
    "type": "object",
    "properties": {
        "robot": {"type": "string", "minLength": 1},
        "grasp_mode": {"enum": ["friction", "weld"]},
        "cameras": {"type": "boolean"},
        "plant": PLANT_OPTIONS,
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
        "faults": {"type": "array", "items": {"enum": list(FAULT_NAMES)}},
    },
    "additionalProperties": False,
}


#: the options of a ``simulation:`` section with the ``town`` backend (JSON schema 2020-12)
TOWN_OPTIONS: dict[str, Any] = {
    "title": "town simulation",
    "type": "object",
    "properties": {
        "split": {"enum": ["train", "test"]},
        "town": {"type": "integer", "minimum": 0, "maximum": 9999},
        "start": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3},
        "ladar_channels": {"type": "integer", "minimum": 2, "maximum": 64},
        "ladar_azimuths": {"type": "integer", "minimum": 36, "maximum": 2880},
        "camera_width": {"type": "integer", "minimum": 32, "maximum": 1280},
        "camera_height": {"type": "integer", "minimum": 24, "maximum": 960},
        "base_speed": {"type": "number", "exclusiveMinimum": 0, "maximum": 3},
    },
    "additionalProperties": False,
}


def build_town(wm: WorldModel, *, seed: int, **options: Any) -> Simulation:
    """The town simulation of ``wm``'s robot (:func:`devices.sim.town_sim.build_town_sim`)."""
    from devices.sim.town_sim import build_town_sim

    return build_town_sim(wm, seed=seed, **options)


def build_pybullet(wm: WorldModel, *, seed: int, **options: Any) -> Simulation:
    """The PyBullet simulation of ``wm``: ``robot`` (default: the arm element's model) and the
    other options go to :func:`devices.sim.build_sim`."""
    from devices.sim import build_sim

    robot = options.pop("robot", None)
    return build_sim(wm, robot, seed=seed, **options)


#: the options of a ``simulation:`` section with the ``hall`` backend: several robots in one world
HALL_OPTIONS: dict[str, Any] = {
    "title": "fleet hall simulation",
    "type": "object",
    "properties": {k: PYBULLET_OPTIONS["properties"][k] for k in ("robot", "grasp_mode", "cameras", "pallet_load")},
    "additionalProperties": False,
}


def build_hall(wm: WorldModel, *, seed: int, **options: Any) -> Simulation:
    """Every robot of ``wm`` in one PyBullet world (:func:`devices.sim.hall.build_hall_sim`)."""
    from devices.sim.hall import build_hall_sim

    return build_hall_sim(wm, options.pop("robot", "ur10"), seed=seed, **options)


@hookimpl
def skiros_mesh_dirs() -> list[Path]:
    """The stand-in part meshes (``skiros:meshUri "parts/alternator.obj"``), without importing pybullet."""
    return [Path(__file__).resolve().parent / "sim" / "models"]


#: the options of a ``simulation:`` section with the tabletop backend (seed 004)
TABLETOP_OPTIONS: dict[str, Any] = {
    "title": "tabletop simulation",
    "type": "object",
    "properties": {"robot": {"enum": ["ur10", "panda"]}},
    "additionalProperties": False,
}


def build_tabletop(wm: WorldModel, *, seed: int, **options: Any) -> Simulation:
    """Seed 004's tabletop (:class:`devices.sim.tabletop.TabletopSimulation`): six objects drawn
    at random by ``seed`` — the scene's world model holds only the robot; it learns the rest
    from its cameras — and the robot's physics sandbox for its twin."""
    from devices.sim.tabletop import TabletopSimulation

    return TabletopSimulation(seed, robot=str(options.get("robot", "ur10")))


@hookimpl
def skiros_simulators() -> dict[str, SimulatorFactory]:
    return {
        "pybullet": SimulatorFactory(
            build_pybullet, PYBULLET_OPTIONS, "PyBullet in DIRECT mode: the digital twin of the scene and the robot"
        ),
        "tabletop": SimulatorFactory(
            build_tabletop,
            TABLETOP_OPTIONS,
            "seed 004's tabletop in PyBullet: objects drawn by the seed, true physics, and the robot's own sandbox",
        ),
        "hall": SimulatorFactory(
            build_hall,
            HALL_OPTIONS,
            "PyBullet in DIRECT mode: every robot of the scene in one world (a fleet hall), its devices split per robot",
        ),
        "town": SimulatorFactory(
            build_town,
            TOWN_OPTIONS,
            "PyBullet in DIRECT mode: a generated town (seed 001) and a Husky-class base with a LADAR, a laser and a camera",
        ),
    }
