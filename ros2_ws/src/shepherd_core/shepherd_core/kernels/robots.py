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

The collision guard (``robots.guard``, :func:`guard_targets`): at a command step, before the
tracking, each driver passes w through the herders' barrier certificates
(:func:`~.guard.guard_body`, the same kernel) from the poses at the start of the step: its own
point is the one the tracking law moves, P_i = T_i + l d_i e_i (offset l, driving direction d_i),
its radius grown by l (the disc of radius r_T + l about P_i contains the body, as in the unicycle
herders' guard); the others are seen as their bodies, at their centres (what a mocap pose gives):
the other targets (radius r_T, responsibility 1/2: they run the same guard on the same poses)
and the herders (r_H, responsibility ``robots.guard_herders``; 0: no herder rows); predicted
velocities and allowances 0; bodies beyond the guard's range ignored; the box |w_x|, |w_y| <=
v_max. |P_i - X_j| >= r_T + l + r_j + margin keeps the centres r_T + r_j + margin apart. (The
herders' guard sees other unicycles at their forward points with grown radii too: for two robot
targets head-on at l = 0.5, r = 0.3 that keeps the centres 2.85 a.u. apart, 1.85 seen at their
centres, of lambda = 2.5.)

The per-episode state ``tstate`` = (yaw (M,) rad, command (M, 2) the held (v a.u./s, omega
rad/s), noise (M, 2) the held noise velocity a.u./s, direction (M,) +-1 each driver's
driving direction, phase (1,) int64 the step within the noise period), updated
in place.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from shepherd_core.kernels.guard import guard_body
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
def guard_targets(tx, ty, yaw, direction, h, r_h, r_t, nominal, robots):
    """Guard the nominal velocities ``nominal`` (M, 2) a.u./s of the robot targets in place (module
    doc): tx, ty (M,) a.u. and yaw (M,) rad their poses, direction (M,) +-1 their driving
    directions, h (N, 2) a.u. the herders' centres, r_h, r_t the radii (a.u.). Target i's rows:
    the targets j != i in index order, then the herders in index order."""
    m = tx.shape[0]
    n = h.shape[0] if robots.guard_herders > 0.0 else 0
    if m == 0:
        return
    k = m - 1 + n
    others = np.empty((k, 2))
    radii = np.empty(k)
    resp = np.empty(k)
    vel = np.zeros((k, 2))
    slack = np.zeros(k)
    for j in range(1, m):  # target 0's rows: targets 1..M-1, then the herders
        others[j - 1, 0], others[j - 1, 1] = tx[j], ty[j]
        radii[j - 1] = r_t
        resp[j - 1] = 0.5
    for j in range(n):
        others[m - 1 + j, 0], others[m - 1 + j, 1] = h[j, 0], h[j, 1]
        radii[m - 1 + j] = r_h
        resp[m - 1 + j] = robots.guard_herders
    p = np.empty(2)
    u = np.empty(2)
    for i in range(m):
        if i > 0:  # target i's rows: targets 0..i-1, then i+1..M-1 (row i-1 was target i)
            others[i - 1, 0], others[i - 1, 1] = tx[i - 1], ty[i - 1]
        ld = robots.offset * direction[i]
        p[0] = tx[i] + ld * math.cos(yaw[i])
        p[1] = ty[i] + ld * math.sin(yaw[i])
        u[0], u[1] = nominal[i, 0], nominal[i, 1]
        out = guard_body(p, u, others, radii, resp, vel, slack, r_t + robots.offset, robots.guard_settings)
        nominal[i, 0], nominal[i, 1] = out[0], out[1]


@njit(cache=True, error_model="numpy")
def hold_noise(noise, held_noise, robots):
    """A new noise velocity: held_noise (M, 2) a.u./s = ``robots.noise_scale`` x noise (M, 2), the
    standard normals of the draw (in place)."""
    for i in range(held_noise.shape[0]):
        held_noise[i, 0] = robots.noise_scale * noise[i, 0]
        held_noise[i, 1] = robots.noise_scale * noise[i, 1]


@njit(cache=True, error_model="numpy")
def command_targets(tx, ty, ax, ay, fx, fy, contact, yaw, held_noise, command, direction, robots, motion, herders):
    """The drivers' law at a command step, into command (M, 2) (v a.u./s, omega rad/s) and
    direction (M,) +-1 (in place): w = {beta a + f}_{v_T} + n tracked from the poses tx, ty (M,)
    a.u., yaw (M,) rad; ax, ay (M,) the herder repulsion sums, fx, fy (M,) F_o at the targets'
    positions and contact = (with bodies, cx (M,), cy (M,)) their contact repulsion
    (:func:`~.target_law.target_drift`), held_noise (M, 2) n a.u./s; herders = (centres (N, 2) a.u.,
    r_H, r_T a.u.): the bodies around the targets at the step's start, for the guard
    (:func:`guard_targets`, with ``robots.guard``)."""
    beta, vt = motion.beta, motion.target_speed
    w = np.empty((tx.shape[0], 2))
    for i in range(tx.shape[0]):
        w[i, 0] = _clip(beta * ax[i] + fx[i], vt)
        w[i, 1] = _clip(beta * ay[i] + fy[i], vt)
        if contact[0]:  # bodies: the contact repulsion, saturated on its own (kernels.bodies)
            w[i, 0] = w[i, 0] + _clip(contact[1][i], vt)
            w[i, 1] = w[i, 1] + _clip(contact[2][i], vt)
        w[i, 0] = w[i, 0] + held_noise[i, 0]
        w[i, 1] = w[i, 1] + held_noise[i, 1]
    if robots.guard:
        h, r_h, r_t = herders
        guard_targets(tx, ty, yaw, direction, h, r_h, r_t, w, robots)
    for i in range(tx.shape[0]):
        command[i, 0], command[i, 1], direction[i] = _track(w[i, 0], w[i, 1], yaw[i], direction[i], robots)


@njit(cache=True, error_model="numpy")
def _robot_targets(tx, ty, ax, ay, fx, fy, contact, noise, tstate, robots, motion, herders):
    """Step the robot targets of one episode in place: tx, ty (M,) a.u. (positions at the start of
    the step -> after the arc, before projection); ax, ay (M,) the herder repulsion sums and
    fx, fy (M,) F_o at the start positions and contact = (bodies, cx (M,), cy (M,)) the contact
    repulsion (see dynamics._step_episode); noise (M, 2) the step's
    standard normals (used at phase 0 only); tstate and robots as in the module doc; herders =
    (centres (N, 2) a.u., r_H, r_T a.u.) for the guard."""
    yaw, command, held_noise, direction, phase = tstate
    if phase[0] == 0:
        hold_noise(noise, held_noise, robots)
    if phase[0] % robots.period == 0:
        command_targets(tx, ty, ax, ay, fx, fy, contact, yaw, held_noise, command, direction, robots, motion, herders)
    for i in range(tx.shape[0]):
        v = _clip(command[i, 0], robots.v_max)
        w = _clip(command[i, 1], robots.omega_max)
        tx[i], ty[i], yaw[i] = _arc(tx[i], ty[i], yaw[i], v, w, robots.dt)
    phase[0] = (phase[0] + 1) % robots.noise_period
