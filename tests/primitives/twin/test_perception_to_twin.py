"""From the wrist camera's frame to the twin: segmentation, alignment (scored with the world's
ground truth, which only a test may read), grasps filtered by Eq. 3.3, and the image checker on
scenes built in the sandbox."""

import math

import numpy as np
import pytest

from devices.sim.sandbox import SimPhysicsSandbox
from devices.sim.tabletop import TabletopWorld
from primitives.motion.kinematics import ur10_model
from primitives.perception.antipodal_grasps import select_for_object, top_grasps
from primitives.perception.mesh_library import COLOURS, MeshLibrary
from primitives.twin.checker import Task, check, checker_camera
from primitives.twin.reachability import ReachabilityMap
from primitives.twin.tabletop import CHECKER_INTRINSICS, TwinPipeline
from skiros.device.manager import DeviceManager
from skiros.device.physics_sandbox import BodySpec, ShapePart
from skiros.world.pose import Pose


@pytest.fixture(scope="module")
def observed(tmp_path_factory):
    world = TabletopWorld(3)
    sandbox = SimPhysicsSandbox()
    devices = DeviceManager([*(world.devices.get(n) for n in world.devices.names()), sandbox])
    robot = ur10_model("tool0")
    reach = ReachabilityMap.cached(robot, "ur10_small", samples=2000, directory=tmp_path_factory.mktemp("reach"))
    pipe = TwinPipeline(devices, robot, world.run_until, world.wait, seed=3, reachability=reach)
    pipe.observe()
    yield world, pipe
    sandbox.release()
    world.close()


def test_segments_and_alignments_match_the_truth(observed):
    world, pipe = observed
    for noun, colour, name in (
        ("banana", "yellow", "banana"),
        ("basket", "red", "basket"),
        ("box", "brown", "wooden_box"),
    ):
        obj = pipe.twin_object(noun, colour)
        assert obj is not None, noun
        error = np.linalg.norm(np.asarray(obj.pose.position) - np.asarray(world.true_pose(name).position))
        assert error < 0.02, (noun, error)
        true_size = max(world.objects[name].size)
        assert abs(max(obj.mesh.size) - true_size) < 0.25 * true_size, (noun, obj.mesh.size)


def test_eq_3_3_keeps_the_grasps_on_the_object(observed):
    _, pipe = observed
    banana = pipe.twin_object("banana", "yellow")
    scene = [g for s in pipe.segments for g in top_grasps(s.points)]
    mine = select_for_object(scene, banana.segment.points)
    assert 0 < len(mine) < len(scene)
    centre = banana.segment.points.mean(axis=0)
    assert all(np.linalg.norm(g.centre[:2] - centre[:2]) < 0.15 for g in mine)


def _cube(name, colour, pose):
    return BodySpec(name, (ShapePart("box", (0.025,) * 3, rgba=(*COLOURS[colour], 1.0)),), pose, 0.1)


@pytest.mark.parametrize(("green", "stacked"), [((0.6, 0.0, 0.076), True), ((0.6, 0.08, 0.026), False)])
def test_the_checker_sees_a_stack_in_the_image(green, stacked):
    sb = SimPhysicsSandbox()
    try:
        sb.add_body(BodySpec("table", (ShapePart("box", (0.5, 0.5, 0.01)),), Pose((0.6, 0.0, -0.01))))
        sb.add_body(_cube("yellow", "yellow", Pose((0.6, 0.0, 0.0255))))
        sb.add_body(_cube("green", "green", Pose(green)))
        sb.simulate(0.5)
        image = sb.render(checker_camera(np.array([0.6, 0.0, 0.05])), CHECKER_INTRINSICS)
        assert check(image, Task("green", "yellow", "on")) is stacked
    finally:
        sb.release()


@pytest.mark.parametrize("flip", [True, False])
def test_the_checker_tells_a_cup_upside_down_from_upright(flip):
    sb = SimPhysicsSandbox()
    try:
        cup = MeshLibrary(np.random.default_rng(0)).generate("cup", "blue").scaled(0.09)
        sb.add_body(BodySpec("table", (ShapePart("box", (0.5, 0.5, 0.01)),), Pose((0.6, 0.0, -0.01))))
        sb.add_body(
            BodySpec(
                "box", (ShapePart("box", (0.07, 0.07, 0.035), rgba=(*COLOURS["brown"], 1.0)),), Pose((0.6, 0.0, 0.035))
            )
        )
        q = (1.0, 0.0, 0.0, 0.0) if flip else (0.0, 0.0, 0.0, 1.0)
        sb.add_body(BodySpec("cup", cup.parts, Pose((0.6, 0.0, 0.07 + cup.size[2] / 2 + 0.001), q), 0.1))
        sb.simulate(0.5)
        image = sb.render(checker_camera(np.array([0.6, 0.0, 0.1])), CHECKER_INTRINSICS)
        assert check(image, Task("blue", "brown", "on", upside_down=True)) is flip
        assert check(image, Task("blue", "brown", "on")) is True
    finally:
        sb.release()
    assert math.isfinite(cup.size[2])


@pytest.mark.parametrize(("tilt", "upside_down"), [(12.0, True), (90.0, False)])
def test_the_checker_sees_an_askew_cup_upside_down_and_a_lying_one_not(tilt, upside_down):
    sb = SimPhysicsSandbox()
    try:
        cup = MeshLibrary(np.random.default_rng(0)).generate("cup", "blue").scaled(0.09)
        sb.add_body(BodySpec("table", (ShapePart("box", (0.5, 0.5, 0.01)),), Pose((0.6, 0.0, -0.01))))
        sb.add_body(
            BodySpec(
                "box", (ShapePart("box", (0.07, 0.07, 0.035), rgba=(*COLOURS["brown"], 1.0)),), Pose((0.6, 0.0, 0.035))
            )
        )
        t = math.radians(tilt)
        # upside down (half a turn about x), then tilted about y; static, its lowest point on the box
        turn = Pose((0, 0, 0), (0.0, math.sin(t / 2), 0.0, math.cos(t / 2))) * Pose((0, 0, 0), (1.0, 0.0, 0.0, 0.0))
        z = 0.07 + cup.size[2] / 2 * math.cos(t) + cup.size[0] / 2 * math.sin(t)
        sb.add_body(BodySpec("cup", cup.parts, Pose((0.6, 0.0, z), turn.orientation), 0.0))
        image = sb.render(checker_camera(np.array([0.6, 0.0, 0.1])), CHECKER_INTRINSICS)
        assert check(image, Task("blue", "brown", "on", upside_down=True)) is upside_down
    finally:
        sb.release()


def _stack_scene(sb, green_half, green_pose, *, occluder=False):
    sb.add_body(BodySpec("table", (ShapePart("box", (0.5, 0.5, 0.01)),), Pose((0.6, 0.0, -0.01))))
    sb.add_body(_cube("yellow", "yellow", Pose((0.6, 0.0, 0.0255))))
    if occluder:  # a tall red box in front of the support, from the robot's side
        red = (*COLOURS["red"], 1.0)
        sb.add_body(BodySpec("wall", (ShapePart("box", (0.01, 0.03, 0.12), rgba=red),), Pose((0.5, 0.0, 0.12))))
    parts = (ShapePart("box", (green_half,) * 3, rgba=(*COLOURS["green"], 1.0)),)
    sb.add_body(BodySpec("green", parts, green_pose, 0.0))


@pytest.mark.parametrize(
    ("half", "pose", "stacked"),
    [
        # a bigger cube overhanging the support towards the camera: the support's top edge hidden
        (0.033, Pose((0.585, 0.0, 0.051 + 0.033)), True),
        # a cube turned 45° on the support: the support's top shows in pieces beside it
        (0.02, Pose((0.6, 0.0, 0.051 + 0.02), (0.0, 0.0, math.sin(math.pi / 8), math.cos(math.pi / 8))), True),
        # the bigger cube beside the support on the table, touching it
        (0.033, Pose((0.6, 0.06, 0.033)), False),
    ],
)
def test_the_checker_sees_stacks_the_support_is_partly_hidden_in(half, pose, stacked):
    sb = SimPhysicsSandbox()
    try:
        _stack_scene(sb, half, pose)
        image = sb.render(checker_camera(np.array([0.6, 0.0, 0.05])), CHECKER_INTRINSICS)
        assert check(image, Task("green", "yellow", "on")) is stacked
    finally:
        sb.release()


def test_the_checker_looks_past_an_object_in_front_of_the_support():
    from primitives.twin.checker import clearest_view

    sb = SimPhysicsSandbox()
    try:
        _stack_scene(sb, 0.025, Pose((0.0, 0.0, -5.0)), occluder=True)  # the green cube still in the hand
        target = np.array([0.6, 0.0, 0.05])
        view = clearest_view(lambda cam: sb.render(cam, CHECKER_INTRINSICS), target, "yellow")
        assert not np.allclose(view.as_matrix(), checker_camera(target).as_matrix())  # the front one is blocked
        sb.set_pose("green", Pose((0.6, 0.0, 0.0765)))
        assert check(sb.render(view, CHECKER_INTRINSICS), Task("green", "yellow", "on"))
    finally:
        sb.release()
