"""System test: a seeded kitting run gives one outcome, whatever ran before it and however
loaded the machine is (issue 16: seed 126 of the bench gave three outcomes under load — OMPL's
sampling carried over from the runs before, library re-plans were bounded by the wall clock)."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from skiros.task.task_manager import TaskManager
from tests.skills.kitting.lab_task import write_lab_task

#: wall times a message quotes ("(12 ms)"): the only part of a step's outcome that may differ
WALL_MS = re.compile(r"\d+(\.\d+)? ms\b")


def _outcome(trace: Path) -> list[tuple]:
    """Every step's end as the run saw it: skill, status, the tick it ended on, its robot time
    and its message (without wall times), and what it changed in the world model."""
    ends = [e for e in map(json.loads, trace.read_text().splitlines()) if e["event"] == "skill_end"]
    return [
        (
            e["skill"],
            e["status"],
            e["tick"],
            e["sim_time"],
            WALL_MS.sub("# ms", e["message"]),
            json.dumps(e["changes"], sort_keys=True),
        )
        for e in ends
    ]


def _run(task_file: Path, trace: Path) -> list[tuple]:
    tm, task = TaskManager.from_task_file(task_file, seed=3, trace=trace)
    try:
        report = tm.run(task)
        assert report.ok, [(o[0], o[4]) for o in _outcome(trace) if o[1] != "success"][-5:]
    finally:
        tm.close()
    return _outcome(trace)


@pytest.mark.slow
def test_one_seeded_pallet_run_twice_has_one_outcome_also_beside_a_cpu_hog(
    tmp_path: Path,
) -> None:
    path = write_lab_task(
        tmp_path,
        [
            {"template": "kit:alternator_model", "count": 2},
            {"template": "kit:compressor_model", "count": 1, "right": False},
        ],
        max_cycles=10,
        snapshot=False,
    )
    first = _run(path, tmp_path / "first.jsonl")
    hog = subprocess.Popen([sys.executable, "-c", "while True: pass"])  # the second run on a busier machine
    try:
        second = _run(path, tmp_path / "second.jsonl")
    finally:
        hog.kill()
        hog.wait()
    kitted = [o for o in first if o[0] == "ks:PlacePart" and o[1] == "success"]
    assert len(kitted) == 2  # the run did something worth repeating
    assert len(first) == len(second)
    for a, b in zip(first, second, strict=True):
        assert a == b, f"the runs parted at {a[:5]} / {b[:5]}"
