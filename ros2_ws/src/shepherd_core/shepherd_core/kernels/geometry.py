"""Rounded-rectangle obstacles: signed distance, gradient, the force F_o, projection outside, closest obstacle.

Points (B, P, 2), centers (B, C, 2), ocos / osin (B, C); ``shape`` a :class:`~.records.Shape`,
``force`` a :class:`~.records.Force`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from shepherd_core.kernels.numeric import _npmax, _npmin


BEYOND_LIMIT = 1e100
"""|local coordinate| below which :func:`_beyond`'s bound is exact (no square overflows or underflows)."""


@njit(cache=True, error_model="numpy")
def _local(px, py, cx, cy, c, s, shape):
    """numpy_oracle._local: point (px, py) in the frame of the obstacle at (cx, cy), yaw (c, s) -> (lx, ly),
    and its excess over the half sides (qx, qy) = (|lx| - L/2, |ly| - S/2)."""
    half_l, half_s, _ = shape
    relx = px - cx
    rely = py - cy
    lx = c * relx + s * rely
    ly = -s * relx + c * rely
    return lx, ly, abs(lx) - half_l, abs(ly) - half_s


@njit(cache=True, error_model="numpy")
def _beyond(px, py, cx, cy, c, s, shape, reach):
    """True only if :func:`_frame`'s signed distance sd of the point is > ``reach`` (>= 0), without its sqrt.

    With q = qx (or qy) > r + reach in floating point: outer = fl(sqrt(fl(ox^2) + fl(oy^2))) >= q, since
    sqrt(fl(q^2)) = q for a correctly rounded sqrt, so sd = fl(outer - r) >= fl(q - r) > reach. The
    limits keep the squares normal; NaN gives False. False means nothing (compute sd)."""
    lx, ly, qx, qy = _local(px, py, cx, cy, c, s, shape)
    r = shape[2]
    sane = (abs(lx) < BEYOND_LIMIT) & (abs(ly) < BEYOND_LIMIT)
    tiny = 1.0 / BEYOND_LIMIT
    return sane & (((qx > tiny) & (qx - r > reach)) | ((qy > tiny) & (qy - r > reach)))


@njit(cache=True, error_model="numpy")
def _frame(px, py, cx, cy, c, s, shape):
    """numpy_oracle._local + _distance for one point (px, py) and one obstacle at (cx, cy), yaw (c, s)."""
    r = shape[2]
    lx, ly, qx, qy = _local(px, py, cx, cy, c, s, shape)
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
def _project_point(px, py, cen, oc, os, shape):
    """project_outside at one point (a point inside no obstacle is returned unchanged)."""
    ncen = cen.shape[0]
    inside = False
    for k in range(ncen):
        sd = _frame(px, py, cen[k, 0], cen[k, 1], oc[k], os[k], shape)[7]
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
        lx, ly, qx, qy, ox, oy, outer, sd = _frame(px, py, cen[k, 0], cen[k, 1], c, s, shape)
        gx, gy = _gradient(lx, ly, qx, qy, ox, oy, outer, c, s)
        push = -sd + 1e-9 if sd < 0.0 else 0.0
        ax += push * gx
        ay += push * gy
    return px + ax, py + ay


@njit(cache=True, error_model="numpy")
def _closest_point(px, py, cen, oc, os, shape):
    """np.argmin over obstacles of the surface distance (first minimum; the first NaN if any)
    and the number of obstacles at exactly np.min of it (0 when that is NaN)."""
    best = 0
    m = np.inf
    ntied = 0
    for k in range(cen.shape[0]):
        sd = _frame(px, py, cen[k, 0], cen[k, 1], oc[k], os[k], shape)[7]
        if sd != sd:
            return k, 0
        if k == 0 or sd < m:
            m = sd
            best = k
            ntied = 1
        elif sd == m:  # one pass: a later minimum resets the count, so it counts the final m
            ntied += 1
    return best, ntied


@njit(cache=True, error_model="numpy")
def _force_term(px, py, cx, cy, c, s, shape, force, inv_d):
    """Branch-free (numpy np.where) magnitude * gradient of one obstacle at one point (inv_d = 1 / d*)."""
    d_star, k_o, min_sd = force
    lx, ly, qx, qy, ox, oy, outer, sd = _frame(px, py, cx, cy, c, s, shape)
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
def _near_mask(x, y, cen, oc, os, shape, reach, near):
    """near (P,) bool = not :func:`_beyond` ``reach`` of some obstacle, for points (x, y) (P,): one
    branch-free pass per obstacle (vectorised), no sqrt. Returns how many points are near."""
    for i in range(x.shape[0]):
        near[i] = False
    for k in range(cen.shape[0]):
        cx = cen[k, 0]
        cy = cen[k, 1]
        c = oc[k]
        s = os[k]
        for i in range(x.shape[0]):
            near[i] |= not _beyond(x[i], y[i], cx, cy, c, s, shape, reach)
    count = 0
    for i in range(x.shape[0]):
        count += near[i]
    return count


@njit(cache=True, error_model="numpy", inline="always")
def _force_soa(x, y, cen, oc, os, shape, force, fx, fy):
    """fx, fy (P,) = obstacle_force at points (x, y) (P,): 0.0 + sum over obstacles in order.

    The terms of an obstacle a point is :func:`_beyond` d* of are skipped (a first pass, :func:`_near_mask`,
    finds the points near any): each would be 0 * g with g finite, +-0.0, which leaves a sum that starts
    at +0.0 as it is (the same bits)."""
    inv_d = 1.0 / force.activation
    npt = x.shape[0]
    near = np.empty(npt, dtype=np.bool_)
    _near_mask(x, y, cen, oc, os, shape, force.activation, near)
    for i in range(npt):
        sx = 0.0
        sy = 0.0
        if near[i]:
            for k in range(cen.shape[0]):
                if not _beyond(x[i], y[i], cen[k, 0], cen[k, 1], oc[k], os[k], shape, force.activation):
                    tx, ty = _force_term(x[i], y[i], cen[k, 0], cen[k, 1], oc[k], os[k], shape, force, inv_d)
                    sx += tx
                    sy += ty
        fx[i] = sx
        fy[i] = sy


@njit(cache=True, error_model="numpy", inline="always")
def _project_soa(x, y, cen, oc, os, shape, flag):
    """project_outside in place on points (x, y) (P,); flag (P,) bool: inside some obstacle (sd < 0,
    computed only for the points :func:`_near_mask` 0 leaves). Returns whether any point was inside
    (see _signed_zero_fixup)."""
    if _near_mask(x, y, cen, oc, os, shape, 0.0, flag) == 0:
        return False
    found = False
    for i in range(x.shape[0]):
        if not flag[i]:
            continue
        inside = False
        for k in range(cen.shape[0]):
            inside |= _frame(x[i], y[i], cen[k, 0], cen[k, 1], oc[k], os[k], shape)[7] < 0.0
        flag[i] = inside
        if inside:
            x[i], y[i] = _project_point(x[i], y[i], cen, oc, os, shape)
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
def surface_distance(points, centers, ocos, osin, shape):
    """numpy_oracle.surface_distance: (B, P, C) signed distances."""
    nb, npt, ncen = points.shape[0], points.shape[1], centers.shape[1]
    out = np.empty((nb, npt, ncen))
    for b in range(nb):
        for p in range(npt):
            for k in range(ncen):
                out[b, p, k] = _frame(
                    points[b, p, 0], points[b, p, 1], centers[b, k, 0], centers[b, k, 1], ocos[b, k], osin[b, k], shape
                )[7]
    return out


@njit(cache=True, error_model="numpy")
def signed_distance(points, centers, ocos, osin, shape):
    """numpy_oracle.signed_distance: sd (B, P, C) and grad (B, P, C, 2)."""
    nb, npt, ncen = points.shape[0], points.shape[1], centers.shape[1]
    sd_out = np.empty((nb, npt, ncen))
    grad = np.empty((nb, npt, ncen, 2))
    for b in range(nb):
        for p in range(npt):
            for k in range(ncen):
                c = ocos[b, k]
                s = osin[b, k]
                lx, ly, qx, qy, ox, oy, outer, sd = _frame(
                    points[b, p, 0], points[b, p, 1], centers[b, k, 0], centers[b, k, 1], c, s, shape
                )
                gx, gy = _gradient(lx, ly, qx, qy, ox, oy, outer, c, s)
                sd_out[b, p, k] = sd
                grad[b, p, k, 0] = gx
                grad[b, p, k, 1] = gy
    return sd_out, grad


@njit(cache=True, error_model="numpy")
def obstacle_force(points, centers, ocos, osin, shape, force):
    """numpy_oracle.obstacle_force: (B, P, 2)."""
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
        _force_soa(x, y, centers[b], ocos[b], osin[b], shape, force, fx, fy)
        for p in range(npt):
            out[b, p, 0] = fx[p]
            out[b, p, 1] = fy[p]
    return out


@njit(cache=True, error_model="numpy")
def project_outside(points, centers, ocos, osin, shape):
    """numpy_oracle.project_outside: (B, P, 2)."""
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
        found[b] = _project_soa(x, y, centers[b], ocos[b], osin[b], shape, flag[b])
        for p in range(npt):
            out[b, p, 0] = x[p]
            out[b, p, 1] = y[p]
    _signed_zero_fixup(out, flag, np.ones(nb, dtype=np.bool_), found)
    return out


@njit(cache=True, error_model="numpy")
def closest_obstacle(points, centers, ocos, osin, shape):
    """numpy_oracle.closest_obstacle without rng: best (B, P) int64 (first minimum) and ntied (B, P),
    the number of obstacles at exactly the minimal distance. The caller breaks ties
    (ntied > 1) with its rng exactly as numpy does (geometry.break_ties)."""
    nb, npt = points.shape[0], points.shape[1]
    best = np.zeros((nb, npt), dtype=np.int64)
    ntied = np.zeros((nb, npt), dtype=np.int64)
    for b in range(nb):
        for p in range(npt):
            k, t = _closest_point(points[b, p, 0], points[b, p, 1], centers[b], ocos[b], osin[b], shape)
            best[b, p] = k
            ntied[b, p] = t
    return best, ntied
