"""The twin's pieces on their own: the sandbox, Eq. 3.10, the GP ranking, simulate-before-execute
with a second use (choosing a kitting compartment), the reachability map."""

import math

import numpy as np
import pytest

from devices.sim.sandbox import SimPhysicsSandbox
from primitives.motion.kinematics import ur10_model
from primitives.twin.arm_motion import TCP_OFFSET
from primitives.twin.reachability import ReachabilityMap, farthest_point_rotations, rotation_bins
from primitives.twin.simulate_before_execute import simulate_before_execute
from primitives.twin.success_model import L_R, SuccessModel, phi
from skiros.device.interfaces import CameraIntrinsics
from skiros.device.physics_sandbox import BodySpec, ShapePart
from skiros.world.pose import Pose


@pytest.fixture
def sandbox():
    sb = SimPhysicsSandbox()
    yield sb
    sb.release()


def test_phi_scales_translation_and_rotation_and_identifies_antipodes():
    q = np.array([0.0, 0.0, math.sin(0.05), math.cos(0.05)])  # 0.1 rad about z
    f = phi(np.array([1.0, 0.0, 0.0]), q)[0]
    assert f[:3] == pytest.approx([0.2, 0.0, 0.0])
    assert f[5] == pytest.approx(0.1 / L_R)
    assert phi(np.zeros(3), -q)[0] == pytest.approx(phi(np.zeros(3), q)[0])


def test_gp_ranks_near_successes_above_near_failures():
    rng = np.random.default_rng(0)
    x = np.vstack([rng.normal(0, 0.3, (6, 6)), rng.normal(3, 0.3, (6, 6))])
    y = np.array([1] * 6 + [0] * 6)
    p = SuccessModel().fit_predict(x, y, np.vstack([np.zeros(6), np.full(6, 3.0)]))
    assert p[0] > 0.5 > p[1]
    assert SuccessModel().fit_predict(x[:3], np.zeros(3, int)).tolist() == [0.0, 0.0, 0.0]


def _tray(name, centre, inner, depth=0.04, t=0.003):
    hx, hy = inner[0] / 2 + t, inner[1] / 2 + t
    parts = (
        ShapePart("box", (hx, hy, t), Pose((0, 0, -depth / 2))),
        ShapePart("box", (t, hy, depth / 2), Pose((hx, 0, 0))),
        ShapePart("box", (t, hy, depth / 2), Pose((-hx, 0, 0))),
        ShapePart("box", (hx, t, depth / 2), Pose((0, hy, 0))),
        ShapePart("box", (hx, t, depth / 2), Pose((0, -hy, 0))),
    )
    return BodySpec(name, parts, Pose(centre))


def test_simulate_before_execute_chooses_the_compartment_a_part_fits(sandbox):
    """The second use: which kitting compartment to drop a 6 cm part into. One compartment is
    too narrow; the part comes to rest on its walls. Simulated and checked from a depth image."""
    sandbox.add_body(BodySpec("floor", (ShapePart("box", (0.5, 0.5, 0.01)),), Pose((0, 0, -0.01))))
    compartments = {"narrow": (0.0, -0.1, 0.02), "wide": (0.0, 0.1, 0.02)}
    sandbox.add_body(_tray("narrow", compartments["narrow"], (0.05, 0.05)))
    sandbox.add_body(_tray("wide", compartments["wide"], (0.09, 0.09)))
    part = BodySpec("part", (ShapePart("box", (0.03, 0.03, 0.015), rgba=(0.9, 0.4, 0.1, 1)),), Pose((0, 0, 1)), 0.2)
    sandbox.add_body(part)
    start = sandbox.save()
    k = CameraIntrinsics(160, 120, 150.0, 150.0, 79.5, 59.5, 0.05, 3.0)

    def simulate(name):
        sandbox.restore(start)
        x, y, z = compartments[name]
        sandbox.set_pose("part", Pose((x, y, z + 0.08)))
        sandbox.simulate(1.0)
        eye = Pose.from_matrix(np.array([[1, 0, 0, x], [0, -1, 0, y], [0, 0, -1, 0.6], [0, 0, 0, 1.0]]))
        return sandbox.render(eye, k)

    def check(name, image):  # the part's visible top below the compartment's rim (0.04 m)
        depth = image.depth[image.mask("part")]
        return bool(depth.size and 0.6 - np.nanmin(depth) < 0.04)

    ranked = simulate_before_execute(list(compartments), simulate, check)
    assert [r.candidate for r in ranked] == ["wide", "narrow"]
    assert ranked[0].label and not ranked[1].label


def test_reachability_map_is_stored_and_queried(tmp_path):
    robot = ur10_model("tool0")
    built = ReachabilityMap.cached(robot, "ur10_test", samples=3000, tcp=TCP_OFFSET, directory=tmp_path)
    path = ReachabilityMap.path_for("ur10_test", 3000, 0.01, 720, tmp_path)
    assert path.is_file()
    loaded = ReachabilityMap.load(path)
    assert len(loaded.voxels) == len(built.voxels)
    q = np.zeros(robot.dof)
    near = loaded.rotations_near(np.asarray((robot.fk(q) * TCP_OFFSET).position), search_range=0.3)
    assert len(near) > 0
    assert np.allclose(np.linalg.norm(near, axis=1), 1.0)
    assert loaded.rotations_near(np.array([10.0, 10.0, 10.0])).shape == (0, 4)
    # a voxel of the map holds a sample or two; asking for more pools the voxels around it
    occupied = (loaded.voxels[0] + 0.5) * loaded.voxel
    own = loaded.rotations_near(occupied, search_range=0.3)
    pooled = loaded.rotations_near(occupied, search_range=0.3, at_least=len(own) + 1)
    assert len(own) == len(loaded.voxel_bins[0]) and len(pooled) > len(own)


def test_farthest_point_rotations_spread_out():
    bins = rotation_bins(200)
    picked = farthest_point_rotations(bins, 5, np.random.default_rng(0))
    angles = [2 * math.acos(min(1.0, abs(float(a @ b)))) for i, a in enumerate(picked) for b in picked[i + 1 :]]
    assert min(angles) > math.radians(60)


def test_a_robustness_score_orders_the_accepted_candidates():
    # candidate → how many of three simulations succeeded; all three candidates pass the checker
    runs = {"fragile": 1, "robust": 3, "middling": 2}
    ranked = simulate_before_execute(
        list(runs),
        simulate=lambda c: runs[c],
        check=lambda c, successes: successes >= 1,
        score=lambda c, successes: successes / 3,
    )
    assert [r.candidate for r in ranked] == ["robust", "middling", "fragile"]
