"""Compiled (numba) kernels: the one physics of the core (geometry, selection, dynamics, metrics).

Array-only API (float64 C-contiguous arrays, bool masks, int64 indices, float scalars); the
modules geometry / selection / dynamics / metrics map :class:`~shepherd_core.params.Params`
and :class:`~shepherd_core.geometry.Obstacles` onto these arguments. The plain numpy version of
the same physics is the test oracle ``tests/numpy_oracle.py``; ``tests/test_kernels.py`` holds
the two equal bit for bit.

Shapes: B episodes, N herders, M targets, C obstacles, P query points; units a.u., s.
  herders (B, N, 2), targets (B, M, 2), commands (B, N, 2) a.u./s, noise (B, M, 2) standard
  normal, centers (B, C, 2), ocos / osin (B, C) = cos / sin of the obstacle yaw, computed once
  per obstacle set by shepherd_core.portable_math (Obstacles.arrays), so the kernels never
  evaluate trigonometric functions.
  ep_mask (B,) bool: episodes to compute; active (B, N) bool: herders taking part in target
  selection (inactive ones are no competitors and get no target).

Bit-identity rules (each held by tests/test_kernels.py):
  * the same operation order as the numpy expression, no FMA contraction (numba's default),
    |v| as sqrt(x*x + y*y) (geometry.norm) and hypot only where numpy uses np.hypot;
  * np.maximum / np.minimum semantics: NaN propagates, equal operands give the second one;
    np.clip as min(max(x, lo), hi) with NaN passing through;
  * sums over herders (repulsion) and obstacles (forces, projection) are numpy's sequential
    reductions: 0.0 + x0 + x1 + ..., every term included (zeros too, for the sign of zero);
  * mean over herders (path length at gathering) is numpy's pairwise summation;
  * error_model="numpy": x / 0 gives inf/NaN as in numpy (and lets LLVM vectorise);
  * the numpy projection's batch-wide side effect on signed zeros is replicated
    (_signed_zero_fixup).
Selection compares squared distances and takes the sqrt only of the two smallest (exact:
see _select_unlimited).

Compilation is lazy (each kernel on its first call, per argument types) and cached on disk
(``cache=True``: ``__pycache__`` next to this file, or NUMBA_CACHE_DIR where that is not
writable). ``python -m shepherd_core.kernels --warm`` compiles every kernel with the argument
types the core uses (scripts/setup runs it). The episode loops use ``prange``, which is a plain
range in these serial kernels; ``njit(parallel=True)(kernel.py_func)`` gives a threaded variant
(bench/evaluator_parallelism.py, bench/core_steps.py measure it against worker processes).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

# ---------------------------------------------------------------------------------------------
# scalar helpers with numpy ufunc semantics
# ---------------------------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _npmax(a, b):
    """np.maximum(a, b): NaN propagates, equal operands give b."""
    return a if ((a > b) | (a != a)) else b


@njit(cache=True, error_model="numpy")
def _npmin(a, b):
    """np.minimum(a, b): NaN propagates, equal operands give b."""
    return a if ((a < b) | (a != a)) else b


@njit(cache=True, error_model="numpy")
def _clip(x, limit):
    """np.clip(x, -limit, limit) (numpy's _NPY_CLIP: min(max(x, lo), hi), NaN passes)."""
    if x != x:
        return x
    lo = -limit
    t = x if x > lo else lo
    return t if t < limit else limit


@njit(cache=True, error_model="numpy")
def _less_nan_last(a, b):
    """a sorts before b in np.sort/np.partition order (NaN last)."""
    return (a < b) | ((b != b) & (a == a))


@njit(cache=True, error_model="numpy")
def _pairwise_leaf(a, start, n):
    """DOUBLE_pairwise_sum for n <= 128 (8 accumulators, then the rest in order)."""
    if n < 8:
        res = 0.0
        for i in range(start, start + n):
            res += a[i]
        return res
    r0 = a[start]
    r1 = a[start + 1]
    r2 = a[start + 2]
    r3 = a[start + 3]
    r4 = a[start + 4]
    r5 = a[start + 5]
    r6 = a[start + 6]
    r7 = a[start + 7]
    i = 8
    stop = n - (n % 8)
    while i < stop:
        r0 += a[start + i]
        r1 += a[start + i + 1]
        r2 += a[start + i + 2]
        r3 += a[start + i + 3]
        r4 += a[start + i + 4]
        r5 += a[start + i + 5]
        r6 += a[start + i + 6]
        r7 += a[start + i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[start + i]
        i += 1
    return res


@njit(cache=True, error_model="numpy")
def _pairwise_sum(a, start, n):
    """numpy's pairwise summation of a[start:start+n] (DOUBLE_pairwise_sum; the reduction adds
    it to the identity +0.0, which changes nothing but the sign of a zero).

    Above 128 elements numpy recurses on halves (rounded down to multiples of 8); the
    recursion is unrolled onto an explicit stack here (numba's on-disk cache crashes on
    recursive functions)."""
    if n <= 128:
        return _pairwise_leaf(a, start, n)
    ps = np.empty(64, dtype=np.int64)
    pn = np.empty(64, dtype=np.int64)
    ph = np.zeros(64, dtype=np.int64)
    lv = np.empty(64)
    top = 0
    ps[0] = start
    pn[0] = n
    while True:
        s = ps[top]
        m = pn[top]
        if ph[top] == 0 and m > 128:
            n2 = m // 2
            n2 -= n2 % 8
            ph[top] = 1
            top += 1
            ps[top] = s
            pn[top] = n2
            ph[top] = 0
            continue
        v = _pairwise_leaf(a, s, m)
        top -= 1
        while True:
            if top < 0:
                return v
            if ph[top] == 1:
                lv[top] = v
                ph[top] = 2
                s = ps[top]
                m = pn[top]
                n2 = m // 2
                n2 -= n2 % 8
                top += 1
                ps[top] = s + n2
                pn[top] = m - n2
                ph[top] = 0
                break
            v = lv[top] + v
            top -= 1


# ---------------------------------------------------------------------------------------------
# geometry (geometry.py)
# ---------------------------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _frame(px, py, cx, cy, c, s, half_l, half_s, r):
    """numpy_oracle._local + _distance for one point and one obstacle."""
    relx = px - cx
    rely = py - cy
    lx = c * relx + s * rely
    ly = -s * relx + c * rely
    qx = abs(lx) - half_l
    qy = abs(ly) - half_s
    ox = _npmax(qx, 0.0)
    oy = _npmax(qy, 0.0)
    outer = math.sqrt(ox * ox + oy * oy)
    sd = (outer + _npmin(_npmax(qx, qy), 0.0)) - r
    return lx, ly, qx, qy, ox, oy, outer, sd


@njit(cache=True, error_model="numpy")
def _gradient(lx, ly, qx, qy, ox, oy, outer, c, s):
    """numpy_oracle.signed_distance's gradient for one point and one obstacle."""
    sx = 1.0 if lx >= 0.0 else -1.0
    sy = 1.0 if ly >= 0.0 else -1.0
    if outer > 0.0:
        gxl = ox / outer * sx
        gyl = oy / outer * sy
    elif qx >= qy:
        gxl = 1.0 * sx
        gyl = 0.0 * sy
    else:
        gxl = 0.0 * sx
        gyl = 1.0 * sy
    return c * gxl - s * gyl, s * gxl + c * gyl


@njit(cache=True, error_model="numpy")
def _project_point(px, py, cen, oc, os, half_l, half_s, r):
    """project_outside at one point (a point inside no obstacle is returned unchanged)."""
    ncen = cen.shape[0]
    inside = False
    for k in range(ncen):
        sd = _frame(px, py, cen[k, 0], cen[k, 1], oc[k], os[k], half_l, half_s, r)[7]
        if sd < 0.0:
            inside = True
            break
    if not inside:
        return px, py
    ax = 0.0
    ay = 0.0
    for k in range(ncen):
        c = oc[k]
        s = os[k]
        lx, ly, qx, qy, ox, oy, outer, sd = _frame(px, py, cen[k, 0], cen[k, 1], c, s, half_l, half_s, r)
        gx, gy = _gradient(lx, ly, qx, qy, ox, oy, outer, c, s)
        push = -sd + 1e-9 if sd < 0.0 else 0.0
        ax += push * gx
        ay += push * gy
    return px + ax, py + ay


@njit(cache=True, error_model="numpy")
def _closest_point(px, py, cen, oc, os, half_l, half_s, r):
    """np.argmin over obstacles of the surface distance (first minimum; the first NaN if any)
    and the number of obstacles at exactly np.min of it (0 when that is NaN)."""
    ncen = cen.shape[0]
    best = 0
    m = np.inf
    for k in range(ncen):
        sd = _frame(px, py, cen[k, 0], cen[k, 1], oc[k], os[k], half_l, half_s, r)[7]
        if sd != sd:
            return k, 0
        if k == 0 or sd < m:
            m = sd
            best = k
    ntied = 0
    for k in range(ncen):
        if _frame(px, py, cen[k, 0], cen[k, 1], oc[k], os[k], half_l, half_s, r)[7] == m:
            ntied += 1
    return best, ntied


@njit(cache=True, error_model="numpy")
def _force_term(px, py, cx, cy, c, s, half_l, half_s, r, d_star, inv_d, k_o, min_sd):
    """Branch-free (numpy np.where) magnitude * gradient of one obstacle at one point."""
    lx, ly, qx, qy, ox, oy, outer, sd = _frame(px, py, cx, cy, c, s, half_l, half_s, r)
    sx = 1.0 if lx >= 0.0 else -1.0
    sy = 1.0 if ly >= 0.0 else -1.0
    outside = outer > 0.0
    safe = outer if outside else 1.0
    x_side = qx >= qy
    gxl = (ox / safe if outside else (1.0 if x_side else 0.0)) * sx
    gyl = (oy / safe if outside else (0.0 if x_side else 1.0)) * sy
    gx = c * gxl - s * gyl
    gy = s * gxl + c * gyl
    sc = _npmax(sd, min_sd)
    mag = k_o * (1.0 / sc - inv_d) / (sc * sc)
    mag = mag if sd <= d_star else 0.0
    return mag * gx, mag * gy


@njit(cache=True, error_model="numpy")
def _force_soa(x, y, cen, oc, os, half_l, half_s, r, d_star, k_o, min_sd, fx, fy):
    """fx, fy (P,) = obstacle_force at points (x, y) (P,): 0.0 + sum over obstacles in order."""
    inv_d = 1.0 / d_star
    npt = x.shape[0]
    for i in range(npt):
        fx[i] = 0.0
        fy[i] = 0.0
    for k in range(cen.shape[0]):
        cx = cen[k, 0]
        cy = cen[k, 1]
        c = oc[k]
        s = os[k]
        for i in range(npt):
            tx, ty = _force_term(x[i], y[i], cx, cy, c, s, half_l, half_s, r, d_star, inv_d, k_o, min_sd)
            fx[i] += tx
            fy[i] += ty


@njit(cache=True, error_model="numpy")
def _project_soa(x, y, cen, oc, os, half_l, half_s, r, flag):
    """project_outside in place on points (x, y) (P,); flag (P,) bool: inside some obstacle.
    Returns whether any point was inside (see _signed_zero_fixup)."""
    npt = x.shape[0]
    for i in range(npt):
        flag[i] = False
    for k in range(cen.shape[0]):
        cx = cen[k, 0]
        cy = cen[k, 1]
        c = oc[k]
        s = os[k]
        for i in range(npt):
            sd = _frame(x[i], y[i], cx, cy, c, s, half_l, half_s, r)[7]
            flag[i] |= sd < 0.0
    found = False
    for i in range(npt):
        if flag[i]:
            x[i], y[i] = _project_point(x[i], y[i], cen, oc, os, half_l, half_s, r)
            found = True
    return found


@njit(cache=True, error_model="numpy")
def _signed_zero_fixup(out, flag, ep_mask, found):
    """numpy's project_outside, once any point of the batch is inside an obstacle, adds
    0.0 + sum_k 0 * grad_k = +0.0 to every other point, turning a -0.0 coordinate into +0.0.
    Replicated here (only the sign of an exactly zero coordinate can change)."""
    if not found.any():
        return
    for b in range(out.shape[0]):
        if ep_mask[b]:
            for p in range(out.shape[1]):
                if not flag[b, p]:
                    out[b, p, 0] += 0.0
                    out[b, p, 1] += 0.0


@njit(cache=True, error_model="numpy")
def surface_distance(points, centers, ocos, osin, obstacle_length, obstacle_width, corner_radius):
    """numpy_oracle.surface_distance: (B, P, C) signed distances."""
    half_l = 0.5 * obstacle_length - corner_radius
    half_s = 0.5 * obstacle_width - corner_radius
    nb, npt, ncen = points.shape[0], points.shape[1], centers.shape[1]
    out = np.empty((nb, npt, ncen))
    for b in range(nb):
        for p in range(npt):
            for k in range(ncen):
                out[b, p, k] = _frame(points[b, p, 0], points[b, p, 1], centers[b, k, 0], centers[b, k, 1], ocos[b, k], osin[b, k], half_l, half_s, corner_radius)[7]
    return out


@njit(cache=True, error_model="numpy")
def signed_distance(points, centers, ocos, osin, obstacle_length, obstacle_width, corner_radius):
    """numpy_oracle.signed_distance: sd (B, P, C) and grad (B, P, C, 2)."""
    half_l = 0.5 * obstacle_length - corner_radius
    half_s = 0.5 * obstacle_width - corner_radius
    nb, npt, ncen = points.shape[0], points.shape[1], centers.shape[1]
    sd_out = np.empty((nb, npt, ncen))
    grad = np.empty((nb, npt, ncen, 2))
    for b in range(nb):
        for p in range(npt):
            for k in range(ncen):
                c = ocos[b, k]
                s = osin[b, k]
                lx, ly, qx, qy, ox, oy, outer, sd = _frame(points[b, p, 0], points[b, p, 1], centers[b, k, 0], centers[b, k, 1], c, s, half_l, half_s, corner_radius)
                gx, gy = _gradient(lx, ly, qx, qy, ox, oy, outer, c, s)
                sd_out[b, p, k] = sd
                grad[b, p, k, 0] = gx
                grad[b, p, k, 1] = gy
    return sd_out, grad


@njit(cache=True, error_model="numpy")
def obstacle_force(points, centers, ocos, osin, obstacle_length, obstacle_width, corner_radius, obstacle_activation, obstacle_gain, min_surface_distance):
    """numpy_oracle.obstacle_force: (B, P, 2)."""
    half_l = 0.5 * obstacle_length - corner_radius
    half_s = 0.5 * obstacle_width - corner_radius
    nb, npt = points.shape[0], points.shape[1]
    out = np.zeros(points.shape)
    x = np.empty(npt)
    y = np.empty(npt)
    fx = np.empty(npt)
    fy = np.empty(npt)
    for b in range(nb):
        if centers.shape[1] == 0:
            continue
        for p in range(npt):
            x[p] = points[b, p, 0]
            y[p] = points[b, p, 1]
        _force_soa(x, y, centers[b], ocos[b], osin[b], half_l, half_s, corner_radius, obstacle_activation, obstacle_gain, min_surface_distance, fx, fy)
        for p in range(npt):
            out[b, p, 0] = fx[p]
            out[b, p, 1] = fy[p]
    return out


@njit(cache=True, error_model="numpy")
def project_outside(points, centers, ocos, osin, obstacle_length, obstacle_width, corner_radius):
    """numpy_oracle.project_outside: (B, P, 2)."""
    half_l = 0.5 * obstacle_length - corner_radius
    half_s = 0.5 * obstacle_width - corner_radius
    nb, npt = points.shape[0], points.shape[1]
    out = points.copy()
    if centers.shape[1] == 0:
        return out
    flag = np.zeros((nb, npt), dtype=np.bool_)
    found = np.zeros(nb, dtype=np.bool_)
    x = np.empty(npt)
    y = np.empty(npt)
    for b in range(nb):
        for p in range(npt):
            x[p] = points[b, p, 0]
            y[p] = points[b, p, 1]
        found[b] = _project_soa(x, y, centers[b], ocos[b], osin[b], half_l, half_s, corner_radius, flag[b])
        for p in range(npt):
            out[b, p, 0] = x[p]
            out[b, p, 1] = y[p]
    _signed_zero_fixup(out, flag, np.ones(nb, dtype=np.bool_), found)
    return out


@njit(cache=True, error_model="numpy")
def closest_obstacle(points, centers, ocos, osin, obstacle_length, obstacle_width, corner_radius):
    """numpy_oracle.closest_obstacle without rng: best (B, P) int64 (first minimum) and ntied (B, P),
    the number of obstacles at exactly the minimal distance. The caller breaks ties
    (ntied > 1) with its rng exactly as numpy does (geometry.break_ties)."""
    half_l = 0.5 * obstacle_length - corner_radius
    half_s = 0.5 * obstacle_width - corner_radius
    nb, npt = points.shape[0], points.shape[1]
    best = np.zeros((nb, npt), dtype=np.int64)
    ntied = np.zeros((nb, npt), dtype=np.int64)
    for b in range(nb):
        for p in range(npt):
            k, t = _closest_point(points[b, p, 0], points[b, p, 1], centers[b], ocos[b], osin[b], half_l, half_s, corner_radius)
            best[b, p] = k
            ntied[b, p] = t
    return best, ntied


# ---------------------------------------------------------------------------------------------
# target selection (selection.py)
# ---------------------------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _admit(j, i, rad, want_mask, adm, has, best_r, chosen):
    """Target i (at radius rad from the goal) is admissible for herder j: mark it and keep the
    farthest (first on equal radius, as np.argmax)."""
    if want_mask:
        adm[j, i] = True
    has[j] = True
    if rad > best_r[j]:
        best_r[j] = rad
        chosen[j] = i


@njit(cache=True, error_model="numpy")
def _select_unlimited(h, t, act, goal_radius, chosen, has, adm, best_r):
    """Unlimited sensing: target i belongs to its strictly nearest active herder (numpy: d ==
    partition(d)[0] < partition(d)[1], NaN sorted last; one herder: every target outside the
    goal). Vectorised over targets, herders in order.

    The two smallest distances are tracked as squared distances d2 = x*x + y*y (numpy's
    norm before its sqrt) and square-rooted at the end: sqrt is monotone, so the order, the
    NaN positions and the argmin agree, and ties that only appear after rounding the sqrt
    (d2 differ, sqrt(d2) equal) are caught by the final sqrt(m1) < sqrt(m2) as in numpy."""
    n = h.shape[0]
    m = t.shape[0]
    want_mask = adm.shape[0] > 0
    tx = np.empty(m)
    ty = np.empty(m)
    for i in range(m):
        tx[i] = t[i, 0]
        ty[i] = t[i, 1]
    m1 = np.empty(m)
    m2 = np.empty(m)
    k1 = np.empty(m, dtype=np.int64)
    na = 0
    for j in range(n):
        if not act[j]:
            continue
        hx = h[j, 0]
        hy = h[j, 1]
        if na == 0:
            for i in range(m):
                dx = hx - tx[i]
                dy = hy - ty[i]
                m1[i] = dx * dx + dy * dy
                k1[i] = j
        elif na == 1:
            for i in range(m):
                dx = hx - tx[i]
                dy = hy - ty[i]
                v = dx * dx + dy * dy
                a = m1[i]
                lt = _less_nan_last(v, a)
                m2[i] = a if lt else v
                m1[i] = v if lt else a
                k1[i] = j if lt else k1[i]
        else:
            for i in range(m):
                dx = hx - tx[i]
                dy = hy - ty[i]
                v = dx * dx + dy * dy
                a = m1[i]
                bb = m2[i]
                lt1 = _less_nan_last(v, a)
                lt2 = _less_nan_last(v, bb)
                m2[i] = a if lt1 else (v if lt2 else bb)
                m1[i] = v if lt1 else a
                k1[i] = j if lt1 else k1[i]
        na += 1
    if na == 0:
        return
    for i in range(m):
        rad = math.sqrt(tx[i] * tx[i] + ty[i] * ty[i])
        if not rad > goal_radius:
            continue
        if na >= 2:
            s1 = math.sqrt(m1[i])
            if not (s1 == s1 and s1 < math.sqrt(m2[i])):
                continue
        _admit(k1[i], i, rad, want_mask, adm, has, best_r, chosen)


@njit(cache=True, error_model="numpy")
def _select_episode(h, t, act, goal_radius, sensing_radius, use_sensing, chosen, has, adm):
    """select_targets for one episode; fills chosen (N,), has (N,) and, if adm.shape[0] > 0,
    the admissibility mask adm (N, M)."""
    n = h.shape[0]
    m = t.shape[0]
    want_mask = adm.shape[0] > 0
    best_r = np.full(n, -np.inf)
    for j in range(n):
        chosen[j] = -1
        has[j] = False
    if not use_sensing:
        _select_unlimited(h, t, act, goal_radius, chosen, has, adm, best_r)
        return
    # sensing radius xi: competitor = min over visible active others (NaN propagates, np.min)
    d = np.empty((n, m))
    for j in range(n):
        for i in range(m):
            dx = h[j, 0] - t[i, 0]
            dy = h[j, 1] - t[i, 1]
            d[j, i] = math.sqrt(dx * dx + dy * dy)
    vis = np.zeros((n, n), dtype=np.bool_)
    for j in range(n):
        for k in range(n):
            if k != j and act[k]:
                dx = h[j, 0] - h[k, 0]
                dy = h[j, 1] - h[k, 1]
                vis[j, k] = math.sqrt(dx * dx + dy * dy) <= sensing_radius
    for j in range(n):
        if not act[j]:
            continue
        for i in range(m):
            tx = t[i, 0]
            ty = t[i, 1]
            rad = math.sqrt(tx * tx + ty * ty)
            dji = d[j, i]
            if not (rad > goal_radius and dji <= sensing_radius):
                continue
            comp = np.inf
            for k in range(n):
                if vis[j, k]:
                    v = d[k, i]
                    if v != v:
                        comp = v
                        break
                    if v < comp:
                        comp = v
            if dji < comp:
                _admit(j, i, rad, want_mask, adm, has, best_r, chosen)


@njit(cache=True, error_model="numpy")
def select_targets(herders, targets, active, goal_radius, sensing_radius, use_sensing):
    """numpy_oracle.select_targets: chosen (B, N) int64 (-1: none), has_target (B, N) bool.

    use_sensing False: unlimited sensing (sensing_radius ignored, numpy's None).
    """
    nb, n = herders.shape[0], herders.shape[1]
    chosen = np.empty((nb, n), dtype=np.int64)
    has = np.empty((nb, n), dtype=np.bool_)
    no_mask = np.zeros((0, 0), dtype=np.bool_)
    for b in range(nb):
        _select_episode(herders[b], targets[b], active[b], goal_radius, sensing_radius, use_sensing, chosen[b], has[b], no_mask)
    return chosen, has


@njit(cache=True, error_model="numpy")
def admissible_targets(herders, targets, active, goal_radius, sensing_radius, use_sensing):
    """numpy_oracle.admissible_targets: mask (B, N, M) bool."""
    nb, n, m = herders.shape[0], herders.shape[1], targets.shape[1]
    adm = np.zeros((nb, n, m), dtype=np.bool_)
    chosen = np.empty(n, dtype=np.int64)
    has = np.empty(n, dtype=np.bool_)
    for b in range(nb):
        _select_episode(herders[b], targets[b], active[b], goal_radius, sensing_radius, use_sensing, chosen, has, adm[b])
    return adm


GOLDEN = 0.6180339887498949  # herder j's own offset fraction is frac(j * GOLDEN): well spread for any N
CIRCLE_UNTIL = 0.1  # rad: a follower circles its target until its bearing is this close to the wanted one


@njit(cache=True, error_model="numpy")
def _toward(hx, hy, gx, gy, herder_speed, dt):
    """Command toward (gx, gy) at v_H, slowing to arrive exactly instead of overshooting."""
    ox = gx - hx
    oy = gy - hy
    dist = math.sqrt(ox * ox + oy * oy)
    if not dist > 0:
        return 0.0, 0.0
    speed = min(herder_speed, dist / dt)
    return ox / dist * speed, oy / dist * speed


@njit(cache=True, error_model="numpy")
def follow_idle(herders, targets, idle, t, out, goal_radius, sensing_radius, use_sensing, standoff, sweep_period, sweep_min, sweep_max, herder_speed, dt):
    """The ``follow`` idle rule (config/herding.yaml), written into ``out`` (B, N, 2) a.u./s for
    the herders marked in ``idle`` (B, N) bool; other rows are left as they are.

    An idle herder j heads for a point behind the nearest target it sees outside the goal: at
    ``standoff * (1 + f/4)`` from it, on the side away from the goal, turned by (f - 1/2) * 90 deg,
    f = frac(j * GOLDEN), so that followers neither coincide nor tie for the target; it gets there
    by circling the target at that distance (until its bearing is within CIRCLE_UNTIL rad of the
    wanted one), never through it. Seeing
    none (only with ``use_sensing``), it sweeps: counter-clockwise about the goal at v_H, toward
    a radius that breathes between ``sweep_min`` and ``sweep_max`` with period ``sweep_period``
    s at its own phase f; t (B,) is each episode's time in s.
    """
    n_ep, n = herders.shape[0], herders.shape[1]
    m = targets.shape[1]
    r_goal2 = goal_radius * goal_radius
    for b in range(n_ep):
        for j in range(n):
            if not idle[b, j]:
                continue
            hx, hy = herders[b, j, 0], herders[b, j, 1]
            f = (j * GOLDEN) % 1.0
            best, best_d = -1, np.inf
            for i in range(m):
                tx, ty = targets[b, i, 0], targets[b, i, 1]
                if not tx * tx + ty * ty > r_goal2:
                    continue
                dx, dy = tx - hx, ty - hy
                d = math.sqrt(dx * dx + dy * dy)
                if (use_sensing and d > sensing_radius) or not d < best_d:
                    continue
                best, best_d = i, d
            if best >= 0:
                tx, ty = targets[b, best, 0], targets[b, best, 1]
                dist = standoff * (1.0 + 0.25 * f)
                # The herder's bearing around the target now, and the one it wants (away from the
                # goal, turned by its own offset). Far from the wanted bearing it circles the target
                # (tangential motion plus a radial pull toward ``dist``), so it never cuts through
                # the target's lambda zone and pushes it outward on its way behind it.
                ox, oy = hx - tx, hy - ty
                dn = math.sqrt(ox * ox + oy * oy)
                want = math.atan2(ty, tx) + (f - 0.5) * (0.5 * math.pi)
                turn = (want - math.atan2(oy, ox) + math.pi) % (2.0 * math.pi) - math.pi
                if abs(turn) < CIRCLE_UNTIL or not dn > 0:
                    gx, gy = tx + dist * math.cos(want), ty + dist * math.sin(want)
                    out[b, j, 0], out[b, j, 1] = _toward(hx, hy, gx, gy, herder_speed, dt)
                else:
                    rx, ry = ox / dn, oy / dn
                    side = 1.0 if turn > 0 else -1.0
                    vx, vy = -ry * side + (dist - dn) * rx, rx * side + (dist - dn) * ry
                    norm = math.sqrt(vx * vx + vy * vy)
                    out[b, j, 0], out[b, j, 1] = vx / norm * herder_speed, vy / norm * herder_speed
            elif use_sensing:
                r = math.sqrt(hx * hx + hy * hy)
                ex, ey = (hx / r, hy / r) if r > 0 else (1.0, 0.0)
                phase = 0.5 - 0.5 * math.cos(2.0 * math.pi * (t[b] / sweep_period + f))
                k = (sweep_min + (sweep_max - sweep_min) * phase - r) / max(sensing_radius, 1.0)
                vx, vy = -ey + k * ex, ex + k * ey
                norm = math.sqrt(vx * vx + vy * vy)
                out[b, j, 0], out[b, j, 1] = vx / norm * herder_speed, vy / norm * herder_speed


@njit(cache=True, error_model="numpy")
def _idle_point(hx, hy, goal_radius, herder_speed, dt):
    """numpy_oracle.idle_command for one herder (np.hypot as C hypot)."""
    r = math.hypot(hx, hy)
    if r > 0:
        dirx = hx / r
        diry = hy / r
    else:
        dirx = 1.0
        diry = 0.0
    ox = goal_radius * dirx - hx
    oy = goal_radius * diry - hy
    dist = math.hypot(ox, oy)
    speed = _npmin(herder_speed, dist / dt)
    if dist > 0:
        return ox / dist * speed, oy / dist * speed
    return 0.0, 0.0


@njit(cache=True, error_model="numpy")
def idle_command(herders, goal_radius, herder_speed, dt):
    """numpy_oracle.idle_command: (B, N, 2)."""
    out = np.empty(herders.shape)
    for b in range(herders.shape[0]):
        for j in range(herders.shape[1]):
            ux, uy = _idle_point(herders[b, j, 0], herders[b, j, 1], goal_radius, herder_speed, dt)
            out[b, j, 0] = ux
            out[b, j, 1] = uy
    return out


@njit(cache=True, error_model="numpy")
def _observe_episode(h, t, cen, oc, os, act, goal_radius, sensing_radius, use_sensing, half_l, half_s, r, herder_speed, dt, chosen, has, nearest, ntied, obs, idle):
    no_mask = np.zeros((0, 0), dtype=np.bool_)
    _select_episode(h, t, act, goal_radius, sensing_radius, use_sensing, chosen, has, no_mask)
    ncen = cen.shape[0]
    for j in range(h.shape[0]):
        hx = h[j, 0]
        hy = h[j, 1]
        obs[j, 0] = hx
        obs[j, 1] = hy
        c = chosen[j]
        if c >= 0:
            obs[j, 2] = t[c, 0]
            obs[j, 3] = t[c, 1]
        else:
            obs[j, 2] = hx
            obs[j, 3] = hy
        if ncen > 0:
            k, nt = _closest_point(hx, hy, cen, oc, os, half_l, half_s, r)
            nearest[j] = k
            ntied[j] = nt
            obs[j, 4] = cen[k, 0]
            obs[j, 5] = cen[k, 1]
        ux, uy = _idle_point(hx, hy, goal_radius, herder_speed, dt)
        idle[j, 0] = ux
        idle[j, 1] = uy


def _observe(herders, targets, centers, ocos, osin, active, ep_mask, goal_radius, sensing_radius, use_sensing, obstacle_length, obstacle_width, corner_radius, herder_speed, dt):
    """Fused numpy_oracle.herder_commands minus the controller, for the episodes in ep_mask.

    Returns obs (B, N, 6) = [H, T*, P], chosen (B, N), has_target (B, N) (False outside
    ep_mask), nearest (B, N) obstacle index (first minimum), ntied (B, N) (caller breaks ties
    with its rng), idle (B, N, 2) idle commands. ``obs[has_target]`` are the controller rows
    in numpy's order. C must be >= 1 (the observation needs an obstacle)."""
    half_l = 0.5 * obstacle_length - corner_radius
    half_s = 0.5 * obstacle_width - corner_radius
    nb, n = herders.shape[0], herders.shape[1]
    obs = np.zeros((nb, n, 6))
    chosen = np.full((nb, n), -1, dtype=np.int64)
    has = np.zeros((nb, n), dtype=np.bool_)
    nearest = np.zeros((nb, n), dtype=np.int64)
    ntied = np.zeros((nb, n), dtype=np.int64)
    idle = np.zeros((nb, n, 2))
    for b in prange(nb):
        if ep_mask[b]:
            _observe_episode(herders[b], targets[b], centers[b], ocos[b], osin[b], active[b], goal_radius, sensing_radius, use_sensing, half_l, half_s, corner_radius, herder_speed, dt, chosen[b], has[b], nearest[b], ntied[b], obs[b], idle[b])
    return obs, chosen, has, nearest, ntied, idle


observe = njit(cache=True, error_model="numpy")(_observe)


# ---------------------------------------------------------------------------------------------
# dynamics (dynamics.py)
# ---------------------------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _step_episode(h, t, u, cen, oc, os, noise, beta, diffusion, lam, d_star, k_o, min_sd, vh, vt, dt, half_l, half_s, r, out_h, out_t, flag_h, flag_t, work):
    """numpy_oracle.step for one episode into out_h (N, 2), out_t (M, 2). Structure-of-arrays
    loops over points (vectorised by LLVM), reductions over herders / obstacles in order.
    flag_h (N,), flag_t (M,): projected points; returns (any herder, any target) projected."""
    n = h.shape[0]
    m = t.shape[0]
    ncen = cen.shape[0]
    # scratch rows (work is (10, max(N, M)), reused across episodes: no allocation per episode)
    tx, ty, ax, ay, fx, fy = work[0, :m], work[1, :m], work[2, :m], work[3, :m], work[4, :m], work[5, :m]
    hx, hy, gx, gy = work[6, :n], work[7, :n], work[8, :n], work[9, :n]
    for i in range(m):
        tx[i] = t[i, 0]
        ty[i] = t[i, 1]
        ax[i] = 0.0
        ay[i] = 0.0
    # herder_repulsion: 0.0 + sum over herders j of gain * (T - H_j)
    for j in range(n):
        hjx = h[j, 0]
        hjy = h[j, 1]
        for i in range(m):
            dx = tx[i] - hjx
            dy = ty[i] - hjy
            dist = math.sqrt(dx * dx + dy * dy)
            ok = (dist <= lam) & (dist > 0.0)
            g = (lam - dist) / (dist if dist > 0.0 else 1.0)
            g = g if ok else 0.0
            ax[i] += g * dx
            ay[i] += g * dy
    if ncen > 0:
        _force_soa(tx, ty, cen, oc, os, half_l, half_s, r, d_star, k_o, min_sd, fx, fy)
    else:
        fx[:] = 0.0
        fy[:] = 0.0
    c_noise = math.sqrt(2.0 * diffusion * dt)
    for i in range(m):
        tx[i] = tx[i] + c_noise * noise[i, 0] + _clip(beta * ax[i] + fx[i], vt) * dt
        ty[i] = ty[i] + c_noise * noise[i, 1] + _clip(beta * ay[i] + fy[i], vt) * dt
    found_t = False
    found_h = False
    if ncen > 0:
        found_t = _project_soa(tx, ty, cen, oc, os, half_l, half_s, r, flag_t)
    for i in range(m):
        out_t[i, 0] = tx[i]
        out_t[i, 1] = ty[i]
    # herders: {u + F_o(H)}_{v_H}
    for j in range(n):
        hx[j] = h[j, 0]
        hy[j] = h[j, 1]
    if ncen > 0:
        _force_soa(hx, hy, cen, oc, os, half_l, half_s, r, d_star, k_o, min_sd, gx, gy)
    else:
        gx[:] = 0.0
        gy[:] = 0.0
    for j in range(n):
        hx[j] = hx[j] + _clip(_clip(u[j, 0], vh) + gx[j], vh) * dt
        hy[j] = hy[j] + _clip(_clip(u[j, 1], vh) + gy[j], vh) * dt
    if ncen > 0:
        found_h = _project_soa(hx, hy, cen, oc, os, half_l, half_s, r, flag_h)
    for j in range(n):
        out_h[j, 0] = hx[j]
        out_h[j, 1] = hy[j]
    return found_h, found_t


@njit(cache=True, error_model="numpy")
def step(herders, targets, commands, centers, ocos, osin, noise, beta, diffusion, interaction_radius, obstacle_activation, obstacle_gain, min_surface_distance, herder_speed, target_speed, dt, obstacle_length, obstacle_width, corner_radius):
    """numpy_oracle.step: returns new herders (B, N, 2) and new targets (B, M, 2)."""
    half_l = 0.5 * obstacle_length - corner_radius
    half_s = 0.5 * obstacle_width - corner_radius
    nb = herders.shape[0]
    out_h = np.empty(herders.shape)
    out_t = np.empty(targets.shape)
    flag_h = np.zeros(herders.shape[:2], dtype=np.bool_)
    flag_t = np.zeros(targets.shape[:2], dtype=np.bool_)
    found_h = np.zeros(nb, dtype=np.bool_)
    found_t = np.zeros(nb, dtype=np.bool_)
    work = np.empty((nb, 10, max(herders.shape[1], targets.shape[1])))
    for b in range(nb):
        found_h[b], found_t[b] = _step_episode(herders[b], targets[b], commands[b], centers[b], ocos[b], osin[b], noise[b], beta, diffusion, interaction_radius, obstacle_activation, obstacle_gain, min_surface_distance, herder_speed, target_speed, dt, half_l, half_s, corner_radius, out_h[b], out_t[b], flag_h[b], flag_t[b], work[b])
    all_eps = np.ones(nb, dtype=np.bool_)
    _signed_zero_fixup(out_h, flag_h, all_eps, found_h)
    _signed_zero_fixup(out_t, flag_t, all_eps, found_t)
    return out_h, out_t


# ---------------------------------------------------------------------------------------------
# metrics (metrics.py)
# ---------------------------------------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _chi_episode(t, goal_radius):
    cnt = 0
    for i in range(t.shape[0]):
        x = t[i, 0]
        y = t[i, 1]
        if math.sqrt(x * x + y * y) <= goal_radius:
            cnt += 1
    return cnt / t.shape[0]


@njit(cache=True, error_model="numpy")
def chi(targets, goal_radius):
    """Fraction (B,) of the targets (B, M, 2) inside the closed goal disc of radius goal_radius."""
    out = np.empty(targets.shape[0])
    for b in range(targets.shape[0]):
        out[b] = _chi_episode(targets[b], goal_radius)
    return out


@njit(cache=True, error_model="numpy")
def _mark_gathered(b, steps, path, chi, gathering_step, path_at_gathering, chi_star):
    if gathering_step[b] < 0 and chi[b] >= chi_star - 1e-12:
        gathering_step[b] = steps[b]
        n = path.shape[1]
        path_at_gathering[b] = (0.0 + _pairwise_sum(path[b], 0, n)) / n


@njit(cache=True, error_model="numpy")
def _metrics_episode(b, old_h, new_h, t, steps, path, chi, gathering_step, path_at_gathering, goal_radius, chi_star):
    for j in range(old_h.shape[0]):
        dx = new_h[j, 0] - old_h[j, 0]
        dy = new_h[j, 1] - old_h[j, 1]
        path[b, j] += math.sqrt(dx * dx + dy * dy)
    steps[b] += 1
    chi[b] = _chi_episode(t, goal_radius)
    _mark_gathered(b, steps, path, chi, gathering_step, path_at_gathering, chi_star)


@njit(cache=True, error_model="numpy")
def metrics_start(targets, steps, path, chi, gathering_step, path_at_gathering, goal_radius, chi_star):
    """numpy_oracle.MetricsTracker.start, in place on steps (B,) int64, path (B, N), chi (B,),
    gathering_step (B,) int64, path_at_gathering (B,)."""
    for b in range(targets.shape[0]):
        chi[b] = _chi_episode(targets[b], goal_radius)
        _mark_gathered(b, steps, path, chi, gathering_step, path_at_gathering, chi_star)


@njit(cache=True, error_model="numpy")
def metrics_update(old_herders, new_herders, targets, ep_mask, steps, path, chi, gathering_step, path_at_gathering, goal_radius, chi_star):
    """numpy_oracle.MetricsTracker.update(old, new, targets, active=ep_mask), in place."""
    for b in range(targets.shape[0]):
        if ep_mask[b]:
            _metrics_episode(b, old_herders[b], new_herders[b], targets[b], steps, path, chi, gathering_step, path_at_gathering, goal_radius, chi_star)


# ---------------------------------------------------------------------------------------------
# fused closed-loop step: dynamics + metrics for the episodes in ep_mask (BatchSim.step)
# ---------------------------------------------------------------------------------------------


def _step_measure(herders, targets, commands, centers, ocos, osin, noise, ep_mask, out_h, out_t, steps, path, chi, gathering_step, path_at_gathering, beta, diffusion, interaction_radius, obstacle_activation, obstacle_gain, min_surface_distance, herder_speed, target_speed, dt, obstacle_length, obstacle_width, corner_radius, goal_radius, chi_star):
    """numpy_oracle.BatchSim.step (dynamics + metrics): episodes in ep_mask advance into out_h/out_t (others are
    copied unchanged) and their metrics are updated in place. out_* must not alias inputs."""
    half_l = 0.5 * obstacle_length - corner_radius
    half_s = 0.5 * obstacle_width - corner_radius
    nb = herders.shape[0]
    flag_h = np.zeros(herders.shape[:2], dtype=np.bool_)
    flag_t = np.zeros(targets.shape[:2], dtype=np.bool_)
    found_h = np.zeros(nb, dtype=np.bool_)
    found_t = np.zeros(nb, dtype=np.bool_)
    work = np.empty((nb, 10, max(herders.shape[1], targets.shape[1])))  # per episode: prange-safe
    for b in prange(nb):
        if ep_mask[b]:
            fh, ft = _step_episode(herders[b], targets[b], commands[b], centers[b], ocos[b], osin[b], noise[b], beta, diffusion, interaction_radius, obstacle_activation, obstacle_gain, min_surface_distance, herder_speed, target_speed, dt, half_l, half_s, corner_radius, out_h[b], out_t[b], flag_h[b], flag_t[b], work[b])
            found_h[b] = fh
            found_t[b] = ft
            _metrics_episode(b, herders[b], out_h[b], out_t[b], steps, path, chi, gathering_step, path_at_gathering, goal_radius, chi_star)
        else:
            out_h[b] = herders[b]
            out_t[b] = targets[b]
    # the metrics above only use norms, which the sign of a zero does not change
    _signed_zero_fixup(out_h, flag_h, ep_mask, found_h)
    _signed_zero_fixup(out_t, flag_t, ep_mask, found_t)


step_measure = njit(cache=True, error_model="numpy")(_step_measure)


# ---------------------------------------------------------------------------------------------
# cache warm-up
# ---------------------------------------------------------------------------------------------


def warm() -> list[str]:
    """Compile (or load from the cache) every kernel with the argument types the core passes;
    returns the names. Idempotent; seconds on a warm cache."""
    b, n, m, c = 2, 3, 5, 2
    rng = np.random.default_rng(0)
    h = rng.uniform(-20.0, 20.0, (b, n, 2))
    t = rng.uniform(-20.0, 20.0, (b, m, 2))
    cen = rng.uniform(-10.0, 10.0, (b, c, 2))
    yaw = rng.uniform(0.0, 3.0, (b, c))
    oc, os = np.cos(yaw), np.sin(yaw)
    u = np.zeros((b, n, 2))
    noise = rng.standard_normal((b, m, 2))
    act = np.ones((b, n), dtype=np.bool_)
    ep = np.ones(b, dtype=np.bool_)
    shape = (8.0, 2.0, 0.5)
    forces = (3.0, 10.0, 0.05)
    steps = np.zeros(b, dtype=np.int64)
    path = np.zeros((b, n))
    chi_ = np.zeros(b)
    gstep = np.full(b, -1, dtype=np.int64)
    pag = np.full(b, np.nan)
    surface_distance(h, cen, oc, os, *shape)
    signed_distance(h, cen, oc, os, *shape)
    obstacle_force(h, cen, oc, os, *shape, *forces)
    project_outside(h, cen, oc, os, *shape)
    closest_obstacle(h, cen, oc, os, *shape)
    for xi, use in ((np.inf, False), (6.0, True)):
        select_targets(h, t, act, 5.0, xi, use)
        admissible_targets(h, t, act, 5.0, xi, use)
        observe(h, t, cen, oc, os, act, ep, 5.0, xi, use, *shape, 5.0, 0.01)
    idle_command(h, 5.0, 5.0, 0.01)
    for xi, use in ((np.inf, False), (6.0, True)):
        follow_idle(h, t, act, np.zeros(b), u.copy(), 5.0, xi, use, 3.0, 20.0, 8.0, 31.0, 8.0, 0.01)
    step(h, t, u, cen, oc, os, noise, 1.0, 0.05, 2.5, *forces, 5.0, 1.0, 0.01, *shape)
    chi(t, 5.0)
    metrics_start(t, steps, path, chi_, gstep, pag, 5.0, 0.9)
    metrics_update(h, h.copy(), t, ep, steps, path, chi_, gstep, pag, 5.0, 0.9)
    step_measure(h, t, u, cen, oc, os, noise, ep, np.empty_like(h), np.empty_like(t), steps, path, chi_, gstep, pag, 1.0, 0.05, 2.5, *forces, 5.0, 1.0, 0.01, *shape, 5.0, 0.9)
    from shepherd_core.controllers import policy_kernel  # the policy's inference kernel

    policy_kernel.warm()
    return ["surface_distance", "signed_distance", "obstacle_force", "project_outside", "closest_obstacle", "select_targets", "admissible_targets", "observe", "idle_command", "follow_idle", "step", "chi", "metrics_start", "metrics_update", "step_measure", "policy_actions"]


def main(argv: list[str] | None = None) -> int:
    """``python -m shepherd_core.kernels --warm``: fill the compile cache, report the time."""
    import argparse
    import time

    parser = argparse.ArgumentParser(prog="python -m shepherd_core.kernels", description="Compile the core's numba kernels into the on-disk cache.")
    parser.add_argument("--warm", action="store_true", help="compile (or load) every kernel now")
    args = parser.parse_args(argv)
    if not args.warm:
        parser.print_help()
        return 0
    start = time.perf_counter()
    names = warm()
    print(f"kernels: {len(names)} kernels ready in {time.perf_counter() - start:.1f} s (cache: {surface_distance.stats.cache_path})")
    return 0


if __name__ == "__main__":
    import sys

    sys.exit(main())
