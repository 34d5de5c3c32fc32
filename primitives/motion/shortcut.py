"""Shortcutting a joint path: straight segments past the waypoints the collision checker lets go.

A path joined from several legs (the library's residual moves and stored trajectories, each
collision-free on its own) detours through the poses it was joined at. From every kept
waypoint the farthest later waypoint that a free straight segment reaches is kept next (the
segment checked densely, coarse to fine, by the caller's ``segment_free``); where none is
free, the next waypoint is kept, so the result is never worse than the path it came from.
"""

from __future__ import annotations

from collections.abc import Callable, Collection

import numpy as np


def shortcut(
    waypoints: np.ndarray,
    segment_free: Callable[[np.ndarray, np.ndarray], bool],
    *,
    blocked: Collection[tuple[int, int]] = (),
) -> np.ndarray:
    """The waypoints (K, dof) with every run that a free straight segment can skip left out;
    the first and the last waypoint are kept. The given path's own segments are taken as free,
    the segments between the waypoint indices in ``blocked`` as not (already checked)."""
    w = np.atleast_2d(np.asarray(waypoints, dtype=float))
    if len(w) <= 2:
        return w.copy()
    kept, i, last = [0], 0, len(w) - 1
    while i < last:
        free = (j for j in range(last, i + 1, -1) if (i, j) not in blocked and segment_free(w[i], w[j]))
        j = next(free, i + 1)
        kept.append(j)
        i = j
    return w[kept]
