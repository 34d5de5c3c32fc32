"""``tasks/sim_move_grasp.yaml`` end to end in simulation: the arm moves between named poses,
grasps the 1 kg box, the base carries it to the dock and the arm puts it on the dock table.
Ground truth (``devices.sim.scoring``) only scores."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from devices.sim import scoring
from skiros.plugins import plugin_manager
from skiros.task import TaskFileError, TaskManager
from skiros.world import namespaces as ns

REPO = Path(__file__).resolve().parents[2]
TASK = REPO / "tasks" / "sim_move_grasp.yaml"


def _run(seed: int = 0) -> tuple[TaskManager, object, dict]:
    tm, task = TaskManager.from_task_file(TASK, seed=seed, trace=False)
    sim, seen = tm.simulation, {}

    def on_event(event: dict) -> None:
        if event.get("event") == "task_start":
            seen["start"] = event
        if event.get("event") == "skill_end" and event.get("skill") == "common:NavigateBase":
            seen["box_in_tcp"] = sim.tcp_pose().inverse() * scoring.true_pose(sim.world, ":box")
            seen["box_after_drive"] = scoring.true_pose(sim.world, ":box")

    report = tm.run(task, on_event=on_event)
    return tm, report, seen


def test_sim_task_moves_grasps_carries_and_places_the_box() -> None:
    tm, report, seen = _run()
    try:
        assert report.ok, report.failure
        sim, wm = tm.simulation, tm.wm
        assert report.skills["succeeded"] == 12
        assert seen["start"]["simulation"] == {"robot": "ur10", "seed": 0, "grasp_mode": "friction"}
        assert report.sim_seconds > 5.0  # simulated time of the motions, much more than the wall time
        # the box rode in the fingers through the drive: still between them, centred
        assert math.dist(seen["box_in_tcp"].position, (0.0, 0.0, 0.0)) < 0.01
        start = wm.pose_of(":table")
        assert math.dist(seen["box_after_drive"].position[:2], start.position[:2]) > 1.5
        # and it stands on the dock table, in the simulation and in the world model
        assert scoring.in_contact(sim.world, ":box", ":dock_table")
        true_box = scoring.true_pose(sim.world, ":box")
        dock = wm.pose_of(":dock_table").position
        assert abs(true_box.position[0] - dock[0]) < 0.2 and abs(true_box.position[1] - dock[1]) < 0.2
        assert true_box.position[2] == pytest.approx(0.83, abs=0.01)
        assert wm.parent_of(":box") == wm.iri(":dock_table")
        assert wm.pose_of(":box").distance_to(true_box)[0] < 0.02
        assert wm.related(":robot", ns.SKIROS + "at") == [wm.iri(":nav_dock")]
    finally:
        tm.close()


def test_sim_task_is_deterministic_under_a_seed() -> None:
    poses = []
    for _ in range(2):
        tm, report, _ = _run(seed=7)
        assert report.ok, report.failure
        poses.append((scoring.true_pose(tm.simulation.world, ":box"), report.ticks))
        tm.close()
    assert poses[0] == poses[1]


def _task(tmp_path: Path, simulation: str) -> Path:
    path = tmp_path / "bad.yaml"
    path.write_text(
        f'scene: sim_cell.ttl\nrobot: ":robot"\nsimulation: {simulation}\n'
        "sequence:\n  - skill: common:Wait\n    params: {duration: 0.1}\n"
    )
    return path


def test_unknown_simulated_robot_is_a_task_file_error(tmp_path: Path) -> None:
    with pytest.raises(TaskFileError, match=r"simulation: cannot simulate .*r2d2") as info:
        TaskManager.from_task_file(_task(tmp_path, "{robot: r2d2}"), trace=False)
    assert info.value.line == 3


def test_unknown_simulation_option_is_refused_at_its_line(tmp_path: Path) -> None:
    with pytest.raises(TaskFileError, match=r"simulation\.warp: unknown key 'warp' in the pybullet simulation") as info:
        TaskManager.from_task_file(_task(tmp_path, "{robot: ur10, warp: 9}"), trace=False)
    assert info.value.line == 3 and "allowed: backend, seed, robot, grasp_mode" in str(info.value)


def test_a_bad_pallet_load_entry_is_refused_at_its_line(tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(
        'scene: sim_cell.ttl\nrobot: ":robot"\nsimulation:\n  backend: pybullet\n  pallet_load:\n'
        "    - {count: 2}\nsequence:\n  - skill: common:Wait\n    params: {duration: 0.1}\n"
    )
    with pytest.raises(
        TaskFileError, match=r"simulation\.pallet_load\[0\]: the pallet load needs the key 'template'"
    ) as info:
        TaskManager.from_task_file(path, trace=False)
    assert info.value.line == 6


def test_an_unknown_backend_names_the_known_ones(tmp_path: Path) -> None:
    with pytest.raises(
        TaskFileError, match=r"no simulator backend 'gazebo' \(known backends: hall, pybullet, tabletop, town\)"
    ) as info:
        TaskManager.from_task_file(_task(tmp_path, "{backend: gazebo}"), trace=False)
    assert info.value.line == 3


def test_without_a_simulator_plugin_the_error_says_so(tmp_path: Path) -> None:
    import skills.plugin

    pm = plugin_manager(entry_points=False, plugins=[skills.plugin])
    with pytest.raises(TaskFileError, match=r"no simulator backend 'pybullet' \(known backends: none") as info:
        TaskManager.from_task_file(_task(tmp_path, "{robot: ur10}"), trace=False, pm=pm)
    assert info.value.line == 3
