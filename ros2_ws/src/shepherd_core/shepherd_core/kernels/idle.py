"""Idle rules' kernels: what a herder without an admissible target does.

``goal_rim`` (the paper): toward the goal boundary (:func:`idle_command`); ``follow``: behind
the nearest visible target outside the goal, sweeping when none is visible (:func:`follow_idle`).
The rules themselves (names, settings) are registered in :mod:`shepherd_core.idle_rules`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from shepherd_core.kernels.numeric import _npmin, wrap_pi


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
def outside_targets(targets, b, r_goal2, ox, oy, oi):
    """The targets of episode ``b`` outside the goal (|T|^2 > ``r_goal2``), in index order: their
    positions into ox, oy (M,) and indices into oi (M,) int64; returns their count (a branch-free
    compaction, once per episode for all its idle herders)."""
    k = 0
    for i in range(targets.shape[1]):
        tx, ty = targets[b, i, 0], targets[b, i, 1]
        ox[k], oy[k], oi[k] = tx, ty, i
        k += tx * tx + ty * ty > r_goal2
    return k


@njit(cache=True, error_model="numpy")
def nearest_visible(ox, oy, oi, count, hx, hy, sensing_radius, use_sensing, d):
    """The index oi[q] of the target nearest to the herder at (hx, hy) among the first ``count`` of
    ox, oy (:func:`outside_targets`) and, with ``use_sensing``, within ``sensing_radius``; the first
    on equal distance, -1 if none (a NaN distance never wins). d (M,) scratch: the distances,
    taken in one vectorised pass before the scan."""
    for q in range(count):
        dx, dy = ox[q] - hx, oy[q] - hy
        d[q] = math.sqrt(dx * dx + dy * dy)
    best, best_d = -1, np.inf
    for q in range(count):
        dq = d[q]
        take = (dq < best_d) & ~(use_sensing & (dq > sensing_radius))
        best = oi[q] if take else best
        best_d = dq if take else best_d
    return best


@njit(cache=True, error_model="numpy")
def follow_command(hx, hy, tx, ty, f, standoff, herder_speed, dt):
    """Command (a.u./s) of a herder at (hx, hy) with offset fraction f following the target at (tx, ty)."""
    dist = standoff * (1.0 + 0.25 * f)
    # The herder's bearing around the target now, and the one it wants (away from the
    # goal, turned by its own offset). Far from the wanted bearing it circles the target
    # (tangential motion plus a radial pull toward ``dist``), so it never cuts through
    # the target's lambda zone and pushes it outward on its way behind it.
    ox, oy = hx - tx, hy - ty
    dn = math.sqrt(ox * ox + oy * oy)
    want = math.atan2(ty, tx) + (f - 0.5) * (0.5 * math.pi)
    turn = wrap_pi(want - math.atan2(oy, ox))
    if abs(turn) < CIRCLE_UNTIL or not dn > 0:
        gx, gy = tx + dist * math.cos(want), ty + dist * math.sin(want)
        return _toward(hx, hy, gx, gy, herder_speed, dt)
    rx, ry = ox / dn, oy / dn
    side = 1.0 if turn > 0 else -1.0
    vx, vy = -ry * side + (dist - dn) * rx, rx * side + (dist - dn) * ry
    norm = math.sqrt(vx * vx + vy * vy)
    return vx / norm * herder_speed, vy / norm * herder_speed


@njit(cache=True, error_model="numpy")
def sweep_command(hx, hy, t, f, follow, sensing_radius, herder_speed):
    """``follow``'s sweep (a.u./s) at time t (s) of a herder at (hx, hy) with offset fraction f:
    counter-clockwise about the goal at v_H, toward a radius breathing between sweep_min and
    sweep_max (``follow``: a :class:`FollowSettings`) with period sweep_period at phase f."""
    sweep_period, sweep_min, sweep_max = follow.sweep_period, follow.sweep_min, follow.sweep_max
    r = math.sqrt(hx * hx + hy * hy)
    ex, ey = (hx / r, hy / r) if r > 0 else (1.0, 0.0)
    phase = 0.5 - 0.5 * math.cos(2.0 * math.pi * (t / sweep_period + f))
    k = (sweep_min + (sweep_max - sweep_min) * phase - r) / max(sensing_radius, 1.0)
    vx, vy = -ey + k * ex, ex + k * ey
    norm = math.sqrt(vx * vx + vy * vy)
    return vx / norm * herder_speed, vy / norm * herder_speed


@njit(cache=True, error_model="numpy")
def follow_idle(herders, targets, idle, t, out, sensing, motion, follow):
    """The ``follow`` idle rule (config/herding.yaml), written into ``out`` (B, N, 2) a.u./s for
    the herders marked in ``idle`` (B, N) bool; other rows are left as they are.

    An idle herder j heads for a point behind the nearest target it sees outside the goal: at
    ``standoff * (1 + f/4)`` from it, on the side away from the goal, turned by (f - 1/2) * 90 deg,
    f = frac(j * GOLDEN), so that followers neither coincide nor tie for the target; it gets there
    by circling the target at that distance (until its bearing is within CIRCLE_UNTIL rad of the
    wanted one), never through it (:func:`follow_command`). Seeing
    none (only with ``use_sensing``), it sweeps: counter-clockwise about the goal at v_H, toward
    a radius that breathes between ``sweep_min`` and ``sweep_max`` with period ``sweep_period``
    s at its own phase f; t (B,) is each episode's time in s. ``follow`` = (standoff,
    sweep_period, sweep_min, sweep_max): a :class:`FollowSettings`.
    """
    goal_radius, sensing_radius, use_sensing = sensing
    herder_speed, dt = motion.herder_speed, motion.dt
    standoff = follow.standoff
    n_ep, n = herders.shape[0], herders.shape[1]
    r_goal2 = goal_radius * goal_radius
    m = targets.shape[1]
    ox, oy, oi, d = np.empty(m), np.empty(m), np.empty(m, dtype=np.int64), np.empty(m)
    for b in range(n_ep):
        count = -1  # this episode's targets outside the goal, listed at its first idle herder
        for j in range(n):
            if not idle[b, j]:
                continue
            if count < 0:
                count = outside_targets(targets, b, r_goal2, ox, oy, oi)
            hx, hy = herders[b, j, 0], herders[b, j, 1]
            f = (j * GOLDEN) % 1.0
            best = nearest_visible(ox, oy, oi, count, hx, hy, sensing_radius, use_sensing, d)
            if best >= 0:
                tx, ty = targets[b, best, 0], targets[b, best, 1]
                out[b, j, 0], out[b, j, 1] = follow_command(hx, hy, tx, ty, f, standoff, herder_speed, dt)
            elif use_sensing:
                out[b, j, 0], out[b, j, 1] = sweep_command(hx, hy, t[b], f, follow, sensing_radius, herder_speed)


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
