"""``skiros bench faults``: every fault of the catalogue, injected from the task file into a real run,
is recovered or reported, never crashes or leaves the world model disagreeing with the simulator."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from benchmarks.faults import PLANNER_TIMEOUT, fault_names, run_one, tasks_of
from devices.sim.faults import CATALOGUE

KITTING = fault_names()
TRUSS = [f for f in fault_names() if "truss" in tasks_of(f)]


def test_every_fault_of_the_catalogue_and_the_planner_timeout_is_benched() -> None:
    assert fault_names() == [*CATALOGUE, PLANNER_TIMEOUT]
    assert tasks_of("slip_once") == ("kitting",) and tasks_of(PLANNER_TIMEOUT) == ("kitting", "truss")
    assert set(TRUSS) == {f for f in KITTING if f == PLANNER_TIMEOUT or not CATALOGUE[f].needs_parts}


@pytest.mark.slow
@pytest.mark.parametrize("fault", KITTING)
def test_a_fault_in_the_kitting_lab_is_recovered_or_reported_and_the_world_agrees(fault: str) -> None:
    run = run_one(fault, "kitting", 5)
    assert run.fired, f"{fault} never fired"
    assert run.outcome in ("recovered", "reported"), run.detail


@pytest.mark.slow
@pytest.mark.parametrize("fault", TRUSS)
def test_a_fault_in_the_truss_scan_is_recovered_or_reported(fault: str) -> None:
    run = run_one(fault, "truss", 2)
    assert run.fired, f"{fault} never fired"
    assert run.outcome in ("recovered", "reported"), run.detail


@pytest.mark.slow
def test_the_bench_writes_its_metrics(run, tmp_path: Path) -> None:
    out = tmp_path / "faults.json"
    code, text, err = run("bench", "faults", "--count", "2", "--faults", "dropped_frame_once", "--json", out)
    assert code == 0, err
    metrics = json.loads(out.read_text())["metrics"]
    names = {"faults_injected", "faults_recovered", "faults_reported", "faults_inconsistent", "faults_crashed"}
    assert names <= set(metrics)
    assert metrics["faults_injected"] == 2 and metrics["faults_recovered"] + metrics["faults_reported"] == 2
    assert "dropped_frame_once 2/2 on truss" in text and "recovered + reported = injected" in text
