"""Initial part detection on rendered kitting-lab frames with the Kinect v1 noise model: every part
found (centroid bound stated below), the pallet's pose and height, parts 2 cm apart kept apart,
a misplaced pallet still found, an empty pallet, a camera that does not see the pallet, and the
order of the candidates. Ground truth (true poses, segmentation) is used only to assert."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from devices.sim import build_sim
from devices.sim.noise import DepthNoise
from devices.sim.scoring import true_pose
from primitives.perception.part_detection import (
    DetectionParams,
    PalletRegion,
    PartDetection,
    Rectangle,
    check_depth,
    detect_parts,
    grid_clusters,
    min_area_rectangle,
)
from skiros.device.interfaces import RGBDFrame
from skiros.world import WorldModel
from skiros.world.pose import Pose
from tests.conftest import KITTING_LAB

#: The candidate's centroid is the mean of the points the camera sees (the top and the side
#: facing it), not the part's centre: within this horizontal distance of the true centre (m);
#: its ``centre`` (the middle of its box on the pallet) within the second bound.
CENTROID_XY_BOUND, CENTRE_XY_BOUND = 0.04, 0.03
#: The pallet top's centre and height, its yaw and its size (m, rad) against the truth.
PALLET_XY_BOUND, PALLET_HEIGHT_BOUND, PALLET_YAW_BOUND, PALLET_SIZE_BOUND = 0.015, 0.005, math.radians(1.0), 0.025


KINECT = DepthNoise.kinect_v1()


@dataclass
class Rendered:
    """One rendered workspace-camera frame of a scene and its ground truth."""

    frame: RGBDFrame
    camera: object
    region: PalletRegion
    parts: dict[str, np.ndarray]  # element → true world position
    bodies: dict[str, int]  # element → segmentation id
    pallet: Pose  # true pose of the pallet top's centre
    pallet_size: tuple[float, float]

    def detect(self, params: DetectionParams = DetectionParams()) -> PartDetection:  # noqa: B008
        return detect_parts(self.frame.depth, self.camera.intrinsics, self.frame.camera_pose, self.region, params)


def expected_region(wm: WorldModel) -> PalletRegion:
    """The region the world model expects the pallet in (as the skill layer builds it)."""
    sx, sy, sz = (float(wm.property(":pallet", f"skiros:size{a}")) for a in "XYZ")  # type: ignore[arg-type]
    return PalletRegion(wm.pose_of(":pallet") * Pose((0.0, 0.0, sz / 2)), (sx, sy))


def render(
    wm: WorldModel,
    camera: str = "camera_left",
    region: PalletRegion | None = None,
    captures: int = 1,
    noise: DepthNoise | None = KINECT,
) -> list[Rendered]:
    """Build the PyBullet twin of ``wm`` (Kinect v1 noise by default) and capture ``captures`` frames."""
    region = region or expected_region(wm)
    sim = build_sim(wm, camera_noise=noise)
    try:
        cam = sim.cameras[camera]
        parts = wm.instances_of("skiros:Part")
        truth = {p: np.asarray(true_pose(sim.world, p).position) for p in parts}
        bodies = {p: sim.world.body_of(p) for p in parts}
        pallet = true_pose(sim.world, ":pallet") * Pose((0.0, 0.0, 0.075))
        return [Rendered(cam.capture(), cam, region, truth, bodies, pallet, (1.2, 0.8)) for _ in range(captures)]
    finally:
        sim.close()


def lab() -> WorldModel:
    return WorldModel.from_scene(str(KITTING_LAB))


def without_parts(wm: WorldModel) -> WorldModel:
    with wm.transaction() as tx:
        for p in wm.instances_of("skiros:Part"):
            tx.remove_element(p, recursive=True)
    return wm


def dense_pallet() -> WorldModel:
    """Six alternators in a 3 × 2 block with 2 cm gaps, two compressors and a turned alternator."""
    wm = without_parts(lab())
    with wm.transaction() as tx:
        for x in (-0.16, 0.0, 0.16):  # alternators are 0.14 × 0.12: 2 cm gaps in x and y
            for y in (-0.07, 0.07):
                tx.instantiate("kit:alternator_model", parent=":pallet", pose=Pose((x, y, 0.135)))
        tx.instantiate("kit:compressor_model", parent=":pallet", pose=Pose((0.4, 0.2, 0.125)))
        tx.instantiate("kit:compressor_model", parent=":pallet", pose=Pose.from_xyz_rpy(-0.4, 0.2, 0.125, yaw=0.7))
        tx.instantiate("kit:alternator_model", parent=":pallet", pose=Pose.from_xyz_rpy(-0.4, -0.25, 0.135, yaw=-0.4))
    return wm


def random_pallet(seed: int, parts: int = 12) -> WorldModel:
    """The paper's pallet: 10 alternators and 2 compressors at random positions and yaws, at least
    19 cm apart (centre to centre), inside the pallet's 5 cm rim."""
    rng = np.random.default_rng(seed)
    wm = without_parts(lab())
    placed: list[tuple[float, float]] = []
    with wm.transaction() as tx:
        while len(placed) < parts:
            x, y = rng.uniform(-0.5, 0.5), rng.uniform(-0.3, 0.3)
            if any(math.hypot(x - a, y - b) < 0.19 for a, b in placed):
                continue
            placed.append((x, y))
            model, z = ("kit:alternator_model", 0.135) if len(placed) <= 10 else ("kit:compressor_model", 0.125)
            tx.instantiate(model, parent=":pallet", pose=Pose.from_xyz_rpy(x, y, z, yaw=rng.uniform(-math.pi, math.pi)))
    return wm


@pytest.fixture(scope="module")
def lab_frames() -> list[Rendered]:
    return render(lab(), captures=3)


@pytest.fixture(scope="module")
def dense_frames() -> list[Rendered]:
    return render(dense_pallet(), captures=3)


def match(det: PartDetection, scene: Rendered) -> dict[str, float]:
    """Each true part → horizontal error of the candidate nearest to it; asserts one-to-one."""
    errors: dict[str, float] = {}
    used: set[int] = set()
    for part, pos in scene.parts.items():
        d = [float(np.hypot(*(c.centroid[:2] - pos[:2]))) for c in det.candidates]
        i = int(np.argmin(d))
        assert i not in used, f"two parts matched to candidate {i}"
        used.add(i)
        errors[part] = d[i]
    return errors


def assert_pallet(det: PartDetection, scene: Rendered) -> None:
    assert det.pallet_pose is not None and det.pallet_size is not None and det.plane is not None
    got, want = det.pallet_pose, scene.pallet
    assert math.dist(got.position[:2], want.position[:2]) < PALLET_XY_BOUND
    assert abs(got.position[2] - want.position[2]) < PALLET_HEIGHT_BOUND
    yaw_err = (got.rpy()[2] - want.rpy()[2] + math.pi / 2) % math.pi - math.pi / 2
    assert abs(yaw_err) < PALLET_YAW_BOUND
    assert np.allclose(det.pallet_size, scene.pallet_size, atol=PALLET_SIZE_BOUND)
    assert det.plane.tilt() < math.radians(1.0) and det.plane.normal[2] > 0


def test_all_parts_of_the_lab_scene_are_found(lab_frames: list[Rendered]) -> None:
    for scene in lab_frames:
        det = scene.detect()
        assert det.status == "parts", det.message
        assert len(det.candidates) == len(scene.parts) == 4
        errors = match(det, scene)
        assert max(errors.values()) < CENTROID_XY_BOUND, errors
        for cand in det.candidates:
            true = min(scene.parts.values(), key=lambda p, c=cand: float(np.hypot(*(c.centroid[:2] - p[:2]))))
            assert np.hypot(*(cand.centre[:2] - true[:2])) < CENTRE_XY_BOUND
            assert scene.pallet.position[2] + 0.04 < cand.centre[2] < scene.pallet.position[2] + 0.08
        assert_pallet(det, scene)
        seg = scene.frame.segmentation
        assert seg is not None
        for cand in det.candidates:
            part = min(scene.parts, key=lambda p, c=cand: float(np.hypot(*(c.centroid[:2] - scene.parts[p][:2]))))
            on_part = seg[cand.pixels[:, 1], cand.pixels[:, 0]] == scene.bodies[part]
            assert on_part.mean() > 0.95, "a candidate's pixels are its part's"
            assert cand.points.shape == (len(cand.pixels), 3)
            assert 0.05 < cand.extent[2] < 0.13 and 0.08 < cand.extent[0] < 0.2
            top = scene.pallet.position[2]
            assert top + 0.02 < cand.centroid[2] < top + 0.12
        assert {"normals", "plane", "support", "clusters", "total"} <= set(det.timings)


def test_candidates_are_ordered_nearest_the_pallet_centre_first(lab_frames: list[Rendered]) -> None:
    scene = lab_frames[0]
    det = scene.detect()
    dist = [c.distance_to_centre for c in det.candidates]
    assert dist == sorted(dist)
    assert det.pallet_pose is not None
    centre = np.asarray(det.pallet_pose.position[:2])
    for c in det.candidates:
        assert c.distance_to_centre == pytest.approx(float(np.hypot(*(c.centroid[:2] - centre))))
    nearest_true = min(scene.parts.values(), key=lambda p: float(np.hypot(*(p[:2] - scene.pallet.position[:2]))))
    assert np.hypot(*(det.candidates[0].centroid[:2] - nearest_true[:2])) < CENTROID_XY_BOUND


def test_parts_two_centimetres_apart_are_separate_candidates(dense_frames: list[Rendered]) -> None:
    for scene in dense_frames:
        det = scene.detect()
        assert det.status == "parts"
        assert len(det.candidates) == len(scene.parts) == 9, [len(c.points) for c in det.candidates]
        assert max(match(det, scene).values()) < CENTROID_XY_BOUND
        assert_pallet(det, scene)


@pytest.mark.parametrize("seed", [11, 12, 13])
def test_all_twelve_parts_of_random_pallets_are_found(seed: int) -> None:
    scene = render(random_pallet(seed))[0]
    det = scene.detect()
    assert det.status == "parts"
    assert len(det.candidates) == len(scene.parts) == 12
    errors = match(det, scene)
    assert max(errors.values()) < CENTROID_XY_BOUND, errors
    assert_pallet(det, scene)


@pytest.mark.parametrize("noise", [None, DepthNoise.realsense_d435()], ids=["exact-depth", "realsense-d435"])
def test_other_depth_models_find_every_part_too(noise: DepthNoise | None) -> None:
    for wm in (dense_pallet(), random_pallet(21)):
        scene = render(wm, noise=noise)[0]
        det = scene.detect()
        assert len(det.candidates) == len(scene.parts), [len(c.points) for c in det.candidates]
        assert max(match(det, scene).values()) < CENTROID_XY_BOUND
        assert_pallet(det, scene)


def test_a_misplaced_pallet_is_found_where_it_really_is() -> None:
    """The world model believes the pallet 6 cm and 0.1 rad away from where the twin has it."""
    believed = lab()
    region = expected_region(believed)
    real = lab()
    with real.transaction() as tx:
        tx.set_pose(":pallet", real.pose_of(":pallet") * Pose.from_xyz_rpy(0.05, -0.035, 0.0, yaw=0.1))
    scene = render(real, region=region)[0]
    det = scene.detect()
    assert det.status == "parts"
    assert len(det.candidates) == 4
    assert max(match(det, scene).values()) < CENTROID_XY_BOUND
    assert_pallet(det, scene)


def test_an_empty_pallet_is_reported_as_empty() -> None:
    scene = render(without_parts(lab()))[0]
    det = scene.detect()
    assert det.status == "empty", det.message
    assert det.candidates == ()
    assert_pallet(det, scene)


def test_a_camera_that_does_not_see_the_pallet_reports_no_pallet() -> None:
    scene = render(lab(), camera="camera_right")[0]
    det = scene.detect()
    assert det.status == "no_pallet"
    assert "no horizontal surface in the expected pallet region" in det.message
    assert det.pallet_pose is None and det.plane is None and det.candidates == ()


def test_a_region_where_there_is_no_pallet_reports_no_pallet(lab_frames: list[Rendered]) -> None:
    scene = lab_frames[0]
    elsewhere = PalletRegion(Pose((2.5, 2.5, 0.15)), (1.2, 0.8))
    det = detect_parts(scene.frame.depth, scene.camera.intrinsics, scene.frame.camera_pose, elsewhere)
    assert det.status == "no_pallet" and "0 gravity-aligned points" in det.message


def test_bad_input_names_what_is_wrong(lab_frames: list[Rendered]) -> None:
    scene = lab_frames[0]
    with pytest.raises(ValueError, match=r"detect_parts: depth of shape \(10, 10\)"):
        detect_parts(np.zeros((10, 10)), scene.camera.intrinsics, scene.frame.camera_pose, scene.region)
    with pytest.raises(ValueError, match=r"PalletRegion\.size"):
        PalletRegion(Pose(), (1.0, -1.0))
    with pytest.raises(ValueError, match="min_height < max_height"):
        DetectionParams(min_height=0.5, max_height=0.1)


def test_min_area_rectangle_recovers_a_rotated_rectangle() -> None:
    rng = np.random.default_rng(2)
    local = rng.uniform([-0.6, -0.4], [0.6, 0.4], (2000, 2))
    local = np.vstack([local, [[0.6, 0.4], [-0.6, 0.4], [0.6, -0.4], [-0.6, -0.4]]])
    yaw = 0.4
    rot = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    rect = min_area_rectangle(local @ rot.T + [1.0, 2.0])
    assert rect.centre == pytest.approx((1.0, 2.0), abs=1e-9)
    assert rect.size == pytest.approx((1.2, 0.8), abs=1e-9)
    assert rect.yaw == pytest.approx(yaw, abs=1e-9)
    # the long side names the yaw, in [-π/2, π/2)
    tall = min_area_rectangle(np.array([[0, 0], [0.2, 0], [0.2, 1.0], [0, 1.0]]))
    assert tall.size == pytest.approx((1.0, 0.2)) and abs(tall.yaw) == pytest.approx(math.pi / 2)
    assert Rectangle((0, 0), 0.0, (1.0, 0.5)).shrunk(0.1).size == pytest.approx((0.8, 0.3))
    with pytest.raises(ValueError, match="degenerate"):
        min_area_rectangle(np.array([[0, 0], [1, 1], [2, 2], [3, 3]]))


def test_grid_clusters_join_within_a_cell_and_split_two_cells_apart() -> None:
    cell = 0.01
    a = np.c_[np.linspace(-0.1, -0.02, 50), np.zeros(50)]
    b = a + np.array([0.08 + 2 * cell + 1e-3, 0.0])  # 2.1 cells between a's last and b's first point
    labels = grid_clusters(np.vstack([a, b]), (0.3, 0.3), cell)
    assert len(set(labels[:50])) == 1 and len(set(labels[50:])) == 1 and labels[0] != labels[-1]
    c = a + np.array([0.08 + 0.9 * cell, 0.0])  # closer than one cell: always joined
    labels = grid_clusters(np.vstack([a, c]), (0.3, 0.3), cell)
    assert len(set(labels)) == 1
    sparse = grid_clusters(np.array([[0.0, 0.0], [0.001, 0.0], [0.2, 0.2]]), (0.3, 0.3), cell, min_cell_points=2)
    assert sparse[2] == -1 and sparse[0] == sparse[1] >= 0
    # a sliver one empty cell from a part 10× its size rejoins it; two equal parts stay apart
    big = np.c_[np.repeat(np.linspace(-0.1, 0.0, 40), 5), np.tile(np.linspace(0.0, 0.04, 5), 40)]
    sliver = np.c_[np.full(20, 0.021), np.linspace(0.0, 0.04, 20)]
    apart = grid_clusters(np.vstack([big, sliver]), (0.3, 0.3), cell)
    assert len(set(apart)) == 2
    merged = grid_clusters(np.vstack([big, sliver]), (0.3, 0.3), cell, merge_cells=2, merge_ratio=4.0)
    assert len(set(merged)) == 1
    twins = grid_clusters(np.vstack([big, big + np.array([0.121, 0.0])]), (0.3, 0.3), cell, merge_cells=2)
    assert len(set(twins)) == 2


def test_zero_and_infinite_depth_mean_no_return(lab_frames: list[Rendered]) -> None:
    scene = lab_frames[0]
    depth = scene.frame.depth.copy()
    missing = ~np.isfinite(depth)
    depth[missing] = 0.0
    lost = np.random.default_rng(0).random(depth.shape) < 0.01
    depth[lost] = np.inf  # 1 % scattered overflow readings
    clean = check_depth(depth, scene.camera.intrinsics, "test")
    assert np.isnan(clean[missing | lost]).all()
    np.testing.assert_array_equal(clean[~(missing | lost)], depth[~(missing | lost)])
    assert check_depth(scene.frame.depth, scene.camera.intrinsics, "test") is scene.frame.depth, "no copy when clean"
    det = detect_parts(depth, scene.camera.intrinsics, scene.frame.camera_pose, scene.region)
    assert det.status == "parts" and len(det.candidates) == 4
    assert max(match(det, scene).values()) < CENTROID_XY_BOUND
