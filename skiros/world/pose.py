"""Rigid transforms: a position and a unit quaternion (x, y, z, w).

Written by hand on plain floats on purpose: the spatial tree composes a handful of
transforms per query, where numpy or scipy's per-call overhead (≈ 1–10 µs) would
dominate. ``as_matrix``/``from_matrix`` bridge to numpy for everything heavier.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from skiros.world.errors import WorldModelError

Vector3 = tuple[float, float, float]
Quaternion = tuple[float, float, float, float]

#: Largest accepted deviation of a quaternion's norm from 1 before it counts as invalid.
UNIT_QUATERNION_TOLERANCE = 1e-3


class PoseError(WorldModelError, ValueError):
    """A pose with non-finite numbers or a quaternion that is not of unit length (also a
    ``ValueError``: a bad number)."""


def _quat_multiply(a: Quaternion, b: Quaternion) -> Quaternion:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    )


def _rotate(q: Quaternion, v: Vector3) -> Vector3:
    # v' = v + 2w (u × v) + 2 u × (u × v), with u the vector part of q
    qx, qy, qz, qw = q
    vx, vy, vz = v
    tx = 2.0 * (qy * vz - qz * vy)
    ty = 2.0 * (qz * vx - qx * vz)
    tz = 2.0 * (qx * vy - qy * vx)
    return (
        vx + qw * tx + (qy * tz - qz * ty),
        vy + qw * ty + (qz * tx - qx * tz),
        vz + qw * tz + (qx * ty - qy * tx),
    )


class Pose(NamedTuple):
    """A 6-DoF transform: ``position`` in metres, ``orientation`` as (x, y, z, w)."""

    position: Vector3 = (0.0, 0.0, 0.0)
    orientation: Quaternion = (0.0, 0.0, 0.0, 1.0)

    @classmethod
    def identity(cls) -> Pose:
        return IDENTITY

    @classmethod
    def from_xyz_rpy(
        cls, x: float = 0.0, y: float = 0.0, z: float = 0.0, roll: float = 0.0, pitch: float = 0.0, yaw: float = 0.0
    ) -> Pose:
        """A pose from a position and roll-pitch-yaw angles (radians, fixed axes x-y-z)."""
        cr, sr = math.cos(roll / 2), math.sin(roll / 2)
        cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
        cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
        q = (
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        )
        return cls((float(x), float(y), float(z)), q)

    def __mul__(self, other: Pose) -> Pose:  # type: ignore[override]  # composes, where tuple's * repeats
        """Composition: ``a * b`` maps points from b's frame through a (a then b)."""
        p = _rotate(self.orientation, other.position)
        sp = self.position
        return Pose((sp[0] + p[0], sp[1] + p[1], sp[2] + p[2]), _quat_multiply(self.orientation, other.orientation))

    def inverse(self) -> Pose:
        qx, qy, qz, qw = self.orientation
        conj = (-qx, -qy, -qz, qw)
        px, py, pz = _rotate(conj, self.position)
        return Pose((-px, -py, -pz), conj)

    def transform_point(self, point: Vector3) -> Vector3:
        r = _rotate(self.orientation, point)
        p = self.position
        return (p[0] + r[0], p[1] + r[1], p[2] + r[2])

    def rotate_vector(self, vector: Vector3) -> Vector3:
        return _rotate(self.orientation, vector)

    def rpy(self) -> Vector3:
        """Roll, pitch, yaw (radians, fixed axes x-y-z) of the orientation."""
        x, y, z, w = self.orientation
        roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
        pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
        yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        return (roll, pitch, yaw)

    def as_matrix(self) -> np.ndarray:
        """The 4×4 homogeneous matrix."""
        x, y, z, w = self.orientation
        m = np.eye(4)
        m[0, :3] = (1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w))
        m[1, :3] = (2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w))
        m[2, :3] = (2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y))
        m[:3, 3] = self.position
        return m

    @classmethod
    def from_matrix(cls, m: np.ndarray) -> Pose:
        """The pose of a 4×4 homogeneous matrix whose rotation block is orthonormal."""
        r = np.asarray(m, dtype=float)
        trace = r[0, 0] + r[1, 1] + r[2, 2]
        if trace > 0:
            s = 2.0 * math.sqrt(trace + 1.0)
            q = ((r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, 0.25 * s)
        elif r[0, 0] > r[1, 1] and r[0, 0] > r[2, 2]:
            s = 2.0 * math.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2])
            q = (0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s, (r[2, 1] - r[1, 2]) / s)
        elif r[1, 1] > r[2, 2]:
            s = 2.0 * math.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2])
            q = ((r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s, (r[0, 2] - r[2, 0]) / s)
        else:
            s = 2.0 * math.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1])
            q = ((r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s, (r[1, 0] - r[0, 1]) / s)
        qx, qy, qz, qw = q
        return cls(
            (float(r[0, 3]), float(r[1, 3]), float(r[2, 3])), (float(qx), float(qy), float(qz), float(qw))
        ).normalized()

    def normalized(self) -> Pose:
        """The same pose with its quaternion scaled to unit length and w ≥ 0."""
        x, y, z, w = self.orientation
        n = math.sqrt(x * x + y * y + z * z + w * w)
        if w < 0:
            n = -n
        return Pose(self.position, (x / n, y / n, z / n, w / n))

    def validated(self) -> Pose:
        """Check finiteness and a unit quaternion; return the pose with its quaternion renormalized.

        Raises :class:`PoseError` saying which number is wrong.
        """
        if len(self.position) != 3 or len(self.orientation) != 4:
            raise PoseError(f"a pose needs 3 position and 4 orientation values, got {self}")
        values = (*self.position, *self.orientation)
        if not all(math.isfinite(v) for v in values):
            raise PoseError(f"pose has non-finite values: position {self.position}, orientation {self.orientation}")
        norm = math.sqrt(sum(v * v for v in self.orientation))
        if abs(norm - 1.0) > UNIT_QUATERNION_TOLERANCE:
            raise PoseError(f"orientation {self.orientation} is not a unit quaternion (norm {norm:.6g})")
        x, y, z, w = self.orientation
        position = (float(self.position[0]), float(self.position[1]), float(self.position[2]))
        return Pose(position, (x / norm, y / norm, z / norm, w / norm))

    def distance_to(self, other: Pose) -> tuple[float, float]:
        """Translation (m) and rotation angle (rad) between two poses."""
        d = math.dist(self.position, other.position)
        dot = abs(sum(a * b for a, b in zip(self.orientation, other.orientation, strict=True)))
        return d, 2.0 * math.acos(min(1.0, dot))


IDENTITY = Pose()
