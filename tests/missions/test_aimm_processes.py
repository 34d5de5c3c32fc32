"""The mission's components in processes of their own: what crosses between processes comes back
as it went, a component process makes its calls under its name, bad arguments are one line and
exit code 2, the world model serves from a process of its own, and (slow) the whole mission in
fourteen processes makes the same calls as in one."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
import yaml

from devices.sim.camera import intrinsics_from_fov
from devices.sim.marker_site import MarkerSighting
from missions.aimm import mission as m
from missions.aimm.hosting import ComponentProxy, decode, encode
from missions.aimm.processes import ComponentStartError, component_processes, run_process_mission, world_process
from missions.aimm.site import arches_prior
from skiros.remote.client import WorldClient
from skiros.remote.errors import RemoteError
from skiros.remote.in_process import free_port, served_in_process
from skiros.remote.interface_services import FileClient, InterfaceServices, fetch_calls
from skiros.world.interfaces import FileInterface
from skiros.world.pose import Pose


def test_arguments_and_results_cross_unchanged() -> None:
    pose = Pose.from_xyz_rpy(0.1, -2.0 / 3.0, 1e-9, yaw=0.7)
    image = np.random.default_rng(0).integers(0, 256, (48, 64, 3), dtype=np.uint8)
    value = {
        "poses": [pose, (pose, 2)],
        "sighting": MarkerSighting("DICT_APRILTAG_36h11", 7, pose),
        "intrinsics": intrinsics_from_fov(64, 48, 60.0),
        "only": {"b", "a"},
        "image": image,
    }
    back = decode(yaml.safe_load(yaml.safe_dump(encode(value))))  # as JSON values only
    assert back["poses"][0].position == pose.position and back["poses"][0].orientation == pose.orientation
    assert back["poses"][1][1] == 2
    assert back["sighting"] == value["sighting"]
    assert back["intrinsics"] == value["intrinsics"]
    assert back["only"] == ["a", "b"]
    assert np.array_equal(back["image"], image)  # PNG: lossless


@pytest.fixture
def served_prior():
    wm, services = m.empty_world(), InterfaceServices()
    FileInterface(wm).load_text(yaml.safe_dump(arches_prior()))
    with served_in_process(wm, "arches_test", services=[services]) as (_server, url):
        yield wm, services, url


def test_a_component_in_its_own_process_calls_under_its_name(served_prior) -> None:
    wm, services, url = served_prior
    client = WorldClient(url, timeout=10.0)
    try:
        with component_processes(url, ["pan_tilt", "decision"], start_timeout=120) as processes:
            assert all(p.pid != os.getpid() for p in processes)
            ComponentProxy(client, "pan_tilt").look_at(":lander")
            storages = ComponentProxy(client, "decision").full_robot_storages()
            decision = ComponentProxy(client, "decision")
            with pytest.raises(RemoteError, match="decision grasp_of: IndexError"):  # the component's error, named
                decision.grasp_of(":no_such_body")
    finally:
        client.close()
    assert storages == []
    assert [(c.caller, c.interface, c.operation) for c in services.log] == [
        ("pan_tilt", "generic", "pose"),
        ("pan_tilt", "generic", "set_pose"),
        ("decision", "decision", "robot_storages"),
        ("decision", "decision", "grasp_approaches"),
    ]
    assert wm.local_pose(":pan_tilt").position == pytest.approx((-0.3, 0.0, 1.2))


def test_a_component_that_cannot_start_is_named_with_its_output() -> None:
    with pytest.raises(ComponentStartError, match=r"component 'pan_tilt' exited with code 2"):
        with component_processes("zenoh://127.0.0.1:1/nowhere", ["pan_tilt"], start_timeout=60):
            pass


def test_the_host_refuses_bad_arguments_in_one_line() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "missions.aimm.host", "radar", "zenoh://127.0.0.1:7447/arches"],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert done.returncode == 2
    assert done.stderr.strip().startswith("error: unknown component 'radar' (known: file_system,")
    assert "Traceback" not in done.stderr


def test_a_proxy_without_its_process_says_so(served_prior) -> None:
    _wm, _services, url = served_prior
    client = WorldClient(url, timeout=1.0)
    try:
        with pytest.raises(RemoteError, match="pan_tilt look_at: component 'pan_tilt' does not answer"):
            ComponentProxy(client, "pan_tilt", timeout=1.0).look_at(":lander")
    finally:
        client.close()


def test_the_world_model_in_its_own_process_logs_each_call_with_its_caller() -> None:
    port = free_port()
    url = f"zenoh://127.0.0.1:{port}/arches_world_test"
    with world_process("arches_world_test", port, start_timeout=120) as (server,):
        assert server.pid != os.getpid()
        file = FileClient(url, "file_system")
        try:
            told = file.load_text(yaml.safe_dump(arches_prior()))
            calls = fetch_calls(file.client)
        finally:
            file.close()
    assert ":rover" in told or any(t.endswith("#rover") for t in told)
    assert [(c.caller, c.interface, c.operation, c.kind) for c in calls] == [("file_system", "file", "load", "tell")]
    assert server.popen.returncode is not None  # stopped with the block


@pytest.mark.parametrize(
    ("args", "message"),
    [(["no world!", "7447"], "world name 'no world!' must be"), (["arches", "70000"], "port must be in 1–65535")],
)
def test_the_world_host_refuses_bad_arguments_in_one_line(args: list[str], message: str) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "missions.aimm.world_host", *args],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert done.returncode == 2 and done.stderr.startswith("error: ") and message in done.stderr
    assert "Traceback" not in done.stderr


@pytest.mark.slow
def test_in_thirteen_processes_the_mission_makes_the_same_calls() -> None:
    local = m.run_mission(rounds=1)
    result, pids = run_process_mission(rounds=1)
    assert set(pids) == {*m.COMPONENTS, "world_model"} and len(set(pids.values())) == 14
    assert os.getpid() not in pids.values()
    assert [(c.caller, c.interface, c.operation, c.kind, c.args, c.elements) for c in result.log] == [
        (c.caller, c.interface, c.operation, c.kind, c.args, c.elements) for c in local.log
    ]
    assert result.final_yaml == local.final_yaml
    assert result.rover_error == local.rover_error and result.placed == local.placed
