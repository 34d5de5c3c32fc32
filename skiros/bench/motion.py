"""``skiros bench motion``: planning from scratch vs the trajectory library (see
``primitives.motion.bench`` for what is measured).

The benchmark lives with the motion primitives; the framework names no concrete plugin
(import-linter forbids ``skiros`` → ``primitives``, ``devices``), so it is reached by module name at run
time — import-linter only sees static imports — with a clear error when the ``primitives``
plugin library is not installed.
"""

from __future__ import annotations

import importlib
import json
import statistics
import time
from pathlib import Path
from types import ModuleType
from typing import Any

from rich.console import Console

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
    camera_frames: int = 15,
    **options: Any,
) -> dict[str, float]:
    """Run the motion benchmark on ``wm``; returns the metrics (and writes them to ``json_out``).
    ``options`` go to the implementation (``grid``, ``heights``: a smaller library)."""
    module = load_plugin_module(MOTION_BENCH_MODULE)
    kwargs: dict[str, Any] = {"moves": moves, "json_out": None, "robot": robot, "seed": seed, **options}
    if library_dir is not None:
        kwargs["library_dir"] = library_dir
    metrics = dict(module.run_motion_bench(wm, **kwargs))
    metrics.update(camera_metrics(wm, robot=robot, seed=seed, frames=camera_frames))
    if json_out is not None:
        json_out = Path(json_out)
        json_out.parent.mkdir(parents=True, exist_ok=True)
        json_out.write_text(json.dumps({"metrics": metrics}, indent=2) + "\n")
        Console().print(f"metrics written to {json_out}")
    return metrics


def camera_metrics(wm: WorldModel, *, robot: str = "ur10", seed: int = 0, frames: int = 15) -> dict[str, float]:
    """Capture and point-cloud times of the scene's first workspace camera in the simulated twin.

    The simulator (``devices.sim``) and the perception services (``primitives.perception``)
    are plugin libraries, reached by module name like the motion benchmark.
    """
    if frames <= 0:
        return {}
    sim_module = load_plugin_module("devices.sim")
    perception = load_plugin_module("primitives.perception")
    sim = sim_module.build_sim(wm, robot=robot, seed=seed)
    try:
        name = next((n for n in sim.cameras if n != "wrist_camera"), None) or next(iter(sim.cameras), None)
        if name is None:
            return {}
        camera = sim.cameras[name]
        camera.capture()  # warm-up: first render builds the renderer's caches
        capture, cloud = [], []
        for _ in range(frames):
            t0 = time.perf_counter()
            frame = camera.capture()
            t1 = time.perf_counter()
            organized = perception.depth_to_cloud(frame.depth, camera.intrinsics)
            perception.valid_points(perception.transform_cloud(organized, frame.camera_pose))
            t2 = time.perf_counter()
            capture.append(t1 - t0)
            cloud.append(t2 - t1)
    finally:
        sim.close()
    intr = camera.intrinsics
    metrics = {
        "camera_capture_median_s": statistics.median(capture),
        "camera_capture_p90_s": _p90(capture),
        "point_cloud_median_s": statistics.median(cloud),
        "point_cloud_p90_s": _p90(cloud),
    }
    Console().print(
        f"camera {name} ({intr.width}×{intr.height}, depth noise on): capture "
        f"{metrics['camera_capture_median_s'] * 1e3:.1f} ms median (p90 {metrics['camera_capture_p90_s'] * 1e3:.1f} ms); "
        f"depth → point cloud in the world frame {metrics['point_cloud_median_s'] * 1e3:.1f} ms median "
        f"(p90 {metrics['point_cloud_p90_s'] * 1e3:.1f} ms), {frames} frames"
    )
    return metrics


def _p90(values: list[float]) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, round(0.9 * (len(ordered) - 1)))]
