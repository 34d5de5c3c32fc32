"""Dense registration of a part's surfel model to a segment: soft-assignment EM, coarse to fine.

Written by hand (no maintained library implements MRSMap registration; Open3D and small_gicp
register points, not multi-resolution surfel maps with soft assignments). The method follows
Stückler & Behnke's soft-assignment surfel registration (MRSMap, ref. [29, 30] of seed 002):

* **Model**: each surfel *j* of the part model (part frame) is a Gaussian N(μ_j, Σ_j); under the
  pose T = (R, t) of the part in the world it predicts a scene surfel at R μ_j + t with
  covariance C_ij = Σ_i + R Σ_j Rᵀ + σ² I (σ² a per-level floor for sensor noise and
  discretization).
* **E-step**: every scene surfel *i* (same resolution, built from the segment) is softly
  associated with the model surfels among its K nearest (KD-tree on model means, in the model
  frame) that were seen from the same view direction: responsibilities
  w_ij ∝ N(r_ij; 0, C_ij), r_ij = μ_i − (R μ_j + t), normalized against an outlier term (the
  density at a Mahalanobis distance of ``outlier_sigma``) so that unexplained surfels pull
  nothing.
* **M-step**: one damped Gauss–Newton (Levenberg–Marquardt) step on Σ w_ij r_ijᵀ C_ij⁻¹ r_ij
  over a left perturbation of T about the segment's centroid (well conditioned), C held fixed,
  clamped to ``max_step``. The step is kept only if the data log-likelihood grows (generalized
  EM); otherwise the damping grows tenfold and the step is retried.
* **Coarse to fine**: EM runs on the coarsest level (5 cm) until the update is below the
  thresholds (or ``max_iterations``), then on each finer level from that pose (2.5, 1.25,
  0.625 cm). The coarse levels have a wider covariance floor (a wider basin) and a Gaussian
  prior on the rotation about the part's long axis (MAP-EM): at 2.5–5 cm the roll of a nearly
  cylindrical part is not resolved and would otherwise drift; the fine levels set it.
* **Axis search**: after the finest level, turns of ±8/16/24° about the long axis are scored
  (one E-step each); if one is more likely, the finest level is refined from it. This is how a
  near-symmetric part leaves a local optimum in roll.

Initial poses (:func:`initial_poses`) come from the segment's centroid and principal axes: the
part rests on the support plane (z up, the model's half height above it — the depalletizing
case of the paper, where the coarse orientation on the pallet is known), and its yaw aligns the
segment's major axis in the plane with the model's top-view major axis; the four yaws
θ + k·90° resolve the sign and axis-swap ambiguities of PCA. :func:`localize_segment` runs the
two coarse levels (a few iterations) from every hypothesis, judges them by the likelihood on
the next level (one E-step: the 5 and 2.5 cm levels alone cannot tell a part from its 180° turn)
and refines the best one on the fine levels.

Speed: every level's EM is a coroutine that asks for its E-steps, so the four hypotheses run
their coarse levels in lockstep with one batched E-step per round (:func:`associate_poses`: one
KD-tree query and one pass of array operations for all poses — on the 5 and 2.5 cm levels, tens
of surfels, numpy's per-call overhead is most of an E-step); the judge and the axis search's six
turns are one batch each. Every pose's result is the one it reaches alone. The normal equations
are one BLAS product over all pairs. CPU time per localization + verification on the Fig. 7
wrist frames (``skiros bench localization``): see ``docs/benchmarks.md``.

Hand-written by design: no library here registers multi-resolution surfel maps with soft
assignments, view-direction bins and per-pair covariances (open3d's ICP variants and small_gicp
are the peers of ``skiros bench kitting``, not the method); the neighbour search is scipy's
``cKDTree`` (built once per model level), the rest is vectorized numpy over all pairs.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Generator, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.spatial.transform import Rotation

from primitives.perception.part_segmentation import PartSegment, segment_part
from primitives.perception.planes import Plane
from primitives.perception.surfel_map import SurfelLevel, SurfelMap, build_surfel_map, view_bins
from primitives.perception.surfel_math import inverse_and_logdet, rotated_covariances
from skiros.device.interfaces import CameraIntrinsics, RGBDFrame
from skiros.world.pose import Pose

_LOG_2PI = math.log(2.0 * math.pi)


@dataclass(frozen=True)
class RegistrationSettings:
    """Tuning of :func:`register` (defaults measured on the kitting parts)."""

    #: model neighbours considered per scene surfel
    neighbours: int = 10
    #: association radius as a multiple of the level's resolution
    radius_factor: float = 2.0
    #: EM iterations per level, coarse to fine (the last value repeats for extra levels)
    max_iterations: tuple[int, ...] = (10, 10, 10, 25)
    #: convergence: rotation (rad) and translation (m) of the last update at the 6.25 mm level
    #: (proportionally larger at coarser levels)
    min_rotation: float = 2e-4
    min_translation: float = 1e-4
    #: exponent of that growth: thresholds × (resolution / 6.25 mm) ** exponent
    threshold_exponent: float = 0.0
    #: covariance floor per level: (noise + factor · resolution)² I, factor per level coarse to
    #: fine (the last repeats): wide at the coarse levels (a wide basin), tight at the fine ones
    noise_sigma: float = 0.0015
    resolution_sigma: tuple[float, ...] = (0.2, 0.2, 0.1, 0.1)
    #: Mahalanobis distance at which a pair is as likely as the outlier term
    outlier_sigma: float = 3.0
    #: Levenberg–Marquardt damping (relative to the Hessian's diagonal), its retries per step
    damping: float = 1e-3
    max_retries: int = 4
    #: keep a step only if the (posterior) likelihood grows (generalized EM); False: plain EM
    monotone: bool = True
    #: σ (rad) of the prior on the rotation about the part's long axis, per level coarse to
    #: fine (None: no prior)
    rotation_prior: tuple[float | None, ...] = (0.05, 0.05, None, None)
    #: coarse levels run from every initial hypothesis (the next level judges them), and their
    #: EM iterations per level
    hypothesis_levels: int = 2
    hypothesis_iterations: int = 4
    #: angles (deg) about the part's long axis tried after the finest level (empty: none)
    axis_search: tuple[float, ...] = (-24.0, -16.0, -8.0, 8.0, 16.0, 24.0)
    #: largest step per iteration: rotation (rad), translation (m)
    max_step: tuple[float, float] = (math.radians(5.0), 0.01)

    def threshold_scale(self, resolution: float) -> float:
        return (resolution / 0.00625) ** self.threshold_exponent


@dataclass
class LevelStats:
    resolution: float
    iterations: int
    converged: bool
    log_likelihood: float
    matched: int
    scene_surfels: int
    seconds: float


@dataclass
class RegistrationResult:
    """The part frame's pose in the world, the EM statistics of every level, and timings."""

    matrix: np.ndarray
    iterations: int
    converged: bool
    levels: list[LevelStats]
    times: dict[str, float] = field(default_factory=dict)

    @property
    def pose(self) -> Pose:
        return Pose.from_matrix(self.matrix)

    @property
    def log_likelihood(self) -> float:
        """Mean per-surfel EM log-likelihood of the last level run."""
        return self.levels[-1].log_likelihood if self.levels else -math.inf


def rotation_vector(rot: np.ndarray) -> np.ndarray:
    """The rotation vector (axis · angle) of a 3×3 rotation matrix (numpy; scipy's Rotation
    costs ~0.2 ms per call, too much inside the EM loop)."""
    cos = min(1.0, max(-1.0, (float(np.trace(rot)) - 1.0) / 2.0))
    angle = math.acos(cos)
    skew = np.array([rot[2, 1] - rot[1, 2], rot[0, 2] - rot[2, 0], rot[1, 0] - rot[0, 1]])
    if angle < 1e-6:
        return skew / 2.0
    if math.pi - angle < 1e-4:  # near 180° the skew part vanishes: scipy's robust path
        return Rotation.from_matrix(rot).as_rotvec()
    return skew * (angle / (2.0 * math.sin(angle)))


def _rotation_matrix(rotvec: np.ndarray) -> np.ndarray:
    """Rodrigues' formula (numpy; see :func:`rotation_vector`)."""
    angle = float(np.linalg.norm(rotvec))
    if angle < 1e-12:
        return np.eye(3)
    k = rotvec / angle
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle) * kx + (1.0 - math.cos(angle)) * (kx @ kx)


@dataclass
class Associations:
    """Candidate pairs of one E-step: scene index, model index, weights and per-pair terms."""

    scene: np.ndarray
    model: np.ndarray
    weight: np.ndarray
    residual: np.ndarray
    info: np.ndarray  # C⁻¹
    predicted: np.ndarray  # R μ_j + t
    log_likelihood: float
    matched: int


def _factor(settings: RegistrationSettings, res: float) -> float:
    """The covariance-floor factor of the level of resolution ``res`` (levels halve: 5 cm = 0)."""
    i = max(0, round(math.log2(0.05 / res)))
    f = settings.resolution_sigma
    return f[min(i, len(f) - 1)]


def associate(
    scene: SurfelLevel,
    model: SurfelLevel,
    matrix: np.ndarray,
    scene_view: np.ndarray,
    settings: RegistrationSettings = RegistrationSettings(),
) -> Associations:
    """E-step: soft associations of the scene surfels to model surfels under pose ``matrix``
    (part → world). ``scene_view`` (N, 3) are the unit view directions of the scene surfels
    (towards the camera, world frame)."""
    return associate_poses(scene, model, [matrix], scene_view, settings)[0]


def associate_poses(
    scene: SurfelLevel,
    model: SurfelLevel,
    matrices: Sequence[np.ndarray],
    scene_view: np.ndarray,
    settings: RegistrationSettings = RegistrationSettings(),
) -> list[Associations]:
    """The E-step (:func:`associate`) under each of several poses at once: one KD-tree query and
    one pass of array operations over the pairs of all poses, which on the coarse levels (tens of
    surfels) costs little more than one pose, since numpy's per-call overhead dominates there.
    Every pose's result is what :func:`associate` computes for it alone."""
    res = scene.resolution
    n, poses = len(scene), len(matrices)
    rots = [np.asarray(m, dtype=np.float64)[:3, :3] for m in matrices]
    ts = [np.asarray(m, dtype=np.float64)[:3, 3] for m in matrices]
    # scene means in the model frame, pose after pose (rows h·n … (h+1)·n − 1 belong to pose h)
    q = np.concatenate([(scene.mean - t) @ rot for rot, t in zip(rots, ts, strict=True)])
    k = min(settings.neighbours, max(1, len(model)))
    _, idx = model.tree.query(q, k=k, distance_upper_bound=settings.radius_factor * res)
    idx = np.asarray(idx).reshape(n * poses, k)
    bins = np.concatenate([view_bins(scene_view @ rot) for rot in rots])
    # a missing neighbour has the index len(model), whose padded bin (−1) matches no view
    row, col = np.nonzero(model.padded_bins[idx] == bins[:, None])
    mj = idx[row, col]
    bounds = np.searchsorted(row, np.arange(poses + 1) * n)  # the pairs of pose h: bounds[h]:bounds[h + 1]
    si = row - np.repeat(np.arange(poses) * n, np.diff(bounds)) if poses > 1 else row
    sigma2 = (settings.noise_sigma + _factor(settings, res) * res) ** 2
    blocks = [slice(int(bounds[h]), int(bounds[h + 1])) for h in range(poses)]
    predicted = np.concatenate(
        [np.take(model.mean, mj[b], axis=0) @ rot.T + t for b, rot, t in zip(blocks, rots, ts, strict=True)]
    )
    residual = np.take(scene.mean, si, axis=0) - predicted
    rotated = np.concatenate([rotated_covariances(model.cov, rot, mj[b]) for b, rot in zip(blocks, rots, strict=True)])
    cov = np.take(scene.cov, si, axis=0) + rotated
    cov[:, [0, 1, 2], [0, 1, 2]] += sigma2
    info, logdet = inverse_and_logdet(cov)
    maha = np.einsum("ni,ni->n", np.einsum("nij,nj->ni", info, residual), residual)
    logp = -0.5 * (maha + logdet + 3.0 * _LOG_2PI)
    # outlier term per scene surfel: the density at outlier_sigma with the pair's covariance
    # (the most permissive of the surfel's pairs)
    logp_out = -0.5 * (settings.outlier_sigma**2 + logdet + 3.0 * _LOG_2PI)
    rows = n * poses
    dense = np.full((rows, k), -np.inf)
    dense[row, col] = logp
    dense_out = np.full((rows, k), -np.inf)
    dense_out[row, col] = logp_out
    out = dense_out.max(axis=1)
    top = np.maximum(dense.max(axis=1), out)
    has = np.isfinite(top)
    top_safe = np.where(has, top, 0.0)
    expd = np.exp(logp - top_safe[row])
    norm = np.bincount(row, weights=expd, minlength=rows) + np.where(has, np.exp(out - top_safe), 0.0)
    weight = expd / norm[row]
    total = np.where(has, top_safe + np.log(np.where(has, norm, 1.0)), 0.0)
    inlier = np.bincount(row, weights=weight, minlength=rows) > 0.5
    results = []
    for h, b in enumerate(blocks):
        if b.start == b.stop:
            empty = np.zeros((0, 3))
            results.append(Associations(si[b], mj[b], np.zeros(0), empty, np.zeros((0, 3, 3)), empty, -math.inf, 0))
            continue
        surfels = slice(h * n, (h + 1) * n)
        scores = total[surfels]
        # surfels without any candidate count at the outlier level of the pose's typical pair
        # (the median only when some surfel has no candidate: same result, less work)
        if not has[surfels].all():
            scores = scores.copy()
            scores[~has[surfels]] = float(np.median(logp_out[b]))
        matched = int(np.count_nonzero(inlier[surfels]))
        results.append(
            Associations(si[b], mj[b], weight[b], residual[b], info[b], predicted[b], float(scores.mean()), matched)
        )
    return results


def _gauss_newton_step(
    a: Associations, centre: np.ndarray, damping: float, prior: np.ndarray | None = None, phi: np.ndarray | None = None
) -> np.ndarray:
    """The 6-vector (ω, v) of one damped Gauss–Newton step (left perturbation about ``centre``);
    ``prior`` (3×3 information, rad⁻²) pulls the rotation back by ``phi`` (its rotation vector
    from the start)."""
    p = a.predicted - centre
    jac = np.zeros((len(p), 3, 6))  # (N, 3, 6): [[p]ₓ, −I]
    jac[:, 0, 1], jac[:, 0, 2] = -p[:, 2], p[:, 1]
    jac[:, 1, 0], jac[:, 1, 2] = p[:, 2], -p[:, 0]
    jac[:, 2, 0], jac[:, 2, 1] = -p[:, 1], p[:, 0]
    jac[:, 0, 3] = jac[:, 1, 4] = jac[:, 2, 5] = -1.0
    # W J per pair (a stacked 3 × 3 by 3 × 6 product), then JᵀWJ and JᵀWr summed over all pairs
    # as one (6, 3N) × (3N, 6) matrix product (BLAS) instead of einsum's loop over the pairs
    wj = np.matmul(a.info * a.weight[:, None, None], jac).reshape(-1, 6)
    h = jac.reshape(-1, 6).T @ wj
    g = wj.T @ a.residual.reshape(-1)
    if prior is not None and phi is not None:
        h[:3, :3] += prior
        g[:3] += prior @ phi
    h += damping * np.diag(np.diag(h)) + 1e-12 * np.eye(6)
    return -np.linalg.solve(h, g)


def _clamped(delta: np.ndarray, max_step: tuple[float, float]) -> np.ndarray:
    """``delta`` scaled down so that its rotation and translation stay within ``max_step``."""
    scale = min(
        1.0,
        max_step[0] / max(float(np.linalg.norm(delta[:3])), 1e-12),
        max_step[1] / max(float(np.linalg.norm(delta[3:])), 1e-12),
    )
    return delta * scale


def _apply(matrix: np.ndarray, delta: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """T ← exp(δ) T with the rotation about ``centre``."""
    upd = np.eye(4)
    rot = _rotation_matrix(delta[:3])
    upd[:3, :3] = rot
    upd[:3, 3] = centre - rot @ centre + delta[3:]
    return upd @ matrix


def _scene_view(scene: SurfelLevel, viewpoint: np.ndarray) -> np.ndarray:
    v = viewpoint - scene.mean
    return v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-12)


#: one level's EM as a coroutine: it yields the poses whose E-step it needs next, is sent their
#: associations and returns the level's pose and stats
LevelRun = Generator[np.ndarray, Associations, tuple[np.ndarray, LevelStats]]


def _level_em(
    scene: SurfelLevel,
    initial: np.ndarray,
    *,
    max_iterations: int,
    settings: RegistrationSettings,
    rotation_prior: float | None,
    prior_axis: np.ndarray | None,
) -> LevelRun:
    """The EM of :func:`register_level`, asking for its E-steps by ``yield`` (so that the E-steps
    of several starts can run together, :func:`_run_levels`)."""
    t0 = time.perf_counter()
    matrix = np.asarray(initial, dtype=np.float64).copy()
    centre = scene.mean.mean(axis=0) if len(scene) else np.zeros(3)
    converged, it = False, 0
    r0 = matrix[:3, :3].copy()
    prior = np.zeros((3, 3))
    if rotation_prior is not None and prior_axis is not None:
        a = r0 @ prior_axis  # the axis in the world
        prior = np.outer(a, a) / rotation_prior**2

    has_prior = bool(prior.any())

    def posterior(assoc: Associations, m: np.ndarray) -> float:
        if not has_prior:
            return assoc.log_likelihood * len(scene)
        phi = rotation_vector(m[:3, :3] @ r0.T)
        return assoc.log_likelihood * len(scene) - 0.5 * float(phi @ prior @ phi)

    a = yield matrix
    post = posterior(a, matrix)
    damping = settings.damping
    for it in range(1, max_iterations + 1):  # noqa: B007 - the count is reported
        if len(a.scene) < 6:
            break
        # generalized EM: a Levenberg–Marquardt step is kept only if the data log-likelihood
        # grows; otherwise the damping grows (a short, safe step in weakly constrained
        # directions, e.g. the roll of a nearly cylindrical part) and the step is retried
        phi = rotation_vector(matrix[:3, :3] @ r0.T) if has_prior else None
        for _ in range(settings.max_retries):
            delta = _clamped(
                _gauss_newton_step(a, centre, damping, prior if has_prior else None, phi), settings.max_step
            )
            candidate = _apply(matrix, delta, centre)
            b = yield candidate
            post_b = posterior(b, candidate)
            if post_b >= post - 1e-9 or not settings.monotone:
                matrix, a, post = candidate, b, post_b
                damping = max(settings.damping, damping / 10.0)
                break
            damping *= 10.0
        else:
            converged = True  # no step improves the likelihood: a local optimum
            break
        # thresholds scale with the resolution: a coarse level only has to bring the next one
        # into its basin
        scale = settings.threshold_scale(scene.resolution)
        if (
            np.linalg.norm(delta[:3]) < settings.min_rotation * scale
            and np.linalg.norm(delta[3:]) < settings.min_translation * scale
        ):
            converged = True
            break
    stats = LevelStats(
        scene.resolution, it, converged, a.log_likelihood, a.matched, len(scene), time.perf_counter() - t0
    )
    return matrix, stats


def _run_levels(
    runs: list[LevelRun], estep: Callable[[list[np.ndarray]], list[Associations]]
) -> list[tuple[np.ndarray, LevelStats]]:
    """Drive several level EMs together: each round, the E-steps all of them ask for in one
    ``estep`` call (:func:`associate_poses`). Each run's result is the one it reaches alone."""
    results: list[tuple[np.ndarray, LevelStats] | None] = [None] * len(runs)
    asked = {i: next(run) for i, run in enumerate(runs)}
    while asked:
        ids = list(asked)
        for i, assoc in zip(ids, estep([asked[i] for i in ids]), strict=True):
            try:
                asked[i] = runs[i].send(assoc)
            except StopIteration as done:
                results[i] = done.value
                del asked[i]
    return [r for r in results if r is not None]


def register_level(
    model: SurfelLevel,
    scene: SurfelLevel,
    initial: np.ndarray,
    viewpoint: np.ndarray,
    *,
    max_iterations: int,
    settings: RegistrationSettings = RegistrationSettings(),
    rotation_prior: float | None = None,
    prior_axis: np.ndarray | None = None,
) -> tuple[np.ndarray, LevelStats]:
    """EM on one resolution from pose ``initial``; returns the pose and the level's stats.
    ``rotation_prior`` (rad): σ of a Gaussian prior on the rotation away from the start about
    ``prior_axis`` (part frame; MAP-EM), which holds a direction the level cannot resolve (the
    roll of a nearly cylindrical part about its long axis at 2.5 cm) where it started instead of
    letting it drift."""
    return _register_levels(model, scene, [initial], viewpoint, max_iterations, settings, rotation_prior, prior_axis)[0]


def _register_levels(
    model: SurfelLevel,
    scene: SurfelLevel,
    starts: list[np.ndarray],
    viewpoint: np.ndarray,
    max_iterations: int,
    settings: RegistrationSettings,
    rotation_prior: float | None,
    prior_axis: np.ndarray | None,
) -> list[tuple[np.ndarray, LevelStats]]:
    """:func:`register_level` from every start, their E-steps batched."""
    view = _scene_view(scene, viewpoint)
    runs = [
        _level_em(
            scene,
            start,
            max_iterations=max_iterations,
            settings=settings,
            rotation_prior=rotation_prior,
            prior_axis=prior_axis,
        )
        for start in starts
    ]
    return _run_levels(runs, lambda poses: associate_poses(scene, model, poses, view, settings))


def _levels(model: SurfelMap, scene: SurfelMap) -> list[tuple[SurfelLevel, SurfelLevel]]:
    pairs = []
    for lvl in scene.levels:
        try:
            pairs.append((model.level(lvl.resolution), lvl))
        except KeyError:
            continue
    if not pairs:
        raise ValueError(
            f"register: the scene's resolutions {scene.resolutions} are not in the model's {model.resolutions}"
        )
    return sorted(pairs, key=lambda p: -p[0].resolution)


def register(
    model: SurfelMap,
    scene: SurfelMap,
    initial: np.ndarray | Pose,
    viewpoint: np.ndarray | tuple[float, float, float],
    *,
    settings: RegistrationSettings = RegistrationSettings(),
    start_level: int = 0,
    stop_level: int | None = None,
) -> RegistrationResult:
    """Register ``model`` (part frame) to ``scene`` (world frame) coarse to fine from the pose
    ``initial`` of the part in the world; ``viewpoint`` is the camera position of the scene.
    ``start_level`` / ``stop_level`` run only levels ``start_level <= i < stop_level``."""
    return register_starts(
        model, scene, [initial], viewpoint, settings=settings, start_level=start_level, stop_level=stop_level
    )[0]


def register_starts(
    model: SurfelMap,
    scene: SurfelMap,
    starts: Sequence[np.ndarray | Pose],
    viewpoint: np.ndarray | tuple[float, float, float],
    *,
    settings: RegistrationSettings = RegistrationSettings(),
    start_level: int = 0,
    stop_level: int | None = None,
) -> list[RegistrationResult]:
    """:func:`register` from each of ``starts``, level by level with the E-steps of all starts
    in one batch (:func:`associate_poses`); every result is the one :func:`register` gives."""
    matrices = [s.as_matrix() if isinstance(s, Pose) else np.asarray(s, dtype=np.float64) for s in starts]
    vp = np.asarray(viewpoint, dtype=np.float64)
    stats: list[list[LevelStats]] = [[] for _ in matrices]
    levels = _levels(model, scene)
    axis = principal_axis(model)[0] if any(p is not None for p in settings.rotation_prior) else None
    stop = len(levels) if stop_level is None else min(stop_level, len(levels))
    for i, (m_lvl, s_lvl) in enumerate(levels):
        if i < start_level or i >= stop:
            continue
        iters = settings.max_iterations[min(i, len(settings.max_iterations) - 1)]
        prior = settings.rotation_prior[i] if i < len(settings.rotation_prior) else None
        done = _register_levels(m_lvl, s_lvl, matrices, vp, iters, settings, prior, axis)
        matrices = [m for m, _ in done]
        for h, (_, st) in enumerate(done):
            stats[h].append(st)
        if settings.axis_search and stop == len(levels) and i == len(levels) - 1:
            for h in range(len(matrices)):
                matrices[h], extra = _axis_search(
                    model, (m_lvl, s_lvl), matrices[h], stats[h][-1].log_likelihood, vp, settings
                )
                stats[h].extend(extra)
    out = []
    for matrix, run in zip(matrices, stats, strict=True):
        times = {f"level_{s.resolution * 100:.3g}cm_s": s.seconds for s in run}
        converged = bool(run) and run[-1].converged
        out.append(RegistrationResult(matrix, sum(s.iterations for s in run), converged, run, times))
    return out


def principal_axis(model: SurfelMap) -> tuple[np.ndarray, np.ndarray]:
    """The model's long axis (unit, part frame) and centroid, from its finest surfels (cached
    on the map)."""
    cached = model.cache.get("principal_axis")
    if cached is None:
        pts = model.levels[-1].mean
        c = pts.mean(axis=0)
        vals, vecs = np.linalg.eigh(np.cov((pts - c).T))
        cached = model.cache["principal_axis"] = (vecs[:, np.argmax(vals)], c)
    return cached


def _axis_search(
    model: SurfelMap,
    pair: tuple[SurfelLevel, SurfelLevel],
    matrix: np.ndarray,
    current: float,
    vp: np.ndarray,
    settings: RegistrationSettings,
) -> tuple[np.ndarray, list[LevelStats]]:
    """Escape the local optima of nearly rotation-symmetric parts: try turning the part about
    its long axis by ``settings.axis_search`` angles; if one scores a higher likelihood on this
    level than ``current`` (the likelihood at ``matrix``, which the level's EM already
    computed), refine from it (once) and keep the better result."""
    m_lvl, s_lvl = pair
    view = _scene_view(s_lvl, vp)
    axis, centre = principal_axis(model)
    candidates = []
    for angle in settings.axis_search:
        turn = np.eye(4)
        rot = Rotation.from_rotvec(math.radians(angle) * axis).as_matrix()
        turn[:3, :3], turn[:3, 3] = rot, centre - rot @ centre
        candidates.append(matrix @ turn)
    best, best_ll = None, current + 1e-6
    for candidate, assoc in zip(candidates, associate_poses(s_lvl, m_lvl, candidates, view, settings), strict=True):
        if assoc.log_likelihood > best_ll:
            best, best_ll = candidate, assoc.log_likelihood
    if best is None:
        return matrix, []
    refined, st = register_level(m_lvl, s_lvl, best, vp, max_iterations=settings.max_iterations[-1], settings=settings)
    if st.log_likelihood > current:
        return refined, [st]
    return matrix, []


# -- initial poses ------------------------------------------------------------------------
def _major_axis_angle(xy: np.ndarray) -> float:
    c = xy - xy.mean(axis=0)
    vals, vecs = np.linalg.eigh(c.T @ c)
    major = vecs[:, np.argmax(vals)]
    return math.atan2(major[1], major[0])


def model_top_view(model: SurfelMap) -> tuple[np.ndarray, float, float]:
    """The model's top-view centroid (x, y), major-axis angle and half height, from its finest
    level's surfels seen from above."""
    lvl = model.levels[-1]
    top = lvl.bins == 4  # seen from +z
    pts = lvl.mean[top] if top.sum() >= 10 else lvl.mean
    weights = lvl.count[top] if top.sum() >= 10 else lvl.count
    centroid = (pts[:, :2] * weights[:, None]).sum(axis=0) / weights.sum()
    size = model.meta.get("size")
    half_height = float(size[2]) / 2.0 if size else float(-lvl.mean[:, 2].min())
    return centroid, _major_axis_angle(pts[:, :2]), half_height


def initial_poses(segment: PartSegment, model: SurfelMap, hypotheses: int = 4) -> list[np.ndarray]:
    """Poses (4×4, part → world) of the part resting on the segment's support plane, its yaw
    from the principal axes of segment and model, one per yaw θ + k·(2π / ``hypotheses``)."""
    up = segment.plane.normal / np.linalg.norm(segment.plane.normal)
    # a frame of the plane: x as close to world x as possible, z up
    ex = np.array([1.0, 0.0, 0.0]) - up[0] * up
    ex /= np.linalg.norm(ex)
    ey = np.cross(up, ex)
    plane_rot = np.stack([ex, ey, up], 1)
    pts = segment.points
    local = pts @ plane_rot
    seg_xy = local[:, :2].mean(axis=0)
    seg_angle = _major_axis_angle(local[:, :2])
    m_xy, m_angle, half_height = model_top_view(model)
    plane_z = -segment.plane.offset  # height of the plane along its normal
    out = []
    for k in range(hypotheses):
        yaw = seg_angle - m_angle + 2.0 * math.pi * k / hypotheses
        c, s = math.cos(yaw), math.sin(yaw)
        rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        xy = seg_xy - rz[:2, :2] @ m_xy
        m = np.eye(4)
        m[:3, :3] = plane_rot @ rz
        m[:3, 3] = plane_rot @ np.array([xy[0], xy[1], plane_z + half_height])
        out.append(m)
    return out


# -- the front door -------------------------------------------------------------------------
@dataclass
class Localization:
    """A localized part: the segment, its surfel map, the registration, per-stage timings."""

    segment: PartSegment
    scene: SurfelMap
    registration: RegistrationResult
    hypotheses: list[tuple[np.ndarray, float]]
    times: dict[str, float]

    @property
    def pose(self) -> Pose:
        return self.registration.pose

    @property
    def matrix(self) -> np.ndarray:
        return self.registration.matrix


def scene_map(segment: PartSegment, resolutions: tuple[float, ...], min_count: int = 6) -> SurfelMap:
    """The surfel map of a segment (world frame), seen from its camera position."""
    return build_surfel_map(
        segment.points,
        segment.camera_position,
        colors=segment.colors,
        resolutions=resolutions,
        min_count=min_count,
        meta={"viewpoint": segment.camera_position.tolist()},
    )


def localize_segment(
    segment: PartSegment,
    model: SurfelMap,
    *,
    initial: np.ndarray | None = None,
    hypotheses: int = 4,
    settings: RegistrationSettings = RegistrationSettings(),
) -> Localization:
    """Localize the part of ``segment``: scene map, initial hypotheses (or ``initial``),
    coarse EM per hypothesis, the best refined on the finer levels."""
    times: dict[str, float] = {}
    t0 = time.perf_counter()
    scene = scene_map(segment, model.resolutions)
    t1 = time.perf_counter()
    times["scene_map_s"] = t1 - t0
    starts = (
        [np.asarray(initial, dtype=np.float64)] if initial is not None else initial_poses(segment, model, hypotheses)
    )
    pairs = _levels(model, scene)
    vp = segment.camera_position
    # every hypothesis runs the coarse levels; the next finer level (one E-step) picks the best
    split = min(settings.hypothesis_levels, len(pairs) - 1)
    # several hypotheses: a few iterations each on the coarse levels; a single start: the full count
    quick = replace(settings, max_iterations=(settings.hypothesis_iterations,)) if len(starts) > 1 else settings
    coarse = register_starts(model, scene, starts, vp, settings=quick, stop_level=split)
    judge_m, judge_s = pairs[split]
    judged = associate_poses(judge_s, judge_m, [c.matrix for c in coarse], _scene_view(judge_s, vp), settings)
    scored = [(c, a.log_likelihood) for c, a in zip(coarse, judged, strict=True)]
    best_i = int(np.argmax([ll for _, ll in scored]))
    best = scored[best_i][0]
    t2 = time.perf_counter()
    times["hypotheses_s"] = t2 - t1
    rest = register(model, scene, best.matrix, vp, settings=settings, start_level=split)
    rest.levels[:0] = best.levels
    rest.iterations += best.iterations
    t3 = time.perf_counter()
    times["refine_s"] = t3 - t2
    rest.times = dict(times)
    return Localization(segment, scene, rest, [(r.matrix, ll) for r, ll in scored], times)


def localize_part(
    frame: RGBDFrame,
    intrinsics: CameraIntrinsics,
    plane: Plane,
    expected_centroid: np.ndarray | tuple[float, float, float],
    model: SurfelMap,
    *,
    hypotheses: int = 4,
    settings: RegistrationSettings = RegistrationSettings(),
) -> Localization:
    """Segment the part near ``expected_centroid`` in a wrist-camera frame and register the
    model to it (see the module docstring). Raises PartNotFoundError when there is no part."""
    t0 = time.perf_counter()
    segment = segment_part(frame, intrinsics, plane, expected_centroid)
    t1 = time.perf_counter()
    loc = localize_segment(segment, model, hypotheses=hypotheses, settings=settings)
    loc.times = {"segment_s": t1 - t0, **loc.times, "total_s": time.perf_counter() - t0}
    return loc


__all__ = [
    "Associations",
    "LevelStats",
    "Localization",
    "RegistrationResult",
    "RegistrationSettings",
    "associate",
    "associate_poses",
    "initial_poses",
    "localize_part",
    "localize_segment",
    "model_top_view",
    "register",
    "register_level",
    "register_starts",
    "scene_map",
]
