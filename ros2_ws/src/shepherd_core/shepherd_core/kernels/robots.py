"""Robot targets (``target_model: unicycle_robots``): unicycle targets driven by the target law.

``robots`` a :class:`~.records.Robots`. Each target is a unicycle (x, y, theta). Its driver runs
at the command rate: every ``robots.period`` steps (a command step) it takes the target law's
velocity w = {beta sum (lambda - d) d/|d| + F_o}_{v_T} + n (a.u./s; the deterministic part is
the point model's, n the noise velocity) and turns it into (v, omega) by the herders' point-offset
tracking law (:func:`_track`, the numba port of :func:`shepherd_core.unicycle.track` with
``law: point_offset``); between command steps (v, omega) is held (zero-order hold) and the
robot moves along the exact arc (:func:`~.unicycle._arc`). The noise velocity
n = ``robots.noise_scale`` x xi, xi the standard normal draw of the step, is drawn anew every
``robots.noise_period`` steps (a whole number of command periods; phase 0) and held in between.
The caller projects the new positions out of obstacles and onto the walls, as for every agent
(headings are kept). A command step is :func:`hold_noise` (at phase 0) and
:func:`command_targets`; :func:`~.target_law.target_commands` runs the same two outside the
physics step, for the driver node of real robot targets.

The per-episode state ``tstate`` = (yaw (M,) rad, command (M, 2) the held (v a.u./s, omega
rad/s), noise (M, 2) the held noise velocity a.u./s, direction (M,) +-1 each driver's
driving direction, phase (1,) int64 the step within the noise period), updated
in place.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from shepherd_core.kernels.numeric import _clip, _npmin
from shepherd_core.kernels.unicycle import _arc


@njit(cache=True, error_model="numpy")
def _headroom(x, limit):
    """min(1, limit / |x|) (1 where |x| <= limit or x is NaN): unicycle._headroom for a scalar."""
    ax = abs(x)
    return limit / ax if ax > limit else 1.0


@njit(cache=True, error_model="numpy")
def _track(ux, uy, theta, direction, robots):
    """unicycle.track (``point_offset``) of one robot: command (ux, uy) a.u./s, heading theta rad,
    driving direction +-1 -> (v a.u./s, omega rad/s, new direction), limited to v_max, omega_max."""
    c = math.cos(theta)
    s = math.sin(theta)
    along = ux * c + uy * s
    across = uy * c - ux * s
    sign = 1.0
    if robots.reverse:
        margin = robots.hysteresis * math.sqrt(along * along + across * across)
        if direction > 0.0:
            sign = -1.0 if along < -margin else 1.0
        else:
            sign = 1.0 if along > margin else -1.0
        direction = sign
    v = along
    omega = sign * across / robots.offset
    if robots.slow_on_turn:
        k = _npmin(_headroom(omega, robots.omega_max), _headroom(v, robots.v_max))
        v = v * k
        omega = omega * k
    return _clip(v, robots.v_max), _clip(omega, robots.omega_max), direction


@njit(cache=True, error_model="numpy")
def track(command, heading, direction, robots):
    """:func:`_track` over K robots: command (K, 2) a.u./s, heading (K,) rad, direction (K,) +-1
    (updated in place) -> (K, 2) (v, omega)."""
    out = np.empty(command.shape)
    for k in range(command.shape[0]):
        out[k, 0], out[k, 1], direction[k] = _track(command[k, 0], command[k, 1], heading[k], direction[k], robots)
    return out


@njit(cache=True, error_model="numpy")
def hold_noise(noise, held_noise, robots):
    """A new noise velocity: held_noise (M, 2) a.u./s = ``robots.noise_scale`` x noise (M, 2), the
    standard normals of the draw (in place)."""
    for i in range(held_noise.shape[0]):
        held_noise[i, 0] = robots.noise_scale * noise[i, 0]
        held_noise[i, 1] = robots.noise_scale * noise[i, 1]


@njit(cache=True, error_model="numpy")
def command_targets(tx, ty, ax, ay, fx, fy, yaw, held_noise, command, direction, robots, motion, herders):
    """The drivers' law at a command step, into command (M, 2) (v a.u./s, omega rad/s) and
    direction (M,) +-1 (in place): w = {beta a + f}_{v_T} + n tracked from the poses tx, ty (M,)
    a.u., yaw (M,) rad; ax, ay (M,) the herder repulsion sums, fx, fy (M,) F_o (+ contact) at the
    targets' positions (:func:`~.target_law.target_drift`), held_noise (M, 2) n a.u./s; herders =
    (centres (N, 2) a.u., r_H, r_T a.u.): the bodies around the targets at the step's start."""
    beta, vt = motion.beta, motion.target_speed
    w = np.empty((tx.shape[0], 2))
    for i in range(tx.shape[0]):
        w[i, 0] = _clip(beta * ax[i] + fx[i], vt) + held_noise[i, 0]
        w[i, 1] = _clip(beta * ay[i] + fy[i], vt) + held_noise[i, 1]
    for i in range(tx.shape[0]):
        command[i, 0], command[i, 1], direction[i] = _track(w[i, 0], w[i, 1], yaw[i], direction[i], robots)


@njit(cache=True, error_model="numpy")
def _robot_targets(tx, ty, ax, ay, fx, fy, noise, tstate, robots, motion, herders):
    """Step the robot targets of one episode in place: tx, ty (M,) a.u. (positions at the start of
    the step -> after the arc, before projection); ax, ay (M,) the herder repulsion sums and
    fx, fy (M,) F_o at the start positions (see dynamics._step_episode); noise (M, 2) the step's
    standard normals (used at phase 0 only); tstate and robots as in the module doc; herders =
    (centres (N, 2) a.u., r_H, r_T a.u.)."""
    yaw, command, held_noise, direction, phase = tstate
    if phase[0] == 0:
        hold_noise(noise, held_noise, robots)
    if phase[0] % robots.period == 0:
        command_targets(tx, ty, ax, ay, fx, fy, yaw, held_noise, command, direction, robots, motion, herders)
    for i in range(tx.shape[0]):
        v = _clip(command[i, 0], robots.v_max)
        w = _clip(command[i, 1], robots.omega_max)
        tx[i], ty[i], yaw[i] = _arc(tx[i], ty[i], yaw[i], v, w, robots.dt)
    phase[0] = (phase[0] + 1) % robots.noise_period
