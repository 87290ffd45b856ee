"""The collision guard: barrier certificates for single integrators, one exact 2-D QP per body.

Wang, Ames & Egerstedt (2017), the Robotarium's barrier certificates. For a body at p (a.u.) with
radius r and each other body j (position p_j, radius r_j) within ``settings.sense_range`` of it:

    h_j = |p - p_j|^2 - D_j^2,   D_j = r + r_j + margin   (a.u.^2, a.u.)

and the velocity u (a.u./s) must satisfy dh_j/dt >= -gamma h_j for what this body controls:

    -2 (p - p_j) . u <= a_j gamma h_j - 2 (p - p_j) . v_j - 2 |p - p_j| w_j

with a_j the responsibility (1/2 for a body that runs the same guard on the same poses: each
takes half of the pair's certificate, no messages; 1 for one that does not cooperate), v_j (a.u./s)
the other body's predicted velocity (zero for a cooperating herder, whose motion is in its own
half) and w_j (a.u./s) an allowance for its unmodelled speed toward this body. The guarded
velocity is the minimiser of |u - u_nom|^2 under these half-planes and the box |u_x|, |u_y| <=
``settings.speed`` (the command is never clipped afterwards), solved exactly: the optimum has at
most two active constraints in the plane, so it is the nearest feasible point among u_nom, the
projections onto each constraint line and the intersections of each pair of lines. Where the
constraints admit no velocity (a body already squeezed below D on two sides), the candidate of
least worst violation is taken. Deterministic (ties: the first candidate in row order).

In discrete time with step dt and gamma dt <= 1 the certificate holds step for step for a static
other body and for a cooperating pair: h(t + dt) = h + 2 d . (u_i - u_j) dt + |u_i - u_j|^2 dt^2
>= (1 - gamma dt) h.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from shepherd_core.kernels.geometry import _force_term, _frame, _gradient
from shepherd_core.kernels.numeric import _clip

_FEASIBLE_TOL = 1e-9  # a.u./s: slack of the feasibility test (rows are normalised to unit normals)


@njit(cache=True, error_model="numpy")
def _worst(ax, ay, b, nrow, ux, uy):
    """max_k (a_k . u - b_k) over the first ``nrow`` rows (<= 0: feasible)."""
    worst = -np.inf
    for k in range(nrow):
        v = ax[k] * ux + ay[k] * uy - b[k]
        if v > worst:
            worst = v
    return worst


@njit(cache=True, error_model="numpy")
def qp2(ux0, uy0, ax, ay, b, nrow):
    """argmin |u - u0|^2 s.t. a_k . u <= b_k (k < nrow; rows with unit normals a_k): exact.

    Returns (ux, uy). Candidates in order: u0, each row's projection, each pair's intersection;
    the nearest feasible one wins; with none feasible, the one of least worst violation."""
    if _worst(ax, ay, b, nrow, ux0, uy0) <= _FEASIBLE_TOL:
        return ux0, uy0
    best_x, best_y, best_d = ux0, uy0, np.inf
    fall_x, fall_y, fall_v = ux0, uy0, _worst(ax, ay, b, nrow, ux0, uy0)
    for k in range(nrow):
        s = ax[k] * ux0 + ay[k] * uy0 - b[k]
        if s <= 0.0:
            continue  # u0 satisfies row k: its projection is u0 itself
        cx, cy = ux0 - s * ax[k], uy0 - s * ay[k]
        v = _worst(ax, ay, b, nrow, cx, cy)
        if v <= _FEASIBLE_TOL:
            d = (cx - ux0) ** 2 + (cy - uy0) ** 2
            if d < best_d:
                best_x, best_y, best_d = cx, cy, d
        elif v < fall_v:
            fall_x, fall_y, fall_v = cx, cy, v
    for k in range(nrow):
        for m in range(k + 1, nrow):
            det = ax[k] * ay[m] - ay[k] * ax[m]
            if abs(det) < 1e-12:
                continue
            cx = (b[k] * ay[m] - ay[k] * b[m]) / det
            cy = (ax[k] * b[m] - b[k] * ax[m]) / det
            v = _worst(ax, ay, b, nrow, cx, cy)
            if v <= _FEASIBLE_TOL:
                d = (cx - ux0) ** 2 + (cy - uy0) ** 2
                if d < best_d:
                    best_x, best_y, best_d = cx, cy, d
            elif v < fall_v:
                fall_x, fall_y, fall_v = cx, cy, v
    if best_d < np.inf:
        return best_x, best_y
    return fall_x, fall_y


@njit(cache=True, error_model="numpy")
def _add_row(ax, ay, b, nrow, dx, dy, h, resp, vx, vy, slack, gain):
    """Append the certificate of one other body (d = p - p_j, h_j, a_j, v_j, w_j), normalised."""
    dist = math.sqrt(dx * dx + dy * dy)
    if dist <= 0.0:
        return nrow  # coincident centres: no direction to keep apart (the box alone applies)
    ax[nrow] = -dx / dist
    ay[nrow] = -dy / dist
    b[nrow] = (resp * gain * h - 2.0 * (dx * vx + dy * vy) - 2.0 * dist * slack) / (2.0 * dist)
    return nrow + 1


@njit(cache=True, error_model="numpy")
def _add_surface(ax, ay, b, nrow, gx, gy, h, gain):
    """Append the certificate of a static surface: h (a.u.) the gap beyond the kept distance, (gx, gy)
    its outward unit normal; dh/dt = g . u >= -gain h."""
    ax[nrow] = -gx
    ay[nrow] = -gy
    b[nrow] = gain * h
    return nrow + 1


@njit(cache=True, error_model="numpy")
def _add_box(ax, ay, b, nrow, speed):
    """Append |u_x|, |u_y| <= speed (nothing where speed is inf)."""
    if not speed < np.inf:
        return nrow
    for k in range(4):
        ax[nrow] = 1.0 if k == 0 else -1.0 if k == 1 else 0.0
        ay[nrow] = 1.0 if k == 2 else -1.0 if k == 3 else 0.0
        b[nrow] = speed
        nrow += 1
    return nrow


@njit(cache=True, error_model="numpy")
def guard_body(p, u_nom, others, radii, resp, vel, slack, radius, settings):
    """The guarded velocity (2,) a.u./s of one body: the per-body kernel (herders, robot targets).

    p (2,) a.u. its position, u_nom (2,) a.u./s its nominal velocity, radius its radius (a.u.);
    others (K, 2) a.u. the bodies it senses, radii (K,) a.u., resp (K,) the responsibilities a_j
    (1/2 cooperating, 1 not), vel (K, 2) a.u./s their predicted velocities, slack (K,) a.u./s the
    allowances w_j; settings a :class:`~.records.GuardSettings`. Bodies beyond
    ``settings.sense_range`` (centre distance) are ignored; with none in range and u_nom inside the
    box, u_nom is returned unchanged."""
    k_max = others.shape[0] + 4
    ax, ay, b = np.empty(k_max), np.empty(k_max), np.empty(k_max)
    nrow = 0
    for j in range(others.shape[0]):
        dx, dy = p[0] - others[j, 0], p[1] - others[j, 1]
        if dx * dx + dy * dy > settings.sense_range * settings.sense_range:
            continue
        reach = radius + radii[j] + settings.margin
        h = dx * dx + dy * dy - reach * reach
        nrow = _add_row(ax, ay, b, nrow, dx, dy, h, resp[j], vel[j, 0], vel[j, 1], slack[j], settings.gain)
    nrow = _add_box(ax, ay, b, nrow, settings.speed)
    out = np.empty(2)
    out[0], out[1] = qp2(u_nom[0], u_nom[1], ax, ay, b, nrow)
    return out


@njit(cache=True, error_model="numpy")
def _obstacle_force(px, py, world):
    """F_o at one point (a.u./s): 0.0 + the obstacles' terms in order (kernels.geometry._force_soa's
    sum); ``world`` = (centers (C, 2), cos (C,), sin (C,), shape, force); C = 0: (0.0, 0.0)."""
    cen, oc, os, shape, force = world
    inv_d = 1.0 / force.activation
    fx = 0.0
    fy = 0.0
    for k in range(cen.shape[0]):
        tx, ty = _force_term(px, py, cen[k, 0], cen[k, 1], oc[k], os[k], shape, force, inv_d)
        fx += tx
        fy += ty
    return fx, fy


@njit(cache=True, error_model="numpy")
def _target_drift(tx, ty, repel, n, motion, world):
    """The deterministic target velocity of eq. 3 from the herders ``repel`` (N, 2) (the first n)
    and the obstacles ``world`` (see :func:`_obstacle_force`, the shape inflated by r_T):
    clip(beta sum_k (lambda - |T - H_k|) (T - H_k) / |T - H_k| + F_o(T), v_T) per axis (not the
    contact repulsion)."""
    ax = 0.0
    ay = 0.0
    for k in range(n):
        dx, dy = tx - repel[k, 0], ty - repel[k, 1]
        dist = math.sqrt(dx * dx + dy * dy)
        if dist <= motion.interaction_radius and dist > 0.0:
            g = (motion.interaction_radius - dist) / dist
            ax += g * dx
            ay += g * dy
    fx, fy = _obstacle_force(tx, ty, world)
    return _clip(motion.beta * ax + fx, motion.target_speed), _clip(motion.beta * ay + fy, motion.target_speed)


@njit(cache=True, error_model="numpy")
def guard_herders(own, points, repel, targets, commands, guarded, active, radii, sensing, motion, settings, world):
    """Guard the commands (B, N, 2) a.u./s in place of the herders marked in ``guarded`` (B, N).

    own (B, N, 2) a.u.: each herder's guard point, the point its command moves (its centre; a
    unicycle's tracked point); points (B, N, 2) a.u.: where each herder sees the others' guard
    points (the same for holonomic herders; a unicycle's forward offset point, from its pose);
    repel (B, N, 2) a.u.: where the herders repel targets (their centres); targets (B, M, 2);
    active (B, N): herders running this guard (an inactive one stands still: responsibility 1);
    radii = (herder radius, target radius) a.u. (the herder's grown by a unicycle's offset);
    sensing a :class:`~.records.Sensing` (a herder senses bodies within xi when limited);
    motion a :class:`~.records.Motion` (the targets' predicted drift); settings a GuardSettings;
    world = (centers (B, C, 2), cos (B, C), sin (B, C), shape (inflated by r_T), force): the
    obstacles, whose force F_o(T) is in a target's predicted drift (C = 0: none), and which every
    herder keeps r_H + margin from (h = signed distance - r_H - margin, a static surface; for
    obstacles whose surface is within ``settings.sense_range``).
    Each herder reads only the poses it senses: decentralized, no messages."""
    nb, n = points.shape[0], points.shape[1]
    m = targets.shape[1]
    r_h, r_t = radii
    xi2 = sensing.radius * sensing.radius
    rng2 = settings.sense_range * settings.sense_range
    cen, oc, os, shape, force = world
    k_max = n + m + cen.shape[1] + 4
    ax, ay, b = np.empty(k_max), np.empty(k_max), np.empty(k_max)
    seen_pos = np.empty((n, 2))  # the herders this one senses, for the targets' drift
    for e in range(nb):
        obstacles = (cen[e], oc[e], os[e], shape, force)
        for i in range(n):
            if not guarded[e, i]:
                continue
            px, py = own[e, i, 0], own[e, i, 1]
            nrow = 0
            ns = 0
            for k in range(n):
                dx, dy = repel[e, i, 0] - repel[e, k, 0], repel[e, i, 1] - repel[e, k, 1]
                if k == i or not sensing.limited or dx * dx + dy * dy <= xi2:
                    seen_pos[ns, 0], seen_pos[ns, 1] = repel[e, k, 0], repel[e, k, 1]
                    ns += 1
                if k == i:
                    continue
                dx, dy = px - points[e, k, 0], py - points[e, k, 1]
                d2 = dx * dx + dy * dy
                if d2 > rng2 or (sensing.limited and d2 > xi2):
                    continue
                reach = r_h + r_h + settings.margin
                resp = 0.5 if active[e, k] else 1.0
                nrow = _add_row(ax, ay, b, nrow, dx, dy, d2 - reach * reach, resp, 0.0, 0.0, 0.0, settings.gain)
            for j in range(m):
                tx, ty = targets[e, j, 0], targets[e, j, 1]
                dx, dy = px - tx, py - ty
                d2 = dx * dx + dy * dy
                if d2 > rng2 or (sensing.limited and d2 > xi2):
                    continue
                vx, vy = _target_drift(tx, ty, seen_pos, ns, motion, obstacles)
                vx, vy = settings.target_drift * vx, settings.target_drift * vy
                reach = r_h + r_t + settings.margin
                nrow = _add_row(
                    ax, ay, b, nrow, dx, dy, d2 - reach * reach, 1.0, vx, vy, settings.target_slack, settings.gain
                )
            for c in range(cen.shape[1]):
                lx, ly, qx, qy, ox, oy, outer, sd = _frame(
                    px, py, cen[e, c, 0], cen[e, c, 1], oc[e, c], os[e, c], shape
                )
                if sd > settings.sense_range:
                    continue
                gx, gy = _gradient(lx, ly, qx, qy, ox, oy, outer, oc[e, c], os[e, c])
                # the shape is inflated by r_T: the herder's gap to the bare surface is sd + r_T
                nrow = _add_surface(ax, ay, b, nrow, gx, gy, sd + r_t - r_h - settings.margin, settings.gain)
            nrow = _add_box(ax, ay, b, nrow, settings.speed)
            if nrow == 0:
                continue
            commands[e, i, 0], commands[e, i, 1] = qp2(commands[e, i, 0], commands[e, i, 1], ax, ay, b, nrow)
