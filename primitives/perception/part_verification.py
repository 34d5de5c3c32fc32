"""Object verification: is the registered segment the expected part? (seed 002, §IV-D.)

Written by hand (the MRSMap verification has no library implementation). At the registered
pose, every scene surfel of the segment (one resolution, the finest by default) is associated
with its most likely model surfel as in the registration (same view direction, covariance
C = Σ_scene + R Σ_model Rᵀ + σ² I), and its log-likelihood is compared with two references:

* the *self* likelihood — the density of the same pair at zero residual, i.e. what the model
  would score if it observed itself (this avoids the partition function of the joint
  likelihood, as in the paper);
* the *outlier* likelihood — the density at ``outlier_sigma`` Mahalanobis distance, which is also
  the floor of every surfel's score (an unexplained surfel, e.g. a bigger pulley, scores it).

Model surfels that would *occlude* observed depth are highly unlikely: the model's surfels are
projected into the depth image with the camera pose and intrinsics; a surfel facing the camera
whose depth is in front of the observed depth at its pixel by more than ``occlusion_margin``
means the model puts matter where the camera saw through to something farther away (e.g. an
ear where the other part has none, the table seen instead). Each such surfel adds a term
``occlusion_penalty`` times below the outlier level. The confidence is the rescaled ratio of
the log-likelihoods,

    confidence = clip((L_obs − L_out) / (L_self − L_out), 0, 1),

1 when every surfel is explained perfectly and nothing is occluded, 0 when nothing is
explained. :data:`DEFAULT_THRESHOLD` separates right from wrong parts (measured on the kitting
parts under the Kinect v1 noise model: see tests/primitives/perception/test_part_verification.py
and ``benchmarks.localization``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import minimum_filter

from primitives.perception.surfel_map import SurfelLevel, SurfelMap, view_bins
from primitives.perception.surfel_math import inverse_and_logdet, log_determinants, rotated_covariances
from skiros.device.interfaces import CameraIntrinsics
from skiros.world.pose import Pose

#: below this confidence the part is rejected as a wrong part: measured with the alternator
#: model on wrist views (0.5 m, Kinect v1 noise) at random yaws, the alternator scored
#: 0.91–0.93, the similar alternator B 0.62–0.77 and the compressor 0.0 — the threshold sits
#: in the middle of the gap
DEFAULT_THRESHOLD = 0.84
_LOG_2PI = math.log(2.0 * math.pi)


@dataclass(frozen=True)
class VerificationSettings:
    #: Mahalanobis distance of the outlier level (and of the association radius in σ)
    outlier_sigma: float = 3.0
    #: how much less likely than an outlier an occluding model surfel is
    occlusion_penalty: float = 2.0
    #: model depth in front of the observed depth by more than this (m) occludes it
    occlusion_margin: float = 0.008
    #: association radius as a multiple of the resolution
    radius_factor: float = 2.0
    neighbours: int = 6
    #: covariance floor (noise + factor · resolution)² I, tighter than the registration's
    noise_sigma: float = 0.0015
    resolution_sigma: float = 0.1


@dataclass(frozen=True)
class Verification:
    """The verdict and its terms (log-likelihood sums over the level's surfels)."""

    confidence: float
    threshold: float
    log_likelihood: float
    self_log_likelihood: float
    outlier_log_likelihood: float
    scene_surfels: int
    explained: int
    occluding: int
    visible_model: int
    resolution: float
    seconds: float

    @property
    def accepted(self) -> bool:
        return self.confidence >= self.threshold


def _scene_terms(
    scene: SurfelLevel, model: SurfelLevel, matrix: np.ndarray, viewpoint: np.ndarray, s: VerificationSettings
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per scene surfel: observed, self and outlier log-likelihoods."""
    rot, t = matrix[:3, :3], matrix[:3, 3]
    res = scene.resolution
    sigma2 = (s.noise_sigma + s.resolution_sigma * res) ** 2
    n = len(scene)
    view = viewpoint - scene.mean
    view /= np.maximum(np.linalg.norm(view, axis=1, keepdims=True), 1e-12)
    q = (scene.mean - t) @ rot
    k = min(s.neighbours, max(1, len(model)))
    dist, idx = model.tree.query(q, k=k, distance_upper_bound=s.radius_factor * res)
    dist, idx = np.asarray(dist).reshape(n, k), np.asarray(idx).reshape(n, k)
    valid = np.isfinite(dist)
    idx_safe = np.where(valid, idx, 0)
    valid &= model.bins[idx_safe] == view_bins(view @ rot)[:, None]
    # the fallback covariance of surfels without a candidate: their own plus the floor
    base_cov = scene.cov + sigma2 * np.eye(3)
    base_logdet = log_determinants(base_cov)
    self_ll = -0.5 * (base_logdet + 3.0 * _LOG_2PI)
    obs_ll = self_ll - 0.5 * s.outlier_sigma**2
    si, col = np.nonzero(valid)
    if len(si):
        mj = idx_safe[si, col]
        cov = scene.cov[si] + rotated_covariances(model.cov, rot, mj) + sigma2 * np.eye(3)
        r = scene.mean[si] - (model.mean[mj] @ rot.T + t)
        info, logdet = inverse_and_logdet(cov)
        maha = np.einsum("ni,ni->n", np.einsum("nij,nj->ni", info, r), r)
        zero = -0.5 * (logdet + 3.0 * _LOG_2PI)
        ll = zero - 0.5 * np.minimum(maha, s.outlier_sigma**2)
        # the best pair per scene surfel decides both its score and its self reference
        order = np.lexsort((-ll, si))
        first = order[np.r_[True, si[order][1:] != si[order][:-1]]]
        obs_ll[si[first]] = ll[first]
        self_ll[si[first]] = zero[first]
    out_ll = self_ll - 0.5 * s.outlier_sigma**2
    return obs_ll, self_ll, out_ll


def occluding_surfels(
    model: SurfelLevel,
    matrix: np.ndarray,
    depth: np.ndarray,
    intrinsics: CameraIntrinsics,
    camera_pose: Pose,
    margin: float,
    *,
    window: int = 3,
    min_cos: float = 0.3,
) -> tuple[np.ndarray, int]:
    """Mask of the model surfels (at pose ``matrix``) that face the camera (normal within
    acos(``min_cos``) of the ray: the sensor sees nothing at grazing incidence), project into
    the image and lie in front of the nearest observed depth within ``window`` pixels by more
    than ``margin``; and how many facing surfels project onto valid depth at all."""
    cam = np.linalg.inv(camera_pose.as_matrix()) @ matrix  # part → optical frame
    p = model.mean @ cam[:3, :3].T + cam[:3, 3]
    n = model.normal @ cam[:3, :3].T
    ray = -p / np.maximum(np.linalg.norm(p, axis=1, keepdims=True), 1e-12)
    facing = np.einsum("ij,ij->i", n, ray) > min_cos
    z = p[:, 2]
    front = facing & (z > 1e-3)
    u = np.full(len(p), -1)
    v = np.full(len(p), -1)
    u[front] = np.rint(intrinsics.fx * p[front, 0] / z[front] + intrinsics.cx).astype(int)
    v[front] = np.rint(intrinsics.fy * p[front, 1] / z[front] + intrinsics.cy).astype(int)
    inside = front & (u >= 0) & (u < intrinsics.width) & (v >= 0) & (v < intrinsics.height)
    observed = np.full(len(p), np.nan)
    if inside.any():
        # the nearest observed surface around each pixel: a surfel at a silhouette is not
        # occluding because lateral noise and the pixel grid showed the background beside it
        r0, r1 = max(0, v[inside].min() - window), min(intrinsics.height, v[inside].max() + window + 1)
        c0, c1 = max(0, u[inside].min() - window), min(intrinsics.width, u[inside].max() + window + 1)
        crop = np.where(np.isfinite(depth[r0:r1, c0:c1]), depth[r0:r1, c0:c1], np.inf)
        nearest = minimum_filter(crop, size=2 * window + 1, mode="nearest")
        observed[inside] = nearest[v[inside] - r0, u[inside] - c0]
        observed[~np.isfinite(observed)] = np.nan
    seen = inside & np.isfinite(observed)
    occluding = np.zeros(len(p), dtype=bool)
    occluding[seen] = z[seen] < observed[seen] - margin
    return occluding, int(seen.sum())


def verify_part(
    model: SurfelMap,
    scene: SurfelMap,
    matrix: np.ndarray | Pose,
    depth: np.ndarray,
    intrinsics: CameraIntrinsics,
    camera_pose: Pose,
    *,
    resolution: float | None = None,
    threshold: float = DEFAULT_THRESHOLD,
    settings: VerificationSettings = VerificationSettings(),
) -> Verification:
    """The confidence that ``scene`` (the segment's surfel map, world frame) shows ``model`` at
    pose ``matrix`` (part → world), given the frame's ``depth`` image, ``intrinsics`` and
    ``camera_pose``; ``resolution`` picks the level (default: the finest)."""
    t0 = time.perf_counter()
    m = matrix.as_matrix() if isinstance(matrix, Pose) else np.asarray(matrix, dtype=np.float64)
    res = resolution if resolution is not None else min(scene.resolutions)
    s_lvl, m_lvl = scene.level(res), model.level(res)
    viewpoint = np.asarray(camera_pose.position, dtype=np.float64)
    obs, self_, out = _scene_terms(s_lvl, m_lvl, m, viewpoint, settings)
    occluding, visible = occluding_surfels(
        m_lvl, m, np.asarray(depth, dtype=np.float64), intrinsics, camera_pose, settings.occlusion_margin
    )
    n_occ = int(occluding.sum())
    # an occluding surfel: self level as a typical scene surfel, far below the outlier level
    typical_self = float(np.median(self_)) if len(self_) else 0.0
    drop = 0.5 * settings.outlier_sigma**2
    l_obs = float(obs.sum()) + n_occ * (typical_self - (1.0 + settings.occlusion_penalty) * drop)
    l_self = float(self_.sum()) + n_occ * typical_self
    l_out = float(out.sum()) + n_occ * (typical_self - drop)
    span = l_self - l_out
    confidence = float(np.clip((l_obs - l_out) / span, 0.0, 1.0)) if span > 0 else 0.0
    explained = int(np.count_nonzero(obs > out + 1e-9))
    return Verification(
        confidence,
        threshold,
        l_obs,
        l_self,
        l_out,
        len(s_lvl),
        explained,
        n_occ,
        visible,
        res,
        time.perf_counter() - t0,
    )


__all__ = ["DEFAULT_THRESHOLD", "Verification", "VerificationSettings", "occluding_surfels", "verify_part"]
