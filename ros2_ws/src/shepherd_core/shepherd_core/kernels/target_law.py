"""The target law's inputs and the robot targets' drivers outside the physics step.

:func:`target_drift` is the part of eq. 6 that acts on the targets at given positions: the herder
repulsion sums sum_j (lambda - |d_j|) d_j / |d_j| over the herders within lambda, and F_o(T) of
the obstacles inflated by the target radius plus the bodies' contact repulsion
(:mod:`.bodies`). The physics step (:func:`.dynamics._step_episode`) calls it for point and
robot targets alike.

:func:`target_commands` is one command step of the robot targets' drivers (:mod:`.robots`) on
its own: what a driver node (``ros2 run shepherd_sim target_driver``) sends real robots, from
the same functions the physics step runs, so the two give the same (v, omega) bit for bit on
the same inputs. Shapes: herders h (N, 2), targets t (M, 2) a.u., headings yaw (M,) rad,
obstacles cen (C, 2), oc / os (C,) (cos / sin of their yaw), one episode.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from shepherd_core.kernels.bodies import contact_soa, has_bodies, inflated
from shepherd_core.kernels.geometry import _force_soa
from shepherd_core.kernels.grid import LIMIT, MARGIN, build, finite
from shepherd_core.kernels.robots import command_targets, hold_noise


GRID_PAIRS = 4096
"""Herder-target pairs (N * M) from which the repulsion bins the targets (kernels.grid): below it
the full loop is as fast (bench/grid_kernels.py)."""


@njit(cache=True, error_model="numpy")
def _gain(d2, lam):
    """(lambda - |d|) / |d| of a target-herder offset d = T - H with d2 = fl(dx * dx + dy * dy);
    0 outside lambda or at d = 0 (a coincident herder adds nothing)."""
    dist = math.sqrt(d2)
    ok = (dist <= lam) & (dist > 0.0)
    g = (lam - dist) / (dist if dist > 0.0 else 1.0)
    return g if ok else 0.0


@njit(cache=True, error_model="numpy", inline="always")
def _repulsion_all(h, tx, ty, lam, ax, ay):
    """ax, ay (M,) += sum_j gain * (T - H_j) over every herder j in order (numpy's sequential sum).

    Per herder a branch-free pass marks the targets within reach; the gain (a sqrt and a division)
    is taken for those only. The others' terms are 0 * d with d finite, +-0.0, which leave a sum that
    starts at +0.0 as it is (see :func:`_repulsion_grid`); a NaN or infinite offset keeps its term."""
    reach2 = lam * lam * (1.0 + MARGIN)
    m = tx.shape[0]
    near = np.empty(m, dtype=np.bool_)
    for j in range(h.shape[0]):
        hjx = h[j, 0]
        hjy = h[j, 1]
        count = 0
        for i in range(m):
            dx = tx[i] - hjx
            dy = ty[i] - hjy
            d2 = dx * dx + dy * dy
            keep = not ((d2 > reach2) & (d2 < np.inf))
            near[i] = keep
            count += keep
        if count == 0:
            continue
        for i in range(m):
            if near[i]:
                dx = tx[i] - hjx
                dy = ty[i] - hjy
                g = _gain(dx * dx + dy * dy, lam)
                ax[i] += g * dx
                ay[i] += g * dy


@njit(cache=True, error_model="numpy")
def _repulsion_grid(h, tx, ty, lam, ax, ay):
    """:func:`_repulsion_all` over the targets binned in cells of side lambda * (1 + 1e-2): a herder
    only meets the targets of the 3 x 3 cells around its own, the rest lie beyond lambda. The
    terms it skips are 0 * d = +-0.0, which leave a sum that starts at +0.0 as it is, and each
    target's terms still arrive in herder order: the same bits (finite coordinates only).
    The targets are copied in cell order, so the 3 cells of a row are one contiguous run, and
    their sums are kept in that order too, then written back by target."""
    x0, y0, side, gx, gy, start, order = build(tx, ty, lam * 1.01, 4 * tx.shape[0] + 16)
    m = order.shape[0]
    sx, sy, sax, say = np.empty(m), np.empty(m), np.zeros(m), np.zeros(m)
    for k in range(m):
        sx[k] = tx[order[k]]
        sy[k] = ty[order[k]]
    # a pair with fl(|d|^2) above reach2 is beyond lambda after the sqrt too (sqrt is monotone and
    # correctly rounded): its term is 0 * d, skipped without the sqrt and the division
    reach2 = lam * lam * (1.0 + MARGIN)
    for j in range(h.shape[0]):
        hjx = h[j, 0]
        hjy = h[j, 1]
        fx = math.floor((hjx - x0) / side)
        fy = math.floor((hjy - y0) / side)
        if fx < -1.0 or fx > gx or fy < -1.0 or fy > gy:
            continue
        cx0, cx1 = max(int(fx) - 1, 0), min(int(fx) + 1, gx - 1)
        cy0, cy1 = max(int(fy) - 1, 0), min(int(fy) + 1, gy - 1)
        for cy in range(cy0, cy1 + 1):
            for k in range(start[cx0 + gx * cy], start[cx1 + gx * cy + 1]):
                dx = sx[k] - hjx
                dy = sy[k] - hjy
                d2 = dx * dx + dy * dy
                if d2 <= reach2:
                    g = _gain(d2, lam)
                    sax[k] += g * dx
                    say[k] += g * dy
    for k in range(m):
        ax[order[k]] = sax[k]
        ay[order[k]] = say[k]


@njit(cache=True, error_model="numpy", inline="always")
def herder_repulsion(h, tx, ty, lam, ax, ay):
    """ax, ay (M,) = the herder repulsion sums at the targets tx, ty (M,) a.u. of the herders h (N, 2),
    lambda ``lam`` a.u.: :func:`_repulsion_grid` for large swarms with finite positions, else
    :func:`_repulsion_all` (the same bits)."""
    for i in range(tx.shape[0]):
        ax[i] = 0.0
        ay[i] = 0.0
    big = h.shape[0] * tx.shape[0] >= GRID_PAIRS and 0.0 < lam < LIMIT
    if big and finite(tx, ty) and finite(h[:, 0], h[:, 1]):
        _repulsion_grid(h, tx, ty, lam, ax, ay)
    else:
        _repulsion_all(h, tx, ty, lam, ax, ay)


@njit(cache=True, error_model="numpy", inline="always")
def target_drift(h, tx, ty, cen, oc, os, lam, shape_t, force, bodies, ax, ay, fx, fy, cx, cy):
    """Into ax, ay (M,) the herder repulsion sums at targets tx, ty (M,) a.u. (numpy's sequential
    sum over the herders h (N, 2), 0.0 + ...; a coincident herder adds nothing) and into fx, fy
    (M,) F_o(T) of the obstacles (``shape_t`` already inflated by the target radius; no obstacle:
    zeros), and with bodies into cx, cy (M,) the contact repulsion of ``bodies`` (saturated apart by
    the callers; untouched without bodies); lam the interaction radius lambda, a.u. Returns whether
    there are bodies (cx, cy written)."""
    herder_repulsion(h, tx, ty, lam, ax, ay)
    if cen.shape[0] > 0:
        _force_soa(tx, ty, cen, oc, os, shape_t, force, fx, fy)
    else:
        fx[:] = 0.0
        fy[:] = 0.0
    contact = has_bodies(bodies)
    if contact:
        cx[:] = 0.0
        cy[:] = 0.0
        contact_soa(tx, ty, h, bodies, cx, cy)
    return contact


@njit(cache=True, error_model="numpy")
def target_commands(
    h, t, yaw, cen, oc, os, noise, refresh, held_noise, direction, motion, force, shape, bodies, robots
):
    """One command step of M robot targets' drivers: (M, 2) (v a.u./s, omega rad/s of the policy's
    time). ``noise`` (M, 2) standard normals, taken as the new held noise velocity held_noise
    (M, 2) a.u./s where ``refresh`` (the physics step's phase 0); direction (M,) +-1 each driver's
    driving direction; both updated in place. The records as in :func:`.dynamics.step` (the
    obstacles inflated by the target radius here, as there)."""
    m = t.shape[0]
    tx = np.empty(m)
    ty = np.empty(m)
    for i in range(m):
        tx[i] = t[i, 0]
        ty[i] = t[i, 1]
    ax, ay, fx, fy, cx, cy = np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    shape_t = inflated(shape, bodies.target_radius)
    lam = motion.interaction_radius
    contact = target_drift(h, tx, ty, cen, oc, os, lam, shape_t, force, bodies, ax, ay, fx, fy, cx, cy)
    if refresh:
        hold_noise(noise, held_noise, robots)
    command = np.zeros((m, 2))
    herders = (h, bodies.herder_radius, bodies.target_radius)
    command_targets(
        tx, ty, ax, ay, fx, fy, (contact, cx, cy), yaw, held_noise, command, direction, robots, motion, herders
    )
    return command
