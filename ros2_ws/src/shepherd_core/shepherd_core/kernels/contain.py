"""The ``contain`` idle rule's kernels: a fence of idle herders just outside the goal rim.

Why a fence and not a ring beyond rho_G + lambda: targets diffuse (D = 0.1 a.u.^2/s), and a
target left alone inside the goal disc of radius rho_G = 5 leaves it after rho_G^2 / (8 D) = 31 s
on average (mean exit time of a uniform start), so a hold of 60 s with chi >= 0.99 needs a
drift that keeps them in, and the only drift is the herders' repulsion, beta (lambda - d) within
lambda. Herders parked at radius r_f = rho_G + fence_gap (< rho_G + lambda) reach into the goal.
Between two neighbours j, j+1 (angle 2 pi / N apart) the line that separates inward from outward
pushes is their chord, at r_f cos(pi / N) from the centre: it must lie outside the rim, and the
drift at the rim must beat the diffusion. With N = 10 and fence_gap 0.5 (r_f = 5.5): the chord at
5.23 > rho_G; at the rim between two herders d = 1.71, an inward drift of 2.4 a.u./s, rising from
0 at radius 3.4, a barrier U / D ~ 19 (e^-19: a target practically never crosses it by
diffusion); with fence_gap 1 (r_f = 6) the barrier is ~7.5 and targets poke out of the rim often
enough to cost some episodes their chi >= 0.99 (docs/hold.md). Fewer than ~8 herders
leave gaps at the rim (the repulsion's reach there spans about 2 x 30 degrees per herder).

Each idle herder j decides alone, from its own index and what it sees (no messages):
- its slot: angle 2 pi j / N on the circle of radius r_f (N: the team size, the rows of its
  commands; each herder knows its own index, as the ``follow`` rule uses it);
- a gate: a visible target outside the goal *beyond* the fence (|T| > r_f) would be pushed
  outward by a fence herder within lambda of it; the herder whose slot is within
  lambda + gate_clearance of the nearest such target moves along the circle, away from it, to
  that distance, so that the target's driver (the herder that selected it) brings it in;
- it gets to its slot along the circle (tangentially at v_H with a radial pull to r_f), never
  across the goal.
Which idle herders fence and which follow (:func:`fence_mask`, from :func:`sight`): a herder fences unless it sees
a target outside the goal farther than ``contain_radius`` from the goal centre (then the
``follow`` rule applies, as during gathering) or, with a sensing radius, sees no target at all
(``follow`` sweeps).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from shepherd_core.kernels.idle import _toward
from shepherd_core.kernels.numeric import wrap_pi

ARRIVE = 0.5  # a.u. of arc: closer than this to its slot a herder heads straight for it (slowing to stop)


SEES, OUTSIDE, FAR = 1, 2, 4
"""Bits of :func:`sight`: the herder sees a target; one outside the goal; one outside beyond ``contain_radius``."""


@njit(cache=True, error_model="numpy")
def sight(herders, targets, idle, sensing, contain_radius):
    """(B, N) int8 for the ``idle`` (B, N) herders (other rows 0): the bits SEES (it sees a
    target), OUTSIDE (one outside the goal) and FAR (one outside the goal farther than
    ``contain_radius`` a.u. from the goal centre). sensing = (rho_G, xi, limited)."""
    goal_radius, sensing_radius, limited = sensing
    n_ep, n = herders.shape[0], herders.shape[1]
    m = targets.shape[1]
    out = np.zeros((n_ep, n), dtype=np.int8)
    r_goal2, r_far2, xi2 = goal_radius * goal_radius, contain_radius * contain_radius, sensing_radius * sensing_radius
    for b in range(n_ep):
        for j in range(n):
            if not idle[b, j]:
                continue
            hx, hy = herders[b, j, 0], herders[b, j, 1]
            for i in range(m):
                tx, ty = targets[b, i, 0], targets[b, i, 1]
                dx, dy = tx - hx, ty - hy
                if limited and dx * dx + dy * dy > xi2:
                    continue
                out[b, j] |= SEES
                r2 = tx * tx + ty * ty
                if r2 > r_goal2:
                    out[b, j] |= OUTSIDE
                    if r2 > r_far2:
                        out[b, j] |= FAR
                        break
    return out


def fence_mask(herders, targets, idle, sensing, contain_radius):
    """(B, N) bool: the ``idle`` (B, N) herders that fence under ``contain``: they see a target and
    none outside the goal beyond ``contain_radius`` (see the module docstring)."""
    seen = sight(herders, targets, idle, sensing, contain_radius)
    return np.ascontiguousarray(idle & (seen & SEES != 0) & (seen & FAR == 0))


@njit(cache=True, error_model="numpy")
def fence_command(herders, targets, fence, out, sensing, motion, fence_radius, gate_distance):
    """Commands (a.u./s) into ``out`` (B, N, 2) of the herders marked in ``fence`` (B, N): to their
    slot on the circle of radius ``fence_radius`` (a.u.), gated at ``gate_distance`` (a.u.) from
    the nearest visible target beyond the fence; other rows untouched."""
    goal_radius, sensing_radius, limited = sensing
    herder_speed, dt = motion.herder_speed, motion.dt
    n_ep, n = herders.shape[0], herders.shape[1]
    m = targets.shape[1]
    rf2, xi2 = fence_radius * fence_radius, sensing_radius * sensing_radius
    two_pi = 2.0 * math.pi
    for b in range(n_ep):
        for j in range(n):
            if not fence[b, j]:
                continue
            hx, hy = herders[b, j, 0], herders[b, j, 1]
            slot = two_pi * j / n
            sx, sy = fence_radius * math.cos(slot), fence_radius * math.sin(slot)
            # the nearest visible target beyond the fence, measured from the slot
            best, best_d = -1, np.inf
            for i in range(m):
                tx, ty = targets[b, i, 0], targets[b, i, 1]
                if not tx * tx + ty * ty > rf2:
                    continue
                if limited and (tx - hx) * (tx - hx) + (ty - hy) * (ty - hy) > xi2:
                    continue
                d = math.sqrt((tx - sx) * (tx - sx) + (ty - sy) * (ty - sy))
                if d < best_d:
                    best, best_d = i, d
            if best >= 0 and best_d < gate_distance:
                tx, ty = targets[b, best, 0], targets[b, best, 1]
                rt = math.sqrt(tx * tx + ty * ty)
                c = (rf2 + rt * rt - gate_distance * gate_distance) / (2.0 * fence_radius * rt)
                if c < 1.0:
                    alpha = math.acos(max(c, -1.0))
                    phi = math.atan2(ty, tx)
                    side = wrap_pi(slot - phi)
                    slot = phi + (alpha if side >= 0 else -alpha)
            # along the circle to the slot: tangential at v_H plus a pull to the radius; near it, straight
            r = math.sqrt(hx * hx + hy * hy)
            here = math.atan2(hy, hx)
            turn = wrap_pi(slot - here)
            if abs(turn) * fence_radius < ARRIVE or not r > 0:
                gx, gy = fence_radius * math.cos(slot), fence_radius * math.sin(slot)
                out[b, j, 0], out[b, j, 1] = _toward(hx, hy, gx, gy, herder_speed, dt)
            else:
                ex, ey = hx / r, hy / r
                side = 1.0 if turn > 0 else -1.0
                k = fence_radius - r
                vx, vy = -ey * side + k * ex, ex * side + k * ey
                norm = math.sqrt(vx * vx + vy * vy)
                out[b, j, 0], out[b, j, 1] = vx / norm * herder_speed, vy / norm * herder_speed
