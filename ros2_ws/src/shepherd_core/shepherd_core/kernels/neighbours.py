"""The multi-agent env's observation of every herder (shepherd_core.marl.spaces), in one pass.

Not physics: a read-only view of the state. The k nearest targets and herders each herder
senses are ranked by (squared distance, index), so the result is a function of the positions
alone, whatever order they are visited in. The last step's k nearest (``hint``) are ranked first:
points move little in a step, so they bound the k-th distance at once and the scan over the
others rarely inserts (few mispredicted branches).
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
def _rank(points, b, j, ox, oy, skip_self, radius2, use_radius, hint, best, which, taken):
    """The k nearest points of episode b to (ox, oy) into best/which (hint[b, j] first; point j left
    out with ``skip_self``); sets hint[b, j] to them (-1 past the last) and returns how many."""
    k, npts = hint.shape[2], points.shape[1]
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
        hint[b, j, s] = which[s] if s < count else -1
    return count


@njit(cache=True, error_model="numpy")
def _put(out, b, j, at, value, bound):
    """out[b, j, at] = value clipped to +-bound (NaN passes, as np.clip)."""
    out[b, j, at] = min(max(value, -bound), bound)


@njit(cache=True, error_model="numpy")
def _write_nearest(out, b, j, at, points, hint, count, ox, oy, inv_r, bound):
    """Offsets (k, 2) / R of the ranked points, then their mask (k), from column ``at``; the next column."""
    k = hint.shape[2]
    for s in range(k):
        if s < count:
            i = hint[b, j, s]
            _put(out, b, j, at + 2 * s, (points[b, i, 0] - ox) * inv_r, bound)
            _put(out, b, j, at + 2 * s + 1, (points[b, i, 1] - oy) * inv_r, bound)
            out[b, j, at + 2 * k + s] = 1.0
        else:
            out[b, j, at + 2 * s] = 0.0
            out[b, j, at + 2 * s + 1] = 0.0
            out[b, j, at + 2 * k + s] = 0.0
    return at + 3 * k


@njit(cache=True, error_model="numpy")
def herder_observations(
    herders, cos_yaw, sin_yaw, targets, s_obs, has, episodes, radius2, use_radius, inv_r, bound, hint_t, hint_h, out
):
    """Every herder's observation into ``out`` (B, N, D) float32 (layout: shepherd_core.marl.spaces).

    herders (B, N, 2), targets (B, M, 2) a.u.; cos_yaw / sin_yaw (B, N) (zero-size (B, 0): holonomic
    herders, no heading entries); s_obs (B, N, 6) = [H, T*, P] and has (B, N) of the selection;
    ``radius2`` xi^2 with ``use_radius``; ``inv_r`` 1/R; entries clipped to +-``bound``. hint_t
    (B, N, k_T) and hint_h (B, N, k_H): the last step's neighbours, updated. Only the episodes
    in ``episodes`` (B,) are computed; the others' rows are zeros."""
    nb, nn = herders.shape[0], herders.shape[1]
    heading = cos_yaw.shape[1] > 0
    kmax = max(hint_t.shape[2], hint_h.shape[2], 1)
    best = np.empty(kmax)
    which = np.empty(kmax, dtype=np.int64)
    taken_t = np.zeros(targets.shape[1], dtype=np.bool_)
    taken_h = np.zeros(nn, dtype=np.bool_)
    for b in prange(nb):
        if not episodes[b]:
            out[b] = 0.0
            continue
        for j in range(nn):
            ox, oy = herders[b, j, 0], herders[b, j, 1]
            _put(out, b, j, 0, ox * inv_r, bound)
            _put(out, b, j, 1, oy * inv_r, bound)
            at = 2
            if heading:
                out[b, j, 2] = cos_yaw[b, j]
                out[b, j, 3] = sin_yaw[b, j]
                at = 4
            out[b, j, at] = 1.0 if has[b, j] else 0.0
            _put(out, b, j, at + 1, (s_obs[b, j, 2] - ox) * inv_r if has[b, j] else 0.0, bound)
            _put(out, b, j, at + 2, (s_obs[b, j, 3] - oy) * inv_r if has[b, j] else 0.0, bound)
            _put(out, b, j, at + 3, (s_obs[b, j, 4] - ox) * inv_r, bound)
            _put(out, b, j, at + 4, (s_obs[b, j, 5] - oy) * inv_r, bound)
            at += 5
            if hint_t.shape[2] > 0:
                count = _rank(targets, b, j, ox, oy, False, radius2, use_radius, hint_t, best, which, taken_t)
                at = _write_nearest(out, b, j, at, targets, hint_t, count, ox, oy, inv_r, bound)
            if hint_h.shape[2] > 0:
                count = _rank(herders, b, j, ox, oy, True, radius2, use_radius, hint_h, best, which, taken_h)
                at = _write_nearest(out, b, j, at, herders, hint_h, count, ox, oy, inv_r, bound)
