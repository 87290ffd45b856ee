"""Unicycle herders: the exact (arc) step of (x, y, theta) under constant (v, omega).

``drive`` a :class:`~.records.Drive`. A unicycle at (x, y) with heading theta (rad) driven for dt
by v (a.u./s, along the heading) and omega (rad/s), both held constant, moves along an arc: the
chord of length v dt sinc(omega dt / 2) in the direction theta + omega dt / 2, exactly (and
without the 1/omega of the textbook form, so omega = 0 needs no special case beyond sinc(0) = 1).
Inputs are saturated first: v to [-v_max, v_max], omega to [-omega_max, omega_max] (np.clip's
semantics, NaN passes). Headings are wrapped into [-pi, pi). math.cos / math.sin are glibc's
(the same as shepherd_core.portable_math), so the step has the same bits on every x86-64 CPU.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from shepherd_core.kernels.numeric import _clip

TWO_PI = 2.0 * math.pi


@njit(cache=True, error_model="numpy")
def wrap_angle(a):
    """a (rad) wrapped into [-pi, pi)."""
    return (a + math.pi) % TWO_PI - math.pi


@njit(cache=True, error_model="numpy")
def _arc(x, y, theta, v, omega, dt):
    """Exact step of one unicycle under constant (v, omega) for dt: (x', y', theta' wrapped)."""
    half = 0.5 * omega * dt
    sinc = math.sin(half) / half if half != 0.0 else 1.0
    chord = v * dt * sinc
    mid = theta + half
    return x + chord * math.cos(mid), y + chord * math.sin(mid), wrap_angle(theta + omega * dt)


@njit(cache=True, error_model="numpy")
def _drive_soa(hx, hy, yaw, u, drive, out_yaw):
    """Step the herders of one episode in place: hx, hy (N,) a.u., yaw (N,) rad -> out_yaw (N,);
    u (N, 2) = (v a.u./s, omega rad/s), saturated to the drive's limits."""
    for j in range(hx.shape[0]):
        v = _clip(u[j, 0], drive.v_max)
        w = _clip(u[j, 1], drive.omega_max)
        hx[j], hy[j], out_yaw[j] = _arc(hx[j], hy[j], yaw[j], v, w, drive.dt)


@njit(cache=True, error_model="numpy")
def unicycle_step(poses, commands, drive):
    """Free unicycles (no obstacles): poses (K, 3) = (x, y, theta), commands (K, 2) = (v, omega)
    -> new poses (K, 3), saturated and integrated exactly over drive.dt."""
    out = np.empty(poses.shape)
    for k in range(poses.shape[0]):
        v = _clip(commands[k, 0], drive.v_max)
        w = _clip(commands[k, 1], drive.omega_max)
        out[k, 0], out[k, 1], out[k, 2] = _arc(poses[k, 0], poses[k, 1], poses[k, 2], v, w, drive.dt)
    return out
