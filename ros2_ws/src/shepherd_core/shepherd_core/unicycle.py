"""A unicycle herder's drive: the holonomic command it is given, turned into (v, omega).

The driving policy, the vortex heuristic and the idle rules command a holonomic velocity u
(a.u./s). A unicycle herder (``Params.herder_model: unicycle``; state (x, y, theta), inputs
v a.u./s along its heading and omega rad/s) converts it with :func:`track`, the one copy of the
tracking law, called by the rollout (evaluator) and by the ROS herder node. The laws and their
settings (``config/unicycle.yaml``, :class:`~shepherd_core.params.TrackingConfig`):

* ``point_offset`` (near-identity / feedback linearisation): the point P = (x, y) + l e ahead of
  the axle, e = (cos theta, sin theta), n = (-sin theta, cos theta), moves at
  dP/dt = v e + l omega n; choosing v = u . e and omega = (u . n) / l makes dP/dt = u exactly
  until a limit saturates;
* ``heading``: omega = k * phi with phi the angle from the heading to u, v = |u| cos(phi);
* ``reverse``: where u points behind the axle (u . e < 0) the robot drives backwards, tracking
  the point behind it (e -> -e): it never turns by more than 90 deg;
* ``slow_on_turn``: where a limit would clip v or omega, both are scaled by one factor
  k = min(1, v_max / |v|, omega_max / |omega|): the robot keeps the commanded curvature omega / v
  and slows down to turn (with ``point_offset`` the tracked point moves along u, at k |u|).

Then v is clipped to [-v_max, v_max] and omega to [-omega_max, omega_max] (the world saturates
again: a command is never trusted). cos / sin / atan2 through :mod:`shepherd_core.portable_math`.
"""

from __future__ import annotations

import numpy as np

from shepherd_core import portable_math as pm
from shepherd_core.params import Params, TrackingConfig


def track(
    command: np.ndarray, heading: np.ndarray, tracking: TrackingConfig, v_max: float, omega_max: float
) -> np.ndarray:
    """(v, omega) of K unicycles given holonomic commands.

    command: (K, 2) a.u./s; heading: (K,) rad; tracking: the law and its settings; v_max a.u./s,
    omega_max rad/s: the robot's limits (``Params.unicycle_v_max``, ``Params.omega_max``).
    Returns (K, 2): column 0 v in [-v_max, v_max] a.u./s, column 1 omega in
    [-omega_max, omega_max] rad/s. Rows are independent; a zero command gives (0, 0).
    """
    u = np.asarray(command, dtype=float).reshape(-1, 2)
    theta = np.asarray(heading, dtype=float).reshape(-1)
    c, s = pm.cos(theta), pm.sin(theta)
    along = u[:, 0] * c + u[:, 1] * s  # u . e
    across = u[:, 1] * c - u[:, 0] * s  # u . n
    sign = np.where(along < 0.0, -1.0, 1.0) if tracking.reverse else np.ones_like(along)
    if tracking.law == "point_offset":
        v = along
        omega = sign * across / tracking.offset
    else:  # heading: the angle from the driving direction (sign * e) to u, in (-pi, pi]
        phi = pm.arctan2(sign * across, sign * along)
        v = np.sqrt(along * along + across * across) * pm.cos(phi) * sign
        omega = tracking.heading_gain * phi
    if tracking.slow_on_turn:  # one factor k <= 1 for both, the largest that meets both limits
        k = np.minimum(_headroom(omega, omega_max), _headroom(v, v_max))
        v, omega = v * k, omega * k
    out = np.empty((u.shape[0], 2))
    out[:, 0] = np.clip(v, -v_max, v_max)
    out[:, 1] = np.clip(omega, -omega_max, omega_max)
    return out


def _headroom(x: np.ndarray, limit: float) -> np.ndarray:
    """min(1, limit / |x|) element-wise (1 where x = 0)."""
    ax = np.abs(x)
    return np.where(ax > limit, limit / np.where(ax > limit, ax, 1.0), 1.0)


def drive_commands(commands: np.ndarray, yaw: np.ndarray, params: Params, tracking: TrackingConfig) -> np.ndarray:
    """:func:`track` over a batch: commands (B, N, 2) a.u./s, yaw (B, N) rad -> (B, N, 2) (v, omega)."""
    out = track(commands.reshape(-1, 2), yaw.reshape(-1), tracking, params.unicycle_v_max, params.omega_max)
    return out.reshape(commands.shape)


def offset_points(herders: np.ndarray, yaw: np.ndarray, offset: float) -> np.ndarray:
    """P = H + l e: herders (..., 2) a.u., yaw (...,) rad -> (..., 2) a.u."""
    out = np.array(herders, dtype=float)
    out[..., 0] += offset * pm.cos(yaw)
    out[..., 1] += offset * pm.sin(yaw)
    return out


def observed_positions(herders: np.ndarray, yaw: np.ndarray, tracking: TrackingConfig) -> np.ndarray:
    """What the herders' policy and selection see: herders (..., 2) a.u. with yaw (...,) rad ->
    the axle centres themselves (``observe: axle``) or the tracked points P = H + l e (``offset``)."""
    return herders if tracking.observe == "axle" else offset_points(herders, yaw, tracking.offset)
