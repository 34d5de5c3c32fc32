"""NavigateByCommand end to end in a held-out town, judged by the independent evaluator.

The quick tests run one short command and plan the order of tasks/navigate_goal.yaml; the task
files and a command with an action constraint and a prediction are slow (``-m slow``)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from benchmarks.navigation import TEMPLATES, Scenario, _Setup, run_one, scenario
from skills.navigation import town_model as tm

ROOT = Path(__file__).resolve().parents[3]


def test_a_barrel_behind_the_car(nav_models) -> None:
    # test town 3: a car 14 m ahead of the robot, a barrel 7 m behind it and out of the camera's reach
    sc = Scenario(
        0, "Navigate quickly to a traffic barrel that is behind the car.", 3, (23.7, 2.9, 1.78), (("car", "car_3"),)
    )
    seen = {}

    def inspect(wm, sim) -> None:
        commands = wm.instances_of(tm.COMMAND)
        seen["state"] = wm.property(commands[-1], tm.P["commandState"])
        seen["hypotheses"] = wm.hypotheses.all()

    result = run_one(_Setup(Path(nav_models)), sc, "ours", inspect=inspect)
    assert result.success, result.message
    assert seen["state"] == "reached"
    assert result.distance > 10.0 and result.detections > 0
    assert seen["hypotheses"] and result.predictions >= 1  # buildings from walls, the barrel from the command


@pytest.mark.slow
def test_stay_right_of_the_car_with_a_predicted_barrel(nav_models) -> None:
    index = TEMPLATES.index(
        "Stay to the right of the car; navigate quickly to a traffic barrel that is behind the car."
    )
    result = run_one(_Setup(Path(nav_models)), scenario(index, TEMPLATES[index], seed=0), "ours")
    assert result.success, result.message
    assert result.predictions >= 1


def _skiros(*args: str, models: bool = True) -> str:
    """``skiros ARGS`` in the repository (the default models trained first when missing); its output."""
    if models and not (ROOT / "out" / "navigation" / "scene_classifier.npz").is_file():
        from benchmarks.navigation_training import train_models

        train_models(ROOT / "out" / "navigation")
    done = subprocess.run(
        [sys.executable, "-m", "skiros", *args], cwd=ROOT, capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    return done.stdout


@pytest.mark.slow
def test_the_task_file_runs(tmp_path) -> None:
    out = _skiros("run", "tasks/navigate_command.yaml", "--trace", str(tmp_path / "t.jsonl"))
    assert "navskills:NavigateByCommand" in out and "success" in out


def test_the_order_as_a_goal_is_planned() -> None:
    out = _skiros("plan", "tasks/navigate_goal.yaml", models=False)
    assert "navskills:FollowCommand" in out and "command=:order" in out


@pytest.mark.slow
def test_the_order_as_a_goal_is_reached() -> None:
    out = _skiros("run", "tasks/navigate_goal.yaml")
    assert ":order.nav:commandReached = true" in out


@pytest.mark.slow
def test_stay_around_the_barrel_passes_by_it(nav_models) -> None:
    """With every object known (the oracle map), "stay around the traffic barrel" goes by the barrel
    (a via point) before the building left of it, though the straight way misses the barrel by 10 m."""
    index = TEMPLATES.index(
        "Stay around the traffic barrel; navigate quickly to the building that is to the left of the traffic barrel."
    )
    result = run_one(_Setup(Path(nav_models)), scenario(index, TEMPLATES[index], seed=0), "oracle")
    assert result.success, result.message
