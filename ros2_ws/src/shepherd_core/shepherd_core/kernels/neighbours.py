"""The k nearest points each herder senses: the multi-agent env's observation (shepherd_core.marl.spaces).

Not physics: a read-only view of the state. Points are ranked by (squared distance, index), so
the result is a function of the positions alone, whatever order they are visited in. The last
step's k nearest (``hint``) are ranked first: points move little in a step, so they bound the
k-th distance at once and the scan over the others rarely inserts (few mispredicted branches).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange


@njit(cache=True, error_model="numpy")
def _insert(d2, i, count, k, best, which):
    """Insert point i at squared distance d2 into the ranked best/which (count used of k); the new count."""
    if count == k and not (d2 < best[k - 1] or (d2 == best[k - 1] and i < which[k - 1])):
        return count
    pos = count if count < k else k - 1
    while pos > 0 and (d2 < best[pos - 1] or (d2 == best[pos - 1] and i < which[pos - 1])):
        best[pos] = best[pos - 1]
        which[pos] = which[pos - 1]
        pos -= 1
    best[pos] = d2
    which[pos] = i
    return count + 1 if count < k else count


@njit(cache=True, error_model="numpy")
def _offer(points, b, i, ox, oy, radius2, use_radius, count, k, best, which):
    """Rank point i of episode b by its squared distance from (ox, oy) (within the radius); the new count."""
    dx = points[b, i, 0] - ox
    dy = points[b, i, 1] - oy
    d2 = dx * dx + dy * dy
    if use_radius and not d2 <= radius2:
        return count
    return _insert(d2, i, count, k, best, which)


@njit(cache=True, error_model="numpy")
def nearest_points(origins, points, skip_self, radius2, use_radius, episodes, hint, rel, mask):
    """Fill ``rel`` (B, N, k, 2) with points (B, K, 2) - origins (B, N, 2) of the k nearest points of
    each origin, nearest first, and ``mask`` (B, N, k) with 1.0 where a slot holds one (0.0 and zeros
    past the last); ``hint`` (B, N, k) int64 (-1: none) is read first and set to the new indices.
    ``skip_self``: point j is origin j itself (herders among herders) and is left out. With
    ``use_radius`` only points with squared distance <= ``radius2`` count. Only the episodes marked
    in ``episodes`` (B,) are computed. k >= 1."""
    nb, nn, k = rel.shape[0], rel.shape[1], rel.shape[2]
    npts = points.shape[1]
    best = np.empty(k)
    which = np.empty(k, dtype=np.int64)
    taken = np.zeros(npts, dtype=np.bool_)
    for b in prange(nb):
        if not episodes[b]:
            continue
        for j in range(nn):
            ox, oy = origins[b, j, 0], origins[b, j, 1]
            count = 0
            for s in range(k):
                i = hint[b, j, s]
                if i < 0 or i >= npts or taken[i] or (skip_self and i == j):
                    continue
                taken[i] = True
                count = _offer(points, b, i, ox, oy, radius2, use_radius, count, k, best, which)
            for i in range(npts):
                if not (taken[i] or (skip_self and i == j)):
                    count = _offer(points, b, i, ox, oy, radius2, use_radius, count, k, best, which)
            for s in range(k):
                i = hint[b, j, s]
                if i >= 0 and i < npts:
                    taken[i] = False
            for s in range(k):
                if s < count:
                    i = which[s]
                    hint[b, j, s] = i
                    rel[b, j, s, 0] = points[b, i, 0] - ox
                    rel[b, j, s, 1] = points[b, i, 1] - oy
                    mask[b, j, s] = 1.0
                else:
                    hint[b, j, s] = -1
                    rel[b, j, s, 0] = 0.0
                    rel[b, j, s, 1] = 0.0
                    mask[b, j, s] = 0.0
