"""``remote_kitting_wall_ratio``: the kitting lab distributed over three processes, against the same run in one.

Each distributed run starts a fresh world-model server (``skiros wm serve kitting_experiment.ttl``) and a
fresh simulation following it (``skiros sim serve tasks/kitting_lab.yaml --wm …``), then runs the task in
a third process (``skiros run tasks/kitting_lab.yaml --wm … --sim …``); each in-process run is
``skiros run tasks/kitting_lab.yaml``. All share one working folder, warmed by a first in-process run that
is not counted (it trains the part models and fills the trajectory library both kinds of run then read).
Runs alternate (in-process, distributed, …) so that the machine's load falls on both alike.

The figure compared is the run's wall time as its trace's ``task_end`` records it (the tick loop, from the
first tick to the last: not the processes' start-up); robot time (``sim_seconds``) and ticks are reported
beside it and must be equal in both kinds of run. The simulation's summary says where its time went
(physics, captures, encoding: its busy seconds; advances, captures, bytes of images sent).
"""

from __future__ import annotations

import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from benchmarks.remote import free_port, serving

REPO = Path(__file__).resolve().parents[1]
TASK = REPO / "tasks" / "kitting_lab.yaml"
SCENE = "kitting_experiment.ttl"
WORLD = "kitting_experiment"
RUN_TIMEOUT = 900.0
_SUMMARY = re.compile(
    r"stopped: (?P<sim>[\d.]+) s of simulated time in (?P<advances>\d+) advances; (?P<wall>[\d.]+) s wall, "
    r"(?P<busy>[\d.]+) s of it serving (?P<requests>\d+) requests \((?P<served>[^;]*); (?P<mb>[\d.]+) MB"
)


@dataclass(frozen=True)
class KittingRun:
    """One run of the kitting lab: its trace's end, and for a distributed run the simulation's summary."""

    distributed: bool
    wall_seconds: float
    sim_seconds: float
    ticks: int
    status: str
    server: dict[str, Any] | None = None


def run_task(folder: Path, seed: int, extra: list[str], trace: Path) -> dict[str, Any]:
    """``skiros run tasks/kitting_lab.yaml`` in ``folder``; the ``task_end`` event of its trace."""
    command = [sys.executable, "-m", "skiros", "run", str(TASK), "--seed", str(seed), "--trace", str(trace), *extra]
    run = subprocess.run(command, cwd=folder, capture_output=True, text=True, timeout=RUN_TIMEOUT, env=_env())
    if not trace.is_file():
        raise RuntimeError(
            f"the kitting run wrote no trace (exit {run.returncode}):\n{run.stdout[-2000:]}{run.stderr[-2000:]}"
        )
    end = json.loads(trace.read_text().splitlines()[-1])
    if end.get("event") != "task_end":
        raise RuntimeError(f"the kitting run's trace {trace} does not end with task_end")
    return end


def in_process(folder: Path, seed: int, number: int) -> KittingRun:
    end = run_task(folder, seed, [], folder / f"in_process_{number}.jsonl")
    return KittingRun(False, end["wall_seconds"], end["sim_seconds"], end["ticks"], end["status"])


def distributed(folder: Path, seed: int, number: int) -> KittingRun:
    wm_port, sim_port = free_port(), free_port()
    wm_url, sim_url = f"zenoh://127.0.0.1:{wm_port}/{WORLD}", f"zenoh://127.0.0.1:{sim_port}/{WORLD}"
    wm_serve = [sys.executable, "-m", "skiros", "wm", "serve", SCENE, "--listen", f"tcp/127.0.0.1:{wm_port}"]
    sim_serve = [sys.executable, "-m", "skiros", "sim", "serve", str(TASK), "--wm", wm_url, "--seed", str(seed)]
    sim_serve += ["--listen", f"tcp/127.0.0.1:{sim_port}"]
    with (
        serving(wm_serve, "serving world", "the world-model server", cwd=folder),
        serving(sim_serve, "serving the simulation", "the simulation", cwd=folder) as sim_lines,
    ):
        end = run_task(folder, seed, ["--wm", wm_url, "--sim", sim_url], folder / f"distributed_{number}.jsonl")
    summary = next((m for m in map(_SUMMARY.search, sim_lines) if m), None)
    server = None
    if summary is not None:
        server = {k: float(v) for k, v in summary.groupdict().items() if k != "served"}
        server["served"] = summary["served"]  # type: ignore[assignment]
    return KittingRun(True, end["wall_seconds"], end["sim_seconds"], end["ticks"], end["status"], server)


def bench_kitting(runs: int = 3, seed: int = 1, say: Any = print) -> dict[str, Any]:
    """``runs`` pairs of kitting runs (in-process, distributed) after one warm-up run; the ratios and the runs."""
    with tempfile.TemporaryDirectory(prefix="skiros-bench-kitting-") as tmp:
        folder = Path(tmp)
        say("kitting: a warm-up run in one process (part models, trajectory library)…")
        warm = in_process(folder, seed, 0)
        if warm.status != "success":
            raise RuntimeError(f"the kitting lab failed in one process: {warm.status}")
        pairs: list[tuple[KittingRun, KittingRun]] = []
        for number in range(1, runs + 1):
            say(f"kitting: run {number} of {runs}, in one process, then in three…")
            local = in_process(folder, seed, number)
            remote = distributed(folder, seed, number)
            pairs.append((local, remote))
    ratios = [remote.wall_seconds / local.wall_seconds for local, remote in pairs]
    same = all(
        (local.status, local.ticks, local.sim_seconds) == (remote.status, remote.ticks, remote.sim_seconds)
        for local, remote in pairs
    )
    return {
        "ratio": statistics.median(ratios),
        "ratios": ratios,
        "in_process_s": statistics.median(local.wall_seconds for local, _ in pairs),
        "distributed_s": statistics.median(remote.wall_seconds for _, remote in pairs),
        "sim_seconds": pairs[0][0].sim_seconds,
        "ticks": pairs[0][0].ticks,
        "same_outcome": same,
        "pairs": pairs,
    }


def _env() -> dict[str, str]:
    return {**os.environ, "COLUMNS": "200"}


__all__ = ["KittingRun", "bench_kitting", "distributed", "in_process"]
