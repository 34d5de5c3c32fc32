"""Antipodal top grasps on RGB-D points, and the instance filter of Eq. 3.3–3.4.

The thesis predicts grasps for the whole scene with AnyGrasp and keeps those whose contact
points lie within τ of the segmented object's cloud: s(g) = 1 iff d(g) = min_p ‖x(g) − p‖ ≤ τ.
Here the predictor is geometric: for every segment of the scene and every closing direction
(every 10°), the two extreme points of the segment's horizontal cross-section through its
centre are the contacts; a candidate's quality is how antipodal the cross-section's outward
normals are there and how well the width fits the gripper. :func:`select_for_object` is
Eq. 3.3 with the object's cloud.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree


@dataclass(frozen=True)
class Grasp:
    """A top grasp: centre (world), closing direction (unit, horizontal), width, contacts, quality."""

    centre: np.ndarray
    axis: np.ndarray
    width: float
    contacts: np.ndarray  # (2, 3)
    quality: float

    @property
    def yaw(self) -> float:
        """The yaw of a down-pointing TCP whose closing axis (tool y) is the grasp's axis."""
        return math.atan2(float(self.axis[0]), -float(self.axis[1]))


def _outward_normal(points2: np.ndarray, contact: np.ndarray, centre: np.ndarray, radius: float = 0.012) -> np.ndarray:
    near = points2[np.linalg.norm(points2 - contact, axis=1) < radius]
    if len(near) < 5:
        n = contact - centre
        return n / max(np.linalg.norm(n), 1e-9)
    cov = np.cov((near - near.mean(axis=0)).T)
    _, vecs = np.linalg.eigh(cov)
    n = vecs[:, 0]  # the least-spread direction of the local edge is its normal
    return n if n @ (contact - centre) >= 0 else -n


def top_grasps(points: np.ndarray, *, max_width: float = 0.15, steps: int = 18, slab: float = 0.008) -> list[Grasp]:
    """Antipodal top-grasp candidates on one segment's points (world frame, z up)."""
    if len(points) < 10:
        return []
    centre = np.median(points, axis=0)
    p2 = points[:, :2]
    c2 = centre[:2]
    out = []
    for k in range(steps):
        theta = math.pi * k / steps
        a = np.array([math.cos(theta), math.sin(theta)])
        normal = np.array([-a[1], a[0]])
        band = np.abs((p2 - c2) @ normal) < slab
        if band.sum() < 4:
            continue
        s = (p2[band] - c2) @ a
        lo, hi = np.argmin(s), np.argmax(s)
        width = float(s[hi] - s[lo])
        if width > max_width or width < 0.01:
            continue
        c_lo, c_hi = p2[band][lo], p2[band][hi]
        n_lo = _outward_normal(p2, c_lo, c2)
        n_hi = _outward_normal(p2, c_hi, c2)
        antipodal = float(max(0.0, -(n_lo @ n_hi))) * float(abs(n_hi @ a))
        z = float(np.percentile(points[:, 2], 60))
        contacts = np.array([[*c_lo, z], [*c_hi, z]])
        mid = contacts.mean(axis=0)
        fit = 1.0 - width / max_width
        out.append(Grasp(mid, np.array([a[0], a[1], 0.0]), width, contacts, antipodal * (0.5 + 0.5 * fit)))
    return out


def select_for_object(grasps: list[Grasp], object_points: np.ndarray, tau: float = 0.006) -> list[Grasp]:
    """Eq. 3.3: the grasps whose contact points are all within ``tau`` (m) of the object's cloud
    (d(g) of Eq. 3.4, in the horizontal plane where the contacts were found), best first."""
    tree = cKDTree(object_points[:, :2])
    kept = [g for g in grasps if float(np.max(np.asarray(tree.query(g.contacts[:, :2])[0]))) <= tau]
    return sorted(kept, key=lambda g: -g.quality)


__all__ = ["Grasp", "select_for_object", "top_grasps"]
