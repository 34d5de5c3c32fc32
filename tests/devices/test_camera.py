"""The simulated RGB-D camera: depth matches the scene geometry, projection matches the
segmentation, noise within its model, determinism under a seed."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pybullet as p
import pytest

from devices.sim.camera import (
    SimRGBDCamera,
    intrinsics_from_fov,
    kinect_v1_intrinsics,
    look_at,
    projection_matrix,
    realsense_d435_intrinsics,
    zbuffer_to_depth,
)
from devices.sim.noise import DepthNoise
from skiros.device.interfaces import CameraIntrinsics, RGBDCamera
from skiros.world.pose import Pose

DOWN = (1.0, 0.0, 0.0, 0.0)  # optical z along world −z, x along world x, y along world −y


class Scene:
    """A DIRECT pybullet world with a ground plane and boxes (what SimWorld offers: ``client``)."""

    def __init__(self) -> None:
        self.client = p.connect(p.DIRECT)
        self.time = 1.25
        col = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=self.client)
        self.plane = p.createMultiBody(0, col, -1, physicsClientId=self.client)

    def box(self, half: tuple[float, float, float], position: tuple[float, float, float]) -> int:
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=self.client)
        vis = p.createVisualShape(
            p.GEOM_BOX, halfExtents=half, rgbaColor=[0.8, 0.3, 0.2, 1], physicsClientId=self.client
        )
        return p.createMultiBody(0, col, vis, basePosition=position, physicsClientId=self.client)

    def close(self) -> None:
        p.disconnect(self.client)


@pytest.fixture
def scene() -> Iterator[Scene]:
    s = Scene()
    yield s
    s.close()


def camera(scene: Scene, pose: Pose, k: CameraIntrinsics | None = None, **kw: object) -> SimRGBDCamera:
    return SimRGBDCamera(scene, "cam", lambda: pose, k or kinect_v1_intrinsics(), **kw)  # type: ignore[arg-type]


def test_frame_contents(scene: Scene) -> None:
    pose = Pose((0.0, 0.0, 1.5), DOWN)
    cam = camera(scene, pose)
    assert isinstance(cam, RGBDCamera) and cam.kind == "camera" and cam.extrinsics() == pose
    frame = cam.capture()
    assert frame.rgb.shape == (480, 640, 3) and frame.rgb.dtype == np.uint8
    assert frame.depth.shape == (480, 640) and frame.depth.dtype == np.float32
    assert frame.segmentation is not None and frame.segmentation.dtype == np.int32
    assert frame.camera_pose == pose and frame.stamp == 1.25
    assert camera(scene, pose, clock=lambda: 3.5).capture().stamp == 3.5
    assert frame.info["camera"] == "cam"


def test_depth_of_a_plane_is_exact_without_noise(scene: Scene) -> None:
    """Looking straight down from 1.5 m every pixel sees the floor at z = 1.5 m, up to the
    z-buffer's float precision."""
    frame = camera(scene, Pose((0.3, -0.2, 1.5), DOWN)).capture()
    assert np.isfinite(frame.depth).all()
    np.testing.assert_allclose(frame.depth, 1.5, atol=1e-4)
    assert (frame.segmentation == scene.plane).all()


def test_depth_of_a_tilted_view_of_the_plane(scene: Scene) -> None:
    """A camera at height h pitched down: the floor's depth along the optical axis is
    h / (ray · down) per pixel — a check of depth *and* of the pixel rays."""
    k = intrinsics_from_fov(320, 240, 60.0)
    eye = (0.0, 0.0, 1.2)
    pose = look_at(eye, (1.0, 0.0, 0.0))
    depth = camera(scene, pose, k).capture().depth
    rot = pose.as_matrix()[:3, :3]
    u, v = np.meshgrid(np.arange(k.width), np.arange(k.height))
    rays = np.stack([(u - k.cx) / k.fx, (v - k.cy) / k.fy, np.ones_like(u, dtype=float)], -1) @ rot.T
    with np.errstate(divide="ignore"):
        expected = np.where(rays[..., 2] < -1e-3, eye[2] / -rays[..., 2], np.nan)
    seen = np.isfinite(expected) & (expected < k.far * 0.9)
    assert seen.sum() > 0.5 * k.width * k.height
    np.testing.assert_allclose(depth[seen], expected[seen], rtol=2e-4, atol=1e-4)
    assert np.isnan(depth[~np.isfinite(expected)]).all()  # sky: no return


@pytest.mark.parametrize("noise", [DepthNoise.kinect_v1(), DepthNoise.realsense_d435()], ids=["kinect", "d435"])
def test_box_face_at_a_known_distance(scene: Scene, noise: DepthNoise) -> None:
    """A camera 1.0 m in front of a box face, looking at it horizontally: the face's depth is
    exactly 1.0 m without noise and within 3σ of the noise model (plus half a quantization
    level and the mm output unit) with it."""
    box = scene.box((0.1, 0.15, 0.15), (1.1, 0.0, 0.5))  # face at x = 1.0
    pose = look_at((0.0, 0.0, 0.5), (1.0, 0.0, 0.5))
    k = kinect_v1_intrinsics()
    exact = camera(scene, pose, k).capture()
    face = exact.segmentation == box
    assert face.sum() > 5000
    np.testing.assert_allclose(exact.depth[face], 1.0, atol=1e-4)

    noisy = camera(scene, pose, k, noise=noise, seed=11).capture()
    # the face's interior (away from its edges, where dropout and lateral noise act)
    inner = face.copy()
    for axis in (0, 1):
        for shift in (-4, 4):
            inner &= np.roll(face, shift, axis=axis)
    d = noisy.depth[inner]
    assert np.isfinite(d).mean() > 0.99
    d = d[np.isfinite(d)]
    tol = 3 * float(noise.axial_sigma(np.array(1.0), math.radians(15))) + float(noise.quantization_step(1.0, k.fx)) / 2
    tol += noise.depth_unit
    assert np.mean(np.abs(d - 1.0) <= tol) > 0.99
    assert abs(float(d.mean()) - 1.0) < 0.002
    assert 0.3 * tol / 3 < float(d.std()) < tol


def test_projection_matches_the_segmentation(scene: Scene) -> None:
    """Projecting known 3D points with the intrinsics lands on the pixel whose segmentation
    shows that body, for an oblique camera and several boxes."""
    centres = [(0.3, 0.2, 0.05), (-0.25, 0.1, 0.08), (0.05, -0.3, 0.04), (0.4, -0.25, 0.06)]
    boxes = [scene.box((0.04, 0.04, c[2]), c) for c in centres]
    pose = look_at((-0.6, -0.9, 1.1), (0.05, 0.0, 0.0))
    for k in (kinect_v1_intrinsics(), intrinsics_from_fov(333, 251, 70.0)):
        seg = camera(scene, pose, k).capture().segmentation
        assert seg is not None
        inv = pose.inverse()
        for body, c in zip(boxes, centres, strict=True):
            top = inv.transform_point((c[0], c[1], 2 * c[2]))
            u, v = k.fx * top[0] / top[2] + k.cx, k.fy * top[1] / top[2] + k.cy
            assert 0 <= u < k.width and 0 <= v < k.height
            assert seg[round(v), round(u)] == body


def test_covered_pixels_are_those_whose_centres_project_inside(scene: Scene) -> None:
    """The pixel convention is exact (OpenCV: centres at integer coordinates): a box's top
    face, seen from straight above, covers exactly the pixels whose centres fall inside it."""
    half = (0.053, 0.031, 0.04)
    body = scene.box(half, (0.0, 0.0, half[2]))
    for k in (kinect_v1_intrinsics(), intrinsics_from_fov(301, 199, 50.0)):
        seg = camera(scene, Pose((0.0, 0.0, 1.0), DOWN), k).capture().segmentation
        z = 1.0 - 2 * half[2]
        inside_u = np.abs((np.arange(k.width) - k.cx) / k.fx * z) < half[0]
        inside_v = np.abs((np.arange(k.height) - k.cy) / k.fy * z) < half[1]
        np.testing.assert_array_equal(seg == body, inside_v[:, None] & inside_u[None, :])


def test_same_seed_same_frames(scene: Scene) -> None:
    scene.box((0.1, 0.1, 0.1), (0.0, 0.0, 0.1))
    pose = look_at((0.8, 0.5, 1.0), (0.0, 0.0, 0.1))
    noise = DepthNoise.realsense_d435()
    a = [camera(scene, pose, noise=noise, seed=5).capture().depth for _ in range(1)]
    cam1, cam2 = camera(scene, pose, noise=noise, seed=5), camera(scene, pose, noise=noise, seed=5)
    f1 = [cam1.capture().depth for _ in range(2)]
    f2 = [cam2.capture().depth for _ in range(2)]
    np.testing.assert_array_equal(f1[0], a[0])
    np.testing.assert_array_equal(f1[1], f2[1])
    assert not np.array_equal(f1[0], f1[1], equal_nan=True)  # successive frames differ
    other = camera(scene, pose, noise=noise, seed=6).capture().depth
    assert not np.array_equal(other, f1[0], equal_nan=True)


def test_mount_is_read_at_each_capture(scene: Scene) -> None:
    poses = iter([Pose((0.0, 0.0, 1.0), DOWN), Pose((0.0, 0.0, 2.0), DOWN)])
    cam = SimRGBDCamera(scene, "cam", lambda: next(poses), kinect_v1_intrinsics())
    assert float(np.median(cam.capture().depth)) == pytest.approx(1.0, abs=1e-4)
    frame = cam.capture()
    assert float(np.median(frame.depth)) == pytest.approx(2.0, abs=1e-4) and frame.camera_pose.position[2] == 2.0


def test_intrinsics_helpers_and_matrices() -> None:
    k = intrinsics_from_fov(640, 480, 90.0)
    assert k.fx == pytest.approx(320.0) and k.fy == k.fx and (k.cx, k.cy) == (319.5, 239.5)
    d = realsense_d435_intrinsics()
    assert d.fx == pytest.approx(320 / math.tan(math.radians(43.5)))
    assert d.fy == pytest.approx(240 / math.tan(math.radians(29.0)))
    with pytest.raises(ValueError, match="field of view"):
        intrinsics_from_fov(640, 480, 180.0)
    with pytest.raises(ValueError, match="near < far"):
        intrinsics_from_fov(640, 480, 60.0, near=1.0, far=0.5)
    # the projection maps a point at the far plane to NDC depth 1 and one at near to −1
    proj = projection_matrix(k)
    for z, ndc in ((k.near, -1.0), (k.far, 1.0)):
        clip = proj @ np.array([0.0, 0.0, -z, 1.0])
        assert clip[2] / clip[3] == pytest.approx(ndc)
    zb = np.array([[0.0, 0.5, 1.0]], dtype=np.float32)
    depth = zbuffer_to_depth(zb, 0.1, 10.0)
    assert depth[0, 0] == pytest.approx(0.1) and depth[0, 1] == pytest.approx(2 * 0.1 * 10 / 10.1, rel=1e-5)
    assert np.isnan(depth[0, 2])


def test_look_at() -> None:
    pose = look_at((0.0, 0.0, 1.0), (1.0, 0.0, 1.0))
    m = pose.as_matrix()
    np.testing.assert_allclose(m[:3, 2], (1, 0, 0), atol=1e-12)  # forward
    np.testing.assert_allclose(m[:3, 0], (0, -1, 0), atol=1e-12)  # right
    np.testing.assert_allclose(m[:3, 1], (0, 0, -1), atol=1e-12)  # down
    with pytest.raises(ValueError, match="parallel"):
        look_at((0.0, 0.0, 1.0), (0.0, 0.0, 0.0))


def test_world_without_a_client_is_refused() -> None:
    with pytest.raises(TypeError, match="client"):
        SimRGBDCamera(object(), "cam", Pose, kinect_v1_intrinsics())
