"""Table II's counts on a log small enough to count by hand, the list and tree backends against the
world model, and bad tells against a served world. The command itself runs in the slow test."""

from __future__ import annotations

import random

import pytest
import yaml

from benchmarks.aimm import GlobalPoseList, LocalPoseTree, bad_writes
from benchmarks.aimm_counts import count, removal_study
from missions.aimm.mission import COMPONENTS, empty_world
from missions.aimm.site import arches_prior
from skiros.world import Pose
from skiros.world.interfaces import CallLog, FileInterface, GenericInterface, PhysicalInterface
from tests.benchmarks.test_metric_names import bench


def small_log() -> CallLog:
    wm, log = empty_world(), CallLog()
    FileInterface(wm, caller="file_system", log=log).load_text(yaml.safe_dump(arches_prior()))
    nav = GenericInterface(wm, caller="navigation", log=log)
    nav.set_pose(":rover", Pose((2.5, 0.0, 0.0)))
    GenericInterface(wm, caller="pan_tilt", log=log).pose(":lander", ":rover")
    PhysicalInterface(wm, caller="motion_planner", log=log).collision_world(scene=":lander_site")
    return log


def test_the_counts_of_a_small_log() -> None:
    log = small_log()
    counts = count(log)
    assert counts.couplings.components == ["file_system", "motion_planner", "navigation", "pan_tilt"]
    assert counts.couplings.with_wm == {
        ("file_system", "WM"),
        ("navigation", "WM"),
        ("WM", "pan_tilt"),
        ("WM", "motion_planner"),
    }
    # pan_tilt read the rover's pose (navigation's) and the lander's (the file's); the planner the
    # scene's bodies, the rover among them (it did not leave the rover out)
    assert counts.couplings.without_wm == {
        ("navigation", "pan_tilt"),
        ("file_system", "pan_tilt"),
        ("file_system", "motion_planner"),
        ("navigation", "motion_planner"),
    }
    wm = empty_world()
    FileInterface(wm).load_text(yaml.safe_dump(arches_prior()))
    assert counts.tree.nodes == [1 + len(wm.descendants(":rover"))]
    assert (counts.tree.pose_updates, counts.tree.reparents) == (1, 0)
    assert counts.scene.scene_nodes == [1 + len(wm.descendants(":lander_site"))]
    assert counts.scene.state_nodes == [len(wm)]
    assert (counts.direct_writes, counts.sync_calls) == (2, 8)
    removal = removal_study(counts.couplings, samples=20)
    assert removal.n[0] == 4 and removal.with_wm[0] == 4 and removal.without_wm[0] == 4


def test_the_list_and_the_tree_agree_with_the_world_model() -> None:
    wm = empty_world()
    FileInterface(wm).load_text(yaml.safe_dump(arches_prior()))
    tree, listed = LocalPoseTree(wm), GlobalPoseList(wm)
    rng = random.Random(1)
    movable = [e for e in wm.instances_of("aimm:PayloadBox")] + [wm.iri(":rover")]
    storages = wm.instances_of("skiros:Storage")
    for _ in range(30):
        node = rng.choice(movable)
        if rng.random() < 0.5:
            pose = Pose.from_xyz_rpy(rng.uniform(-1, 1), rng.uniform(-1, 1), 0.0, yaw=rng.uniform(-3, 3))
            with wm.transaction() as tx:
                tx.set_pose(node, pose)
            tree.set_pose(node, pose)
            listed.set_pose(node, pose)
        else:
            target = rng.choice([s for s in storages if not wm.is_inside(s, node)])
            with wm.transaction() as tx:
                tx.reparent(node, target)
            tree.reparent(node, target)
            listed.reparent(node, target)
    for e in wm.descendants(wm.root):
        if wm.is_spatial(e):
            assert tree.world(e).distance_to(wm.pose_of(e))[0] == pytest.approx(0.0, abs=1e-9)
            assert listed.poses[e].distance_to(wm.pose_of(e))[0] == pytest.approx(0.0, abs=1e-9)


def test_bad_tells_are_all_refused_and_leave_no_inconsistent_state() -> None:
    log = small_log()
    result = bad_writes([c for c in log if c.kind == "tell"][:1], 40, seed=3)
    assert result.sent == result.refused == 40
    assert result.inconsistent == 0
    assert set(result.kinds) == {"wrong_parent", "cycle", "second_parent", "bad_pose"}


AIMM = {
    "aimm_components",
    "aimm_calls",
    "aimm_state_nodes_mean",
    "aimm_state_nodes_final",
    "aimm_coupling_with_wm",
    "aimm_coupling_without_wm",
    "aimm_coupling_factor",
    "aimm_coupling_slope",
    "aimm_coupling_quadratic",
    "aimm_coupling_break_even",
    "aimm_direct_writes",
    "aimm_sync_calls",
    "aimm_sync_factor",
    "aimm_sync_messages_single",
    "aimm_sync_messages_multi",
    "aimm_sync_wall_single_s",
    "aimm_sync_wall_multi_s",
    "aimm_sync_wall_ratio",
    "aimm_sync_direct_s",
    "aimm_sync_sync_s",
    "aimm_sync_time_factor",
    "aimm_sync_consistent",
    "aimm_pose_updates",
    "aimm_reparents",
    "aimm_tree_factor",
    "aimm_tree_move_tree_s",
    "aimm_tree_move_list_s",
    "aimm_tree_move_wm_s",
    "aimm_tree_speedup",
    "aimm_planner_queries",
    "aimm_scene_nodes_mean",
    "aimm_scene_state_nodes_mean",
    "aimm_scene_factor",
    "aimm_scene_query_scene_s",
    "aimm_scene_query_state_s",
    "aimm_scene_served_speedup",
    "aimm_scene_plan_speedup",
    "aimm_scene_speedup",
    "aimm_bad_writes",
    "aimm_bad_writes_refused",
    "aimm_inconsistent",
    "aimm_rover_error_m",
}


@pytest.mark.slow
def test_bench_aimm(run, tmp_path) -> None:
    args = ("--bad", "40", "--checks", "5", "--repeats", "1", "--log", tmp_path / "calls.jsonl")
    metrics = bench(run, tmp_path / "aimm.json", "aimm", *args)  # the mission in fourteen processes
    assert set(metrics) == AIMM
    assert metrics["aimm_inconsistent"] == 0 and metrics["aimm_bad_writes_refused"] == 40
    assert metrics["aimm_sync_consistent"] == 1
    assert metrics["aimm_components"] == 13 and metrics["aimm_coupling_factor"] >= 2.6  # the paper's 2.60
    calls = CallLog.load(tmp_path / "calls.jsonl")
    assert {c.caller for c in calls} == set(COMPONENTS)


def test_bench_aimm_refuses_an_unknown_mode(run) -> None:
    code, _out, err = run("bench", "aimm", "--mode", "threads")
    assert code == 2
    assert "--mode must be one of processes, served, local, not 'threads'" in err
    assert "Traceback" not in err
