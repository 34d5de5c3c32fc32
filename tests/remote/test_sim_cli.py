"""``skiros sim serve`` and ``skiros run --sim`` from the command line: a task driving a simulation in another process."""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
import yaml

from tests.remote.conftest import REPO, SimProcess, free_port

SIM_MOVE_GRASP = REPO / "tasks" / "sim_move_grasp.yaml"


@pytest.fixture(scope="module")
def cell() -> Iterator[SimProcess]:
    """``skiros sim serve tasks/sim_move_grasp.yaml`` in its own process, for the tests of this module."""
    sim = SimProcess(str(SIM_MOVE_GRASP), world="cell").start()
    yield sim  # type: ignore[misc]
    sim.stop()


def test_a_task_drives_a_simulation_served_by_another_process(cli: Callable, cell: SimProcess, tmp_path: Path) -> None:
    sim = cell
    trace = tmp_path / "run.jsonl"
    code, out, err = cli("run", SIM_MOVE_GRASP, "--sim", sim.url, "--trace", trace)
    assert code == 0, out + err
    assert "✓ success: 12 skill runs succeeded; 562 ticks, 11.220 s on the task clock" in out  # as in one process
    events = [json.loads(line) for line in trace.read_text().splitlines()]
    start, end = events[0], events[-1]
    assert start["simulation"] == {
        "robot": "ur10",
        "seed": 0,
        "grasp_mode": "friction",
        "served": sim.url,
        "robot_element": "robot",
    }
    assert end["sim_seconds"] == pytest.approx(11.22) and end["wall_seconds"] > 0  # robot time and wall time apart
    placed = [e for e in events if e["event"] == "skill_end" and e["skill"] == "common:OpenGripper"][-1]
    assert [":dock_table", "skiros:contain", ":box"] in placed["changes"]["added"]  # the task's own world changed


def test_a_task_of_another_scene_is_refused(cli: Callable, cell: SimProcess) -> None:
    code, _, err = cli("run", REPO / "tasks" / "wm_pick_place.yaml", "--sim", cell.url)
    assert code == 2 and "simulates the scene sim_cell.ttl, not the task's kitting_lab.ttl" in err
    assert "Traceback" not in err


def test_no_simulation_at_the_address_is_bad_input(cli: Callable) -> None:
    code, _, err = cli("run", SIM_MOVE_GRASP, "--sim", f"zenoh://127.0.0.1:{free_port()}/cell")
    assert code == 2 and "cannot connect to the simulation of world 'cell'" in err and "Traceback" not in err
    code, _, err = cli("run", SIM_MOVE_GRASP, "--sim", "tcp://127.0.0.1:7448/cell")
    assert code == 2 and "zenoh://HOST:PORT/WORLD" in err


def _task(tmp_path: Path, simulation: dict) -> Path:
    task = yaml.safe_load(SIM_MOVE_GRASP.read_text())
    task["scene"] = str(REPO / "ontology" / "scenes" / "sim_cell.ttl")
    task["simulation"] = simulation
    path = tmp_path / "task.yaml"
    path.write_text(yaml.safe_dump(task, sort_keys=False))
    return path


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("no/such/task.yaml",), "no/such/task.yaml"),
        (("sim_cell.ttl", "--world", "a/b"), "world name 'a/b'"),
        (("sim_cell.ttl", "--listen", "nonsense"), "--listen 'nonsense' is not a Zenoh endpoint"),
        (("sim_cell.ttl", "--read-only", "reader"), "read-only users need --auth"),
        (("sim_cell.ttl", "--wm", "zenoh://127.0.0.1:1/lab"), "cannot connect to the world 'lab'"),
    ],
)
def test_serve_refuses_bad_input(cli: Callable, args: tuple[str, ...], message: str) -> None:
    code, _, err = cli("sim", "serve", *args, "--listen", f"tcp/127.0.0.1:{free_port()}")
    assert code == 2 and message in err and "Traceback" not in err


def test_serve_refuses_bad_simulation_sections_at_their_line(cli: Callable, tmp_path: Path) -> None:
    listen = ("--listen", f"tcp/127.0.0.1:{free_port()}")
    code, _, err = cli("sim", "serve", _task(tmp_path, {"backend": "gazebo"}), *listen)
    assert code == 2 and "no simulator backend 'gazebo'" in err and "task.yaml:" in err
    code, _, err = cli("sim", "serve", _task(tmp_path, {"warp": 2}), *listen)
    assert code == 2 and "simulation.warp" in err
    code, _, err = cli("sim", "serve", _task(tmp_path, {"operator": "web"}), *listen)
    assert code == 2 and "use operator: auto or console" in err and "Traceback" not in err
    nobody = _task(tmp_path, {})
    nobody.write_text(nobody.read_text().replace("robot: :robot", "robot: :nobody"))
    code, _, err = cli("sim", "serve", nobody, *listen)
    assert code == 2 and "robot: no element ':nobody' in the scene" in err


def test_serve_refuses_a_port_in_use(cli: Callable, cell: SimProcess) -> None:
    code, _, err = cli("sim", "serve", "sim_cell.ttl", "--world", "other", "--listen", f"tcp/127.0.0.1:{cell.port}")
    assert code == 2 and "Address already in use" in err
