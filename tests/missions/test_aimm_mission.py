"""The ARCHES-like mission: thirteen components, one interface each, boxes moved between the
lander, the rover and the pads, a tool exchanged, stones sampled, the rover localized from
landmarks; the log replays to the same state, and the mission over Zenoh makes the same calls."""

from __future__ import annotations

import pytest

from missions.aimm import mission as m
from missions.aimm.replay import replay
from skiros.remote.replica import fingerprint
from skiros.world.interfaces import CallLog


@pytest.fixture(scope="module")
def run() -> tuple[m.MissionResult, object]:
    wm, log = m.empty_world(), CallLog()
    mission = m.Mission(wm, m.local_interfaces(wm, log))
    mission.log = log  # type: ignore[attr-defined]
    return mission.run(rounds=1), wm


def test_each_component_uses_exactly_one_interface(run) -> None:
    result, _ = run
    used: dict[str, set[str]] = {}
    for call in result.log:
        used.setdefault(call.caller, set()).add(call.interface)
    assert set(used) == set(m.COMPONENTS)
    assert {c: {i} for c, i in m.COMPONENTS.items()} == used
    assert {c.kind for c in result.log} == {"tell", "ask"}


def test_the_mission_moves_what_it_should_and_localizes(run) -> None:
    result, wm = run
    placed = [(wm.ns.compact(a), wm.ns.compact(b)) for a, b in result.placed]
    assert placed[:2] == [(":payload_box_0", ":rover_storage_0"), (":payload_box_1", ":rover_storage_1")]
    assert (":shovel", ":ur10_effector") in placed and (":shovel", ":holder_storage_0") in placed
    assert (":libs", ":ur10_effector") in placed  # the spectrometer, docked and returned
    assert wm.ns.compact(wm.parent_of(":libs")).startswith(":holder_storage_")
    deployed = [(":payload_box_0", ":pad_0_storage"), (":payload_box_1", ":pad_1_storage")]
    deployed += [(":payload_box_2", ":pad_2_storage"), (":payload_box_3", ":pad_3_storage")]  # the second site
    assert [p for p in placed if p[1].startswith(":pad_")] == deployed
    assert result.stones_sampled == 2
    assert result.points_analysed == 2 * (len(wm.instances_of("aimm:Stone")) - 2)  # LIBS at the stones left
    assert wm.parent_of(":payload_box_0") == wm.iri(":pad_0_storage")
    assert wm.parent_of(":payload_box_3") == wm.iri(":pad_3_storage")
    assert wm.parent_of(":pad_3") is not None and wm.scene_of(":pad_3") == wm.iri(":deploy_site_b")
    assert wm.property(":pad_0_storage", "skiros:occupied") is True
    assert wm.property(":lander_storage_0", "skiros:occupied") is False
    assert wm.parent_of(":rover") == wm.iri(":lander_site")
    assert result.rover_error < 0.1  # odometry drifts metres over the drives; the landmarks correct it
    assert all(error < 0.15 for error in result.box_errors.values())
    assert 300 <= len(wm) <= 420  # the paper's size (≈ 326 nodes)


def test_the_log_replays_to_the_same_state(run, tmp_path) -> None:
    result, wm = run
    result.log.save(tmp_path / "calls.jsonl")
    assert fingerprint(replay(CallLog.load(tmp_path / "calls.jsonl"))) == fingerprint(wm)


def test_over_zenoh_the_mission_makes_the_same_calls(run) -> None:
    result, _ = run
    served = m.run_served_mission(rounds=1)
    assert [(c.caller, c.interface, c.operation, c.args) for c in served.log] == [
        (c.caller, c.interface, c.operation, c.args) for c in result.log
    ]
    assert served.rover_error == pytest.approx(result.rover_error)


def test_with_rendered_markers_the_rover_localizes_from_images() -> None:
    result = m.run_mission(rounds=1, camera="rendered")
    tells = [c for c in result.log if c.kind == "tell" and c.caller in ("localization", "marker_detector")]
    assert {c.caller for c in tells} == {"localization", "marker_detector"}
    assert result.rover_error < 0.2  # from OpenCV's aruco on 640×480 TinyRenderer images
    with pytest.raises(ValueError, match="camera must be one of"):
        m.run_mission(rounds=1, camera="lidar")
