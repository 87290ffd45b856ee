"""One Euler-Maruyama step of herders and targets (eqs. 3, 6) with the obstacle force and projection.

``motion`` a :class:`~.records.Motion`, ``force`` a :class:`~.records.Force`, ``shape`` a
:class:`~.records.Shape`, ``drive`` a :class:`~.records.Drive` (holonomic or unicycle herders);
``yaw`` (B, N) the herders' headings, rad; ``bodies`` a :class:`~.records.Bodies` (radii 0: points,
nothing of kernels.bodies runs). Robot targets
(``target_model: unicycle_robots``): ``tstate`` = (target yaw (B, M) rad, held commands (B, M, 2),
noise velocities (B, M, 2), driving directions (B, M), command phase (B,) int64) updated in
place, and a :class:`~.records.Robots` (kernels.robots; disabled: the paper's points, the state
untouched).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from shepherd_core.kernels.bodies import inflated
from shepherd_core.kernels.geometry import _force_soa, _project_soa, _signed_zero_fixup
from shepherd_core.kernels.numeric import _clip
from shepherd_core.kernels.robots import _robot_targets
from shepherd_core.kernels.target_law import target_drift
from shepherd_core.kernels.unicycle import _drive_soa


@njit(cache=True, error_model="numpy", inline="always")
def _wall_soa(x, y, half_width):
    """Clip points (x (K,), y (K,)) in place to the square [-half_width, half_width]^2: the arena's walls."""
    for i in range(x.shape[0]):
        x[i] = _clip(x[i], half_width)
        y[i] = _clip(y[i], half_width)


@njit(cache=True, error_model="numpy", inline="always")
def _step_episode(
    h, t, u, cen, oc, os, noise, motion, force, shape, out_h, out_t, flag_h, flag_t, work, pose, tpose, bodies
):
    """numpy_oracle.step for one episode into out_h (N, 2), out_t (M, 2). Structure-of-arrays
    loops over points (vectorised by LLVM), reductions over herders / obstacles in order.
    flag_h (N,), flag_t (M,): projected points; returns (any herder, any target) projected.
    pose = (yaw (N,), out_yaw (N,), drive): holonomic herders (drive.unicycle False) keep their
    yaw; unicycles take u = (v, omega) and step exactly (kernels.unicycle), with no F_o.
    With walls (motion.arena_half_width a > 0) every agent ends the step clipped into the square
    [-a, a]^2, after the obstacle projection. tpose = (target yaw (M,), command (M, 2), noise
    (M, 2), direction (M,), phase (1,), robots): with robots.enabled the targets are unicycle
    robots (kernels.robots), their state updated in place.
    Bodies (kernels.bodies): each kind's obstacles (walls included) are inflated by its radius, and
    the targets' contact repulsion F_c, saturated at v_T on its own, is added to their drift."""
    beta, diffusion, lam, vh, vt, dt, arena = motion
    shape_h = inflated(shape, bodies.herder_radius)
    shape_t = inflated(shape, bodies.target_radius)
    n = h.shape[0]
    m = t.shape[0]
    ncen = cen.shape[0]
    # scratch rows (work is (12, max(N, M)), reused across episodes: no allocation per episode)
    tx, ty, ax, ay, fx, fy = work[0, :m], work[1, :m], work[2, :m], work[3, :m], work[4, :m], work[5, :m]
    hx, hy, gx, gy = work[6, :n], work[7, :n], work[8, :n], work[9, :n]
    for i in range(m):
        tx[i] = t[i, 0]
        ty[i] = t[i, 1]
    cx, cy = work[10, :m], work[11, :m]
    contact = target_drift(h, tx, ty, cen, oc, os, lam, shape_t, force, bodies, ax, ay, fx, fy, cx, cy)
    robots = tpose[5]
    if robots.enabled:
        herders = (h, bodies.herder_radius, bodies.target_radius)
        _robot_targets(tx, ty, ax, ay, fx, fy, (contact, cx, cy), noise, tpose[:5], robots, motion, herders)
    elif contact:
        # bodies: {beta sum + F_o}_{v_T} + {F_c}_{v_T}: the contact is saturated on its own, so a
        # target pushed at v_T by the herders still gives way to a body it touches
        c_noise = math.sqrt(2.0 * diffusion * dt)
        for i in range(m):
            tx[i] = tx[i] + c_noise * noise[i, 0] + (_clip(beta * ax[i] + fx[i], vt) + _clip(cx[i], vt)) * dt
            ty[i] = ty[i] + c_noise * noise[i, 1] + (_clip(beta * ay[i] + fy[i], vt) + _clip(cy[i], vt)) * dt
    else:
        c_noise = math.sqrt(2.0 * diffusion * dt)
        for i in range(m):
            tx[i] = tx[i] + c_noise * noise[i, 0] + _clip(beta * ax[i] + fx[i], vt) * dt
            ty[i] = ty[i] + c_noise * noise[i, 1] + _clip(beta * ay[i] + fy[i], vt) * dt
    found_t = False
    found_h = False
    if ncen > 0:
        found_t = _project_soa(tx, ty, cen, oc, os, shape_t, flag_t)
    if arena > 0.0:
        _wall_soa(tx, ty, arena - bodies.target_radius)
    for i in range(m):
        out_t[i, 0] = tx[i]
        out_t[i, 1] = ty[i]
    for j in range(n):
        hx[j] = h[j, 0]
        hy[j] = h[j, 1]
    yaw, out_yaw, drive = pose
    if drive.unicycle:
        _drive_soa(hx, hy, yaw, u, drive, out_yaw)
    else:
        # herders: {u + F_o(H)}_{v_H}
        out_yaw[:] = yaw
        if ncen > 0:
            _force_soa(hx, hy, cen, oc, os, shape_h, force, gx, gy)
        else:
            gx[:] = 0.0
            gy[:] = 0.0
        for j in range(n):
            hx[j] = hx[j] + _clip(_clip(u[j, 0], vh) + gx[j], vh) * dt
            hy[j] = hy[j] + _clip(_clip(u[j, 1], vh) + gy[j], vh) * dt
    if ncen > 0:
        found_h = _project_soa(hx, hy, cen, oc, os, shape_h, flag_h)
    if arena > 0.0:
        _wall_soa(hx, hy, arena - bodies.herder_radius)
    for j in range(n):
        out_h[j, 0] = hx[j]
        out_h[j, 1] = hy[j]
    return found_h, found_t


@njit(cache=True, error_model="numpy")
def step_scratch(herders, targets):
    """Scratch of a batch step: projected-point flags (B, N), (B, M), per-episode found flags (B,)
    for herders and targets, and the per-episode work rows (B, 12, max(N, M)) (prange-safe)."""
    nb = herders.shape[0]
    flag_h = np.zeros(herders.shape[:2], dtype=np.bool_)
    flag_t = np.zeros(targets.shape[:2], dtype=np.bool_)
    found_h = np.zeros(nb, dtype=np.bool_)
    found_t = np.zeros(nb, dtype=np.bool_)
    return flag_h, flag_t, found_h, found_t, np.empty((nb, 12, max(herders.shape[1], targets.shape[1])))


@njit(cache=True, error_model="numpy")
def step(
    herders, targets, commands, centers, ocos, osin, noise, motion, force, shape, yaw, drive, tstate, robots, bodies
):
    """numpy_oracle.step: returns new herders (B, N, 2), new targets (B, M, 2) and the herders'
    new headings (B, N) (``yaw`` unchanged for holonomic herders; see _step_episode); robot
    targets' ``tstate`` (module doc) updated in place."""
    tyaw, tcmd, tnoise, tdir, tphase = tstate
    nb = herders.shape[0]
    out_h = np.empty(herders.shape)
    out_t = np.empty(targets.shape)
    out_yaw = np.empty(yaw.shape)
    flag_h, flag_t, found_h, found_t, work = step_scratch(herders, targets)
    for b in range(nb):
        found_h[b], found_t[b] = _step_episode(
            herders[b],
            targets[b],
            commands[b],
            centers[b],
            ocos[b],
            osin[b],
            noise[b],
            motion,
            force,
            shape,
            out_h[b],
            out_t[b],
            flag_h[b],
            flag_t[b],
            work[b],
            (yaw[b], out_yaw[b], drive),
            (tyaw[b], tcmd[b], tnoise[b], tdir[b], tphase[b : b + 1], robots),
            bodies,
        )
    all_eps = np.ones(nb, dtype=np.bool_)
    _signed_zero_fixup(out_h, flag_h, all_eps, found_h)
    _signed_zero_fixup(out_t, flag_t, all_eps, found_t)
    return out_h, out_t, out_yaw
