"""Initial part detection on a pallet from one workspace-camera depth frame (seed 002, §IV-B).

The pipeline, all vectorized numpy / scipy on the organized cloud:

1. **Cloud and normals** on an image subsampled by ``normal_step`` (the plane only needs a
   sample): rays × depth (:mod:`~primitives.perception.clouds`), normals from integral images
   (:mod:`~primitives.perception.integral_normals`).
2. **Points whose normal is parallel to gravity** (gravity in the camera frame, from the camera
   pose), kept only **inside the region where the world model expects the pallet** (an
   oriented box: the pallet's top centre and size plus a tolerance).
3. **Horizontal planes**: every such point lies on a plane perpendicular to its normal, i.e. at
   its height, so the planes are the peaks of the height histogram; the **dominant support
   plane** is the peak with most points, refined by a least-squares fit (numpy SVD).
4. **Support surface**: all points within ``plane_distance`` of that plane, the largest
   connected region of them in the image (scipy ``ndimage.label``, so a stray patch at the same
   height cannot widen the pallet); its **2D convex hull** (scipy ``ConvexHull``) and the
   **minimum-area bounding rectangle** (rotating calipers: the best rectangle has a side on a
   hull edge, so every edge direction is tried), **shrunk by a margin** to drop the pallet's
   exterior walls. The hull is taken over the first and last support pixel of every image row:
   image → plane is a projective map, which keeps convex hulls, so those points span the same
   hull as all of them.
5. **Points above the plane inside the rectangle** — all points, not only gravity-aligned ones,
   at full resolution (``cluster_step``), inside the image box the rectangle projects to.
6. **Euclidean clustering on the support plane's grid**: the points fall into square cells of
   ``cluster_cell`` on the plane and the 8-connected components of the cells holding at least
   ``min_cell_points`` points (``ndimage.label``) are the candidates. Two points closer than
   one cell always join and two cells apart never do: it is the organized, grid-based form of
   Euclidean clustering, one ``bincount`` and one label pass instead of a neighbour search, and
   it works in the plane, so the sensor's depth steps along the rays (≈ 1 cm at 1.8 m) do not
   split a part as they split 3D neighbourhoods. The noise narrows a 2 cm gap between parts
   to ≈ 1.2 cm in the data, hence 5 mm cells; a cell needs two points, so a lone stray point
   cannot bridge a gap, and a sliver of a part cut off by a sparsely sampled strip (seen
   without noise, where sampling aliases with the grid) rejoins the much larger cluster
   next to it.
7. **Candidates nearest the pallet centre first**, in the world frame.

Hand-written here (no library does it on organized images): the integral-image normals, the
height-histogram plane extraction, the rotating calipers (a few lines over scipy's hull) and the
grid clustering (numpy ``bincount`` + scipy ``label``). The world model is never
read or written: the caller passes the expected pallet region and writes the results.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from scipy import ndimage
from scipy.spatial import ConvexHull, QhullError

from primitives.perception.clouds import subsampled_rays
from primitives.perception.integral_normals import integral_image_normals
from primitives.perception.planes import Plane
from skiros.device.interfaces import CameraIntrinsics
from skiros.world.pose import Pose

DetectionStatus = Literal["parts", "empty", "no_pallet"]
_EIGHT = np.ones((3, 3), dtype=bool)


@dataclass(frozen=True)
class PalletRegion:
    """Where the world model expects the pallet: ``pose`` of its top surface's centre in the world
    (its yaw orients the box), its top's ``size`` (x, y) in metres, a horizontal ``tolerance``
    added on every side and a ``height_tolerance`` above and below its top (m)."""

    pose: Pose
    size: tuple[float, float]
    tolerance: float = 0.15
    height_tolerance: float = 0.05

    def __post_init__(self) -> None:
        if len(self.size) != 2 or min(self.size) <= 0:
            raise ValueError(f"PalletRegion.size must be two positive lengths, got {self.size}")
        if self.tolerance < 0 or self.height_tolerance <= 0:
            raise ValueError(
                f"PalletRegion tolerances must be ≥ 0 (horizontal) and > 0 (height), got {self.tolerance}, {self.height_tolerance}"
            )


@dataclass(frozen=True)
class DetectionParams:
    """Parameters of :func:`detect_parts` (lengths in metres, angles in radians).

    The defaults suit a Kinect-class camera 1–2 m from a pallet: at 1.8 m its depth comes in
    ~1 cm disparity steps with ~5 mm noise, hence the 1.5 cm plane band and 2.5 cm floor above it.
    """

    #: Image subsampling for normals and plane fitting (every n-th row and column).
    normal_step: int = 4
    #: Integral-image window (pixels of the subsampled image; odd): 5 × 4 px ≈ 6 cm at 1.5 m.
    window: int = 5
    #: Depth step (fraction of depth) between neighbours that breaks a surface for the normals.
    max_depth_change: float = 0.02
    #: Largest angle between a normal and the vertical for a "horizontal" point.
    normal_angle: float = math.radians(12.0)
    #: Bin width of the height histogram whose peaks are the horizontal planes.
    height_bin: float = 0.01
    #: Half-width of the band around the support plane whose points belong to it.
    plane_distance: float = 0.015
    #: Fewest gravity-aligned points (subsampled image) for a support plane.
    min_plane_points: int = 200
    #: Largest tilt of the fitted support plane from horizontal.
    max_plane_tilt: float = math.radians(5.0)
    #: Inward shrink of the support rectangle (drops the pallet's rim and exterior walls).
    margin: float = 0.03
    #: Points between these heights above the support plane are candidates' points.
    min_height: float = 0.025
    max_height: float = 0.4
    #: Image subsampling for the candidates' points (1 = full resolution).
    cluster_step: int = 1
    #: Cell of the clustering grid on the plane: points closer than this join, 2 cells apart never
    #: (before sliver merging, below).
    cluster_cell: float = 0.005
    #: Cells with fewer points are empty: a lone stray point in a gap cannot bridge two parts.
    min_cell_points: int = 2
    #: A cluster within this many cells of one with ``merge_ratio`` × its points joins it (a part's
    #: sliver cut off by a sparsely sampled strip); parts of similar size are never merged.
    merge_cells: int = 2
    merge_ratio: float = 4.0
    #: Clusters with fewer points are dropped (at ``cluster_step`` resolution).
    min_cluster_points: int = 150
    #: DBSCAN ``eps`` of the open3d peer (its Euclidean cluster tolerance), tuned on the bench's
    #: Fig. 7 frames (10 frames of 12 parts, seeds 0–9): 11 mm splits parts along the sensor's
    #: ≈ 1 cm depth steps (0/10 exact frames, 18 spurious), 15 mm gives 10/10 exact at the least
    #: time (20 mm: 10/10 but 1.5× slower, the neighbourhoods grow).
    cluster_tolerance: float = 0.015
    #: RANSAC of the open3d peer: iterations and seed.
    ransac_iterations: int = 1000
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("normal_step", "cluster_step", "min_plane_points", "min_cluster_points", "min_cell_points"):
            if getattr(self, name) < 1:
                raise ValueError(f"DetectionParams.{name} must be ≥ 1, got {getattr(self, name)}")
        for name in ("height_bin", "plane_distance", "cluster_cell", "cluster_tolerance"):
            if getattr(self, name) <= 0:
                raise ValueError(f"DetectionParams.{name} must be positive, got {getattr(self, name)}")
        if self.merge_cells < 0 or self.merge_ratio < 1:
            raise ValueError(
                f"DetectionParams: need merge_cells ≥ 0 and merge_ratio ≥ 1, got {self.merge_cells}, {self.merge_ratio}"
            )
        if not 0 <= self.min_height < self.max_height:
            raise ValueError(
                f"DetectionParams: need 0 ≤ min_height < max_height, got {self.min_height}, {self.max_height}"
            )


@dataclass(frozen=True)
class PartCandidate:
    """One object candidate: ``centroid`` (3,) and ``points`` (N, 3) in the world, their image
    ``pixels`` (N, 2) as (u, v), ``extent`` (3,) along the pallet's long side, short side and up,
    and the horizontal ``distance_to_centre`` of the centroid from the pallet centre (m).

    ``centre`` (3,, world) is the middle of the points' box in the pallet frame, at half their
    height above the plane: the camera sees a part's top and the side facing it, so the
    centroid leans towards the camera (median 1.6 cm, up to 4 cm on the test pallets) while
    the box middle is nearer the part's centre (median 1 cm, up to 2.8 cm)."""

    centroid: np.ndarray
    points: np.ndarray
    pixels: np.ndarray
    extent: np.ndarray
    distance_to_centre: float
    centre: np.ndarray


@dataclass(frozen=True)
class PartDetection:
    """The result: ``status`` "parts" (candidates, nearest the pallet centre first), "empty"
    (a pallet, nothing on it) or "no_pallet" (``message`` says why); the support plane
    (``plane``, world frame, normal up; ``inliers`` are flat pixel indices ``v · W + u`` of the
    gravity-aligned points it was fitted to), the pallet's pose (rectangle centre on the plane,
    yaw of its long side) and size (long, short); ``timings`` in seconds per stage."""

    status: DetectionStatus
    pallet_pose: Pose | None
    pallet_size: tuple[float, float] | None
    plane: Plane | None
    candidates: tuple[PartCandidate, ...]
    timings: dict[str, float] = field(default_factory=dict)
    message: str = ""


@dataclass(frozen=True)
class Rectangle:
    """A rectangle on a horizontal plane: centre (x, y), ``yaw`` of its long side, full ``size``
    (long, short)."""

    centre: tuple[float, float]
    yaw: float
    size: tuple[float, float]

    def axes(self) -> np.ndarray:
        """Rows: the unit long-side and short-side directions (2, 2)."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return np.array([[c, s], [-s, c]])

    def local(self, xy: np.ndarray) -> np.ndarray:
        """Coordinates (N, 2) of world points (N, ≥2) along the long and short side."""
        return (np.asarray(xy)[:, :2] - np.asarray(self.centre)) @ self.axes().T

    def shrunk(self, margin: float) -> Rectangle:
        return Rectangle(
            self.centre, self.yaw, (max(0.0, self.size[0] - 2 * margin), max(0.0, self.size[1] - 2 * margin))
        )


def min_area_rectangle(xy: np.ndarray) -> Rectangle:
    """The minimum-area bounding rectangle of 2D points (N ≥ 3, not collinear): scipy's convex
    hull, then rotating calipers — the optimum has a side on a hull edge, so each edge direction
    is tried (vectorized over edges). Raises ``ValueError`` for degenerate input."""
    pts = np.asarray(xy, dtype=np.float64)[:, :2]
    if len(pts) < 3:
        raise ValueError(f"min_area_rectangle needs at least 3 points, got {len(pts)}")
    try:
        hull = pts[ConvexHull(pts).vertices]
    except QhullError as exc:
        raise ValueError(f"min_area_rectangle: points are degenerate (collinear?): {exc}") from exc
    edges = np.roll(hull, -1, axis=0) - hull
    angles = np.arctan2(edges[:, 1], edges[:, 0])
    c, s = np.cos(angles), np.sin(angles)
    u = hull @ np.vstack([c, s])  # (V, E): coordinate along each edge direction
    w = hull @ np.vstack([-s, c])
    du, dw = u.max(axis=0) - u.min(axis=0), w.max(axis=0) - w.min(axis=0)
    i = int(np.argmin(du * dw))
    mu, mw = (u[:, i].max() + u[:, i].min()) / 2, (w[:, i].max() + w[:, i].min()) / 2
    centre = (mu * c[i] - mw * s[i], mu * s[i] + mw * c[i])
    yaw, size = float(angles[i]), (float(du[i]), float(dw[i]))
    if size[1] > size[0]:
        yaw, size = yaw + math.pi / 2, (size[1], size[0])
    yaw = (yaw + math.pi / 2) % math.pi - math.pi / 2  # a rectangle's long side: yaw in [-π/2, π/2)
    return Rectangle((float(centre[0]), float(centre[1])), yaw, size)


def plane_from_points(points: np.ndarray, inliers: np.ndarray) -> Plane:
    """Least-squares plane (numpy SVD of the centred points), normal up."""
    centroid = points.mean(axis=0)
    centred = points - centroid
    _, _, vt = np.linalg.svd(centred.T @ centred)
    normal = vt[2] if vt[2][2] >= 0 else -vt[2]
    offset = -float(normal @ centroid)
    rmse = float(np.sqrt(np.mean((centred @ normal) ** 2)))
    return Plane(normal, offset, inliers, rmse)


def _region_local(region: PalletRegion, world: np.ndarray) -> np.ndarray:
    """World points (N, 3) in the region's frame (origin at the expected pallet top centre)."""
    m = region.pose.as_matrix()
    return (world - m[:3, 3]) @ m[:3, :3]


def in_region(region: PalletRegion, world: np.ndarray, above: float = 0.0) -> np.ndarray:
    """Mask (N,) of world points inside the region's box, extended ``above`` m upwards."""
    loc = _region_local(region, world)
    hx, hy = region.size[0] / 2 + region.tolerance, region.size[1] / 2 + region.tolerance
    return (
        (np.abs(loc[:, 0]) <= hx)
        & (np.abs(loc[:, 1]) <= hy)
        & (loc[:, 2] >= -region.height_tolerance)
        & (loc[:, 2] <= region.height_tolerance + above)
    )


def pallet_pose(rect: Rectangle, plane: Plane) -> Pose:
    """The pallet's pose: the rectangle centre on the plane, z up, x along the long side."""
    x, y = rect.centre
    z = -(plane.offset + plane.normal[0] * x + plane.normal[1] * y) / plane.normal[2]
    return Pose.from_xyz_rpy(x, y, float(z), yaw=rect.yaw)


def make_candidates(
    world: np.ndarray,
    pixels: np.ndarray,
    labels: np.ndarray,
    local_xy: np.ndarray,
    heights: np.ndarray,
    rect: Rectangle,
    plane: Plane,
    min_points: int,
) -> tuple[PartCandidate, ...]:
    """Candidates from clustered points (``labels`` < 0 = noise) given in the world, in the image,
    in the frame of ``rect`` (``local_xy``, origin at its centre) and as ``heights`` above
    ``plane``: clusters of at least ``min_points``, nearest the centre first. One sort and a few
    ``reduceat`` passes for all clusters at once (no per-point Python)."""
    keep = labels >= 0
    if not keep.any():
        return ()
    labels = labels[keep]
    small = labels.max() < 2**15  # a stable sort of int16 is a radix sort: linear time
    order = np.argsort(labels.astype(np.int16) if small else labels, kind="stable")
    idx = np.flatnonzero(keep)[order]
    # the runs of the sorted labels: their lengths by one count (labels merged away have none)
    counts = np.bincount(labels)
    sizes = counts[counts > 0]
    starts = np.zeros(len(sizes), dtype=np.intp)
    np.cumsum(sizes[:-1], out=starts[1:])
    big = sizes >= min_points
    if not big.any():
        return ()
    # np.take gathers rows 3-4× faster than fancy indexing; no np.c_ (it copies twice), and the
    # plane coordinates and heights reduced apart (filling columns of one array is a strided copy)
    pts = np.take(world, idx, axis=0).astype(np.float64, copy=False)
    loc_xy, loc_z = np.take(local_xy, idx, axis=0), np.take(heights, idx)
    centroids = np.add.reduceat(pts, starts, axis=0)[big] / sizes[big, None]
    hi = np.empty((int(big.sum()), 3))
    lo = np.empty_like(hi)
    hi[:, :2], lo[:, :2] = (
        np.maximum.reduceat(loc_xy, starts, axis=0)[big],
        np.minimum.reduceat(loc_xy, starts, axis=0)[big],
    )
    hi[:, 2], lo[:, 2] = np.maximum.reduceat(loc_z, starts)[big], np.minimum.reduceat(loc_z, starts)[big]
    centres_xy = (hi[:, :2] + lo[:, :2]) / 2 @ rect.axes() + np.asarray(rect.centre)
    base = -(plane.offset + centres_xy @ plane.normal[:2]) / plane.normal[2]
    centres = np.c_[centres_xy, base + hi[:, 2] / 2]
    dist = np.hypot(*(centroids[:, :2] - np.asarray(rect.centre)).T)
    pix = np.take(pixels, idx, axis=0)
    out = [
        PartCandidate(centroids[i], pts[a : a + n], pix[a : a + n], hi[i] - lo[i], float(dist[i]), centres[i])
        for i, (a, n) in enumerate(zip(starts[big], sizes[big], strict=True))
    ]
    out.sort(key=lambda c: (c.distance_to_centre, tuple(c.centroid)))
    return tuple(out)


def grid_clusters(
    local_xy: np.ndarray,
    half: tuple[float, float],
    cell: float,
    min_cell_points: int = 1,
    *,
    merge_cells: int = 0,
    merge_ratio: float = 4.0,
    merge_min_points: int = 1,
) -> np.ndarray:
    """Labels (N,) of points by the 8-connected components of the occupied cells (at least
    ``min_cell_points`` points) of a square grid of side ``cell`` over the rectangle
    ``|x| ≤ half[0], |y| ≤ half[1]``; −1 for points in cells that are not occupied.

    With ``merge_cells`` > 0 a component joins the largest component within ``merge_cells``
    cells of it that has at least ``merge_ratio`` times its points: a sliver of a part cut off
    by a sparsely sampled strip goes back to its part, while two parts of similar size stay
    apart however close they are. Components of fewer than ``merge_min_points`` points (speckle
    the caller drops anyway) are left alone, which keeps the merge loop short."""
    if len(local_xy) == 0:
        return np.zeros(0, dtype=np.intp)
    nx, ny = max(1, math.ceil(2 * half[0] / cell)), max(1, math.ceil(2 * half[1] / cell))
    ix = np.clip(((local_xy[:, 0] + half[0]) / cell).astype(np.intp), 0, nx - 1)
    iy = np.clip(((local_xy[:, 1] + half[1]) / cell).astype(np.intp), 0, ny - 1)
    flat = ix * ny + iy
    occupied = np.bincount(flat, minlength=nx * ny) >= min_cell_points
    grid, count = ndimage.label(occupied.reshape(nx, ny), structure=_EIGHT)
    if merge_cells > 0 and count > 1:
        sizes = np.bincount(grid.reshape(-1)[flat], minlength=count + 1)
        _merge_slivers(grid, sizes, merge_cells, merge_ratio, merge_min_points)
    return grid.reshape(-1)[flat].astype(np.intp) - 1


def _merge_slivers(grid: np.ndarray, sizes: np.ndarray, reach: int, ratio: float, min_points: int) -> None:
    """In place: relabel each component (smallest first) as the largest component within
    ``reach`` cells that has ≥ ``ratio`` × its points. Few components are small, so the loop
    runs over a handful of cropped masks."""
    sizes = sizes.copy()
    sizes[0] = 0
    boxes = ndimage.find_objects(grid)
    ring = np.ones((2 * reach + 1, 2 * reach + 1), dtype=bool)
    for lab in np.argsort(sizes[1:], kind="stable") + 1:
        if sizes[lab] < max(1, min_points) or sizes[lab] * ratio > sizes.max():
            continue
        box = boxes[lab - 1]
        if box is None:
            continue
        sl = tuple(slice(max(0, b.start - reach), b.stop + reach) for b in box)
        patch = grid[sl]
        near = np.unique(patch[ndimage.binary_dilation(patch == lab, structure=ring)])
        near = near[(near != 0) & (near != lab)]
        near = near[sizes[near] >= ratio * sizes[lab]]
        if len(near) == 0:
            continue
        target = int(near[np.argmax(sizes[near])])
        patch[patch == lab] = target
        sizes[target] += sizes[lab]
        sizes[lab] = 0


def check_depth(depth: np.ndarray, intrinsics: CameraIntrinsics, where: str) -> np.ndarray:
    """The depth image as float32 with NaN for no return (≤ 0, NaN, inf); a shape that does not
    match the intrinsics is a ``ValueError`` naming ``where``."""
    d = np.asarray(depth)
    if d.shape != (intrinsics.height, intrinsics.width):
        raise ValueError(
            f"{where}: depth of shape {d.shape} does not match the intrinsics {intrinsics.width}×{intrinsics.height}"
        )
    d = d.astype(np.float32, copy=False)
    # NaN already means no return; zeros (many drivers' "no return") and infinities become NaN —
    # two cheap scans, and a copy only when there is something to replace
    # (fmin / fmax skip NaN: one vectorized reduction each)
    if d.size and (np.fmin.reduce(d, axis=None) <= 0 or np.fmax.reduce(d, axis=None) == np.inf):
        with np.errstate(invalid="ignore"):
            d = np.where((d > 0) & np.isfinite(d), d, np.float32(np.nan))
    return d


def no_pallet(message: str, timings: dict[str, float], start: float) -> PartDetection:
    """The "no_pallet" result with ``message`` and the total time since ``start``."""
    timings["total"] = time.perf_counter() - start
    return PartDetection("no_pallet", None, None, None, (), timings, message)


def _image_box(
    rect: Rectangle, plane: Plane, max_height: float, camera_pose: Pose, k: CameraIntrinsics
) -> tuple[int, int, int, int]:
    """Pixel bounds (v0, v1, u0, u1) of the box over ``rect`` up to ``max_height`` above the plane
    (the whole image if part of it is behind the camera)."""
    corners = np.array([[sx, sy] for sx in (-0.5, 0.5) for sy in (-0.5, 0.5)]) * rect.size
    xy = corners @ rect.axes() + np.asarray(rect.centre)
    z0 = -(plane.offset + xy @ plane.normal[:2]) / plane.normal[2]
    world = np.vstack([np.c_[xy, z0], np.c_[xy, z0 + max_height]])
    m = camera_pose.inverse().as_matrix()
    cam = world @ m[:3, :3].T + m[:3, 3]
    if (cam[:, 2] <= 1e-3).any():
        return 0, k.height, 0, k.width
    u = k.fx * cam[:, 0] / cam[:, 2] + k.cx
    v = k.fy * cam[:, 1] / cam[:, 2] + k.cy
    u0, u1 = int(np.clip(np.floor(u.min()), 0, k.width)), int(np.clip(np.ceil(u.max()) + 1, 0, k.width))
    v0, v1 = int(np.clip(np.floor(v.min()), 0, k.height)), int(np.clip(np.ceil(v.max()) + 1, 0, k.height))
    return v0, v1, u0, u1


def _affine_of_rays(
    affine: tuple[np.ndarray, np.ndarray],
    xt: np.ndarray,
    yt: np.ndarray,
    cols: np.ndarray,
    rows: np.ndarray,
    z: np.ndarray,
) -> np.ndarray:
    """``A · (z · ray) + b`` (N, len(b)) float64 for the pixels (``cols``, ``rows``) of depth ``z``,
    whose rays are (``xt[col]``, ``yt[row]``, 1): per output coordinate a column term and a row
    term gathered, added, scaled by z — linear in N with no per-point matrix product."""
    a, b = np.asarray(affine[0], dtype=np.float64), np.asarray(affine[1], dtype=np.float64)
    out = np.empty((len(z), len(b)))
    for i in range(len(b)):
        col_term = np.take(a[i, 0] * xt.astype(np.float64) + a[i, 2], cols)
        col_term += np.take(a[i, 1] * yt.astype(np.float64), rows)
        col_term *= z
        col_term += b[i]
        out[:, i] = col_term
    return out


def support_plane(
    depth: np.ndarray,
    intrinsics: CameraIntrinsics,
    camera_pose: Pose,
    region: PalletRegion,
    params: DetectionParams,
    timings: dict[str, float],
) -> tuple[Plane, Rectangle] | str:
    """Steps 1–4: the dominant horizontal plane in the region and the support rectangle on it,
    or the reason there is none. ``depth`` is validated float32 (NaN = no return)."""
    t = time.perf_counter()
    s = params.normal_step
    k = intrinsics
    cloud = subsampled_rays(k, s) * depth[::s, ::s, None]
    timings["cloud"] = time.perf_counter() - t

    t = time.perf_counter()
    normals = integral_image_normals(cloud, window=params.window, max_depth_change=params.max_depth_change)
    timings["normals"] = time.perf_counter() - t

    t = time.perf_counter()
    m = camera_pose.as_matrix()
    rot, trans = m[:3, :3].astype(np.float32), m[:3, 3].astype(np.float32)
    up_cam = rot[2]  # world z in the camera frame (R^T e_z)
    # the subsampled cloud in the world and in the region once, for the plane and the support
    world_all = cloud.reshape(-1, 3) @ rot.T + trans
    with np.errstate(invalid="ignore"):
        inside_all = in_region(region, world_all)
        horizontal = (normals.reshape(-1, 3) @ up_cam >= math.cos(params.normal_angle)) & inside_all
    idx = np.flatnonzero(horizontal)
    world = np.take(world_all, idx, axis=0)
    if len(idx) < params.min_plane_points:
        return (
            f"no horizontal surface in the expected pallet region: {len(idx)} gravity-aligned points "
            f"(need {params.min_plane_points}) within {region.tolerance} m of the expected {region.size[0]:.2f}×"
            f"{region.size[1]:.2f} m pallet top at {tuple(round(v, 3) for v in region.pose.position)}"
        )
    # horizontal planes = peaks of the height histogram; the dominant one has most points
    z = world[:, 2].astype(np.float64)
    lo = float(z.min())
    hist = np.bincount(((z - lo) / params.height_bin).astype(np.intp))
    smooth = np.convolve(hist, np.ones(3), mode="same")
    peak = int(np.argmax(smooth))
    band = (z >= lo + (peak - 1) * params.height_bin) & (z < lo + (peak + 2) * params.height_bin)
    h0 = float(np.median(z[band]))
    near = np.abs(z - h0) <= params.plane_distance
    if np.count_nonzero(near) < params.min_plane_points:
        return (
            f"no dominant horizontal plane in the expected pallet region: the strongest height peak at "
            f"{h0:.3f} m holds {np.count_nonzero(near)} points (need {params.min_plane_points})"
        )
    fine_idx = idx[near]
    rows, cols = np.divmod(fine_idx, cloud.shape[1])
    plane = plane_from_points(world[near].astype(np.float64), (rows * s) * k.width + cols * s)
    if plane.tilt() > params.max_plane_tilt:
        return (
            f"the dominant plane in the pallet region is tilted {math.degrees(plane.tilt()):.1f}° "
            f"(at most {math.degrees(params.max_plane_tilt):.1f}°)"
        )
    timings["plane"] = time.perf_counter() - t

    # support surface: every point within the band, inside the region, largest image component
    t = time.perf_counter()
    with np.errstate(invalid="ignore"):
        band = np.abs(world_all @ plane.normal.astype(np.float32) + np.float32(plane.offset)) <= params.plane_distance
    support = (band & inside_all).reshape(cloud.shape[:2])
    labels, count = ndimage.label(support, structure=_EIGHT)
    if count == 0:
        return "the support plane has no points inside the expected pallet region"
    sizes = np.bincount(labels.reshape(-1))
    sizes[0] = 0
    support = labels == int(np.argmax(sizes))
    # hull over each row's first and last support pixel (image → plane keeps convex hulls)
    has = support.any(axis=1)
    rows_idx = np.flatnonzero(has)
    first = np.argmax(support[rows_idx], axis=1)
    last = support.shape[1] - 1 - np.argmax(support[rows_idx, ::-1], axis=1)
    edge_pts = np.vstack([cloud[rows_idx, first], cloud[rows_idx, last]]) @ rot.T + trans
    try:
        rect = min_area_rectangle(edge_pts[:, :2])
    except ValueError as exc:
        return f"the support plane's region is degenerate: {exc}"
    timings["support"] = time.perf_counter() - t
    return plane, rect


def detection_result(
    candidates: tuple[PartCandidate, ...] | list[PartCandidate],
    points_above: int,
    rect: Rectangle,
    plane: Plane,
    timings: dict[str, float],
    start: float,
) -> PartDetection:
    """The result of a detection that found the pallet: "parts" or "empty", with the total time."""
    timings["total"] = time.perf_counter() - start
    pose = pallet_pose(rect, plane)
    if not candidates:
        message = f"pallet found, nothing on it ({points_above} points above it)"
        return PartDetection("empty", pose, rect.size, plane, (), timings, message)
    return PartDetection(
        "parts", pose, rect.size, plane, tuple(candidates), timings, f"{len(candidates)} candidates on the pallet"
    )


def detect_parts(
    depth: np.ndarray,
    intrinsics: CameraIntrinsics,
    camera_pose: Pose,
    region: PalletRegion,
    params: DetectionParams = DetectionParams(),
) -> PartDetection:
    """Find the pallet and the object candidates on it in one depth image (metres, NaN = no
    return) of a camera whose optical frame (x right, y down, z forward) has ``camera_pose`` in
    the world. Everything returned is in the world frame; see the module docstring."""
    start = time.perf_counter()
    timings: dict[str, float] = {}
    d = check_depth(depth, intrinsics, "detect_parts")
    found = support_plane(d, intrinsics, camera_pose, region, params, timings)
    if isinstance(found, str):
        return no_pallet(found, timings, start)
    plane, rect = found

    # points above the plane inside the shrunk rectangle, at cluster_step resolution
    t = time.perf_counter()
    k = intrinsics
    inner = rect.shrunk(params.margin)
    v0, v1, u0, u1 = _image_box(inner, plane, params.max_height, camera_pose, k)
    cs = params.cluster_step
    m = camera_pose.as_matrix()
    # a pixel's ray is (x̃(u), ỹ(v), 1): its height above the plane is z · (n·ray) + offset, and
    # n·ray is a row term plus a column term, so the height image costs three array operations
    xt = ((np.arange(u0, u1, cs, dtype=np.float32) - np.float32(k.cx)) / np.float32(k.fx)).astype(np.float32)
    yt = ((np.arange(v0, v1, cs, dtype=np.float32) - np.float32(k.cy)) / np.float32(k.fy)).astype(np.float32)
    dz = d[v0:v1:cs, u0:u1:cs]
    normal_cam = (plane.normal @ m[:3, :3]).astype(np.float32)
    offset_cam = np.float32(plane.offset + float(plane.normal @ m[:3, 3]))
    along = (normal_cam[1] * yt + normal_cam[2])[:, None] + (normal_cam[0] * xt)[None, :]
    with np.errstate(invalid="ignore"):
        height = dz * along
        height += offset_cam
        above = (height >= params.min_height) & (height <= params.max_height)
    flat = np.flatnonzero(above)
    rr, cc = np.divmod(flat, above.shape[1])
    z = np.take(dz.reshape(-1), flat).astype(np.float64)
    # the same separability for every affine function of the camera point z · ray: its value is
    # z · (column term + row term) + constant, so the rectangle coordinates and the world point of
    # the selected pixels cost a few gathers each, not 3 × 3 matrix products per point
    half = (inner.size[0] / 2, inner.size[1] / 2)
    axes = inner.axes()
    to_local = axes @ m[:2, :3], axes @ (m[:2, 3] - np.asarray(inner.centre))
    local = _affine_of_rays(to_local, xt, yt, cc, rr, z)
    ok = np.flatnonzero((np.abs(local[:, 0]) <= half[0]) & (np.abs(local[:, 1]) <= half[1]))
    local, z, rr, cc = np.take(local, ok, axis=0), np.take(z, ok), np.take(rr, ok), np.take(cc, ok)
    pts = _affine_of_rays((m[:3, :3], m[:3, 3]), xt, yt, cc, rr, z)
    heights = np.take(height.reshape(-1), np.take(flat, ok))
    pixels = np.empty((len(ok), 2), dtype=np.intp)
    pixels[:, 0] = cc * cs + u0
    pixels[:, 1] = rr * cs + v0
    timings["above"] = time.perf_counter() - t

    t = time.perf_counter()
    labels = grid_clusters(
        local,
        half,
        params.cluster_cell,
        params.min_cell_points,
        merge_cells=params.merge_cells,
        merge_ratio=params.merge_ratio,
        merge_min_points=params.min_cluster_points,
    )
    candidates = make_candidates(pts, pixels, labels, local, heights, rect, plane, params.min_cluster_points)
    timings["clusters"] = time.perf_counter() - t
    return detection_result(candidates, len(pts), rect, plane, timings, start)
