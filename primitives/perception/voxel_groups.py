"""Grouping integer codes (voxel keys) without sorting them, when their range is small.

``np.unique(code, return_inverse=True, return_counts=True)`` sorts the codes — O(N log N), about
1.5 ms for the 15 000–30 000 points of a wrist-camera segment. The codes of a segment's voxels
lie in the bounding grid of the segment (a few hundred thousand cells at 5 mm), where a dense
count (``np.bincount``) and a lookup table give the same three arrays in O(N + cells) time.
:func:`unique_codes` does so when the grid has at most :data:`DENSE_LIMIT` cells and falls back
to ``np.unique`` otherwise; either way the groups are in increasing code order.
"""

from __future__ import annotations

import numpy as np

#: the largest code range grouped by a dense count (cells; 32 MiB of int64 lookup)
DENSE_LIMIT = 1 << 22


def unique_codes(code: np.ndarray, size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The sorted distinct values of ``code`` (integers in ``[0, size)``), the index of every
    element's value among them and how often each occurs — as ``np.unique`` with
    ``return_inverse`` and ``return_counts``."""
    code = np.asarray(code).reshape(-1)
    if size > DENSE_LIMIT:
        uniq, inverse, counts = np.unique(code, return_inverse=True, return_counts=True)
        return uniq, inverse.reshape(-1), counts
    per_cell = np.bincount(code, minlength=size)
    uniq = np.flatnonzero(per_cell)
    group = np.empty(size, dtype=np.int64)
    group[uniq] = np.arange(len(uniq))
    return uniq, group[code], per_cell[uniq]


def voxel_codes(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Integer voxel ``keys`` (N, 3) as codes in their bounding grid: the codes, the grid's
    origin (its smallest key) and span, and its number of cells."""
    lo = keys.min(axis=0)
    k = keys - lo
    span = k.max(axis=0) + 1
    code = (k[:, 0] * span[1] + k[:, 1]) * span[2] + k[:, 2]
    return code, lo, span, int(span[0] * span[1] * span[2])


__all__ = ["DENSE_LIMIT", "unique_codes", "voxel_codes"]
