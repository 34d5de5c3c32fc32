"""A kinematic simulation of a mission site: the true poses of marker-tagged bodies and of a
mobile base, a camera that sees fiducial markers, and odometry that drifts.

The world model holds what the robot *believes*; this module holds the *truth* (seeded): the
prior knowledge's poses of movable bodies are off by a few centimetres, and the base's odometry
drifts as it drives. The marker camera reports each marker it sees — in front of it, facing it,
within range and field of view — as a pose in its optical frame (x right, y down, z forward)
with Gaussian noise, the way a fiducial detector would from an image. Perception turns those
into body poses with the marker geometry the world model gives; localization into a base pose.
No physics: bodies move only when the robot carries them (:meth:`~devices.sim.marker_site.MarkerSite.pick` /
:meth:`~devices.sim.marker_site.MarkerSite.place`).

Rendering the markers as textures in PyBullet and detecting them in RGB images with OpenCV's
``aruco`` module is the next step (``docs/aimm.md``); this model stands in for the detector's
output, with the same geometry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from skiros.device.interfaces import CameraIntrinsics
from skiros.world.pose import Pose


@dataclass(frozen=True)
class MarkerTruth:
    """A marker as it really is: its ``body``, ``family``/``id``, its pose on the body and its size."""

    name: str
    body: str
    family: str
    id: int
    pose_on_body: Pose
    size: float = 0.1


@dataclass(frozen=True)
class MarkerSighting:
    """What the camera reports of one marker: its pose in the camera's optical frame."""

    family: str
    id: int
    pose: Pose


@dataclass(frozen=True)
class CameraModel:
    """Range, field of view and noise of the marker camera."""

    max_range: float = 9.0
    half_fov: float = math.radians(35.0)
    position_sigma: float = 0.004  # metres, per axis, growing with the distance (× d / 1 m)
    angle_sigma: float = math.radians(0.4)


def _rotation(rng: np.random.Generator, sigma: float) -> tuple[float, float, float, float]:
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis) or 1.0
    angle = rng.normal(0.0, sigma)
    s = math.sin(angle / 2)
    return (float(axis[0] * s), float(axis[1] * s), float(axis[2] * s), math.cos(angle / 2))


class MarkerSite:
    """The truth of one site: body poses in the world, the base pose, the markers on bodies."""

    def __init__(
        self,
        bodies: dict[str, Pose],
        markers: list[MarkerTruth],
        base: Pose,
        *,
        seed: int = 0,
        camera: CameraModel | None = None,
        odometry_drift: float = 0.02,
    ) -> None:
        self.bodies = dict(bodies)
        self.markers = list(markers)
        self.base = base
        self.camera = camera or CameraModel()
        self.odometry_drift = odometry_drift
        self.rng = np.random.default_rng(seed)
        self.held: dict[str, Pose] = {}  # body -> its pose in the base frame while carried
        self._scene: Any = None  # the PyBullet scene of the markers, made on the first render
        self._odometry = base

    # -- the base ---------------------------------------------------------------------------
    def drive(self, goal: Pose) -> Pose:
        """Drive to ``goal`` (a world pose); the true base ends there, the odometry's estimate
        drifts by a fraction of the distance. Returns the odometry's estimate."""
        dx = goal.position[0] - self.base.position[0]
        dy = goal.position[1] - self.base.position[1]
        distance = math.hypot(dx, dy)
        self.base = goal
        error = self.rng.normal(0.0, self.odometry_drift * distance, size=2)
        yaw_error = float(self.rng.normal(0.0, self.odometry_drift * 0.05 * distance))
        self._odometry = Pose.from_xyz_rpy(
            goal.position[0] + error[0], goal.position[1] + error[1], goal.position[2], yaw=goal.rpy()[2] + yaw_error
        )
        return self._odometry

    # -- carrying ---------------------------------------------------------------------------
    def pick(self, body: str, pose_in_base: Pose) -> None:
        """The arm took ``body``; it is carried at ``pose_in_base`` from now on."""
        self.held[body] = pose_in_base

    def place(self, body: str, pose_in_base: Pose) -> None:
        """The arm set ``body`` down at ``pose_in_base`` (relative to the true base)."""
        self.held.pop(body, None)
        self.bodies[body] = self.base * pose_in_base

    def body_pose(self, body: str) -> Pose:
        """A body's true world pose (scoring only)."""
        held = self.held.get(body)
        return self.base * held if held is not None else self.bodies[body]

    # -- the camera -------------------------------------------------------------------------
    def render(self, camera_in_base: Pose, intrinsics: CameraIntrinsics) -> np.ndarray:
        """An RGB image of the markers as they really are, from the camera at ``camera_in_base``:
        every marker a textured quad of its printed size in a PyBullet scene of its own."""
        from devices.sim.fiducials import MarkerScene

        if self._scene is None:
            self._scene = MarkerScene()
        scene = self._scene
        for m in self.markers:
            key = (m.family, m.id)
            pose = self.body_pose(m.body) * m.pose_on_body if m.body in self.bodies or m.body in self.held else None
            if pose is None:
                continue
            if key not in scene.bodies:
                scene.add(m.family, m.id, m.size, pose)
            else:
                scene.move(m.family, m.id, pose)
        return scene.render(self.base * camera_in_base, intrinsics)

    def close(self) -> None:
        if self._scene is not None:
            self._scene.close()
            self._scene = None

    def sightings(self, camera_in_base: Pose, bodies: set[str] | None = None) -> list[MarkerSighting]:
        """Markers the camera at ``camera_in_base`` (optical frame) sees, on ``bodies`` if given."""
        cam = self.base * camera_in_base
        to_camera = cam.inverse()
        model, rng = self.camera, self.rng
        seen = []
        for m in self.markers:
            if (bodies is not None and m.body not in bodies) or m.body in self.held or m.body not in self.bodies:
                continue
            pose = to_camera * self.bodies[m.body] * m.pose_on_body
            x, y, z = pose.position
            distance = math.sqrt(x * x + y * y + z * z)
            if z <= 0.05 or distance > model.max_range or math.atan2(math.hypot(x, y), z) > model.half_fov:
                continue
            normal = pose.rotate_vector((0.0, 0.0, 1.0))  # the marker's face points along its z
            if normal[0] * x + normal[1] * y + normal[2] * z >= 0.0:  # seen from behind
                continue
            sigma = model.position_sigma * max(distance, 0.3)
            noise = rng.normal(0.0, sigma, size=3)
            noisy = Pose((x + float(noise[0]), y + float(noise[1]), z + float(noise[2])), pose.orientation)
            seen.append(
                MarkerSighting(m.family, m.id, noisy * Pose((0.0, 0.0, 0.0), _rotation(rng, model.angle_sigma)))
            )
        return seen


def site_from_world(
    wm: object,
    base: str,
    *,
    movable: tuple[str, ...] = (),
    error: float = 0.03,
    seed: int = 0,
    camera: CameraModel | None = None,
    odometry_drift: float = 0.02,
) -> MarkerSite:
    """The truth of a site built from a world model's initial state (its digital twin): every
    body that carries markers, at its world pose; bodies of the ``movable`` classes off by
    ``error`` (m, per axis, and a tenth of it in radians of yaw), as prior knowledge is."""
    site = MarkerSite({}, [], Pose(), seed=seed, camera=camera, odometry_drift=odometry_drift)
    site.base = wm.pose_of(base)  # type: ignore[attr-defined]
    site._odometry = site.base
    add_bodies(site, wm, movable=movable, error=error)
    return site


def add_bodies(
    site: MarkerSite, wm: object, *, root: str | None = None, movable: tuple[str, ...] = (), error: float = 0.03
) -> None:
    """Add the marker-carrying bodies of ``wm`` (under ``root``) to the site's truth."""
    from skiros.world.interfaces.perception import markers_of
    from skiros.world.interfaces.vocabulary import FIDUCIAL_MARKER

    rng = site.rng
    bodies = sorted({wm.parent_of(m) for m in wm.instances_of(FIDUCIAL_MARKER, scene=root)} - {None})  # type: ignore[attr-defined]
    for body in bodies:
        if body in site.bodies:
            continue
        pose = wm.pose_of(body)  # type: ignore[attr-defined]
        if any(wm.is_a(body, c) for c in movable):  # type: ignore[attr-defined]
            dx, dy = rng.normal(0.0, error, size=2)
            pose = pose * Pose.from_xyz_rpy(float(dx), float(dy), 0.0, yaw=float(rng.normal(0.0, error / 10)))
        site.bodies[body] = pose
        for g in markers_of(wm, body):  # type: ignore[arg-type]
            site.markers.append(MarkerTruth(g.marker, body, g.family, g.id, g.pose, g.size))


def stones_in_view(site: MarkerSite, stones: dict[str, Pose], camera_in_base: Pose, sigma: float = 0.01) -> list[Pose]:
    """The segmentation of unknown objects: the world poses of ``stones`` (truth) the camera
    sees, as poses in the base frame with noise."""
    cam = site.base * camera_in_base
    to_base = site.base.inverse()
    found = []
    for pose in stones.values():
        rel = cam.inverse() * pose
        x, y, z = rel.position
        if z <= 0.05 or math.atan2(math.hypot(x, y), z) > site.camera.half_fov * 1.3 or z > site.camera.max_range:
            continue
        in_base = to_base * pose
        noise = site.rng.normal(0.0, sigma, size=2)
        found.append(
            Pose(
                (in_base.position[0] + float(noise[0]), in_base.position[1] + float(noise[1]), in_base.position[2]),
                in_base.orientation,
            )
        )
    return found
