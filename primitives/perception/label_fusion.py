"""Labels on LADAR points and semantic objects from them (seed 001 §5.2).

1. **Projection**: each LADAR return in the camera's field of view takes the label of the pixel it
   projects to (pinhole model, the camera's pose when it captured); the others stay unlabelled.
2. **Euclidean clustering** of the returns above the ground (``scipy.spatial.cKDTree`` pairs within
   ``cluster_radius``, connected components with ``scipy.sparse.csgraph``): the labels are *not* a
   criterion, so mislabeled border pixels cannot split or invent an object.
3. **Naive-Bayes fusion** per cluster: ``p(c | l_1..l_n) ∝ p(c) Π p(l_i | c)`` with ``p(l | c)`` the
   classifier's held-out confusion matrix, from a uniform prior. The evidence of ``n`` points is
   tempered by ``evidence_weight`` (each point counts as that fraction of an independent
   observation: neighbouring pixels are not independent), so one frame does not make a cluster
   certain.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from skiros.device.interfaces import CameraIntrinsics
from skiros.world.pose import Pose


def project_labels(
    points: np.ndarray, label_image: np.ndarray, intrinsics: CameraIntrinsics, camera_pose: Pose
) -> np.ndarray:
    """The label index of each world point (N, 3) from a label image (H, W); -1 outside the view."""
    if len(points) == 0:
        return np.zeros(0, dtype=int)
    local = (np.asarray(points) - camera_pose.as_matrix()[:3, 3]) @ camera_pose.as_matrix()[:3, :3]
    z = local[:, 2]
    out = np.full(len(points), -1, dtype=int)
    ahead = z > 0.2
    u = np.rint(intrinsics.fx * local[ahead, 0] / z[ahead] + intrinsics.cx).astype(int)
    v = np.rint(intrinsics.fy * local[ahead, 1] / z[ahead] + intrinsics.cy).astype(int)
    inside = (u >= 0) & (u < intrinsics.width) & (v >= 0) & (v < intrinsics.height)
    idx = np.flatnonzero(ahead)[inside]
    out[idx] = label_image[v[inside], u[inside]]
    return out


def euclidean_components(points: np.ndarray, radius: float, min_points: int = 1) -> list[np.ndarray]:
    """Indices of each connected group of points (pairs closer than ``radius``), biggest first."""
    n = len(points)
    if n == 0:
        return []
    pairs = cKDTree(points).query_pairs(radius, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n)) if len(pairs) else None
    if graph is None:
        groups = [np.array([i]) for i in range(n)]
    else:
        _, labels = connected_components(graph, directed=False)
        order = np.argsort(labels, kind="stable")
        splits = np.flatnonzero(np.diff(labels[order])) + 1
        groups = np.split(order, splits)
    groups = [g for g in groups if len(g) >= min_points]
    return sorted(groups, key=len, reverse=True)


def naive_bayes(
    label_counts: np.ndarray, likelihood: np.ndarray, prior: np.ndarray | None = None, evidence_weight: float = 1.0
) -> np.ndarray:
    """Posterior over classes (rows of ``likelihood`` = p(label | class)) from per-label counts."""
    log_post = np.log(prior) if prior is not None else np.zeros(len(likelihood))
    log_post = log_post + evidence_weight * (np.log(likelihood) @ np.asarray(label_counts, dtype=float))
    log_post -= log_post.max()
    post = np.exp(log_post)
    return post / post.sum()


@dataclass(frozen=True)
class PointCluster:
    """A Euclidean cluster of LADAR returns with its projected label counts."""

    points: np.ndarray  # (n, 3) world
    label_counts: np.ndarray  # (len(labels),)

    @property
    def centre(self) -> tuple[float, float]:
        lo, hi = self.points[:, :2].min(axis=0), self.points[:, :2].max(axis=0)
        return float((lo[0] + hi[0]) / 2), float((lo[1] + hi[1]) / 2)

    @property
    def extent(self) -> float:
        """The cluster's largest horizontal extent (m)."""
        d = self.points[:, :2].max(axis=0) - self.points[:, :2].min(axis=0)
        return float(np.hypot(*d))

    @property
    def height(self) -> float:
        return float(self.points[:, 2].max())


def cluster_points(
    points: np.ndarray, labels: np.ndarray, n_labels: int, *, radius: float = 0.6, min_points: int = 3
) -> list[PointCluster]:
    """Euclidean clusters of ``points`` (labels not used to cluster), each with its label counts."""
    out = []
    for idx in euclidean_components(points, radius, min_points):
        lab = labels[idx]
        counts = np.bincount(lab[lab >= 0], minlength=n_labels).astype(float)
        out.append(PointCluster(points[idx], counts))
    return out


__all__ = [
    "PointCluster",
    "cluster_points",
    "euclidean_components",
    "naive_bayes",
    "project_labels",
]
