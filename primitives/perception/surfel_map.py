"""Multi-resolution surfel maps (after Stückler & Behnke's MRSMaps), written by hand.

No maintained Python library builds MRSMaps (the authors' C++ code is unmaintained and not on
PyPI), so this module implements the representation with numpy: a stack of voxel grids (by default
5 / 2.5 / 1.25 / 0.625 cm), and in every occupied voxel one *surfel* per view direction — the
sample count, mean and covariance of the points that fell into it, the normal (the covariance's
smallest eigenvector, turned towards the viewer) and the mean colour. As in MRSMaps, a voxel
keeps up to six surfels, one per axis-aligned view direction (the dominant axis of the ray from
the point to the camera), so that the two faces of an edge seen from different sides are not
mixed into one Gaussian — a camera sees only the faces turned towards it, and so do the surfels
it is matched with. Unlike MRSMaps the grids are uniform per level (no octree with a
distance-dependent finest level): the maps here cover a single part at close range.

Building a map is a group-by on integer voxel keys (``np.unique`` + ``np.bincount`` of the
first and second moments) on the finest level; the coarser levels (nested grids, each twice
the voxel size) sum the finest groups' moments — ≈ 4 ms for a 15 000-point segment. Maps fuse several views
(the training views of a part) by concatenating their points in a common frame. They are saved
as ``.npz`` files with a format version (:data:`FORMAT_VERSION`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from primitives.perception.voxel_groups import unique_codes, voxel_codes

#: version of the .npz layout written by :meth:`SurfelMap.save`
FORMAT_VERSION = 1
#: voxel sizes (m) of the levels, coarse to fine
DEFAULT_RESOLUTIONS = (0.05, 0.025, 0.0125, 0.00625)
#: the six view directions (+x, −x, +y, −y, +z, −z)
VIEW_DIRECTIONS = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=np.float64)


def view_bins(directions: np.ndarray) -> np.ndarray:
    """Index (0–5) into :data:`VIEW_DIRECTIONS` of the dominant axis of each direction (N, 3)."""
    d = np.ascontiguousarray(directions, dtype=np.float64).reshape(-1, 3)
    axis = np.abs(d).argmax(axis=1)
    negative = d.reshape(-1)[np.arange(0, 3 * len(d), 3) + axis] < 0  # the dominant component's sign
    return (2 * axis + negative).astype(np.int8)


@dataclass(eq=False)
class SurfelLevel:
    """The surfels of one resolution: arrays of length M (one row per surfel)."""

    resolution: float
    keys: np.ndarray  # (M, 3) int32 voxel indices
    bins: np.ndarray  # (M,) int8 view-direction bin
    count: np.ndarray  # (M,) int32 points
    mean: np.ndarray  # (M, 3) float64
    cov: np.ndarray  # (M, 3, 3) float64
    normal: np.ndarray  # (M, 3) float64, unit, towards the viewer
    color: np.ndarray  # (M, 3) float32 in [0, 1]
    _tree: cKDTree | None = field(default=None, repr=False)
    _padded_bins: np.ndarray | None = field(default=None, repr=False)

    def __len__(self) -> int:
        return len(self.count)

    @property
    def tree(self) -> cKDTree:
        """A KD-tree of the surfel means (built on first use)."""
        if self._tree is None:
            self._tree = cKDTree(self.mean if len(self.mean) else np.zeros((0, 3)))
        return self._tree

    @property
    def padded_bins(self) -> np.ndarray:
        """The view bins with one −1 appended (built on first use): indexed by a KD-tree query's
        neighbour indices, a missing neighbour (index ``len(self)``) matches no view bin."""
        if self._padded_bins is None:
            self._padded_bins = np.append(self.bins, np.int8(-1)).astype(np.int8)
        return self._padded_bins

    def transformed(self, matrix: np.ndarray) -> SurfelLevel:
        """The surfels moved by a rigid 4×4 transform (means, covariances, normals; the voxel
        keys and view bins are those of the original frame)."""
        rot, t = matrix[:3, :3], matrix[:3, 3]
        return SurfelLevel(
            self.resolution,
            self.keys,
            self.bins,
            self.count,
            self.mean @ rot.T + t,
            rot @ self.cov @ rot.T,
            self.normal @ rot.T,
            self.color,
        )


@dataclass(eq=False)
class SurfelMap:
    """Surfel levels, coarse to fine, and free-form ``meta`` data (JSON-serializable)."""

    levels: tuple[SurfelLevel, ...]
    meta: dict = field(default_factory=dict)
    #: values derived from the levels (not saved), e.g. the principal axis
    cache: dict = field(default_factory=dict, repr=False)

    @property
    def resolutions(self) -> tuple[float, ...]:
        return tuple(level.resolution for level in self.levels)

    def level(self, resolution: float) -> SurfelLevel:
        for lvl in self.levels:
            if abs(lvl.resolution - resolution) < 1e-9:
                return lvl
        raise KeyError(f"surfel map has no level of resolution {resolution} m (has {self.resolutions})")

    def save(self, path: str | Path) -> Path:
        """Write the map to ``path`` (.npz, compressed)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays: dict[str, np.ndarray] = {
            "format_version": np.array(FORMAT_VERSION),
            "resolutions": np.array(self.resolutions),
            "meta": np.array(json.dumps(self.meta)),
        }
        for i, lvl in enumerate(self.levels):
            for name in ("keys", "bins", "count", "mean", "cov", "normal", "color"):
                arrays[f"l{i}_{name}"] = getattr(lvl, name)
        with path.open("wb") as fh:
            # numpy's stub takes a ** mapping to maybe hold allow_pickle, which these keys never are
            np.savez_compressed(fh, **arrays)  # type: ignore[arg-type]
        return path

    @classmethod
    def load(cls, path: str | Path) -> SurfelMap:
        """Read a map written by :meth:`save`; a different format version is an error."""
        path = Path(path)
        with np.load(path, allow_pickle=False) as data:
            version = int(data["format_version"]) if "format_version" in data else None
            if version != FORMAT_VERSION:
                raise ValueError(f"{path}: surfel map format version {version}, this code reads {FORMAT_VERSION}")
            levels = []
            for i, res in enumerate(data["resolutions"]):
                cols = {n: data[f"l{i}_{n}"] for n in ("keys", "bins", "count", "mean", "cov", "normal", "color")}
                levels.append(SurfelLevel(float(res), **cols))
            meta = json.loads(str(data["meta"]))
        return cls(tuple(levels), meta)


def _group(keys: np.ndarray, bins: np.ndarray, columns: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Group rows by (voxel key, view bin): the keys and bins of the groups and the column sums."""
    code, lo, span, cells = voxel_codes(keys)
    uniq, inverse, _ = unique_codes(code * 6 + bins, cells * 6)
    m = len(uniq)
    sums = np.stack([np.bincount(inverse, weights=columns[:, j], minlength=m) for j in range(columns.shape[1])], 1)
    rest, ubins = np.divmod(uniq, 6)
    rest, kz = np.divmod(rest, span[2])
    kx, ky = np.divmod(rest, span[1])
    return np.stack([kx, ky, kz], 1) + lo, ubins.astype(np.int8), sums


def _surfels(
    res: float, keys: np.ndarray, bins: np.ndarray, sums: np.ndarray, ref: np.ndarray, min_count: int
) -> SurfelLevel:
    """Surfels from grouped moment sums (columns: n, Σx (3), Σxxᵀ (9), Σ view (3), Σ colour (3);
    positions relative to ``ref``)."""
    n = sums[:, 0]
    keep = n >= min_count
    keys, bins, sums, n = keys[keep], bins[keep], sums[keep], n[keep]
    mean_local = sums[:, 1:4] / n[:, None]
    cov = sums[:, 4:13].reshape(-1, 3, 3) / n[:, None, None] - mean_local[:, :, None] * mean_local[:, None, :]
    cov = 0.5 * (cov + cov.transpose(0, 2, 1))
    _, vecs = np.linalg.eigh(cov)
    normal = vecs[:, :, 0]
    flip = np.einsum("ij,ij->i", normal, sums[:, 13:16]) < 0
    normal[flip] *= -1.0
    color = (sums[:, 16:19] / n[:, None]).astype(np.float32)
    return SurfelLevel(res, keys.astype(np.int32), bins, n.astype(np.int32), mean_local + ref, cov, normal, color)


def _levels(
    points: np.ndarray,
    bins: np.ndarray,
    colors: np.ndarray | None,
    view_dirs: np.ndarray,
    resolutions: tuple[float, ...],
    min_count: int,
) -> tuple[SurfelLevel, ...]:
    """All levels, coarse to fine. When the resolutions halve from level to level, the coarser
    levels are summed from the finest level's groups (exact: the grids nest), which costs a
    fraction of grouping the points again."""
    res = sorted((float(r) for r in resolutions), reverse=True)
    ref = points.min(axis=0)
    local = points - ref
    cols = colors if colors is not None else np.full((len(points), 3), 0.5)
    outer = (local[:, :, None] * local[:, None, :]).reshape(-1, 9)
    columns = np.concatenate([np.ones((len(points), 1)), local, outer, view_dirs, cols], axis=1)
    finest = res[-1]
    keys, gbins, sums = _group(np.floor(points / finest).astype(np.int64), bins, columns)
    out = []
    for r in res:
        ratio = r / finest
        factor = round(ratio)
        if abs(ratio - factor) < 1e-9 and factor & (factor - 1) == 0:
            lk, lb, ls = (keys, gbins, sums) if factor == 1 else _group(keys // factor, gbins, sums)
        else:  # not nested in the finest grid: group the points
            lk, lb, ls = _group(np.floor(points / r).astype(np.int64), bins, columns)
        out.append(_surfels(r, lk, lb, ls, ref, min_count))
    return tuple(out)


def build_surfel_map(
    points: np.ndarray,
    viewpoints: np.ndarray,
    *,
    colors: np.ndarray | None = None,
    resolutions: tuple[float, ...] = DEFAULT_RESOLUTIONS,
    min_count: int = 6,
    meta: dict | None = None,
) -> SurfelMap:
    """The multi-resolution surfel map of ``points`` (N, 3), each seen from ``viewpoints``
    ((N, 3) camera positions, or one (3,) position for all), in the points' frame.

    ``colors`` (N, 3) are in [0, 1] (or uint8, rescaled). Surfels with fewer than ``min_count``
    points are dropped (too few for a covariance)."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    finite = np.isfinite(pts).all(axis=1)
    vp = np.asarray(viewpoints, dtype=np.float64)
    vp = np.broadcast_to(vp, pts.shape) if vp.shape == (3,) else vp.reshape(-1, 3)
    if len(vp) != len(pts):
        raise ValueError(f"build_surfel_map: {len(vp)} viewpoints for {len(pts)} points")
    cols = None
    if colors is not None:
        cols = np.asarray(colors).reshape(-1, 3)
        if len(cols) != len(pts):
            raise ValueError(f"build_surfel_map: {len(cols)} colours for {len(pts)} points")
        cols = cols.astype(np.float64) / 255.0 if cols.dtype == np.uint8 else cols.astype(np.float64)
        cols = cols[finite]
    if not resolutions or any(r <= 0 for r in resolutions):
        raise ValueError(f"build_surfel_map: resolutions must be positive, got {resolutions}")
    pts, vp = pts[finite], vp[finite]
    if len(pts) == 0:
        raise ValueError("build_surfel_map: no finite points")
    view = vp - pts
    view /= np.maximum(np.linalg.norm(view, axis=1, keepdims=True), 1e-12)
    bins = view_bins(view)
    levels = _levels(pts, bins, cols, view, tuple(resolutions), min_count)
    return SurfelMap(levels, dict(meta or {}))


__all__ = [
    "DEFAULT_RESOLUTIONS",
    "FORMAT_VERSION",
    "VIEW_DIRECTIONS",
    "SurfelLevel",
    "SurfelMap",
    "build_surfel_map",
    "view_bins",
]
