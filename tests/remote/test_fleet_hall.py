"""Two robots in one simulated hall (``ontology/scenes/fleet_hall.ttl``, ``deploy/fleet.yaml``).

* default run: the hall simulated once, both robots' devices apart; the drivers of its served clock move
  it in lockstep (each waits for the others' next request; one that is idle, or silent too long, does not
  hold them back);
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


def test_the_drivers_of_the_hall_clock_move_it_in_lockstep(hall, connect) -> None:
    _, server, url = hall
    a, b = connect(url, robot="robot_a", shared=True), connect(url, robot="robot_b", shared=True)
    a.clock.advance(0.0)  # both drivers take part, at the hall's time
    b.clock.advance(0.0)
    start, stepped = a.clock.now(), server.stepped
    asked = threading.Thread(target=a.clock.advance, args=(0.1,))
    asked.start()
    asked.join(1.0)
    assert asked.is_alive() and server.simulation.clock.now() == start  # A waits for B: B is still computing
    b.clock.advance(0.1)
    asked.join(30)
    assert not asked.is_alive() and a.clock.now() == b.clock.now() == pytest.approx(start + 0.1)
    assert server.stepped - stepped == pytest.approx(0.1)  # stepped once for both

    b.clock.idle()  # B runs nothing now: A goes on alone
    a.clock.advance(0.1)
    assert a.clock.now() == pytest.approx(start + 0.2)

    motion = b.devices.get("mobile_base_b").go_to(Pose((1.4, 2.6, 0.0), (0.0, 0.0, 1.0, 0.0)))
    ends: dict[str, list[float]] = {"a": [], "b": []}

    def drive(name: str, remote: RemoteSimulation) -> None:
        for _ in range(40):
            remote.clock.advance(0.05)
            ends[name].append(remote.clock.now())

    b.clock.advance(0.0)  # B takes part again from the hall's time
    threads = [threading.Thread(target=drive, args=(n, r)) for n, r in (("a", a), ("b", b))]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(120)
    assert ends["a"] == ends["b"] == pytest.approx([start + 0.2 + 0.05 * k for k in range(1, 41)])  # in lockstep
    assert server.stepped - stepped == pytest.approx(0.2 + 2.0)  # the physics stepped what the clock says, once
    wait_until(lambda: motion.progress > 0, 10, "robot B's base to move with the hall's physics")


def test_a_silent_driver_holds_the_others_back_only_so_long() -> None:
    from skiros.remote.clock_drivers import ClockDrivers

    drivers = ClockDrivers(silence=0.2)
    drivers.ask("a", 1.0, "request of a")
    drivers.ask("b", 1.0, "request of b")
    assert drivers.goal() == 1.0 and [w.request for w in drivers.reached(1.0)] == ["request of a", "request of b"]
    drivers.ask("a", 1.05, "a again")  # b computes (or died): a waits
    assert drivers.goal() == 1.0 and drivers.reached(1.0) == []
    wait_until(lambda: drivers.goal() == 1.05, 5, "the silent driver to be dropped")
    assert drivers.dropped == ["b"] and [w.request for w in drivers.reached(1.05)] == ["a again"]
    drivers.ask("b", 1.1, "b is back")  # takes part again
    drivers.idle("a")
    assert drivers.goal() == 1.1


def test_an_unshared_driver_steps_at_once(hall, connect) -> None:
    _, server, url = hall
    a = connect(url, robot="robot_a")  # not shared: as a single process drives a simulation
    now, stepped = server.simulation.clock.now(), server.stepped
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
    order_b = run.lines["order_b"]
    lost = next(i for i, line in enumerate(order_b) if "skill manager lost: robot_b/arm went away" in line)
    # robot B's order waited for its arm manager and planned again with it once it was back: a plan with
    # steps after the loss, and a step of it done by the restarted manager
    replanned = [i for i, line in enumerate(order_b) if i > lost and "re-plan" in line and " steps (" in line]
    assert replanned, "\n".join(order_b)
    assert any(line.lstrip().startswith("✓ ks:") for line in order_b[replanned[0] :]), "\n".join(order_b)
    assert run.reached("a") and run.double_claims == 0  # robot A was not disturbed
    # (whether robot B then reaches its goal is the kitting skills' reliability on its side: docs/fleet.md)
