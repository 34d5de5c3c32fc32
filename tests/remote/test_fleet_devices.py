"""A served skill manager that drives a served simulation's devices: four processes on loopback — the
world-model server (``skiros wm serve``), the simulation following it (``skiros sim serve``'s code, in
a thread here so the test can score from the simulator's ground truth), the robot's skill manager
(``--sim``: the device proxies) and the task manager (``skiros run --wm … --remote-skills``, this
process). The arm grasps the box, the base carries it, the arm puts it on the dock table."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from devices.sim import scoring
from skiros.remote.sim_serve import ServedSimulation
from tests.remote.conftest import REPO, ServerProcess, simulation_served_here

pytestmark = [pytest.mark.slow, pytest.mark.timeout(300)]

SIM_MOVE_GRASP = REPO / "tasks" / "sim_move_grasp.yaml"


@pytest.fixture
def server(server_factory: Callable[..., ServerProcess]) -> ServerProcess:
    return server_factory("sim_cell.ttl", world="cell")


@pytest.fixture
def served_simulation(server: ServerProcess) -> Iterator[tuple[ServedSimulation, str]]:
    """The cell's simulation, following the served world, served from this process (a thread)."""
    with simulation_served_here(SIM_MOVE_GRASP, server.url) as served:
        yield served


def test_a_served_skill_manager_drives_the_devices_of_a_served_simulation(
    cli: Callable,
    server: ServerProcess,
    served_simulation: tuple[ServedSimulation, str],
    skill_worker,
    client_factory: Callable,
    tmp_path: Path,
) -> None:
    sim, sim_url = served_simulation
    worker = skill_worker(server.url, ":robot", "robot", "--sim", sim_url, "--task", str(SIM_MOVE_GRASP))
    assert f"the devices served at {sim_url}" in worker.output[-1]
    trace = tmp_path / "run.jsonl"
    code, out, err = cli("run", SIM_MOVE_GRASP, "--wm", server.url, "--remote-skills", "--trace", trace)
    assert code == 0, out + err + "\n".join(worker.output)
    assert "✓ success: 12 skill runs succeeded" in out
    # the box stands on the dock table: in the simulation (ground truth, to score) and in the served world
    truth = sim.simulation
    assert scoring.in_contact(truth.world, ":box", ":dock_table")  # type: ignore[attr-defined]
    wm = client_factory(server.url)
    true_box = scoring.true_pose(truth.world, ":box")  # type: ignore[attr-defined]
    assert wm.parent_of(":box") == wm.iri(":dock_table")
    assert wm.pose_of(":box").distance_to(true_box)[0] < 0.02
    assert truth.clock.now() > 5.0  # the skill manager drove the simulated clock through the motions
