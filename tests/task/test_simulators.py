"""Simulators are plugins: a task's ``simulation:`` section picks a backend among what the
``skiros_simulators`` hook offers; the framework uses only the Simulation protocol (clock,
devices, info, close). A fake backend (no physics, no PyBullet) shows the contract."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

import skills.plugin
from skiros.core.clock import SimClock
from skiros.device.manager import DeviceManager
from skiros.device.simulation import SimulatorFactory
from skiros.plugins import hookimpl, plugin_manager
from skiros.task import TaskFileError, TaskManager


class FakeSimulation:
    """A simulation without physics: a simulated clock and no devices."""

    def __init__(self, seed: int, speed: float) -> None:
        self.clock = SimClock()
        self.devices = DeviceManager()
        self.seed, self.speed = seed, speed
        self.closed = 0

    def info(self) -> dict[str, Any]:
        return {"backend": "fake", "seed": self.seed, "speed": self.speed}

    def close(self) -> None:
        self.closed += 1


class FakePlugin:
    def __init__(self) -> None:
        self.built: list[FakeSimulation] = []

    def build(self, wm: Any, *, seed: int, speed: float = 1.0) -> FakeSimulation:
        if speed > 10:
            raise ValueError(f"speed {speed} is faster than this fake can go")
        sim = FakeSimulation(seed, speed)
        self.built.append(sim)
        return sim

    @hookimpl
    def skiros_simulators(self) -> dict[str, SimulatorFactory]:
        options = {
            "type": "object",
            "properties": {"speed": {"type": "number", "exclusiveMinimum": 0}},
            "additionalProperties": False,
        }
        return {"fake": SimulatorFactory(self.build, options, "a clock and no devices")}


def _task(tmp_path: Path, simulation: str) -> Path:
    path = tmp_path / "fake.yaml"
    path.write_text(
        f'scene: sim_cell.ttl\nrobot: ":robot"\nsimulation: {simulation}\nrate: 10\n'
        "sequence:\n  - skill: common:Wait\n    params: {duration: 0.5}\n"
    )
    return path


@pytest.fixture
def fake() -> FakePlugin:
    return FakePlugin()


def test_a_task_runs_on_the_clock_of_the_backend_it_names(fake: FakePlugin, tmp_path: Path) -> None:
    pm = plugin_manager(entry_points=False, plugins=[skills.plugin, fake])
    tm, task = TaskManager.from_task_file(_task(tmp_path, "{backend: fake, speed: 2.5}"), seed=4, trace=False, pm=pm)
    started: list[dict[str, Any]] = []
    try:
        (sim,) = fake.built
        assert tm.simulation is sim and tm.clock is sim.clock
        report = tm.run(task, on_event=lambda e: started.append(e) if e["event"] == "task_start" else None)
        assert report.ok, report.failure
        assert sim.clock.now() == pytest.approx(0.5)  # the wait ran on the simulation's clock
        assert started[0]["simulation"] == {"backend": "fake", "seed": 4, "speed": 2.5}
    finally:
        tm.close()
    assert sim.closed == 1 and tm.simulation is None


def test_the_section_seed_wins_over_the_run_seed(fake: FakePlugin, tmp_path: Path) -> None:
    pm = plugin_manager(entry_points=False, plugins=[skills.plugin, fake])
    tm, _ = TaskManager.from_task_file(_task(tmp_path, "{backend: fake, seed: 9}"), seed=4, trace=False, pm=pm)
    tm.close()
    assert fake.built[0].seed == 9


@pytest.mark.parametrize(
    ("simulation", "words"),
    [
        ("{backend: fake, speed: 0}", "simulation.speed: must be > 0, got 0"),
        ("{backend: fake, warp: 1}", "simulation.warp: unknown key 'warp' in the fake simulation"),
        ("{backend: fake, seed: -1}", "simulation.seed: must be ≥ 0, got -1"),
        ("{backend: fake, speed: 20}", "simulation: cannot simulate the scene"),
        ("{backend: pybullet}", "no simulator backend 'pybullet' (known backends: fake)"),
    ],
)
def test_bad_sections_are_errors_at_the_simulation_line(
    fake: FakePlugin, tmp_path: Path, simulation: str, words: str
) -> None:
    pm = plugin_manager(entry_points=False, plugins=[skills.plugin, fake])
    with pytest.raises(TaskFileError) as info:
        TaskManager.from_task_file(_task(tmp_path, simulation), trace=False, pm=pm)
    assert words in str(info.value) and info.value.line == 3
    assert all(sim.closed == 0 for sim in fake.built) and len(fake.built) <= 1
