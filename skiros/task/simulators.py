"""A task's simulation: the backend its ``simulation:`` section names, among the plugins' simulators.

The framework knows no simulator: plugins offer them by name through the ``skiros_simulators``
hook (:class:`~skiros.device.simulation.SimulatorFactory`). A section
``simulation: {backend: pybullet, seed: 3, robot: ur10, ...}`` picks a backend (``pybullet``
when it names none, so older task files run unchanged), ``seed`` seeds it (else the run's
seed, else 0), and the other keys are the backend's options, checked against its schema
before anything is built: an unknown backend or option is a :class:`~skiros.task.yaml_document.TaskFileError` at its line.
"""

from __future__ import annotations

import jsonschema
import pluggy

from skiros.device.simulation import Simulation, SimulatorFactory
from skiros.task.task_file import Task
from skiros.task.task_schema import SIMULATION_KEYS, schema_error
from skiros.task.yaml_document import TaskFileError, key_path
from skiros.world import WorldModel

#: the backend of a ``simulation:`` section that names none
DEFAULT_BACKEND = "pybullet"


def offered_simulators(pm: pluggy.PluginManager) -> dict[str, SimulatorFactory]:
    """Every simulator backend the plugins offer, by name (of a name offered twice, the one
    pluggy calls first: the plugin registered last)."""
    found: dict[str, SimulatorFactory] = {}
    for offered in pm.hook.skiros_simulators():
        for name, factory in (offered or {}).items():
            found.setdefault(name, factory)
    return found


def build_simulation(
    wm: WorldModel, task: Task, offered: dict[str, SimulatorFactory], seed: int | None = None
) -> Simulation:
    """The simulation a task's ``simulation:`` section asks for, built from ``wm`` by the
    backend it names among ``offered`` (the plugins' simulators)."""
    options = dict(task.simulation or {})
    backend = str(options.pop("backend", DEFAULT_BACKEND))
    factory = offered.get(backend)
    if factory is None:
        line, where = task.locate("simulation.backend" if "simulation.backend" in task.lines else "simulation")
        known = ", ".join(sorted(offered)) or "none: no plugin offers a simulator (skiros_simulators hook)"
        raise TaskFileError(
            f"{where}: no simulator backend '{backend}' (known backends: {known})", _path(task), line, where
        )
    check_options(task, backend, factory)
    sim_seed = options.pop("seed", None)
    sim_seed = sim_seed if sim_seed is not None else (seed if seed is not None else 0)
    try:
        return factory.build(wm, seed=int(sim_seed), **options)
    except (OSError, RuntimeError, ValueError, KeyError) as exc:
        line, where = task.locate("simulation")
        raise TaskFileError(
            f"simulation: cannot simulate the scene {task.scene}: {exc}", _path(task), line, where
        ) from None


def check_options(task: Task, backend: str, factory: SimulatorFactory) -> None:
    """Check the ``simulation:`` section against the backend's options schema (and the
    framework's ``backend`` and ``seed``); the first error, at its line."""
    schema = dict(factory.options)
    schema["properties"] = {**SIMULATION_KEYS, **schema.get("properties", {})}
    schema.setdefault("title", f"{backend} simulation")
    errors = list(jsonschema.Draft202012Validator(schema).iter_errors(task.simulation or {}))
    if not errors:
        return
    doc = task.document
    if doc is not None:
        found = [schema_error(doc, e, ("simulation",)) for e in errors]
        raise min(found, key=lambda e: (e.line or 0, -len(e.key or "")))
    error = errors[0]
    where = key_path(("simulation", *error.absolute_path))
    raise TaskFileError(f"{where}: {error.message}", _path(task), None, where)


def _path(task: Task) -> str | None:
    return str(task.path) if task.path else None
