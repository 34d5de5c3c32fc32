"""The result checker: did a simulated placement do what the instruction says? From the image.

The thesis shows GPT-4o the twin rendered from a front viewpoint tilted −60° and asks whether
the task is fulfilled. Without a downloadable vision-language model, this checker reads the same
rendered RGB-D image with explicit image predicates: the objects are found by their colours in
the rendering (as any viewer would), their visible surface back-projected with the rendered
depth, and the relation tested on those points — *inside* (the moved object's points inside the
container's outline and below its rim), *on* (its lowest visible points at the support's top — or above it, where it hides the support's
upper edge —, high above the table, its middle over the support across and along the view),
*upside down* (standing, its top face a filled disc — a bottom — not the ring of a rim). It never reads the
twin's body poses: that ground truth only scores the checker (Table 4.5).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError, cKDTree

from primitives.perception.clusters import euclidean_clusters
from primitives.perception.mesh_library import COLOURS
from primitives.perception.planes import PlaneFitError, fit_plane_ransac
from primitives.perception.rgbd_segmentation import chromaticity, world_cloud
from skiros.device.physics_sandbox import SandboxImage
from skiros.world.pose import Pose

#: same-coloured pieces of the image this close (m) to the support are the support
JOIN_GAP = 0.03


def checker_camera(
    target: np.ndarray, *, distance: float = 0.55, tilt: float = math.radians(60.0), azimuth: float = 0.0
) -> Pose:
    """The checker's viewpoint: in front of ``target`` (from the robot's side, −x, turned
    ``azimuth`` about the vertical), looking at it tilted 60° down."""
    heading = np.array([-math.cos(tilt) * math.cos(azimuth), -math.cos(tilt) * math.sin(azimuth), math.sin(tilt)])
    eye = np.asarray(target, dtype=float) + distance * heading
    z = (np.asarray(target) - eye) / np.linalg.norm(np.asarray(target) - eye)
    x = np.cross(z, (0.0, 0.0, 1.0))
    x /= np.linalg.norm(x)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, np.cross(z, x), z, eye
    return Pose.from_matrix(m)


#: the front views the checker may look from (rad about the vertical): the one that sees most of
#: the support in the twin before anything is placed — another object in front may hide it
AZIMUTHS = (0.0, math.radians(-35.0), math.radians(35.0))


def clearest_view(render: Callable[[Pose], SandboxImage], target: np.ndarray, colour: str) -> Pose:
    """Among the front views of :data:`AZIMUTHS`, the one showing most pixels of the support's
    colour near the view's centre (``render`` renders the twin from a camera pose)."""

    def seen(camera: Pose) -> int:
        image = render(camera)
        support = _nearest_cluster(_points(image, colour), camera, None)
        return len(support)

    views = [checker_camera(target, azimuth=a) for a in AZIMUTHS]
    counts = [seen(v) for v in views]
    return views[int(np.argmax(counts))] if max(counts) > 1.5 * counts[0] else views[0]


@dataclass(frozen=True)
class Task:
    """What the instruction asks: ``moved`` and ``target`` colours, the relation (in, on), and
    whether the moved object must end upside down."""

    moved_colour: str
    target_colour: str
    relation: str
    upside_down: bool = False


def _mask(image: SandboxImage, colour: str | tuple[float, float, float], threshold: float = 0.06) -> np.ndarray:
    """The pixels of a colour: the same chromaticity at the same brightness, ± shading."""
    ref = np.asarray(COLOURS[colour] if isinstance(colour, str) else colour, dtype=np.float32)
    chroma = chromaticity(image.rgb)
    close = np.linalg.norm(chroma - chromaticity(ref[None, None, :] * 255)[0, 0], axis=-1) < threshold
    bright = image.rgb.astype(np.float32).sum(axis=-1)
    return np.asarray(close & (np.abs(bright - ref.sum() * 255) < 150))


def _points(image: SandboxImage, colour: str | tuple[float, float, float], threshold: float = 0.06) -> np.ndarray:
    close = _mask(image, colour, threshold)
    cloud = world_cloud(image.depth, image.intrinsics, image.camera_pose)
    pts = cloud[close]
    return pts[np.isfinite(pts).all(axis=1)].astype(np.float64)


def _nearest_cluster(points: np.ndarray, camera: Pose, near: np.ndarray | None) -> np.ndarray:
    """The one object among same-coloured points: the cluster nearest ``near`` (xy), or the
    cluster nearest the image's centre of view when ``near`` is None."""
    if len(points) < 15:
        return points
    clusters = euclidean_clusters(points, tolerance=0.012, min_points=15)
    if not clusters:
        return points[:0]
    if near is None:
        axis = np.asarray(camera.as_matrix())[:3, 2]
        origin = np.asarray(camera.position)

        def off_axis(c: np.ndarray) -> float:
            v = c - origin
            return float(np.linalg.norm(v - (v @ axis) * axis))

        chosen = min(clusters, key=lambda c: off_axis(c.centroid)).points
        # the support may show in pieces (the moved object on it splits its top face): the
        # pieces within a few centimetres of the one nearest the view's centre are the same object
        tree = cKDTree(chosen)
        pieces = [
            c.points
            for c in clusters
            if c.points is not chosen and float(np.min(tree.query(c.points, k=1)[0])) < JOIN_GAP
        ]
        return np.vstack([chosen, *pieces])
    return min(clusters, key=lambda c: float(np.linalg.norm(c.centroid[:2] - near[:2]))).points


def _inside_outline(points: np.ndarray, outline: np.ndarray) -> np.ndarray:
    """Which points lie inside the convex outline (in the horizontal plane) of ``outline``."""
    if len(outline) < 4:
        return np.zeros(len(points), dtype=bool)
    try:
        hull = ConvexHull(outline[:, :2])
    except QhullError:  # degenerate outline (a line): nothing is inside it
        return np.zeros(len(points), dtype=bool)
    eq = hull.equations  # a·x + b·y + c ≤ 0 inside
    return np.asarray(np.all((points[:, :2] @ eq[:, :2].T + eq[:, 2]) <= 1e-9, axis=1))


def check(image: SandboxImage, task: Task) -> bool:
    """True when the rendered outcome fulfils ``task`` (image predicates only)."""
    target = _nearest_cluster(_points(image, task.target_colour), image.camera_pose, None)
    if len(target) < 15:
        return False
    moved = _nearest_cluster(_points(image, task.moved_colour), image.camera_pose, target.mean(axis=0))
    if len(moved) < 15:
        return False
    top = float(np.percentile(target[:, 2], 98))
    if task.relation == "in":
        inside = _inside_outline(moved, target).mean()
        return bool(inside > 0.9 and float(np.percentile(moved[:, 2], 95)) < top + 0.015)
    # on: resting at the support's top (its lowest visible points there, high above the table)
    # and over it (its top face is what the moved object hides)
    cloud = world_cloud(image.depth, image.intrinsics, image.camera_pose)
    table = float(np.percentile(cloud[np.isfinite(cloud).all(axis=-1)][:, 2], 2))
    low = float(np.percentile(moved[:, 2], 3))
    # where the moved object hides the support's upper edge, the support's visible top is below
    # its real one: then the moved object may rest above the visible top by any amount
    hidden = _top_hidden(image, task, target)
    high = low > table + 0.5 * (top - table)
    resting = high and top - 0.015 < low and (hidden or low < top + 0.025)
    ok = bool(resting and _over(moved, target, image.camera_pose))
    if ok and task.upside_down:
        ok = _upside_down(image, moved, task.moved_colour)
    return ok


def _over(moved: np.ndarray, target: np.ndarray, camera: Pose) -> bool:
    """The moved object's middle over the support, judged along the image's horizontal (across
    the view: the support's visible width is its whole width) and along the view (where only the
    support's front is visible when its top is covered: the support reaches from its front face
    as far back as it is wide)."""
    m = np.asarray(camera.as_matrix())
    across = m[:3, 0] / np.linalg.norm(m[:3, 0])
    along = np.array([m[0, 2], m[1, 2], 0.0])
    along /= max(float(np.linalg.norm(along)), 1e-9)
    t_across, m_across = target @ across, moved @ across
    width = float(t_across.max() - t_across.min())
    lateral = abs(float((m_across.max() + m_across.min()) / 2 - (t_across.max() + t_across.min()) / 2))
    t_along, m_along = target @ along, moved @ along
    front = float(t_along.min())
    middle = float((m_along.max() + m_along.min()) / 2)
    return bool(lateral < width / 2 + 0.01 and front - 0.01 < middle < front + width + 0.01)


def _top_hidden(image: SandboxImage, task: Task, support: np.ndarray, *, share: float = 0.5) -> bool:
    """Whether the moved object covers the support's upper edge in the image: in at least
    ``share`` of the support's columns, the pixel just above its topmost one is the moved one's.
    ``support`` is the support's cluster of points (other objects of its colour are not it)."""
    cloud = world_cloud(image.depth, image.intrinsics, image.camera_pose)
    lo, hi = support.min(axis=0) - 0.005, support.max(axis=0) + 0.005
    with np.errstate(invalid="ignore"):
        near = np.all((cloud >= lo) & (cloud <= hi), axis=-1)
    target = _mask(image, task.target_colour) & near
    moved = _mask(image, task.moved_colour)
    columns = np.flatnonzero(target.any(axis=0))
    if len(columns) == 0:
        return False
    covered = 0
    for c in columns:
        r = int(np.argmax(target[:, c]))  # the topmost support pixel of the column
        covered += bool(moved[max(0, r - 3) : r, c].any())
    return covered >= share * len(columns)


def _upside_down(image: SandboxImage, moved: np.ndarray, colour: str) -> bool:
    """Standing (its top face is round, not a strip) and closed on top: the top face — the plane
    fitted to the highest 3 cm of its points, so that a cup standing a little askew still shows
    its whole face — seen as a filled disc (a bottom), not a ring (a rim around the opening)."""
    upper = moved[moved[:, 2] > moved[:, 2].max() - 0.03]
    if len(upper) < 8:
        return False
    try:
        plane = fit_plane_ransac(upper, distance=0.004, iterations=200, max_samples=4000)
    except PlaneFitError:
        return False
    if plane.tilt() > math.radians(35.0):
        return False  # the highest face is a side: lying
    cap = upper[plane.inliers]
    if len(cap) < 8:
        return False
    # the face's extent in its own plane
    u = np.cross(plane.normal, (1.0, 0.0, 0.0) if abs(plane.normal[0]) < 0.9 else (0.0, 1.0, 0.0))
    u /= np.linalg.norm(u)
    flat = np.stack([(cap - cap.mean(axis=0)) @ u, (cap - cap.mean(axis=0)) @ np.cross(plane.normal, u)], axis=1)
    spread = np.sqrt(np.maximum(np.linalg.eigvalsh(np.cov(flat.T)), 0.0))
    standing = spread[0] > 0.55 * spread[1]  # round, not the strip along a lying cup's side
    radius = 2.0 * spread[1]
    filled = float((np.linalg.norm(flat, axis=1) < 0.5 * radius).mean())
    return bool(standing and filled > 0.08)


__all__ = ["AZIMUTHS", "Task", "check", "checker_camera", "clearest_view"]
