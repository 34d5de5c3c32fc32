"""The robot's physics sandbox in PyBullet: a second, private client for the twin it builds.

:class:`SimPhysicsSandbox` implements :class:`skiros.device.physics_sandbox.PhysicsSandbox`
with its own ``BulletClient`` (DIRECT), separate from the world the robot acts in: the twin
primitives (``primitives.twin``) drive it through the interface and never import PyBullet. Bodies
are compounds of boxes, cylinders, capsules and spheres (:func:`create_compound`, shared with the
tabletop world so that both engines see shapes the same way); rendering is TinyRenderer with
the camera conventions of :mod:`devices.sim.camera`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p
from pybullet_utils.bullet_client import BulletClient

from devices.sim.camera import TINY_RENDERER_PIXEL_OFFSET, _gl, projection_matrix, view_matrix, zbuffer_to_depth
from devices.sim.quiet import quiet_output
from devices.sim.world import from_bullet, to_bullet
from skiros.device.interfaces import CameraIntrinsics
from skiros.device.physics_sandbox import BodySpec, PhysicsSandbox, SandboxImage, ShapePart
from skiros.world.pose import Pose

#: PyBullet's limit of shapes in one compound (more crash its shape arrays)
MAX_PARTS = 16

_GEOM = {"box": p.GEOM_BOX, "cylinder": p.GEOM_CYLINDER, "capsule": p.GEOM_CAPSULE, "sphere": p.GEOM_SPHERE}


def create_compound(bc: BulletClient, spec: BodySpec) -> int:
    """A PyBullet multibody of ``spec``'s parts with its mass, friction and restitution.

    The body frame is ``spec``'s frame (the centre of mass is placed at the parts' volume-weighted
    centre, so hollow and curved shapes tip as they should)."""
    parts = spec.parts
    if len(parts) > MAX_PARTS:
        raise ValueError(f"body '{spec.name}' has {len(parts)} parts; PyBullet takes at most {MAX_PARTS} in one shape")
    com = _centre_of_volume(parts) if spec.mass > 0 else np.zeros(3)
    kinds, halves, radii, lengths, positions, orientations, colours = [], [], [], [], [], [], []
    for part in parts:
        kinds.append(_GEOM[part.kind])
        d = part.dims
        halves.append(tuple(d) if part.kind == "box" else (0.01, 0.01, 0.01))
        radii.append(d[0] if part.kind != "box" else 0.01)
        lengths.append(d[1] if part.kind in ("cylinder", "capsule") else 0.01)
        positions.append(tuple(np.asarray(part.pose.position) - com))
        orientations.append(tuple(part.pose.orientation))
        colours.append(part.rgba)
    col = bc.createCollisionShapeArray(
        kinds,
        radii=radii,
        halfExtents=halves,
        lengths=lengths,
        collisionFramePositions=positions,
        collisionFrameOrientations=orientations,
    )
    vis = bc.createVisualShapeArray(
        kinds,
        radii=radii,
        halfExtents=halves,
        lengths=lengths,
        visualFramePositions=positions,
        visualFrameOrientations=orientations,
        rgbaColors=colours,
    )
    base_pos = spec.pose.transform_point((float(com[0]), float(com[1]), float(com[2])))
    body = bc.createMultiBody(spec.mass, col, vis, base_pos, spec.pose.orientation)
    bc.changeDynamics(
        body,
        -1,
        lateralFriction=spec.friction,
        restitution=spec.restitution,
        rollingFriction=spec.rolling_friction,
        spinningFriction=spec.spinning_friction,
    )
    return body


def _centre_of_volume(parts: tuple[ShapePart, ...]) -> np.ndarray:
    volumes, centres = [], []
    for part in parts:
        d = part.dims
        if part.kind == "box":
            v = 8 * d[0] * d[1] * d[2]
        elif part.kind == "sphere":
            v = 4 / 3 * np.pi * d[0] ** 3
        elif part.kind == "cylinder":
            v = np.pi * d[0] ** 2 * d[1]
        else:
            v = np.pi * d[0] ** 2 * d[1] + 4 / 3 * np.pi * d[0] ** 3
        volumes.append(v)
        centres.append(part.pose.position)
    w = np.asarray(volumes)
    return (np.asarray(centres) * w[:, None]).sum(axis=0) / w.sum()


def body_origin_pose(bc: BulletClient, body: int, spec: BodySpec) -> Pose:
    """The pose of ``spec``'s frame for a body made by :func:`create_compound` (its base sits at
    the centre of volume)."""
    com = _centre_of_volume(spec.parts) if spec.mass > 0 else np.zeros(3)
    pos, orn = bc.getBasePositionAndOrientation(body)
    return from_bullet(pos, orn) * Pose(tuple(float(-c) for c in com))  # type: ignore[arg-type]


def set_origin_pose(bc: BulletClient, body: int, spec: BodySpec, pose: Pose) -> None:
    """Put a :func:`create_compound` body's frame at ``pose``, at rest."""
    com = _centre_of_volume(spec.parts) if spec.mass > 0 else np.zeros(3)
    base = pose * Pose(tuple(float(c) for c in com))  # type: ignore[arg-type]
    bc.resetBasePositionAndOrientation(body, *to_bullet(base))
    bc.resetBaseVelocity(body, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


def render(bc: BulletClient, camera_pose: Pose, k: CameraIntrinsics) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """TinyRenderer RGB, metric depth (NaN = nothing) and body ids of a client, from an optical frame."""
    projection = _gl(projection_matrix(k, TINY_RENDERER_PIXEL_OFFSET))
    _, _, rgba, zbuf, seg = bc.getCameraImage(
        k.width,
        k.height,
        viewMatrix=_gl(view_matrix(camera_pose)),
        projectionMatrix=projection,
        renderer=p.ER_TINY_RENDERER,
        flags=p.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX,
    )
    rgb = np.asarray(rgba, dtype=np.uint8).reshape(k.height, k.width, 4)[..., :3].copy()
    depth = zbuffer_to_depth(np.asarray(zbuf, dtype=np.float32).reshape(k.height, k.width), k.near, k.far)
    raw = np.asarray(seg, dtype=np.int64).reshape(k.height, k.width)
    ids = np.where(raw >= 0, raw & ((1 << 24) - 1), -1).astype(np.int32)  # object id, link index dropped
    return rgb, depth, ids


@dataclass
class _Body:
    spec: BodySpec
    id: int


class SimPhysicsSandbox(PhysicsSandbox):
    """A :class:`~skiros.device.physics_sandbox.PhysicsSandbox` in its own PyBullet client (DIRECT, 240 Hz, gravity −z)."""

    def __init__(self, name: str = "twin_physics", *, time_step: float = 1.0 / 240.0, solver_iterations: int = 50):
        super().__init__(name)
        with quiet_output():
            self.bc = BulletClient(connection_mode=p.DIRECT)
        self.time_step = time_step
        self.bc.setPhysicsEngineParameter(
            fixedTimeStep=time_step, numSolverIterations=solver_iterations, deterministicOverlappingPairs=1
        )
        self.bc.setGravity(0.0, 0.0, -9.81)
        self._bodies: dict[str, _Body] = {}
        self._saved: dict[int, dict[str, tuple[BodySpec, Pose]]] = {}
        #: simulated seconds run, all told (for the benchmarks' robot-time figures)
        self.simulated_seconds = 0.0

    def clear(self) -> None:
        for name in list(self._bodies):
            self.remove_body(name)

    def add_body(self, spec: BodySpec) -> None:
        if spec.name in self._bodies:
            self.remove_body(spec.name)
        self._bodies[spec.name] = _Body(spec, create_compound(self.bc, spec))

    def remove_body(self, name: str) -> None:
        body = self._bodies.pop(name)
        self.bc.removeBody(body.id)

    def names(self) -> list[str]:
        return list(self._bodies)

    def set_pose(self, name: str, pose: Pose) -> None:
        body = self._bodies[name]
        set_origin_pose(self.bc, body.id, body.spec, pose)

    def body_pose(self, name: str) -> Pose:
        body = self._bodies[name]
        return body_origin_pose(self.bc, body.id, body.spec)

    def simulate(self, seconds: float) -> None:
        if seconds < 0 or not np.isfinite(seconds):
            raise ValueError(f"simulate: a finite, non-negative time, not {seconds}")
        for _ in range(round(seconds / self.time_step)):
            self.bc.stepSimulation()
        self.simulated_seconds += seconds

    def render(self, camera_pose: Pose, intrinsics: CameraIntrinsics) -> SandboxImage:
        rgb, depth, ids = render(self.bc, camera_pose, intrinsics)
        labels = {b.id: name for name, b in self._bodies.items()}
        return SandboxImage(rgb, depth, ids, labels, camera_pose, intrinsics)

    def save(self) -> int:
        handle = len(self._saved) + 1
        self._saved[handle] = {name: (b.spec, self.body_pose(name)) for name, b in self._bodies.items()}
        return handle

    def restore(self, handle: int) -> None:
        state = self._saved[handle]
        for name in [n for n in self._bodies if n not in state or self._bodies[n].spec is not state[n][0]]:
            self.remove_body(name)
        for name, (spec, pose) in state.items():
            if name not in self._bodies:
                self.add_body(spec)
            self.set_pose(name, pose)

    def release(self) -> None:
        if self.bc._client >= 0:
            self.bc.disconnect()
            self.bc._client = -1


__all__ = ["SimPhysicsSandbox", "body_origin_pose", "create_compound", "render", "set_origin_pose"]
