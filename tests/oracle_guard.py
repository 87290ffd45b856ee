"""Test oracle of the robot targets' collision guard: plain Python (scalar floats, math.sqrt and
the portable cos/sin), written from the method, not from the kernels.

:func:`qp_nearest` is the exact 2-D QP of shepherd_core.kernels.guard (the candidates in the same
order, the same arithmetic, so the bits match); :func:`guard_targets` builds each robot target's
certificates as kernels.robots documents them. Imported by numpy_oracle.step_robots.
"""

from __future__ import annotations

import math

import numpy as np

from shepherd_core import portable_math as pm

TOL = 1e-9


def _worst(rows, ux, uy):
    worst = -math.inf
    for ax, ay, b in rows:
        v = ax * ux + ay * uy - b
        if v > worst:
            worst = v
    return worst


def qp_nearest(ux0: float, uy0: float, rows: list[tuple[float, float, float]]) -> tuple[float, float]:
    """argmin |u - u0|^2 s.t. a . u <= b for rows (ax, ay, b) with unit normals; infeasible: the
    candidate (u0, projections, pairwise intersections) of least worst violation."""
    if _worst(rows, ux0, uy0) <= TOL:
        return ux0, uy0
    cands = []
    for ax, ay, b in rows:
        s = ax * ux0 + ay * uy0 - b
        if s > 0.0:
            cands.append((ux0 - s * ax, uy0 - s * ay))
    for k in range(len(rows)):
        for m in range(k + 1, len(rows)):
            (a1, c1, b1), (a2, c2, b2) = rows[k], rows[m]
            det = a1 * c2 - c1 * a2
            if abs(det) < 1e-12:
                continue
            cands.append(((b1 * c2 - c1 * b2) / det, (a1 * b2 - b1 * a2) / det))
    best, best_d = None, math.inf
    fall, fall_v = (ux0, uy0), _worst(rows, ux0, uy0)
    for cx, cy in cands:
        v = _worst(rows, cx, cy)
        if v <= TOL:
            d = (cx - ux0) ** 2 + (cy - uy0) ** 2
            if d < best_d:
                best, best_d = (cx, cy), d
        elif v < fall_v:
            fall, fall_v = (cx, cy), v
    return best if best is not None else fall


def certificate(dx: float, dy: float, reach: float, resp: float, gain: float):
    """The row of one other body at offset d = p - p_j (static, no allowance); None if coincident."""
    dist = math.sqrt(dx * dx + dy * dy)
    if dist <= 0.0:
        return None
    h = dx * dx + dy * dy - reach * reach
    return (-dx / dist, -dy / dist, (resp * gain * h - 2.0 * (dx * 0.0 + dy * 0.0) - 2.0 * dist * 0.0) / (2.0 * dist))


def guard_targets(w, targets, yaw, direction, herders, rec, r_h: float, r_t: float) -> np.ndarray:
    """The guarded nominal velocities (M, 2) of one episode's robot targets (kernels.robots): each
    target's tracked point (radius r_T + offset) kept from the other targets' and the herders'
    centres (radii r_T, r_H; responsibilities 1/2, ``rec.guard_herders``)."""
    s = rec.guard_settings
    m = targets.shape[0]
    offset = rec.offset
    bodies = [(j, targets[j], r_t, 0.5) for j in range(m)]  # (index, centre, radius, responsibility)
    if rec.guard_herders > 0.0:
        bodies += [(-1, herders[j], r_h, rec.guard_herders) for j in range(herders.shape[0])]
    out = np.array(w, dtype=float)
    for i in range(m):
        ld = offset * direction[i]
        px = targets[i, 0] + ld * float(pm.cos(yaw[i]))
        py = targets[i, 1] + ld * float(pm.sin(yaw[i]))
        rows = []
        for j, q, radius, resp in bodies:
            if j == i:
                continue
            dx, dy = px - float(q[0]), py - float(q[1])
            if dx * dx + dy * dy > s.sense_range * s.sense_range:
                continue
            row = certificate(dx, dy, (r_t + offset) + radius + s.margin, resp, s.gain)
            if row is not None:
                rows.append(row)
        if s.speed < math.inf:
            rows += [(1.0, 0.0, s.speed), (-1.0, 0.0, s.speed), (0.0, 1.0, s.speed), (0.0, -1.0, s.speed)]
        out[i] = qp_nearest(float(w[i, 0]), float(w[i, 1]), rows)
    return out
