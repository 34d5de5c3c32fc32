"""The digital twin: bodies from the world model, determinism, the physics clock, bad models."""

from __future__ import annotations

import numpy as np
import pytest

from devices.sim import MissingModelFileError, PhysicsClock, SimWorld, build_sim, scoring
from skiros.device.interfaces import JointTrajectory
from skiros.world import WorldModel
from skiros.world.pose import Pose
from tests.conftest import KITTING_LAB
from tests.devices.conftest import add_box, cell

PHYSICAL = "skiros:PhysicalObject"


def test_lab_twin_has_a_body_per_physical_element_at_its_pose(lab: WorldModel) -> None:
    world = SimWorld(lab)
    try:
        expected = {
            e
            for e in lab.instances_of(PHYSICAL)
            if lab.property(e, "skiros:sizeX") is not None
            and not (lab.is_a(e, "skiros:Device") and not lab.is_a(e, "skiros:MobileBase"))
        }
        assert set(world.bodies()) == expected
        assert {lab.ns.compact(e) for e in expected} >= {
            ":pallet",
            ":table",
            ":kitting_box",
            ":compartment_a",
            ":alternator_1",
        }
        for e in expected:
            d, a = world.body_pose(world.body_of(e)).distance_to(lab.pose_of(e))
            assert d < 1e-9 and a < 1e-6, lab.ns.compact(e)
        # parts are dynamic with their mass, the rest static
        assert world.bc.getDynamicsInfo(world.body_of(":alternator_1"), -1)[0] == pytest.approx(2.5)
        assert world.bc.getDynamicsInfo(world.body_of(":pallet"), -1)[0] == 0.0
        # the kitting box is open: floor and four walls
        assert len(world.bc.getCollisionShapeData(world.body_of(":kitting_box"), -1)) == 5
    finally:
        world.close()


def test_parts_rest_on_the_pallet_and_stay_inside_it(lab: WorldModel) -> None:
    sim = build_sim(lab)
    sim.clock.advance(1.0)
    for part in (":alternator_1", ":compressor_1"):
        before, after = lab.pose_of(part), scoring.true_pose(sim.world, part)
        assert before.distance_to(after)[0] < 0.005
        assert scoring.is_inside(sim.world, part, ":pallet", tolerance=0.0) is False  # on top, not inside the slab
        assert scoring.in_contact(sim.world, part, ":pallet")
    sim.close()


def test_physics_clock_steps_the_world(sim_cell) -> None:
    clock = sim_cell.clock
    assert isinstance(clock, PhysicsClock) and clock.simulated
    clock.advance(0.1)
    clock.advance(1.0 / 480.0)  # half a step carries over
    assert sim_cell.world.steps == 24
    clock.advance(1.0 / 480.0)
    assert sim_cell.world.steps == 25
    assert clock.now() == pytest.approx(sim_cell.world.time)
    with pytest.raises(ValueError):
        clock.advance(-1.0)


def _run(seed: int) -> tuple[np.ndarray, list[tuple]]:
    wm = WorldModel.from_scene(str(KITTING_LAB))
    sim = build_sim(wm, seed=seed)
    q0 = sim.arm.joint_positions()
    q1 = q0 + np.array([0.4, -0.2, 0.3, 0.1, 0.2, 0.3])
    sim.arm.execute(JointTrajectory(sim.arm.joint_names, np.linspace(0, 1, 6), np.linspace(q0, q1, 6)))
    sim.gripper.close()
    sim.clock.advance(1.5)
    state = sim.arm.joint_positions()
    poses = [tuple(sim.world.bc.getBasePositionAndOrientation(b)) for _, b in sorted(sim.world.bodies().items())]
    sim.close()
    return state, poses


def test_same_seed_same_state_bitwise() -> None:
    a, b = _run(7), _run(7)
    assert np.array_equal(a[0], b[0])
    assert a[1] == b[1]


def test_sync_follows_added_moved_and_removed_elements(sim_cell) -> None:
    wm, world = sim_cell.world.wm, sim_cell.world
    box = add_box(wm, "crate", (1.5, 0.0, 0.1), 0.2, cls="skiros:Table")
    sim_cell.clock.advance(0.01)  # the world model's change reaches the sim on the next step
    assert world.body_pose(world.body_of(box)).position == pytest.approx((1.5, 0.0, 0.1))
    with wm.transaction() as tx:
        tx.set_pose(box, Pose((1.6, 0.1, 0.1)))
    world.sync_from_world_model()
    assert world.body_pose(world.body_of(box)).position == pytest.approx((1.6, 0.1, 0.1))
    with wm.transaction() as tx:
        tx.remove_element(box)
    world.sync_from_world_model()
    assert box not in world.bodies()


def test_a_part_with_a_mesh_loads_it(tmp_path) -> None:
    wm = cell()
    with wm.transaction() as tx:
        tx.instantiate("kit:alternator_model", id=":alt", pose=Pose((1.0, 0.0, 0.1)))
    world = SimWorld(wm)
    shapes = world.bc.getCollisionShapeData(world.body_of(":alt"), -1)
    assert shapes[0][2] == 5  # GEOM_MESH
    world.close()


def test_missing_part_mesh_names_the_file() -> None:
    wm = cell()
    add_box(wm, "widget", (1.0, 0.0, 0.1), 0.05)
    with wm.transaction() as tx:
        tx.set_property(":widget", "skiros:meshUri", "meshes/no_such_widget.obj")
    with pytest.raises(MissingModelFileError, match=r"no_such_widget\.obj"):
        SimWorld(wm)


def test_missing_robot_urdf_names_the_file() -> None:
    wm = cell()
    with wm.transaction() as tx:
        tx.set_property(":arm", "skiros:modelUri", "/nowhere/robots/missing_arm.urdf")
    with pytest.raises(MissingModelFileError, match=r"missing_arm\.urdf"):
        build_sim(wm, robot=None)


def test_missing_mesh_in_a_urdf_names_the_mesh(tmp_path) -> None:
    urdf = tmp_path / "one_link.urdf"
    urdf.write_text(
        """<robot name="one"><link name="base"/>
        <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
        <limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
        <link name="l1"><collision><geometry><mesh filename="package://meshes/lost_link.stl"/></geometry></collision></link>
        </robot>"""
    )
    with pytest.raises(MissingModelFileError, match=r"lost_link\.stl"):
        build_sim(cell(), robot=str(urdf), cache_dir=tmp_path)


def test_reparenting_a_part_in_the_world_model_does_not_teleport_it(lab: WorldModel) -> None:
    sim = build_sim(lab)
    sim.clock.advance(0.2)
    before = scoring.true_pose(sim.world, ":alternator_1")
    with lab.transaction() as tx:
        tx.reparent(":alternator_1", ":gripper")
    sim.clock.advance(0.2)
    assert scoring.true_pose(sim.world, ":alternator_1").distance_to(before)[0] < 1e-3
    sim.close()
