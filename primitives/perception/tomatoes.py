"""Tomato perception from RGB-D images: round, fruit-coloured surfaces → 3D tomato centres → tracks → trusses.

Seed 000 localizes tomatoes with a neural network and clusters them into trusses (its ref. [14]).
Here a detector of colour, outline and depth cues finds them, so that red, half-red and green
tomatoes are found, partly hidden ones too, and red things that are not tomatoes (clips, labels, a
neighbour's reddish stem) are not:

1. **Colour** (numpy): a pixel is fruit-coloured when its hue lies between red and yellow-green,
   saturated and not black (:func:`fruit_mask`). Hue survives uneven light and shadow; leaves
   (bluer green) and the white or grey background do not pass, stems and red plastic do.
2. **Pieces**: depth edges (:func:`depth_edges`) cut the mask where the depth jumps, so touching
   things of one colour at different depths come apart (``scipy.ndimage.label``); the rim the cut
   took off is given back to its piece by depth.
3. **Candidates**: the peaks of the pieces' Euclidean distance transform
   (``scipy.ndimage.distance_transform_edt`` + ``maximum_filter``, peaks closer than a radius
   suppressed); a piece with several peaks is tried whole first (a tomato half hidden leaves two),
   else each peak gets the part of its piece nearer to it than to the others.
4. **Outline**: a candidate's silhouette is its border where nothing nearer touches it (where
   something does, a leaf or another fruit hides it). A circle is fitted to it (:func:`circle_fit`,
   robust to a stretch of stem on the outline) and must fit well, cover enough of its
   circumference, hold the candidate, and the candidate must meet the rest of its piece at a neck
   only (a stretch of a stem meets the next one over its whole width). The circle of a crescent —
   a tomato behind another — is the whole tomato's.
5. **Depth**: the sphere of that circle's radius must show in the depth (:func:`sphere_bulge`: the
   depth bulges by about the sphere's rise over its rim, a label or a clip's face is flat). The
   centre lies on the circle centre's ray, one radius behind the visible surface.
6. **Filtering over viewpoints** (:func:`fuse_tomatoes`): a detection within ``merge_radius`` of a
   track (``scipy.spatial.cKDTree``, one-to-one) updates the track's running mean; others start
   tracks.
7. **Trusses** (:func:`cluster_trusses`): DBSCAN (open3d, via
   :func:`~primitives.perception.clusters.euclidean_clusters`) over the track centres; a cluster of
   at least ``min_tomatoes`` tracks is a truss, one of more tracks than a truss can have (the plant
   type's count, from the caller) is trusses that touch, split by Ward's hierarchical clustering.

:func:`tomato_candidates` returns every candidate with the test that refused it (for tuning and
tests); :func:`detect_tomatoes` the tomatoes. Written by hand: the peak suppression, the outline and
bulge tests and the track update (a few lines each; no library does this for a fruit detector).
The segmentation image of the simulator is never read. The :class:`TomatoPerception` primitive
captures from a camera device and runs the steps; it returns data and never writes the world model.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from scipy import ndimage
from scipy.cluster.hierarchy import fcluster, linkage
from scipy.spatial import cKDTree

from primitives.perception.clusters import euclidean_clusters
from skiros.device.interfaces import CameraIntrinsics, RGBDCamera
from skiros.device.manager import DeviceManager
from skiros.primitive.manager import Primitive, PrimitiveError
from skiros.world.pose import Pose


@dataclass(frozen=True)
class TomatoParams:
    """Thresholds of the tomato detector (defaults: tomatoes of 1.5-3 cm radius at 0.4-1.5 m, Kinect-v1 images)."""

    #: fruit hues (degrees; red is 0, negative = the magenta side of red), least saturation and value (0-1)
    hue_range: tuple[float, float] = (-30.0, 100.0)
    min_saturation: float = 0.3
    min_value: float = 0.07
    #: smallest inscribed radius of a candidate in the image (px) and the metric radius range (m)
    min_radius_px: float = 4.0
    radius_range: tuple[float, float] = (0.008, 0.05)
    #: detections farther than this from the camera are ignored (m)
    max_range: float = 2.0
    #: neighbouring pixels whose depths differ by more than this share of the depth are an edge
    depth_edge: float = 0.02
    #: a candidate's silhouette (its piece's border where nothing nearer touches it) must be a circle:
    #: fitted to ``circle_rms`` px (or 6 % of its radius), covering ``min_arc`` degrees of it, at most
    #: ``max_radius_ratio`` × the candidate's inscribed radius (a tomato partly hidden shows a crescent)
    circle_rms: float = 1.2
    min_arc: float = 150.0
    max_radius_ratio: float = 4.0
    #: at most this share of a candidate's pixels may lie outside its circle (by 10 % of the radius)
    max_outside: float = 0.1
    #: a tomato's own part of its piece borders the parts of the piece's other peaks over at most this
    #: many of its radii (touching fruit meet at a neck; a stem's stretches meet over its width)
    max_contact: float = 1.6
    #: the depth must bulge like that sphere: the bulge's share β (:func:`sphere_bulge`) in this range,
    #: its lower end by two standard errors (a label, a leaf or a clip's face is a plane: β ≈ 0)
    bulge_range: tuple[float, float] = (0.5, 1.8)
    #: a detection this close to a track is the same tomato (m)
    merge_radius: float = 0.03
    #: DBSCAN neighbourhood for trusses (m) and the smallest truss
    truss_eps: float = 0.06
    min_tomatoes: int = 2

    def __post_init__(self) -> None:
        if self.min_radius_px <= 0 or self.merge_radius <= 0 or self.truss_eps <= 0 or self.depth_edge <= 0:
            raise ValueError(f"TomatoParams: radii and distances must be positive: {self}")
        lo, hi = self.hue_range
        if not -180.0 <= lo < hi <= 180.0:
            raise ValueError(f"TomatoParams.hue_range: need −180 ≤ low < high ≤ 180 degrees, got {self.hue_range}")
        if self.circle_rms <= 0 or not 0 < self.min_arc <= 360 or self.max_radius_ratio < 1:
            raise ValueError(f"TomatoParams: circle_rms > 0, 0 < min_arc ≤ 360 and max_radius_ratio ≥ 1 needed: {self}")
        if not 0 <= self.bulge_range[0] < self.bulge_range[1] or not 0 <= self.max_outside <= 1 or self.max_contact < 0:
            raise ValueError(f"TomatoParams: 0 ≤ bulge low < high, 0 ≤ max_outside ≤ 1, max_contact ≥ 0 needed: {self}")
        if self.min_tomatoes < 1:
            raise ValueError(f"TomatoParams.min_tomatoes must be ≥ 1, got {self.min_tomatoes}")


@dataclass(frozen=True)
class Tomato:
    """One tomato seen in one image: centre (world frame), radius (m), pixel (u, v), disc radius (px),
    and its colour's hue (degrees: ≈ 0 red, ≈ 35 turning, ≈ 80 green)."""

    centre: tuple[float, float, float]
    radius: float
    pixel: tuple[int, int]
    radius_px: float
    hue: float = 0.0


@dataclass(frozen=True)
class TomatoTrack:
    """A tomato filtered over views: mean centre, mean radius, and how many views saw it."""

    centre: tuple[float, float, float]
    radius: float
    views: int


@dataclass(frozen=True)
class TrussCluster:
    """A truss: the centre of its tomatoes and the indices of the tracks it is made of."""

    centre: tuple[float, float, float]
    members: tuple[int, ...]


@dataclass(frozen=True)
class TomatoView:
    """What one capture gave: the tomatoes, where the camera was, and when (the frame's stamp)."""

    tomatoes: tuple[Tomato, ...]
    camera_pose: Pose
    stamp: float


def hue_saturation_value(rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """HSV of an (H, W, 3) RGB image: hue in degrees (−180, 180] with red at 0, saturation and value in 0-1."""
    img = np.asarray(rgb)
    if img.ndim != 3 or img.shape[2] < 3:
        raise ValueError(f"expected an (H, W, 3) RGB image, got shape {img.shape}")
    scale = np.float32(1.0 / 255.0 if img.dtype == np.uint8 else 1.0)
    r, g, b = (img[..., i].astype(np.float32) * scale for i in range(3))
    hi = np.maximum(np.maximum(r, g), b)
    delta = hi - np.minimum(np.minimum(r, g), b)
    safe = np.where(delta > 0, delta, np.float32(1.0))
    hue = np.where(hi == r, (g - b) / safe, np.where(hi == g, 2.0 + (b - r) / safe, 4.0 + (r - g) / safe)) * 60.0
    hue = np.where(hue > 180.0, hue - 360.0, hue)
    return hue, delta / np.where(hi > 0, hi, np.float32(1.0)), hi


def fruit_mask(rgb: np.ndarray, params: TomatoParams = TomatoParams(), *, hsv: tuple | None = None) -> np.ndarray:
    """(H, W) bool: the pixels coloured like a tomato at any ripeness (after a 3×3 closing and opening:
    noise neither pierces a fruit nor makes one);
    ``hsv``: :func:`hue_saturation_value` of ``rgb`` when the caller has it already."""
    hue, sat, val = hsv if hsv is not None else hue_saturation_value(rgb)
    lo, hi = params.hue_range
    mask = (hue >= lo) & (hue <= hi) & (sat >= params.min_saturation) & (val >= params.min_value)
    square = np.ones((3, 3), bool)
    return ndimage.binary_opening(ndimage.binary_closing(mask, structure=square), structure=square)


def depth_edges(depth: np.ndarray, jump: float) -> np.ndarray:
    """(H, W) bool: pixels with a 4-neighbour whose depth differs by more than ``jump`` × depth, or missing."""
    d = np.asarray(depth, dtype=np.float32)
    missing = ~np.isfinite(d)
    z = np.where(missing, np.inf, d)
    edge = missing.copy()
    with np.errstate(invalid="ignore"):
        dx = np.abs(z[:, 1:] - z[:, :-1]) > jump * np.minimum(z[:, 1:], z[:, :-1])
        dy = np.abs(z[1:] - z[:-1]) > jump * np.minimum(z[1:], z[:-1])
    edge[:, 1:] |= dx
    edge[:, :-1] |= dx
    edge[1:] |= dy
    edge[:-1] |= dy
    return edge


def _peaks(dist: np.ndarray, min_radius: float) -> list[tuple[int, int, float]]:
    """Peaks (v, u, radius px) of a distance transform, largest first, none inside a larger one's radius."""
    local = (dist == ndimage.maximum_filter(dist, size=5)) & (dist >= min_radius)
    vs, us = np.nonzero(local)
    order = np.argsort(-dist[vs, us], kind="stable")
    kept_v, kept_u, kept_r = np.empty(len(order)), np.empty(len(order)), np.empty(len(order))
    n = 0
    for i in order:
        v, u, rad = vs[i], us[i], dist[vs[i], us[i]]
        if n:
            reach = 0.9 * np.maximum(kept_r[:n], rad)
            if np.any((kept_v[:n] - v) ** 2 + (kept_u[:n] - u) ** 2 <= reach * reach):
                continue
        kept_v[n], kept_u[n], kept_r[n] = v, u, rad
        n += 1
    return [(int(kept_v[i]), int(kept_u[i]), float(kept_r[i])) for i in range(n)]


def _kasa(us: np.ndarray, vs: np.ndarray) -> tuple[float, float, float]:
    a = np.stack((us, vs, np.ones_like(us)), axis=1)
    sol = np.linalg.lstsq(a, us * us + vs * vs, rcond=None)[0]
    cu, cv = 0.5 * sol[0], 0.5 * sol[1]
    return float(cu), float(cv), math.sqrt(max(0.0, float(sol[2] + cu * cu + cv * cv)))


def circle_fit(us: np.ndarray, vs: np.ndarray, outlier_px: float = 2.0) -> tuple[float, float, float, float, float]:
    """The circle through pixels (Kåsa's algebraic least squares, refitted twice without the pixels
    farther than ``outlier_px`` from it: a stretch of stem or leaf edge on a fruit's outline is not
    the fruit's): centre u, v, radius (px), RMS distance of the kept pixels (px) and how much of the
    circle they cover (degrees: the 10° sectors around the centre that hold one)."""
    keep = np.ones(len(us), bool)
    cu, cv, radius = _kasa(us, vs)
    for _ in range(2):
        near = np.abs(np.hypot(us - cu, vs - cv) - radius) <= outlier_px
        if near.sum() < 6 or (near.all() and keep.all()):
            break
        keep = near
        cu, cv, radius = _kasa(us[keep], vs[keep])
    us, vs = us[keep], vs[keep]
    rms = float(np.sqrt(np.mean((np.hypot(us - cu, vs - cv) - radius) ** 2)))
    sectors = np.floor((np.degrees(np.arctan2(vs - cv, us - cu)) + 180.0) / 10.0).astype(int) % 36
    return cu, cv, radius, rms, 10.0 * len(np.unique(sectors))


def sphere_bulge(x: np.ndarray, y: np.ndarray, z: np.ndarray, rise: np.ndarray) -> tuple[float, float]:
    """How much of a sphere's bulge the depth ``z`` shows: the factor β of the fit
    ``z = c₀ + c₁x + c₂y − β·rise`` (least squares, refitted once without the points farther than 3
    median deviations), with its standard error. ``rise``: how far the sphere's surface stands out
    of its rim at each point (r·√(1 − q²)): a sphere of that radius gives β ≈ 1, a plane 0."""
    a = np.stack((np.ones_like(x), x, y, -rise), axis=1)
    coef = np.linalg.lstsq(a, z, rcond=None)[0]
    resid = z - a @ coef
    keep = np.abs(resid) <= 3.0 * max(1.4826 * float(np.median(np.abs(resid))), 1e-5)
    if keep.sum() >= 8:
        a, z = a[keep], z[keep]
        coef = np.linalg.lstsq(a, z, rcond=None)[0]
        resid = z - a @ coef
    var = float(resid @ resid) / max(1, len(z) - 4)
    try:
        error = math.sqrt(max(0.0, float(np.linalg.inv(a.T @ a)[3, 3]) * var))
    except np.linalg.LinAlgError:
        error = math.inf
    return float(coef[3]), error


def _own_pixels(labels: np.ndarray, depth: np.ndarray, free: np.ndarray, rounds: int = 2) -> np.ndarray:
    """``labels`` grown into the ``free`` pixels with depth next to them, each taking the neighbour
    label whose depth is closest to its own: the rim a depth-edge cut took off a piece is given back
    to it (a pixel without depth stays out: it may lie between two pieces)."""
    out = labels.copy()
    z = np.where(np.isfinite(depth), depth, np.inf)
    h, w = out.shape
    for _ in range(rounds):
        best = np.full((h, w), np.inf)
        pick = np.zeros_like(out)
        todo = free & (out == 0) & np.isfinite(z)
        for dv in (-1, 0, 1):
            for du in (-1, 0, 1):
                if dv == du == 0:
                    continue
                dst = (slice(max(0, -dv), h - max(0, dv)), slice(max(0, -du), w - max(0, du)))
                src = (slice(max(0, dv), h - max(0, -dv)), slice(max(0, du), w - max(0, -du)))
                lab = np.zeros_like(out)
                zz = np.full((h, w), np.inf)
                lab[dst], zz[dst] = out[src], z[src]
                with np.errstate(invalid="ignore"):
                    gap = np.abs(zz - z)
                better = todo & (lab > 0) & (gap < best)
                best[better], pick[better] = gap[better], lab[better]
        take = todo & (pick > 0)
        out[take] = pick[take]
    return out


@dataclass(frozen=True)
class TomatoCandidate:
    """A peak of a fruit-coloured piece and what the tests made of it (``rejected``: why not a tomato,
    or None): the evidence behind :func:`detect_tomatoes`, for tuning and tests. ``circle``: the
    silhouette circle (u, v, radius px, RMS px, arc degrees); ``bulge``: the share of the
    bulge of the sphere the depth shows, and its standard error (:func:`sphere_bulge`)."""

    peak: tuple[int, int]
    peak_radius: float
    rejected: str | None
    circle: tuple[float, float, float, float, float] | None = None
    depth: float = math.nan
    radius: float = math.nan
    bulge: tuple[float, float] | None = None
    tomato: Tomato | None = None
    contact: int = 0


def _own_region(
    pieces: np.ndarray, peak: tuple[int, int], rivals: list[tuple[int, int]], window: tuple[slice, slice]
) -> np.ndarray:
    """The pixels of ``peak``'s piece in ``window`` that are nearer to it than to the ``rivals``
    (the piece's other peaks)."""
    v, u = peak
    rows, cols = window
    yy, xx = np.mgrid[rows, cols]
    mine = pieces[rows, cols] == pieces[v, u]
    own = (yy - v) ** 2 + (xx - u) ** 2
    for pv, pu in rivals:
        mine &= own <= (yy - pv) ** 2 + (xx - pu) ** 2
    return mine


def _touching(inner: np.ndarray, outer: np.ndarray) -> int:
    """How many pixels of ``inner`` have a 4-neighbour in ``outer``."""
    t = np.zeros_like(inner)
    t[1:] |= outer[:-1]
    t[:-1] |= outer[1:]
    t[:, 1:] |= outer[:, :-1]
    t[:, :-1] |= outer[:, 1:]
    return int((inner & t).sum())


@dataclass(frozen=True)
class _Evidence:
    """What the candidates of one image are tested against."""

    depth: np.ndarray
    hue: np.ndarray
    pieces: np.ndarray
    silhouette: np.ndarray
    intrinsics: CameraIntrinsics
    params: TomatoParams


def _test(
    ev: _Evidence, peak: tuple[int, int, float], mine: np.ndarray, window: tuple[slice, slice]
) -> TomatoCandidate:
    """The verdict on the part ``mine`` (in ``window``) of ``peak``'s piece: silhouette circle, size, sphere."""
    v, u, rad = peak
    d, k, params = ev.depth, ev.intrinsics, ev.params
    h, w = d.shape
    rows, cols = window
    yy, xx = np.mgrid[rows, cols]
    rim = mine & ev.silhouette[rows, cols]
    if rim.sum() < 10:
        return TomatoCandidate((u, v), rad, "no silhouette")
    cu, cv, big_r, rms, arc = circle_fit(xx[rim].astype(float), yy[rim].astype(float))
    big_r += 0.5  # the rim pixels' centres lie half a pixel inside the silhouette
    circle = (cu, cv, big_r, rms, arc)
    if arc < params.min_arc or rms > max(params.circle_rms, 0.06 * big_r):
        return TomatoCandidate((u, v), rad, "silhouette not a circle", circle)
    if not (big_r <= cu <= w - 1 - big_r and big_r <= cv <= h - 1 - big_r):
        return TomatoCandidate((u, v), rad, "cut by the image border", circle)
    if not rad * 0.8 <= big_r <= params.max_radius_ratio * rad or math.hypot(cu - u, cv - v) + rad > big_r + 2.0:
        return TomatoCandidate((u, v), rad, "circle does not hold the piece", circle)
    # a tomato touches the other tomatoes of its piece at a neck; a stretch of a stem goes on into the
    # next stretch over the stem's whole width
    contact = _touching(mine, (ev.pieces[rows, cols] == ev.pieces[v, u]) & ~mine)
    if contact > params.max_contact * big_r:
        return TomatoCandidate((u, v), rad, "wide contact with the piece's other peaks", circle, contact=contact)
    q2 = ((xx - cu) ** 2 + (yy - cv) ** 2) / (big_r * big_r)
    if (mine & (q2 > 1.2)).sum() > params.max_outside * mine.sum():
        return TomatoCandidate((u, v), rad, "circle does not hold the piece", circle, contact=contact)
    disc = mine & (q2 <= 0.9) & np.isfinite(d[rows, cols])
    if disc.sum() < 12:
        return TomatoCandidate((u, v), rad, "too few pixels with depth", circle, contact=contact)
    zs = d[rows, cols][disc]
    rise = np.sqrt(1.0 - q2[disc])
    z_c, r_m = float(np.median(zs)), 0.0
    for _ in range(2):  # the centre is one radius behind the apex; the radius follows the depth
        r_m = big_r * z_c / k.fx
        z_c = float(np.median(zs + r_m * rise))
    if z_c > params.max_range:
        return TomatoCandidate((u, v), rad, "too far", circle, z_c, r_m, contact=contact)
    if not params.radius_range[0] <= r_m <= params.radius_range[1]:
        return TomatoCandidate((u, v), rad, "radius out of range", circle, z_c, r_m, contact=contact)
    bulge = sphere_bulge(xx[disc] * z_c / k.fx, yy[disc] * z_c / k.fy, zs, r_m * rise)
    lo_b, hi_b = params.bulge_range
    if not lo_b <= bulge[0] - 2.0 * bulge[1] and bulge[0] <= hi_b:
        return TomatoCandidate((u, v), rad, "depth not a sphere", circle, z_c, r_m, bulge, contact=contact)
    centre = (float((cu - k.cx) / k.fx * z_c), float((cv - k.cy) / k.fy * z_c), z_c)  # camera frame, for now
    hue = float(np.median(ev.hue[rows, cols][disc]))
    tomato = Tomato(centre, float(r_m), (round(cu), round(cv)), big_r, hue)
    return TomatoCandidate((u, v), rad, None, circle, z_c, r_m, bulge, tomato, contact)


def tomato_candidates(
    rgb: np.ndarray,
    depth: np.ndarray,
    intrinsics: CameraIntrinsics,
    camera_pose: Pose,
    params: TomatoParams = TomatoParams(),
) -> list[TomatoCandidate]:
    """Every candidate of one RGB-D image with the tests' verdicts (see :func:`detect_tomatoes`): each
    piece of more than one peak as a whole first (a tomato half hidden leaves two peaks on its
    straight edge), then, unless that was a tomato, each peak's part of its piece."""
    d = np.asarray(depth, dtype=np.float64)
    k = intrinsics
    if d.shape != (k.height, k.width) or np.asarray(rgb).shape[:2] != d.shape:
        raise ValueError(
            f"detect_tomatoes: rgb {np.asarray(rgb).shape[:2]} and depth {d.shape} must match the intrinsics "
            f"{k.height}×{k.width}"
        )
    hsv = hue_saturation_value(rgb)
    colour = fruit_mask(rgb, params, hsv=hsv)
    if not colour.any():
        return []
    edges = depth_edges(d, params.depth_edge)
    pieces, _ = ndimage.label(colour & ~edges)
    pieces = _own_pixels(pieces, d, colour & edges)
    inside = pieces > 0
    far = np.where(np.isfinite(d), d, np.inf)
    # a piece's border is its silhouette where nothing nearer touches it (else something occludes it
    # there); a border pixel without depth (the sensor's dropout at a rim) counts as silhouette
    with np.errstate(invalid="ignore"):
        behind = np.isfinite(d) & (ndimage.minimum_filter(far, size=5) < far * (1.0 - params.depth_edge))
    border = inside & ~ndimage.binary_erosion(inside, structure=np.ones((3, 3), bool), border_value=1)
    silhouette = border & ~behind
    silhouette[[0, -1], :] = False
    silhouette[:, [0, -1]] = False
    ev = _Evidence(d, hsv[0], pieces, silhouette, k, params)
    by_piece: dict[int, list[tuple[int, int, float]]] = {}
    for peak in _peaks(ndimage.distance_transform_edt(inside), params.min_radius_px):
        by_piece.setdefault(int(pieces[peak[0], peak[1]]), []).append(peak)
    boxes = ndimage.find_objects(pieces)
    h, w = d.shape
    out: list[TomatoCandidate] = []
    for label, group in by_piece.items():
        rows, cols = boxes[label - 1]
        largest = group[0][2]
        whole = (
            len(group) > 1
            and max(rows.stop - rows.start, cols.stop - cols.start) <= 2 * params.max_radius_ratio * largest
        )
        if whole:
            window = (
                slice(max(0, rows.start - 2), min(h, rows.stop + 2)),
                slice(max(0, cols.start - 2), min(w, cols.stop + 2)),
            )
            verdict = _test(ev, group[0], pieces[window] == label, window)
            if verdict.rejected is None:
                out.append(verdict)
                continue
        for v, u, rad in group:
            reach = math.ceil(params.max_radius_ratio * rad) + 2
            window = (slice(max(0, v - reach), min(h, v + reach + 1)), slice(max(0, u - reach), min(w, u + reach + 1)))
            rivals = [
                (pv, pu)
                for pv, pu, _ in group
                if (pv, pu) != (v, u) and abs(pv - v) <= 2 * reach and abs(pu - u) <= 2 * reach
            ]
            out.append(_test(ev, (v, u, rad), _own_region(pieces, (v, u), rivals, window), window))
    return _placed(out, camera_pose)


def _placed(candidates: list[TomatoCandidate], camera_pose: Pose) -> list[TomatoCandidate]:
    """The candidates with their tomatoes' centres in ``camera_pose``'s frame; a tomato found twice
    (centres closer than half a radius) is kept once."""
    kept: list[tuple[float, float, float]] = []
    out = []
    for c in candidates:
        t = c.tomato
        if t is not None and any(math.dist(t.centre, other) < 0.5 * t.radius for other in kept):
            c = replace(c, rejected="the same tomato again", tomato=None)
        elif t is not None:
            kept.append(t.centre)
            c = replace(c, tomato=replace(t, centre=camera_pose.transform_point(t.centre)))
        out.append(c)
    return out


def detect_tomatoes(
    rgb: np.ndarray,
    depth: np.ndarray,
    intrinsics: CameraIntrinsics,
    camera_pose: Pose,
    params: TomatoParams = TomatoParams(),
) -> list[Tomato]:
    """The tomatoes of one RGB-D image, centres in the frame ``camera_pose`` is expressed in.

    ``camera_pose``: the optical frame (x right, y down, z forward), as ``RGBDFrame.camera_pose``.
    """
    return [c.tomato for c in tomato_candidates(rgb, depth, intrinsics, camera_pose, params) if c.tomato is not None]


def fuse_tomatoes(
    tracks: Sequence[TomatoTrack], detections: Sequence[Tomato], merge_radius: float = 0.03
) -> list[TomatoTrack]:
    """Tracks updated with one view's detections: each detection joins the nearest unused track
    within ``merge_radius`` (running mean of centre and radius) or starts a new track."""
    out = list(tracks)
    if not detections:
        return out
    used: set[int] = set()
    tree = cKDTree(np.array([t.centre for t in tracks])) if tracks else None
    for det in sorted(detections, key=lambda t: -t.radius_px):
        match = None
        if tree is not None:
            dists, idx = tree.query(det.centre, k=min(4, len(tracks)), distance_upper_bound=merge_radius)
            for dd, i in zip(np.atleast_1d(dists), np.atleast_1d(idx), strict=True):
                if np.isfinite(dd) and int(i) not in used:
                    match = int(i)
                    break
        if match is None:
            out.append(TomatoTrack(det.centre, det.radius, 1))
            continue
        used.add(match)
        t = out[match]
        n = t.views + 1
        centre = tuple((a * t.views + b) / n for a, b in zip(t.centre, det.centre, strict=True))
        out[match] = TomatoTrack(centre, (t.radius * t.views + det.radius) / n, n)  # type: ignore[arg-type]
    return out


def cluster_trusses(
    centres: Sequence[Sequence[float]], *, eps: float = 0.06, min_tomatoes: int = 2, max_tomatoes: int | None = None
) -> list[TrussCluster]:
    """Trusses from tomato centres: DBSCAN clusters of at least ``min_tomatoes`` (lowest first).

    ``max_tomatoes``: the most tomatoes one truss can have; a cluster of more is trusses that touch
    (two plants' trusses hanging into each other), split by Ward's hierarchical clustering
    (``scipy.cluster.hierarchy``) into as few parts as hold at most that many each."""
    pts = np.asarray(centres, dtype=np.float64).reshape(-1, 3)
    if len(pts) == 0:
        return []
    groups = [np.asarray(cl.indices) for cl in euclidean_clusters(pts, tolerance=eps, min_points=min_tomatoes)]
    if max_tomatoes is not None:
        groups = [part for g in groups for part in _split(pts, g, max_tomatoes)]
    out = [
        TrussCluster(tuple(float(c) for c in pts[g].mean(axis=0)), tuple(int(i) for i in g))  # type: ignore[arg-type]
        for g in groups
        if len(g) >= min_tomatoes
    ]
    return sorted(out, key=lambda c: c.centre[2])


def _split(pts: np.ndarray, members: np.ndarray, most: int) -> list[np.ndarray]:
    """``members`` as one truss, or cut into ⌈n / most⌉ by Ward linkage when they are too many for one."""
    parts = math.ceil(len(members) / max(1, most))
    if parts <= 1:
        return [members]
    labels = fcluster(linkage(pts[members], method="ward"), t=parts, criterion="maxclust")
    return [members[labels == k] for k in np.unique(labels)]


class TomatoPerception(Primitive):
    """Capture an RGB-D frame from a camera device and find its tomatoes; fuse and cluster."""

    name = "tomato_perception"
    #: the track type :meth:`fuse` takes and returns (skills rebuild tracks from the world model with it)
    track_type = TomatoTrack

    def __init__(self, devices: DeviceManager, params: TomatoParams | None = None) -> None:
        super().__init__(devices)
        self.params = params or TomatoParams()

    def camera(self, name: str | None = None) -> RGBDCamera:
        cams = [d for d in self.devices.of_kind("camera") if isinstance(d, RGBDCamera)]
        for cam in cams:
            if name is None or cam.name == name:
                return cam
        raise PrimitiveError(
            f"primitive '{self.name}': no RGB-D camera named {name!r} (cameras: {', '.join(c.name for c in cams) or 'none'})"
        )

    def capture(self, camera: str | None = None) -> TomatoView:
        """One frame from ``camera`` (its device name) and the tomatoes in it (world frame)."""
        cam = self.camera(camera)
        frame = cam.capture()
        tomatoes = detect_tomatoes(frame.rgb, frame.depth, cam.intrinsics, frame.camera_pose, self.params)
        return TomatoView(tuple(tomatoes), frame.camera_pose, frame.stamp)

    def fuse(self, tracks: Sequence[TomatoTrack], view: TomatoView) -> list[TomatoTrack]:
        return fuse_tomatoes(tracks, view.tomatoes, self.params.merge_radius)

    def cluster(self, centres: Sequence[Sequence[float]], max_tomatoes: int | None = None) -> list[TrussCluster]:
        return cluster_trusses(
            centres, eps=self.params.truss_eps, min_tomatoes=self.params.min_tomatoes, max_tomatoes=max_tomatoes
        )


PERCEPTION_PRIMITIVES: tuple[type[Primitive], ...] = (TomatoPerception,)

__all__ = [
    "PERCEPTION_PRIMITIVES",
    "Tomato",
    "TomatoCandidate",
    "TomatoParams",
    "TomatoPerception",
    "TomatoTrack",
    "TomatoView",
    "TrussCluster",
    "circle_fit",
    "cluster_trusses",
    "depth_edges",
    "detect_tomatoes",
    "fruit_mask",
    "fuse_tomatoes",
    "hue_saturation_value",
    "sphere_bulge",
    "tomato_candidates",
]
