"""Device proxies against a device server on loopback: the same readings, motions and frames as the devices
themselves, typed errors for bad requests, and no hang when the server goes away or stops answering.

The server runs in this process (a thread of its own, its own Zenoh session), so a test can compare a proxy
with the device it stands for; ``test_sim_cli.py`` runs it as ``skiros sim serve`` in its own process.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from skiros.device.interfaces import JointTrajectory, MotionStatus, Operator, OperatorReport
from skiros.device.manager import DeviceError, DeviceManager
from skiros.remote.device_payloads import encode
from skiros.remote.device_proxies import RemoteSimulation
from skiros.remote.device_server import DeviceServer, DeviceServerLimits
from skiros.remote.errors import DeviceAccessError, DeviceRequestError, SimulationUnavailableError
from skiros.remote.keys import SimKeys
from skiros.remote.session import open_session, server_config
from skiros.remote.sim_serve import ServedSimulation, open_simulation, serve_simulation
from skiros.world.pose import Pose
from tests.remote.conftest import free_port, wait_until


class WaitingOperator(Operator):
    """An operator who answers only when told to (a person who went for coffee)."""

    def __init__(self) -> None:
        super().__init__("operator")
        self.answer = threading.Event()

    def ask(self, report: OperatorReport) -> str:
        self.answer.wait(30.0)
        return "continue"


@dataclass
class Served:
    """A simulation served in this process, and what a test needs to reach it."""

    sim: ServedSimulation
    server: DeviceServer
    url: str
    operator: WaitingOperator

    def close(self) -> None:
        self.operator.answer.set()
        self.server.close()
        self.server.session.close()


@pytest.fixture
def serve() -> Iterator[Callable[..., Served]]:
    """Serve a scene's simulation (``serve(scene, auth=..., read_only=...)``); everything is closed at teardown."""
    started: list[Served] = []

    def start(scene: str = "kitting_experiment.ttl", *, auth: Path | None = None, read_only: tuple = ()) -> Served:
        sim = open_simulation(scene, world="lab")
        port = free_port()
        config = server_config(SimKeys("lab"), listen=[f"tcp/127.0.0.1:{port}"], auth=auth, read_only=read_only)
        session = open_session(config, "a test simulation")
        operator = WaitingOperator()
        devices = DeviceManager([*(sim.simulation.devices.get(n) for n in sim.simulation.devices.names()), operator])
        server = DeviceServer(
            sim.simulation, {"robot": devices}, session, "lab", limits=DeviceServerLimits(max_request_bytes=2**20)
        )
        server.start()
        served = Served(sim, server, f"zenoh://127.0.0.1:{port}/lab", operator)
        started.append(served)
        return served

    yield start
    for served in started:
        served.close()
        served.sim.close()


@pytest.fixture
def connect() -> Iterator[Callable[..., RemoteSimulation]]:
    opened: list[RemoteSimulation] = []

    def open_(url: str, **options: object) -> RemoteSimulation:
        sim = RemoteSimulation.connect(url, **options)  # type: ignore[arg-type]
        opened.append(sim)
        return sim

    yield open_
    for sim in opened:
        sim.close()


def test_proxies_read_exactly_what_the_devices_read(serve: Callable, connect: Callable) -> None:
    served = serve()
    local = served.sim.simulation.devices
    remote = connect(served.url, timeout=10.0)
    assert sorted(remote.devices.names()) == sorted([*local.names(), "operator"])
    arm, rarm = local.get("ur10"), remote.devices.get("ur10")
    assert (
        rarm.joint_names == arm.joint_names and Path(rarm.model_path).read_bytes() == Path(arm.model_path).read_bytes()
    )
    remote.clock.advance(0.25)  # the served physics steps; the reply brings the new readings
    assert remote.clock.now() == served.sim.simulation.clock.now() == pytest.approx(0.25)
    assert rarm.joint_positions().tobytes() == arm.joint_positions().tobytes()  # bit for bit
    grip, rgrip = local.get("gripper"), remote.devices.get("gripper")
    assert (rgrip.width(), rgrip.force(), rgrip.grasp_detected()) == (grip.width(), grip.force(), grip.grasp_detected())
    assert remote.devices.get("mobile_base").pose() == local.get("mobile_base").pose()
    camera, rcamera = local.get("wrist_camera"), remote.devices.get("wrist_camera")
    assert rcamera.intrinsics == camera.intrinsics and rcamera.extrinsics() == camera.extrinsics()
    frame = rcamera.capture()
    rgb, depth, segmentation = camera.render()  # exact images from the same pose: the frame has them plus noise
    assert frame.rgb.shape == (480, 640, 3) and frame.rgb.dtype == np.uint8 and np.array_equal(frame.rgb, rgb)
    assert frame.depth.dtype == np.float32 and np.array_equal(frame.segmentation, segmentation)
    hit = np.isfinite(depth) & np.isfinite(frame.depth)
    assert hit.mean() > 0.1 and np.nanmedian(np.abs(frame.depth[hit] - depth[hit])) < 0.01  # the sensor's noise
    assert frame.camera_pose == camera.extrinsics() and frame.stamp == pytest.approx(0.25)


def test_a_trajectory_runs_on_the_served_arm_exactly_as_on_a_local_one(serve: Callable, connect: Callable) -> None:
    served = serve()
    remote = connect(served.url, timeout=10.0)
    twin = open_simulation("kitting_experiment.ttl", world="twin")  # the same scene and seed, in this process
    try:
        outcomes = []
        for clock, arm in (
            (remote.clock, remote.devices.get("ur10")),
            (twin.simulation.clock, twin.simulation.devices.get("ur10")),
        ):
            q0 = arm.joint_positions()
            times = np.linspace(0.0, 1.0, 21)
            positions = q0 + np.outer(np.sin(times * np.pi / 2), [0.3, -0.2, 0.2, 0.1, 0.0, 0.4])
            motion = arm.execute(JointTrajectory(arm.joint_names, times, positions))
            ticks = 0
            while not motion.done and ticks < 200:
                clock.advance(0.05)
                ticks += 1
            outcomes.append((motion.status, motion.message, ticks, arm.joint_positions().tobytes()))
        assert outcomes[0] == outcomes[1] and outcomes[0][0] is MotionStatus.SUCCEEDED
    finally:
        twin.close()


def test_bad_requests_get_typed_errors_and_the_server_keeps_serving(serve: Callable, connect: Callable) -> None:
    served = serve()
    remote = connect(served.url, timeout=5.0)
    link, keys = remote.link, remote.link.keys
    with pytest.raises(DeviceError, match="no robot 'other'"):
        link.request(keys.device("other", "ur10", "stop"), what="stop")
    with pytest.raises(DeviceError, match=r"robot 'robot' has no device 'laser'.*devices: ur10, gripper"):
        link.request(keys.device("robot", "laser", "capture"), what="capture")
    with pytest.raises(DeviceRequestError, match=r"no operation 'capture'.*operations: execute, stop, model"):
        link.request(keys.device("robot", "ur10", "capture"), what="capture")
    with pytest.raises(DeviceRequestError, match="no such key"):
        link.request(f"{keys.root}/robots/robot/joints", what="joints")
    with pytest.raises(DeviceRequestError, match="wildcard"):
        link.request(f"{keys.root}/robots/*/state", what="states")
    with pytest.raises(DeviceRequestError, match="unknown field"):
        link.request(keys.advance, {"seconds": 0.1, "warp": 9}, what="advance")
    with pytest.raises(DeviceRequestError, match="'seconds' must be in"):
        link.request(keys.advance, {"seconds": -1.0}, what="advance")
    with pytest.raises(DeviceRequestError, match="more than the limit"):
        link.request(keys.device("robot", "ur10", "execute"), {}, {"junk": np.zeros(2**18)}, what="execute")
    session = link.session
    for attachment, payload in ((b"\x00\x01garbage", b""), (b'{"format": 1}', b"\x00" * 10), (None, b"{}")):
        replies = list(session.get(keys.advance, payload=payload, attachment=attachment, timeout=5.0))
        assert len(replies) == 1 and replies[0].err is not None
        assert b'"request"' in replies[0].err.payload.to_bytes()
    arm = remote.devices.get("ur10")
    with pytest.raises(ValueError, match="lacks joints"):  # as the driver raises it
        arm.execute(JointTrajectory(("x",), np.zeros(1), np.zeros((1, 1))))
    with pytest.raises(ValueError, match="times must start at 0"):
        arm.execute(JointTrajectory(arm.joint_names, np.array([1.0, 2.0]), np.zeros((2, 6))))
    motion = arm.execute(JointTrajectory(arm.joint_names, np.array([0.0, 1.0]), np.full((2, 6), 9.0)))
    assert motion.status is MotionStatus.FAILED and "outside its limits" in motion.message
    assert remote.devices.get("gripper").open(5.0).status is MotionStatus.FAILED
    remote.clock.advance(0.1)  # still serving, and nothing of the garbage moved the clock
    assert remote.clock.now() == pytest.approx(0.1)


def test_commands_stop_what_they_started(serve: Callable, connect: Callable) -> None:
    served = serve()
    remote = connect(served.url, timeout=5.0)
    arm, base = remote.devices.get("ur10"), remote.devices.get("mobile_base")
    q0 = arm.joint_positions()
    times = np.linspace(0.0, 2.0, 11)
    motion = arm.execute(JointTrajectory(arm.joint_names, times, q0 + np.outer(times / 10, np.ones(6))))
    start = base.pose()
    drive = base.go_to(start * Pose((1.0, 0.0, 0.0)))
    remote.clock.advance(0.2)
    assert not motion.done and not drive.done and base.pose().position[0] == pytest.approx(start.position[0] + 0.1)
    arm.stop()
    base.stop()
    assert (motion.status, motion.message) == (MotionStatus.STOPPED, "stopped")  # the reply's state, at once
    assert drive.status is MotionStatus.STOPPED
    held = arm.joint_positions()
    remote.clock.advance(0.5)
    assert np.allclose(arm.joint_positions(), held, atol=0.01)


def test_a_server_gone_mid_trajectory_fails_the_motion_and_every_request(serve: Callable, connect: Callable) -> None:
    served = serve()
    remote = connect(served.url, timeout=2.0)
    arm = remote.devices.get("ur10")
    q0 = arm.joint_positions()
    times = np.linspace(0.0, 3.0, 31)
    motion = arm.execute(JointTrajectory(arm.joint_names, times, q0 + np.outer(times / 10, np.ones(6))))
    remote.clock.advance(0.5)
    assert not motion.done and 0.1 < motion.progress < 0.3
    served.close()  # the token goes first: the proxies hear of it
    wait_until(lambda: motion.done, 5.0, "the motion to fail")
    assert motion.status is MotionStatus.FAILED and "went away" in motion.message
    start = time.monotonic()
    with pytest.raises(SimulationUnavailableError, match="world 'lab'"):
        remote.clock.advance(0.05)
    with pytest.raises(DeviceError):  # a SimulationUnavailableError is a DeviceError, as a driver's would be
        remote.devices.get("gripper").close()
    assert time.monotonic() - start < 6.0


def test_a_server_that_stops_answering_times_out(serve: Callable, connect: Callable) -> None:
    served = serve()
    remote = connect(served.url, timeout=0.5, operator_timeout=0.5)
    start = time.monotonic()
    with pytest.raises(SimulationUnavailableError, match=r"no answer .* within 0.5 s"):
        remote.devices.get("operator").ask(OperatorReport("failure", "help"))  # the person does not answer
    with pytest.raises(SimulationUnavailableError, match=r"within 1.5 s"):  # the server waits with the robot
        remote.clock.advance(0.05)  # (an advance may take 20 wall seconds per simulated second more)
    assert time.monotonic() - start < 5.0
    served.operator.answer.set()
    wait_until(lambda: _answers(remote), 10.0, "the server to serve again")


def _answers(remote: RemoteSimulation) -> bool:
    try:
        remote.clock.advance(0.0)
    except SimulationUnavailableError:
        return False
    return True


def test_a_follower_clock_follows_the_process_that_drives(serve: Callable, connect: Callable) -> None:
    served = serve()
    driver = connect(served.url, timeout=5.0)
    follower = connect(served.url, timeout=5.0, drive=False)
    follower.clock.follow_timeout = 0.3
    with pytest.raises(SimulationUnavailableError, match="does a process drive it"):
        follower.clock.wait(0.1)  # nobody drives yet
    gripper, seen = driver.devices.get("gripper"), follower.devices.get("gripper")
    gripper.close()
    follower.clock.follow_timeout = 10.0
    done = threading.Event()

    def drive() -> None:
        for _ in range(40):
            driver.clock.advance(0.05)
        done.set()

    threading.Thread(target=drive, daemon=True).start()
    follower.clock.wait(1.0)  # returns once the served clock passed 1 s
    assert follower.clock.now() >= 1.0 - 1e-6
    assert done.wait(10.0)
    wait_until(lambda: seen.width() == gripper.width(), 5.0, "the follower's readings to catch up")
    assert seen.width() < 0.01  # it saw the fingers close, from the published states


def test_the_arm_model_and_its_meshes_are_served(serve: Callable, connect: Callable, tmp_path: Path) -> None:
    served = serve()
    remote = connect(served.url, timeout=5.0)
    robot = remote._robot
    reply = robot.command("ur10", "model")
    assert reply.arrays["bytes"].tobytes() == Path(served.sim.simulation.devices.get("ur10").model_path).read_bytes()
    mesh = reply.header["meshes"][0]
    assert robot.command("ur10", "model", {"file": mesh}).arrays["bytes"].tobytes() == Path(mesh).read_bytes()
    with pytest.raises(DeviceRequestError, match="not a file the model of 'ur10' references"):
        robot.command("ur10", "model", {"file": "/etc/passwd"})


def test_read_only_users_read_the_simulation_but_do_not_drive_it(
    serve: Callable, connect: Callable, tmp_path: Path
) -> None:
    users = tmp_path / "users.txt"
    users.write_text("driver:secret1\nwatcher:secret2\n")
    served = serve(auth=users, read_only=("watcher",))
    host_port = served.url.removeprefix("zenoh://")
    watcher = connect(f"zenoh://watcher:secret2@{host_port}", timeout=2.0)
    assert watcher.devices.get("ur10").joint_positions().shape == (6,)  # it reads the info and the states
    with pytest.raises(DeviceAccessError, match="user 'watcher' has read-only access"):
        watcher.clock.advance(0.1)
    with pytest.raises(DeviceAccessError):
        watcher.devices.get("gripper").close()
    driver = connect(f"zenoh://driver:secret1@{host_port}", timeout=2.0)
    driver.clock.advance(0.1)
    assert driver.clock.now() == pytest.approx(0.1)
    with pytest.raises(SimulationUnavailableError):
        RemoteSimulation.connect(f"zenoh://driver:wrong@{host_port}", timeout=1.0)


def test_encode_refuses_arrays_it_cannot_send() -> None:
    with pytest.raises(DeviceRequestError, match="cannot be sent"):
        encode({}, {"objects": np.array([object()])})


def test_serving_says_when_it_is_ready_and_sums_up_robot_time_and_wall_time_apart() -> None:
    lines: list[str] = []
    stop, ready = threading.Event(), threading.Event()
    port = free_port()
    served = open_simulation("sim_cell.ttl", world="cell")
    thread = threading.Thread(
        target=serve_simulation,
        args=(served,),
        kwargs={"listen": [f"tcp/127.0.0.1:{port}"], "say": lines.append, "stop": stop, "ready": lambda _: ready.set()},
        daemon=True,
    )
    thread.start()
    assert ready.wait(30.0)
    assert lines[0].startswith("serving the simulation of world 'cell' (robot 'robot': arm ur10, gripper gripper,")
    remote = RemoteSimulation.connect(f"zenoh://127.0.0.1:{port}/cell", timeout=5.0)
    for _ in range(3):
        remote.clock.advance(0.1)
    remote.close()
    stop.set()
    thread.join(15.0)
    assert lines[-1].startswith("stopped: 0.300 s of simulated time in 3 advances; ") and " s wall, " in lines[-1]


def test_a_run_whose_simulation_goes_away_ends_with_a_typed_failure(serve: Callable, tmp_path: Path) -> None:
    from skiros.skill.result import FailureKind
    from skiros.task.task_manager import TaskManager
    from tests.remote.conftest import REPO

    served = serve("sim_cell.ttl")
    trace = tmp_path / "run.jsonl"
    tm, task = TaskManager.from_task_file(
        REPO / "tasks" / "sim_move_grasp.yaml",
        trace=trace,
        simulator=lambda wm, task: RemoteSimulation.for_task(served.url, wm, task, timeout=2.0),
    )
    try:
        report = tm.run(task, on_tick=lambda progress: served.close() if progress.ticks == 60 else None)
    finally:
        tm.close()
    assert not report.ok and report.failure is not None and report.failure.kind is FailureKind.EXECUTION
    assert "went away" in report.failure.message or "the clock stopped" in report.failure.message
    assert 60 <= report.ticks < 80 and '"task_end"' in trace.read_text().splitlines()[-1]


def test_the_devices_of_several_robots_are_named_per_robot(connect: Callable) -> None:
    """Two robots in one simulated hall: each one's devices under its own name, one clock for both."""
    from skiros.remote.errors import ConfigurationError

    sim = open_simulation("kitting_experiment.ttl", world="hall")
    devices = sim.simulation.devices
    robots = {
        "robot_1": DeviceManager([devices.get("ur10"), devices.get("gripper")]),
        "robot_2": DeviceManager([devices.get("mobile_base"), devices.get("camera_left")]),
    }
    port = free_port()
    session = open_session(server_config(SimKeys("hall"), listen=[f"tcp/127.0.0.1:{port}"]), "a test hall")
    server = DeviceServer(sim.simulation, robots, session, "hall")
    server.start()
    try:
        url = f"zenoh://127.0.0.1:{port}/hall"
        with pytest.raises(ConfigurationError, match="serves robots robot_1, robot_2: say which"):
            RemoteSimulation.connect(url, timeout=5.0)
        first, second = connect(url, robot="robot_1", timeout=5.0), connect(url, robot="robot_2", drive=False)
        assert first.devices.names() == ["ur10", "gripper"] and second.devices.names() == ["mobile_base", "camera_left"]
        with pytest.raises(DeviceError, match="no robot 'robot_3'"):
            connect(url, robot="robot_3", timeout=5.0)
        motion = second.devices.get("mobile_base").go_to(Pose((1.0, 0.0, 0.0)))  # a follower commands too
        for _ in range(10):
            first.clock.advance(0.1)  # one process drives the hall's clock
        wait_until(lambda: second.clock.now() >= 1.0 - 1e-9, 5.0, "the follower's clock")
        wait_until(lambda: motion.progress > 0, 5.0, "the follower's motion to progress")
    finally:
        server.close()
        session.close()
        sim.close()
