"""Bodies: obstacles inflated by a body's radius, the targets' contact repulsion, and the contact metrics.

``bodies`` a :class:`~.records.Bodies` (radii r_H, r_T, contact gain k_c, margin m; a.u., 1/s).
With both radii 0 (the paper's points) the physics never calls into this module
(:func:`inflated` returns the very Shape it is given), so every point-body record is unchanged.

Contact repulsion on target i (saturated at v_T on its own and added to the target's saturated
drift {beta sum + F_o}_{v_T}, so a target the herders push at v_T still gives way): with reach
s = r_i + r_j + m and d = T_i - X_j,
    F_c += k_c (s - |d|) d / |d|   where 0 < |d| < s (masked product: 0.0 elsewhere),
summed in order from 0.0: herders j = 0..N-1 (reach r_H + r_T + m, whenever a
radius is set), then targets j = 0..M-1, j != i (reach (r_T + r_T) + m, only with r_T > 0).
The target-target pairs are found by sorting the targets by x once per step and sweeping only
|dx| <= s (slightly padded); each target's neighbours are then summed in index order, so the
result does not depend on the sort (bit for bit tests/numpy_oracle.contact_force).

Contact metrics (every step, every episode, points too): the minimum squared centre distance of
herder-herder (brute force, N(N-1)/2 pairs), herder-target and target-target pairs (targets kept
sorted by x across steps by an insertion sort, then a sweep pruned by the best so far: exact).
Bodies are at the simulated position (a unicycle's axle).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from shepherd_core.kernels.records import Shape

# the target-target sweep's padding of |dx| against the reach: sqrt(fl(dx^2) + fl(dy^2)) can round
# an ulp below |dx|, so a pair at |dx| just above the reach may still be in contact
_SWEEP_PAD = 1.0 + 1e-12


@njit(cache=True, error_model="numpy", inline="always")
def inflated(shape, radius):
    """The rounded rectangle ``shape`` inflated by ``radius`` a.u. (same half sides, corner radius +
    radius): what a body of that radius's centre must stay outside of. radius 0: ``shape`` itself."""
    if radius == 0.0:
        return shape
    return Shape(shape.half_l, shape.half_s, shape.radius + radius)


@njit(cache=True, error_model="numpy")
def has_bodies(bodies):
    """Whether any radius is set (the physics then calls :func:`contact_soa`)."""
    return bodies.herder_radius > 0.0 or bodies.target_radius > 0.0


@njit(cache=True, error_model="numpy")
def _term(dx, dy, reach, gain):
    """The contact term (x, y) of one pair at offset (dx, dy) from the other body, reach s:
    k_c (s - d) / d * (dx, dy) where 0 < d < s, else (0.0, 0.0) (masked product)."""
    dist = math.sqrt(dx * dx + dy * dy)
    ok = (dist < reach) & (dist > 0.0)
    g = gain * (reach - dist) / (dist if dist > 0.0 else 1.0)
    return (g * dx if ok else 0.0), (g * dy if ok else 0.0)


@njit(cache=True, error_model="numpy")
def contact_soa(tx, ty, h, bodies, fx, fy):
    """Add the contact repulsion on the targets (tx, ty) (M,) from the herders h (N, 2) and from
    each other onto fx, fy (M,) a.u./s, in place (see the module docstring for the order)."""
    r_h, r_t, gain, margin = bodies
    m = tx.shape[0]
    reach = r_h + r_t + margin
    for j in range(h.shape[0]):
        hjx = h[j, 0]
        hjy = h[j, 1]
        for i in range(m):
            cx, cy = _term(tx[i] - hjx, ty[i] - hjy, reach, gain)
            fx[i] += cx
            fy[i] += cy
    if r_t > 0.0 and m > 1:
        _target_contacts(tx, ty, (r_t + r_t) + margin, gain, fx, fy)


@njit(cache=True, error_model="numpy")
def _target_contacts(tx, ty, reach, gain, fx, fy):
    """Target-target terms onto fx, fy: sort by x, sweep |dx| <= reach (padded), sum each target's
    contacts in index order."""
    m = tx.shape[0]
    order = np.argsort(tx)  # NaN last
    pos = np.empty(m, dtype=np.int64)
    for k in range(m):
        pos[order[k]] = k
    buf = np.empty(m, dtype=np.int64)
    sweep = reach * _SWEEP_PAD
    reach2 = reach * reach * _SWEEP_PAD  # a prefilter before the sqrt; the exact test follows
    for i in range(m):
        p = pos[i]
        xi = tx[i]
        yi = ty[i]
        c = 0
        for direction in (-1, 1):
            k = p + direction
            while 0 <= k < m:
                j = order[k]
                if not (abs(tx[j] - xi) <= sweep):
                    break
                dx = xi - tx[j]
                dy = yi - ty[j]
                d2 = dx * dx + dy * dy
                if d2 <= reach2 and d2 > 0.0 and math.sqrt(d2) < reach:
                    buf[c] = j
                    c += 1
                k += direction
        # index order (insertion sort of the few neighbours)
        for a in range(1, c):
            v = buf[a]
            q = a - 1
            while q >= 0 and buf[q] > v:
                buf[q + 1] = buf[q]
                q -= 1
            buf[q + 1] = v
        for a in range(c):
            j = buf[a]
            cx, cy = _term(xi - tx[j], yi - ty[j], reach, gain)
            fx[i] += cx
            fy[i] += cy


# --- contact metrics -------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _key(x):
    """Sort key of an x coordinate: NaN sorts last."""
    return x if x == x else np.inf


@njit(cache=True, error_model="numpy")
def _sort_targets(t, order, xs):
    """Insertion sort of ``order`` (M,) int64 (a permutation, last step's order) by the targets'
    x (t (M, 2)); xs (M,) gets the sorted keys. O(M) when the order barely changed."""
    m = t.shape[0]
    for k in range(m):
        xs[k] = _key(t[order[k], 0])
    for a in range(1, m):
        v = xs[a]
        o = order[a]
        q = a - 1
        while q >= 0 and xs[q] > v:
            xs[q + 1] = xs[q]
            order[q + 1] = order[q]
            q -= 1
        xs[q + 1] = v
        order[q + 1] = o


@njit(cache=True, error_model="numpy")
def _min_d2_hh(h):
    """Minimum squared distance over herder pairs (inf with fewer than two herders; NaN pairs skipped)."""
    best = np.inf
    n = h.shape[0]
    for j in range(n):
        for k in range(j + 1, n):
            dx = h[k, 0] - h[j, 0]
            dy = h[k, 1] - h[j, 1]
            d2 = dx * dx + dy * dy
            if d2 < best:
                best = d2
    return best


@njit(cache=True, error_model="numpy")
def _min_d2_tt(t, order, xs, ys):
    """Minimum squared distance over target pairs, targets sorted by x (order, keys xs; ys (M,)
    scratch: their y in that order). Seeded with the pairs adjacent in x (one branch-free pass),
    then for each target the sweep to the right stops once dx^2 >= the best so far (exact:
    d^2 >= fl(dx^2)). Offsets from the keys equal those of the coordinates (a NaN x, key inf,
    gives an inf or NaN distance: skipped, as a NaN pair is)."""
    m = t.shape[0]
    for k in range(m):
        ys[k] = t[order[k], 1]
    best = np.inf
    for p in range(m - 1):
        dx = xs[p + 1] - xs[p]
        dy = ys[p + 1] - ys[p]
        d2 = dx * dx + dy * dy
        best = d2 if d2 < best else best
    for p in range(m):
        xp = xs[p]
        yp = ys[p]
        for q in range(p + 2, m):
            dx = xs[q] - xp
            dx2 = dx * dx
            if dx2 >= best:
                break
            dy = ys[q] - yp
            d2 = dx2 + dy * dy
            if d2 < best:
                best = d2
    return best


@njit(cache=True, error_model="numpy")
def _lower_bound(xs, v):
    """The first index k of the sorted xs with xs[k] >= v (np.searchsorted, side left: numba's costs
    ~200 ns a call, this a few)."""
    lo = 0
    hi = xs.shape[0]
    while lo < hi:
        mid = (lo + hi) >> 1
        if xs[mid] < v:
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit(cache=True, error_model="numpy")
def _min_d2_ht(h, t, order, xs):
    """Minimum squared herder-target distance: each herder's position in the sorted x (binary
    search), then sweeps both ways pruned by the best so far."""
    best = np.inf
    m = t.shape[0]
    for j in range(h.shape[0]):
        hx = h[j, 0]
        hy = h[j, 1]
        p = _lower_bound(xs, _key(hx))
        for direction in (1, -1):
            q = p if direction == 1 else p - 1
            while 0 <= q < m:
                dxs = xs[q] - hx
                if dxs * dxs >= best:
                    break
                i = order[q]
                dx = t[i, 0] - hx
                dy = t[i, 1] - hy
                d2 = dx * dx + dy * dy
                if d2 < best:
                    best = d2
                q += direction
    return best


@njit(cache=True, error_model="numpy")
def contact_episode(b, h, t, contact):
    """Account the contacts of episode b's state h (N, 2), t (M, 2) (after a step) in ``contact`` =
    (min_d2 (B, 3) float, steps (B, 4) int64, order (B, M) int64, xs (B, 2, M) float, touch (3,)):
    min_d2[b] = min over the steps of the squared centre distance per pair kind (hh, ht, tt),
    steps[b] = steps with a pair of any kind / hh / ht / tt closer than its touch distance
    touch = (r_H + r_H, r_H + r_T, r_T + r_T) (strict: d < r_i + r_j). order: the targets' x order
    kept across steps (see _sort_targets); xs: scratch, the sorted x keys and the y in that order."""
    min_d2, steps, order, xs, touch = contact
    keys = xs[b, 0]
    _sort_targets(t, order[b], keys)
    d2 = (_min_d2_hh(h), _min_d2_ht(h, t, order[b], keys), _min_d2_tt(t, order[b], keys, xs[b, 1]))
    any_contact = False
    for k in range(3):
        if d2[k] < min_d2[b, k]:
            min_d2[b, k] = d2[k]
        if math.sqrt(d2[k]) < touch[k]:
            steps[b, k + 1] += 1
            any_contact = True
    if any_contact:
        steps[b, 0] += 1
