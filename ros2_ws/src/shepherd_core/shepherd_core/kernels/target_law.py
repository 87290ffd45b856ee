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
from shepherd_core.kernels.robots import command_targets, hold_noise


@njit(cache=True, error_model="numpy")
def target_drift(h, tx, ty, cen, oc, os, lam, shape_t, force, bodies, ax, ay, fx, fy, cx, cy):
    """Into ax, ay (M,) the herder repulsion sums at targets tx, ty (M,) a.u. (numpy's sequential
    sum over the herders h (N, 2), 0.0 + ...; a coincident herder adds nothing) and into fx, fy
    (M,) F_o(T) of the obstacles (``shape_t`` already inflated by the target radius; no obstacle:
    zeros), and with bodies into cx, cy (M,) the contact repulsion of ``bodies`` (saturated apart by
    the callers; untouched without bodies); lam the interaction radius lambda, a.u. Returns whether
    there are bodies (cx, cy written)."""
    n = h.shape[0]
    m = tx.shape[0]
    for i in range(m):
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
