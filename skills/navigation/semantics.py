"""The reference meaning of the spatial relations (geometry written by hand), kept apart from the
learned models: it labels the training examples of :mod:`skills.navigation.relations` and it is
what :mod:`skills.navigation.evaluator` scores runs with. No skill uses :func:`holds`; the
learned side shares only the geometry (footprints, frames, where a relation is measured).

Relations are seen from a viewpoint (seed 001 §7.2: the robot's position when the command was
given): the axis ``u`` runs from the viewpoint to the landmark, ``v`` is ``u`` turned left. A
landmark has a footprint (a polygon; a small object a square of its size); its extent along ``u``
and ``v`` is ``[a_min, a_max] × [s_min, s_max]`` about its centre. For the robot as a landmark the
axis is its heading, and its front is ahead of it (:data:`EGOCENTRIC` swaps front and back). With ``(along, side)`` a point's coordinates about the landmark's centre:

* ``behind``: past the far face (``along ≥ a_max − 0.5``), within the landmark's width (± 0.5 m)
  widened by :data:`CONE` × how far past it is, and at most :data:`REACH` beyond;
* ``in_front_of``: the same before the near face; ``left_of`` / ``right_of`` the same beside it;
* ``near``: the gap between the footprints at most :data:`NEAR` (judged at the object's point nearest
  the landmark, :func:`relation_point`);
* ``around`` (an action constraint): the path comes within :data:`AROUND` of the footprint.

Scale 1:1: the thresholds are metres of the town.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: how far beyond a landmark a "behind / left of …" object may be (m)
REACH = 15.0
#: the gap (m) under which an object is near a landmark
NEAR = 5.0
#: a path is "around" a landmark when it passes within this (m)
AROUND = 4.0
#: how fast the band of "behind / left of …" widens with the distance past the landmark (0.5: a 27° cone)
CONE = 0.5


@dataclass(frozen=True)
class Footprint:
    """A landmark or object on the ground: its outline (K, 2) in the world."""

    outline: np.ndarray

    @classmethod
    def square(cls, x: float, y: float, size: float) -> Footprint:
        h = size / 2
        return cls(np.array([[x + h, y + h], [x - h, y + h], [x - h, y - h], [x + h, y - h]]))

    @property
    def centre(self) -> np.ndarray:
        return self.outline.mean(axis=0)

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Distance of points (N, 2) to the outline's edges, 0 inside."""
        from matplotlib.path import Path as PolygonPath

        pts = np.atleast_2d(points)
        a, b = self.outline, np.roll(self.outline, -1, axis=0)
        d = b - a
        rel = pts[:, None, :] - a[None]
        t = np.clip((rel * d[None]).sum(-1) / np.maximum((d * d).sum(-1), 1e-12)[None], 0, 1)
        dist = np.linalg.norm(rel - t[..., None] * d[None], axis=-1).min(axis=1)
        return np.where(PolygonPath(self.outline).contains_points(pts), 0.0, dist)

    def nearest_to(self, other: Footprint, step: float = 0.25) -> np.ndarray:
        """The point of this outline nearest to ``other`` (sampled every ``step`` m along the edges):
        where the gap between the two footprints is measured."""
        a, b = self.outline, np.roll(self.outline, -1, axis=0)
        counts = np.maximum(np.ceil(np.linalg.norm(b - a, axis=1) / step).astype(int), 1)
        samples = np.concatenate(
            [a[i] + np.linspace(0.0, 1.0, n, endpoint=False)[:, None] * (b[i] - a[i]) for i, n in enumerate(counts)]
        )
        return samples[int(np.argmin(other.distance(samples)))]


@dataclass(frozen=True)
class Frame:
    """The viewpoint frame of one landmark: centre, axes, extents."""

    centre: np.ndarray
    u: np.ndarray
    v: np.ndarray
    a_min: float
    a_max: float
    s_min: float
    s_max: float
    #: the landmark is the robot itself: its front is ahead of it (along its heading), not toward the viewer
    egocentric: bool = False

    def coords(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = np.atleast_2d(points) - self.centre
        return d @ self.u, d @ self.v


def landmark_frame(landmark: Footprint, viewpoint: tuple[float, float], heading: float | None = None) -> Frame:
    """The frame of ``landmark`` seen from ``viewpoint`` (``heading``: the robot's, when the landmark
    is the robot itself)."""
    c = landmark.centre
    if heading is not None:
        u = np.array([math.cos(heading), math.sin(heading)])
    else:
        d = c - np.asarray(viewpoint, dtype=float)
        n = float(np.linalg.norm(d))
        u = d / n if n > 1e-6 else np.array([1.0, 0.0])
    v = np.array([-u[1], u[0]])
    rel = landmark.outline - c
    a, s = rel @ u, rel @ v
    return Frame(c, u, v, float(a.min()), float(a.max()), float(s.min()), float(s.max()), heading is not None)


#: in front of / behind an object seen from the robot mean nearer / farther; of the robot itself, ahead / back
EGOCENTRIC = {"behind": "in_front_of", "in_front_of": "behind"}


def holds(relation: str, points: np.ndarray, landmark: Footprint, frame: Frame) -> np.ndarray:
    """Whether ``relation`` holds for each point (N, 2) with respect to the landmark."""
    if frame.egocentric:
        relation = EGOCENTRIC.get(relation, relation)
    along, side = frame.coords(points)
    if relation == "near":
        return landmark.distance(points) <= NEAR
    if relation == "around":
        return landmark.distance(points) <= AROUND
    if relation in ("behind", "in_front_of"):
        past = along - frame.a_max if relation == "behind" else frame.a_min - along
        width = CONE * np.maximum(past, 0.0) + 0.5
        inside = (side >= frame.s_min - width) & (side <= frame.s_max + width)
        return (past >= -0.5) & (past <= REACH) & inside
    if relation in ("left_of", "right_of"):
        past = side - frame.s_max if relation == "left_of" else frame.s_min - side
        width = CONE * np.maximum(past, 0.0) + 0.5
        inside = (along >= frame.a_min - width) & (along <= frame.a_max + width)
        return (past >= -0.5) & (past <= REACH) & inside
    raise ValueError(f"unknown relation {relation!r}")


def region_point(region: str, landmark: Footprint, frame: Frame, offset: float = 3.0) -> np.ndarray:
    """The middle of a landmark's region (the back of a building: ``offset`` m past its far face)."""
    c = frame.centre
    if region == "back":
        return c + (frame.a_max + offset) * frame.u + 0.5 * (frame.s_min + frame.s_max) * frame.v
    if region == "front":
        return c + (frame.a_min - offset) * frame.u + 0.5 * (frame.s_min + frame.s_max) * frame.v
    if region == "left":
        return c + (frame.s_max + offset) * frame.v + 0.5 * (frame.a_min + frame.a_max) * frame.u
    if region == "right":
        return c + (frame.s_min - offset) * frame.v + 0.5 * (frame.a_min + frame.a_max) * frame.u
    raise ValueError(f"unknown region {region!r}")


#: relations of the gap between two footprints: an object is near a landmark when its nearest point is
GAP_RELATIONS = ("near", "around")


def relation_point(relation: str, obj: Footprint, landmark: Footprint) -> np.ndarray:
    """The point of ``obj`` a relation to ``landmark`` is judged at: for a gap relation its point
    nearest the landmark ("the building near the car": the wall by the car, not the building's
    middle), else its centre."""
    return obj.nearest_to(landmark) if relation in GAP_RELATIONS else obj.centre


REGION_RELATION = {"back": "behind", "front": "in_front_of", "left": "left_of", "right": "right_of"}
#: a pose is in a region of a landmark when the region's relation holds and it is this close (m)
REGION_DEPTH = 6.0
#: a pose is at an object when it is this close to its footprint (m)
AT_OBJECT = 2.5


__all__ = [
    "AROUND",
    "AT_OBJECT",
    "CONE",
    "EGOCENTRIC",
    "GAP_RELATIONS",
    "NEAR",
    "REACH",
    "REGION_DEPTH",
    "REGION_RELATION",
    "Footprint",
    "Frame",
    "holds",
    "landmark_frame",
    "region_point",
    "relation_point",
]
