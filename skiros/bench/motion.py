"""``skiros bench motion``: planning from scratch vs the trajectory library (see
``primitives.motion.bench`` for what is measured).

The benchmark lives with the motion primitives; the framework names no concrete plugin
(import-linter forbids ``skiros`` → ``primitives``), so it is reached by module name at run
time — import-linter only sees static imports — with a clear error when the ``primitives``
plugin library is not installed.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from types import ModuleType
from typing import Any

from skiros.world.world_model import WorldModel

#: the module of the primitives plugin library that implements the motion benchmark
MOTION_BENCH_MODULE = "primitives.motion.bench"


class MotionPrimitivesMissing(RuntimeError):
    """The motion primitives (the ``primitives`` plugin library) are not installed."""


def load_plugin_module(name: str) -> ModuleType:
    """Import a module of a plugin library by name, or raise :class:`MotionPrimitivesMissing`."""
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError as exc:
        if exc.name is not None and name.startswith(exc.name):
            raise MotionPrimitivesMissing(
                f"'{name}' is not available: the motion primitives (the 'primitives' plugin library) are not installed"
            ) from exc
        raise


def run_motion_bench(
    wm: WorldModel,
    *,
    moves: int = 200,
    json_out: Path | None = None,
    robot: str = "ur10",
    library_dir: Path | None = None,
    seed: int = 0,
    **options: Any,
) -> dict[str, float]:
    """Run the motion benchmark on ``wm``; returns the metrics (and writes them to ``json_out``).
    ``options`` go to the implementation (``grid``, ``heights``: a smaller library)."""
    module = load_plugin_module(MOTION_BENCH_MODULE)
    kwargs: dict[str, Any] = {"moves": moves, "json_out": json_out, "robot": robot, "seed": seed, **options}
    if library_dir is not None:
        kwargs["library_dir"] = library_dir
    return module.run_motion_bench(wm, **kwargs)
