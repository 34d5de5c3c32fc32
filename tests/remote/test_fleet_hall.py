"""Two robots in one simulated hall (``ontology/scenes/fleet_hall.ttl``, ``deploy/fleet.yaml``).

* default run: the hall simulated once, both robots' devices apart; several drivers of its served clock
  step the physics for the union of their requests (never twice for one interval, nobody waiting);
* slow (real processes, the hall's eight: world model, simulation, four skill managers, two orders):
  both kitting orders complete with no part claimed twice; robot B's arm manager killed mid-order is
  started again and its order plans again with it and completes, robot A's undisturbed.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from benchmarks.fleet_hall import Kill, run_hall
from skiros.remote.device_proxies import RemoteSimulation
from skiros.remote.device_server import DeviceServer
from skiros.remote.keys import SimKeys
from skiros.remote.session import open_session, server_config
from skiros.remote.sim_serve import ServedSimulation, open_simulation
from skiros.task import read_trace
from skiros.world.pose import Pose
from tests.remote.conftest import free_port, wait_until

pytestmark = pytest.mark.timeout(900)

REPO = Path(__file__).resolve().parents[2]
ORDER_A = REPO / "tasks" / "hall_order_a.yaml"


@pytest.fixture(scope="module")
def hall() -> Iterator[tuple[ServedSimulation, DeviceServer, str]]:
    """The hall's simulation (as ``skiros sim serve tasks/hall_order_a.yaml`` builds it) served in this process."""
    sim = open_simulation(ORDER_A, world="hall")
    port = free_port()
    session = open_session(server_config(SimKeys("hall"), listen=[f"tcp/127.0.0.1:{port}"]), "the test hall")
    server = DeviceServer(sim.simulation, sim.robots(), session, "hall")
    server.start()
    yield sim, server, f"zenoh://127.0.0.1:{port}/hall"
    server.close()
    session.close()
    sim.close()


@pytest.fixture
def connect() -> Iterator[Callable[..., RemoteSimulation]]:
    opened: list[RemoteSimulation] = []

    def open_(url: str, **options: object) -> RemoteSimulation:
        remote = RemoteSimulation.connect(url, timeout=10.0, **options)  # type: ignore[arg-type]
        opened.append(remote)
        return remote

    yield open_
    for remote in opened:
        remote.close()


def test_the_hall_simulates_both_robots_in_one_world_each_ones_devices_apart(hall, connect) -> None:
    sim, _, url = hall
    assert sorted(sim.robots()) == ["robot_a", "robot_b"]
    a, b = connect(url, robot="robot_a"), connect(url, robot="robot_b")
    assert sorted(a.devices.names()) == sorted(
        ["ur10_a", "gripper_a", "mobile_base_a", "camera_left_a", "camera_kit_a", "wrist_camera_a"]
    )
    assert all(name.endswith("_b") for name in b.devices.names())
    # each robot's arm stands where the world model puts it: robot B faces robot A across the pallets
    world = sim.simulation.world
    for robot, arm in (("robot_a", "ur10_a"), ("robot_b", "ur10_b")):
        body = sim.simulation.robots[sim.wm.iri(f":{robot}")].arm.robot.id
        assert world.body_pose(body).position == pytest.approx(sim.wm.pose_of(f":{arm}").position, abs=1e-6)
    assert len(sim.simulation.pallet_parts) == 4  # one part on each side of each pallet (ground truth)


def test_drivers_of_the_hall_clock_step_the_union_of_their_requests(hall, connect) -> None:
    _, server, url = hall
    a, b = connect(url, robot="robot_a"), connect(url, robot="robot_b")
    a.clock.advance(0.0)
    b.clock.advance(0.0)
    start, stepped = a.clock.now(), server.stepped
    a.clock.advance(0.1)
    b.clock.advance(0.1)  # B last read the time A started from: A stepped this interval already
    assert b.clock.now() == a.clock.now() == pytest.approx(start + 0.1)
    assert server.stepped - stepped == pytest.approx(0.1)
    a.clock.advance(0.1)  # B is behind now: A alone moves the hall
    assert a.clock.now() == pytest.approx(start + 0.2) and server.stepped - stepped == pytest.approx(0.2)

    motion = b.devices.get("mobile_base_b").go_to(Pose((1.4, 2.6, 0.0), (0.0, 0.0, 1.0, 0.0)))
    ends: dict[str, list[float]] = {"a": [], "b": []}

    def drive(name: str, remote: RemoteSimulation) -> None:
        for _ in range(40):
            remote.clock.advance(0.05)
            ends[name].append(remote.clock.now())

    threads = [threading.Thread(target=drive, args=(n, r)) for n, r in (("a", a), ("b", b))]
    before = server.simulation.clock.now()
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(120)
    now = server.simulation.clock.now()
    for times in ends.values():
        assert len(times) == 40 and times == sorted(times)  # every driver's clock only moves on
    # each driver had its 40 periods, and the hall moved less than both together would have stepped
    assert 2.0 - 1e-6 <= now - before < 4.0 - 1e-6
    assert server.stepped - stepped == pytest.approx(now - start, abs=1e-6)  # the physics stepped what the clock says
    wait_until(lambda: motion.progress > 0, 10, "robot B's base to move with the hall's physics")


def test_an_unshared_driver_steps_whatever_the_others_did(hall, connect) -> None:
    _, server, url = hall
    a = connect(url, robot="robot_a")
    a.clock.advance(0.0)
    a.clock.shared = False
    now, stepped = a.clock.now(), server.stepped
    a.clock.advance(0.05)
    a.clock.advance(0.05)
    assert a.clock.now() == pytest.approx(now + 0.1) and server.stepped - stepped == pytest.approx(0.1)


def test_a_scene_whose_robot_has_no_arm_is_no_hall() -> None:
    from devices.sim import SimModelError
    from devices.sim.hall import build_hall_sim
    from skiros.plugins import ontology_dirs, ontology_files, plugin_manager
    from skiros.world import OntologyCatalog, WorldModel

    pm = plugin_manager()
    scene = REPO / "ontology" / "scenes" / "kitting_lab.ttl"
    wm = WorldModel.from_scene(str(scene), ontologies=ontology_files(pm), catalog=OntologyCatalog(ontology_dirs(pm)))
    for arm in wm.instances_of("skiros:Arm"):
        with wm.transaction() as tx:
            tx.remove_element(arm, recursive=True)
    with pytest.raises(SimModelError, match=r"the robot :robot has no skiros:Arm to simulate"):
        build_hall_sim(wm)


@pytest.mark.slow
def test_two_robots_complete_their_orders_in_one_hall_and_no_part_is_claimed_twice(tmp_path: Path) -> None:
    run = run_hall(tmp_path)
    assert run.result.code == 0, run.result.message + "\n" + "\n".join(run.reports["a"] + run.reports["b"])
    assert run.reached("a") and run.reached("b")
    assert sorted(run.placed["a"]) == [":alternator_1a", ":compressor_2a"]  # each from its own pallet sides
    assert sorted(run.placed["b"]) == [":alternator_1b", ":compressor_2b"]
    assert run.double_claims == 0 and not set(run.fetched["a"]) & set(run.fetched["b"])
    assert run.simulated > 0  # the four skill managers drove the one clock
    arm = read_trace(tmp_path / "arm_a.jsonl")  # each manager's own trace: the skills below the dispatched steps
    below = {e["skill"] for e in arm if e["event"] == "skill_end" and e["depth"] > 0}
    assert {"ks:DetectParts", "ks:LocalizePart", "ks:PickPart"} <= below


@pytest.mark.slow
def test_a_robot_whose_arm_manager_is_killed_mid_order_plans_again_when_it_is_back(tmp_path: Path) -> None:
    run = run_hall(tmp_path, kill=Kill("arm_b", "order_b", 8.0))
    assert run.killed == "arm_b"
    launch = run.lines["launch"]
    assert any("component 'arm_b' (skills) died with exit code -9: starting it again" in line for line in launch)
    order_b = "\n".join(run.lines["order_b"])
    assert "skill manager lost: robot_b/arm went away" in order_b
    assert run.result.code == 0, run.result.message + "\n" + order_b
    assert run.reached("a") and run.reached("b")  # B planned again with its manager back, A was not disturbed
    assert sorted(run.placed["b"]) == [":alternator_1b", ":compressor_2b"] and run.double_claims == 0
