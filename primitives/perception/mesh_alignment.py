"""7-DoF alignment of a library mesh to one RGB-D observation (seed 004 §3.4.2).

Two stages, as the thesis: **coarse** — render the mesh at sampled poses (Eq. 3.5) in the robot's
physics sandbox and compare each rendering with the observation (Eq. 3.6–3.8); the thesis
compares DINOv2 features by cosine similarity, here the features are what a small renderer can
compare without a learned model: the silhouette's overlap (IoU of the masks), the colour
layout inside it (cosine similarity of colour histograms over a 3×3 grid, which tells a cup's
lighter inside from its outside) and depth agreement. The best hypothesis is rendered to depth
and back-projected, turning partial-to-complete into **partial-to-partial** alignment; the
**scale** comes from the two partial clouds' bounding boxes; the **fine** stage is Open3D's
RANSAC on FPFH features followed by point-to-plane ICP. :func:`align_direct` is the thesis'
baseline: RANSAC + ICP straight from the whole mesh, without the coarse stage.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import open3d as o3d

from primitives.perception.clouds import depth_to_cloud, to_open3d, transform_cloud
from primitives.perception.mesh_library import Mesh
from primitives.perception.part_detection import min_area_rectangle
from skiros.device.interfaces import CameraIntrinsics
from skiros.device.physics_sandbox import BodySpec, PhysicsSandbox
from skiros.world.pose import Pose

#: the sandbox body the hypotheses are rendered as
PROBE = "__alignment_probe__"
#: a window larger than this (pixels) is rendered at half resolution
MAX_WINDOW_PIXELS = 12000
#: voxel (m) of the direct baseline's clouds (a whole mesh has many more points)
DIRECT_VOXEL = 0.006
#: voxel (m) of the fine stage's clouds
VOXEL = 0.004


@dataclass(frozen=True)
class Observation:
    """What the camera saw of one object: pixel mask, RGB, depth, camera pose and intrinsics."""

    mask: np.ndarray
    rgb: np.ndarray
    depth: np.ndarray
    camera_pose: Pose
    intrinsics: CameraIntrinsics

    def points(self) -> np.ndarray:
        cloud = transform_cloud(
            depth_to_cloud(np.where(self.mask, self.depth, np.nan), self.intrinsics), self.camera_pose
        )
        pts = cloud.reshape(-1, 3)
        return pts[np.isfinite(pts).all(axis=1)].astype(np.float64)


@dataclass(frozen=True)
class Alignment:
    """The mesh's estimated world pose and scale, the fine stage's RMSE (m) and fitness, and the
    coarse stage's best similarity."""

    pose: Pose
    scale: float
    rmse: float
    fitness: float
    similarity: float
    hypotheses: int


def _features(image_rgb: np.ndarray, mask: np.ndarray, depth: np.ndarray, box: tuple[int, int, int, int]) -> np.ndarray:
    """A colour-layout descriptor: a 3×3 grid over ``box`` of 4-bin chromaticity histograms."""
    r0, r1, c0, c1 = box
    feats = []
    rgb = image_rgb[r0:r1, c0:c1].astype(np.float32)
    m = mask[r0:r1, c0:c1]
    s = rgb.sum(axis=-1, keepdims=True)
    chroma = rgb / np.maximum(s, 1e-6)
    bright = s[..., 0] / 765.0
    h, w = m.shape
    for i in range(3):
        for j in range(3):
            cell = (slice(i * h // 3, (i + 1) * h // 3), slice(j * w // 3, (j + 1) * w // 3))
            cm = m[cell]
            if cm.sum() == 0:
                feats.extend([0.0] * 4)
                continue
            c = chroma[cell][cm]
            feats.extend([c[:, 0].mean(), c[:, 1].mean(), c[:, 2].mean(), bright[cell][cm].mean()])
            feats[-4:] = [f * math.sqrt(cm.mean()) for f in feats[-4:]]
    return np.asarray(feats)


def _bbox(mask: np.ndarray, pad: int = 4) -> tuple[int, int, int, int]:
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    h, w = mask.shape
    return (max(0, rows[0] - pad), min(h, rows[-1] + pad + 1), max(0, cols[0] - pad), min(w, cols[-1] + pad + 1))


def similarity(obs: Observation, rgb: np.ndarray, mask: np.ndarray, depth: np.ndarray) -> float:
    """How alike a rendering and the observation are: silhouette IoU × colour-layout cosine ×
    depth agreement (Eq. 3.8's role), in [0, 1]."""
    if mask.sum() == 0:
        return 0.0
    union = np.logical_or(mask, obs.mask).sum()
    iou = np.logical_and(mask, obs.mask).sum() / max(union, 1)
    box = _bbox(obs.mask | mask)
    a, b = _features(obs.rgb, obs.mask, obs.depth, box), _features(rgb, mask, depth, box)
    cosine = float(a @ b / max(np.linalg.norm(a) * np.linalg.norm(b), 1e-9))
    both = obs.mask & mask & np.isfinite(obs.depth) & np.isfinite(depth)
    depth_term = float(np.exp(-np.median(np.abs(obs.depth[both] - depth[both])) / 0.01)) if both.any() else 0.0
    return float(iou * max(cosine, 0.0) ** 4 * (0.5 + 0.5 * depth_term))


def hypotheses(
    mesh: Mesh, scale: float, centroid: np.ndarray, table_height: float, *, yaw_steps: int = 12
) -> list[Pose]:
    """Sampled 6-D poses (Eq. 3.5's P̃): the mesh resting on each face of its bounding box,
    turned in ``yaw_steps`` about the vertical, centred over the observed centroid."""
    rests = [
        (0.0, 0.0, 0.0, 1.0),  # upright
        (1.0, 0.0, 0.0, 0.0),  # upside down
        (math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5)),  # on its sides
        (-math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5)),
        (0.0, math.sqrt(0.5), 0.0, math.sqrt(0.5)),
        (0.0, -math.sqrt(0.5), 0.0, math.sqrt(0.5)),
    ]
    out = []
    for q in rests:
        rest = Pose((0.0, 0.0, 0.0), q)
        up = np.abs(np.asarray(rest.as_matrix())[2, :3]) @ np.asarray(mesh.size) * scale
        for k in range(yaw_steps):
            yaw = 2 * math.pi * k / yaw_steps
            turn = Pose(
                (float(centroid[0]), float(centroid[1]), table_height + float(up) / 2),
                (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)),
            )
            out.append(turn * rest)
    return out


def _render_probe(
    sandbox: PhysicsSandbox, mesh: Mesh, pose: Pose, obs: Observation
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    sandbox.set_pose(PROBE, pose)
    image = sandbox.render(obs.camera_pose, obs.intrinsics)
    mask = image.mask(PROBE)
    return image.rgb, mask, np.where(mask, image.depth, np.nan)


def _probe(sandbox: PhysicsSandbox, mesh: Mesh) -> None:
    sandbox.add_body(BodySpec(PROBE, mesh.parts, Pose((0.0, 0.0, -10.0))))


def object_extent(points: np.ndarray) -> np.ndarray:
    """An object's sides from its points, largest first: the horizontal minimum-area rectangle's
    two sides and the height. Not the axis-aligned box's sides — those of a square box turned
    45° are √2 too long, and a twin scaled by them is too big to match its own image."""
    height = float(points[:, 2].max() - points[:, 2].min())
    try:
        sides = min_area_rectangle(points[:, :2]).size
    except ValueError:  # collinear or too few points: the axis-aligned sides
        sides = tuple(points[:, :2].max(axis=0) - points[:, :2].min(axis=0))
    return np.sort(np.array([sides[0], sides[1], height]))[::-1]


def scale_from_boxes(observed: np.ndarray, rendered: np.ndarray) -> float:
    """The uniform scale that makes the rendered partial cloud's bounding box match the
    observed one's (the mean ratio of the two largest sides)."""
    a = np.sort(observed.max(axis=0) - observed.min(axis=0))[::-1][:2]
    b = np.sort(rendered.max(axis=0) - rendered.min(axis=0))[::-1][:2]
    return float(np.mean(a / np.maximum(b, 1e-6)))


def _fpfh(pcd: o3d.geometry.PointCloud, voxel: float = VOXEL) -> o3d.pipelines.registration.Feature:
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=voxel * 3, max_nn=30))
    search = o3d.geometry.KDTreeSearchParamHybrid(radius=voxel * 6, max_nn=60)
    # open3d's stub lists the optional ``indices`` as required
    return o3d.pipelines.registration.compute_fpfh_feature(pcd, search)  # type: ignore[call-arg]


def register(
    source: np.ndarray, target: np.ndarray, *, seed: int = 0, ransac: bool = True, voxel: float = VOXEL
) -> tuple[np.ndarray, float, float]:
    """Open3D RANSAC on FPFH correspondences (when ``ransac``), then point-to-plane ICP; returns the
    4×4 transform taking ``source`` onto ``target``, the inlier RMSE (m) and the fitness."""
    reg = o3d.pipelines.registration
    o3d.utility.random.seed(seed)
    src = to_open3d(source).voxel_down_sample(voxel)
    dst = to_open3d(target).voxel_down_sample(voxel)
    init = np.eye(4)
    if ransac and len(src.points) > 10 and len(dst.points) > 10:
        fs, fd = _fpfh(src, voxel), _fpfh(dst, voxel)
        result = reg.registration_ransac_based_on_feature_matching(
            src,
            dst,
            fs,
            fd,
            True,
            voxel * 2.5,
            reg.TransformationEstimationPointToPoint(False),
            3,
            [reg.CorrespondenceCheckerBasedOnEdgeLength(0.9), reg.CorrespondenceCheckerBasedOnDistance(voxel * 2.5)],
            reg.RANSACConvergenceCriteria(20000, 0.999),
        )
        init = result.transformation
    dst.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=voxel * 3, max_nn=30))
    icp = reg.registration_icp(
        src,
        dst,
        voxel * 2,
        init,
        reg.TransformationEstimationPointToPlane(),
        reg.ICPConvergenceCriteria(max_iteration=40),
    )
    return np.asarray(icp.transformation), float(icp.inlier_rmse), float(icp.fitness)


def crop(obs: Observation, pad: float = 0.35) -> Observation:
    """The observation cut to its mask's bounding box (grown by ``pad`` of its size), with the
    intrinsics of that window: hypotheses render only those pixels, at full resolution."""
    r0, r1, c0, c1 = _bbox(obs.mask, 0)
    h, w = obs.mask.shape
    dr, dc = int((r1 - r0) * pad) + 2, int((c1 - c0) * pad) + 2
    r0, r1, c0, c1 = max(0, r0 - dr), min(h, r1 + dr), max(0, c0 - dc), min(w, c1 + dc)
    k = obs.intrinsics
    window = CameraIntrinsics(c1 - c0, r1 - r0, k.fx, k.fy, k.cx - c0, k.cy - r0, k.near, k.far)
    step = 2 if (r1 - r0) * (c1 - c0) > MAX_WINDOW_PIXELS else 1  # big objects: half resolution
    cut = (slice(r0, r1, step), slice(c0, c1, step))
    if step > 1:
        rows, cols = len(range(r0, r1, step)), len(range(c0, c1, step))
        window = CameraIntrinsics(
            cols,
            rows,
            k.fx / step,
            k.fy / step,
            (k.cx - c0 + 0.5) / step - 0.5,
            (k.cy - r0 + 0.5) / step - 0.5,
            k.near,
            k.far,
        )
    return Observation(obs.mask[cut], obs.rgb[cut], obs.depth[cut], obs.camera_pose, window)


def align(
    sandbox: PhysicsSandbox,
    mesh: Mesh,
    obs: Observation,
    table_height: float,
    *,
    yaw_steps: int = 12,
    seed: int = 0,
    candidates: list[Pose] | None = None,
) -> Alignment:
    """Coarse (render and compare over sampled poses) then fine (scale from bounding boxes,
    RANSAC + ICP partial to partial) alignment of ``mesh`` to the observation. ``candidates``
    replaces the sampled hypotheses (e.g. poses near a prior estimate)."""
    observed = obs.points()
    if len(observed) < 20:
        raise ValueError(f"too few points ({len(observed)}) of the {mesh.noun} to align a mesh")
    obs = crop(obs)
    scale0 = float(object_extent(observed)[0] / max(mesh.size))  # first guess: the largest sides agree
    mesh_s = mesh.scaled(scale0)
    _probe(sandbox, mesh_s)
    try:
        poses = (
            candidates
            if candidates is not None
            else hypotheses(mesh, scale0, observed.mean(axis=0), table_height, yaw_steps=yaw_steps)
        )
        scored = []
        for pose in poses:
            rgb, mask, depth = _render_probe(sandbox, mesh_s, pose, obs)
            scored.append((similarity(obs, rgb, mask, depth), pose, depth))
        best_sim, best_pose, best_depth = max(scored, key=lambda s: s[0])
        # partial-to-partial: the rendered depth of the best hypothesis, back-projected
        rendered = transform_cloud(depth_to_cloud(best_depth, obs.intrinsics), obs.camera_pose).reshape(-1, 3)
        rendered = rendered[np.isfinite(rendered).all(axis=1)].astype(np.float64)
        if len(rendered) < 20:
            return Alignment(best_pose, scale0, math.inf, 0.0, best_sim, len(poses))
        ratio = scale_from_boxes(observed, rendered)
        # scale about the hypothesis' centre, then RANSAC + ICP from there (or ICP alone, when
        # RANSAC's answer fits worse: few features on a small partial cloud)
        centre = np.asarray(best_pose.position)
        rendered = centre + (rendered - centre) * ratio
        fits = [register(rendered, observed, seed=seed, ransac=r) for r in (True, False)]
        transform, rmse, fitness = max(fits, key=lambda f: (round(f[2], 2), -f[1]))
        scaled_pose = Pose.from_matrix(transform @ best_pose.as_matrix())
        return Alignment(scaled_pose, scale0 * ratio, rmse, fitness, best_sim, len(poses))
    finally:
        sandbox.remove_body(PROBE)


def mesh_surface(sandbox: PhysicsSandbox, mesh: Mesh, intrinsics: CameraIntrinsics, views: int = 6) -> np.ndarray:
    """Points all over a mesh (its frame), rendered from ``views`` directions around it."""
    from primitives.perception.clouds import valid_points

    _probe(sandbox, mesh)
    try:
        sandbox.set_pose(PROBE, Pose((0.0, 0.0, 5.0)))
        pts = []
        d = 2.2 * max(mesh.size)
        for k in range(views):
            a = 2 * math.pi * k / views
            elevation = 0.6 if k % 2 == 0 else -0.6
            eye = np.array(
                [
                    d * math.cos(a) * math.cos(elevation),
                    d * math.sin(a) * math.cos(elevation),
                    5.0 + d * math.sin(elevation),
                ]
            )
            cam = _look(eye, np.array([0.0, 0.0, 5.0]))
            img = sandbox.render(cam, intrinsics)
            depth = np.where(img.mask(PROBE), img.depth, np.nan)
            pts.append(valid_points(transform_cloud(depth_to_cloud(depth, intrinsics), cam)))
        return np.vstack(pts) - np.array([0.0, 0.0, 5.0])
    finally:
        sandbox.remove_body(PROBE)


def _look(eye: np.ndarray, target: np.ndarray) -> Pose:
    z = (target - eye) / np.linalg.norm(target - eye)
    up = np.array([0.0, 0.0, 1.0])
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, np.cross(z, x), z, eye
    return Pose.from_matrix(m)


def align_direct(
    sandbox: PhysicsSandbox, mesh: Mesh, obs: Observation, intrinsics: CameraIntrinsics, *, seed: int = 0
) -> Alignment:
    """The baseline of Table 4.1: RANSAC + ICP from the whole mesh's surface to the partial
    observation (scale from the bounding boxes, no coarse stage)."""
    observed = obs.points()
    surface = mesh_surface(sandbox, mesh, intrinsics)
    ratio = scale_from_boxes(observed, surface)
    source = surface * ratio + observed.mean(axis=0) - surface.mean(axis=0) * ratio
    transform, rmse, fitness = register(source, observed, seed=seed, voxel=DIRECT_VOXEL)
    offset = Pose(tuple(float(v) for v in observed.mean(axis=0) - surface.mean(axis=0) * ratio))  # type: ignore[arg-type]
    pose = Pose.from_matrix(transform @ offset.as_matrix())
    return Alignment(pose, ratio, rmse, fitness, 0.0, 0)


__all__ = [
    "Alignment",
    "Observation",
    "align",
    "align_direct",
    "hypotheses",
    "register",
    "scale_from_boxes",
    "similarity",
]
