"""System test: the kitting lab in three processes — the world-model server (``skiros wm serve``), the
simulation, and the task (``skiros run tasks/kitting_lab.yaml --wm … --sim …``) — ends as it does in one.

The simulation is served from this test's process (``skiros.remote.sim_serve``, what ``skiros sim serve``
runs), so the test can score the run from the simulator's ground truth through ``devices.sim``'s scoring
API: only the simulator knows where the parts really are. The task runs in a process of its own.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from devices.sim.pallet_load import on_pallet, part_inside
from skiros.remote.sim_serve import ServedSimulation
from skiros.task.task_manager import TaskManager
from tests.remote.conftest import REPO, ServerProcess, simulation_served_here

KITTING_LAB = REPO / "tasks" / "kitting_lab.yaml"
COMPARTMENTS = [":compartment_a", ":compartment_b", ":compartment_c", ":compartment_d"]
RUN_TIMEOUT = 600.0


@pytest.fixture
def served_simulation(server: ServerProcess) -> Iterator[tuple[ServedSimulation, str]]:
    """The kitting lab's simulation, following the served world, served from this process (a thread)."""
    with simulation_served_here(KITTING_LAB, server.url, seed=1) as served:
        yield served


@pytest.fixture
def server(server_factory: Callable[..., ServerProcess]) -> ServerProcess:
    return server_factory("kitting_experiment.ttl", world="kitting_experiment")


def skill_ends(trace: Path) -> list[dict]:
    return [e for e in map(json.loads, trace.read_text().splitlines()) if e["event"] == "skill_end"]


def outcome(ends: list[dict]) -> list[tuple]:
    """What a run did, skill by skill, without its wall times and the replica-tagged ids."""
    return [(e["skill"], e["status"], e["failure"], e["tick"], e["sim_time"]) for e in ends]


@pytest.mark.slow
def test_the_kitting_lab_in_three_processes_ends_as_in_one(
    server: ServerProcess,
    served_simulation: tuple[ServedSimulation, str],
    client_factory: Callable,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    sim, sim_url = served_simulation
    monkeypatch.chdir(tmp_path)  # the trajectory library, part models and snapshot go to ./out
    trace = tmp_path / "distributed.jsonl"
    command = [sys.executable, "-m", "skiros", "run", str(KITTING_LAB), "--seed", "1"]
    command += ["--wm", server.url, "--sim", sim_url, "--trace", str(trace)]
    run = subprocess.run(
        command, cwd=tmp_path, capture_output=True, text=True, timeout=RUN_TIMEOUT, env={**os.environ, "COLUMNS": "300"}
    )
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    ends = skill_ends(trace)
    world, truth = sim.simulation.world, sim.simulation  # type: ignore[attr-defined]  # the PyBullet twin, for scoring
    right = [p for p in truth.pallet_parts if p.right]
    wrong = [p for p in truth.pallet_parts if not p.right]
    # every right part really lies in a compartment (ground truth), and the served world model says which
    assert len(right) == 3 and all(any(part_inside(world, p, c) for c in COMPARTMENTS) for p in right)
    wm = client_factory(server.url)
    kitted = [p for c in COMPARTMENTS for p in wm.children_of(c) if wm.is_a(p, "skiros:Part")]
    assert len(kitted) == 3 and all(wm.is_a(p, "kit:Alternator") for p in kitted)
    # the wrong part was reported (the simulated operator took it away), then the empty pallet
    reports = [e["params"]["kind"] for e in ends if e["skill"] == "ks:ReportToOperator" and e["status"] == "success"]
    assert "wrong_part" in reports and reports[-1] == "empty_pallet"
    assert [kind for kind, _ in truth.operator.removed] == ["wrong_part"] and all(p.removed for p in wrong)
    assert not on_pallet(world, truth.pallet_parts, ":pallet")
    assert wm.property(":pallet", "ks:reportedEmpty") is True
    # the same run as in one process: the same skills, outcomes, ticks and robot times
    local_trace = tmp_path / "in_process.jsonl"
    tm, task = TaskManager.from_task_file(KITTING_LAB, seed=1, trace=local_trace)
    try:
        report = tm.run(task)
    finally:
        tm.close()
    assert report.ok and outcome(skill_ends(local_trace)) == outcome(ends)
