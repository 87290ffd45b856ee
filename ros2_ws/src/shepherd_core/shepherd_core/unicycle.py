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
  the point behind it (e -> -e): it never turns by more than 90 deg. With
  ``reverse_hysteresis`` h > 0 each herder keeps its driving direction d = +-1 (``direction``,
  its own state) and flips it only where u . (d e) < -h |u|, so a command that swings about the
  robot's side does not make the tracked point jump between front and back;
* ``slow_on_turn``: where a limit would clip v or omega, both are scaled by one factor
  k = min(1, v_max / |v|, omega_max / |omega|): the robot keeps the commanded curvature omega / v
  and slows down to turn (with ``point_offset`` the tracked point moves along u, at k |u|).

Then v is clipped to [-v_max, v_max] and omega to [-omega_max, omega_max] (the world saturates
again: a command is never trusted). Before the law, ``command_limit`` (:func:`command_limit`)
says how the driving controller limited u to v_H: per axis (``box``, the paper's) or in norm
(``disc``, which keeps the direction the network gives; the policy kernel computes it).
cos / sin / atan2 through :mod:`shepherd_core.portable_math`.
"""

from __future__ import annotations

import numpy as np

from shepherd_core import portable_math as pm
from shepherd_core.params import Params, TrackingConfig


def track(
    command: np.ndarray,
    heading: np.ndarray,
    tracking: TrackingConfig,
    v_max: float,
    omega_max: float,
    direction: np.ndarray | None = None,
) -> np.ndarray:
    """(v, omega) of K unicycles given holonomic commands.

    command: (K, 2) a.u./s; heading: (K,) rad; tracking: the law and its settings; v_max a.u./s,
    omega_max rad/s: the robot's limits in the policy's time (``Params.unicycle_v_max``,
    ``Params.policy_omega_max``: k x the lab's ``omega_max`` under a time scale k);
    direction: (K,) float, each robot's driving direction (+1 forwards, -1 backwards), updated in
    place by ``reverse`` (None: every robot starts this call going forwards).
    Returns (K, 2): column 0 v in [-v_max, v_max] a.u./s, column 1 omega in
    [-omega_max, omega_max] rad/s. Rows are independent; a zero command gives (0, 0).
    """
    u = np.asarray(command, dtype=float).reshape(-1, 2)
    theta = np.asarray(heading, dtype=float).reshape(-1)
    c, s = pm.cos(theta), pm.sin(theta)
    along = u[:, 0] * c + u[:, 1] * s  # u . e
    across = u[:, 1] * c - u[:, 0] * s  # u . n
    sign = np.ones_like(along)
    if tracking.reverse:
        sign = driving_direction(along, np.sqrt(along * along + across * across), tracking, direction)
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


def driving_direction(
    along: np.ndarray, speed: np.ndarray, tracking: TrackingConfig, direction: np.ndarray | None = None
) -> np.ndarray:
    """The driving directions (K,) +-1 after commands with u . e = ``along`` (K,) and |u| = ``speed``
    (K,): a robot going forwards turns backwards where along < -h speed, one going backwards
    forwards where along > h speed (h = ``tracking.reverse_hysteresis``). ``direction`` (K,) is
    the previous one, updated in place (None: all forwards); h = 0 flips wherever along changes sign."""
    previous = np.ones_like(along) if direction is None else direction
    margin = tracking.reverse_hysteresis * speed
    new = np.where(previous > 0.0, np.where(along < -margin, -1.0, 1.0), np.where(along > margin, 1.0, -1.0))
    if direction is not None:
        direction[:] = new
    return new


def command_limit(params: Params, tracking: TrackingConfig | None) -> str:
    """How the driving controller limits its command: ``tracking.command_limit`` for unicycle
    herders, ``box`` (the paper's per-axis saturation) for holonomic ones."""
    return tracking.command_limit if params.unicycle and tracking is not None else "box"


def _headroom(x: np.ndarray, limit: float) -> np.ndarray:
    """min(1, limit / |x|) element-wise (1 where x = 0)."""
    ax = np.abs(x)
    return np.where(ax > limit, limit / np.where(ax > limit, ax, 1.0), 1.0)


def drive_commands(
    commands: np.ndarray,
    yaw: np.ndarray,
    params: Params,
    tracking: TrackingConfig,
    direction: np.ndarray | None = None,
) -> np.ndarray:
    """:func:`track` over a batch: commands (B, N, 2) a.u./s, yaw (B, N) rad -> (B, N, 2) (v a.u./s, omega rad/s),
    limited in the policy's time (omega to ``params.policy_omega_max``, k x the lab's omega_max);
    ``direction`` (B, N) the herders' driving directions, updated in place (see :func:`track`)."""
    flat = None if direction is None else direction.reshape(-1)
    out = track(
        commands.reshape(-1, 2), yaw.reshape(-1), tracking, params.unicycle_v_max, params.policy_omega_max, flat
    )
    if direction is not None and not np.shares_memory(flat, direction):
        direction[...] = flat.reshape(direction.shape)
    return out.reshape(commands.shape)


def offset_points(herders: np.ndarray, yaw: np.ndarray, offset: float | np.ndarray) -> np.ndarray:
    """P = H + l e: herders (..., 2) a.u., yaw (...,) rad, l a.u. (scalar or (...,)) -> (..., 2) a.u."""
    out = np.array(herders, dtype=float)
    out[..., 0] += offset * pm.cos(yaw)
    out[..., 1] += offset * pm.sin(yaw)
    return out


def observed_positions(herders: np.ndarray, yaw: np.ndarray, tracking: TrackingConfig) -> np.ndarray:
    """What the target selection (and a herder of every other) sees: herders (..., 2) a.u. with yaw
    (...,) rad -> the axle centres themselves (``observe: axle``) or the points ahead P = H + l e
    (``offset``): computable by anyone from the published poses."""
    return herders if tracking.observe == "axle" else offset_points(herders, yaw, tracking.offset)


def driving_points(
    herders: np.ndarray, yaw: np.ndarray, tracking: TrackingConfig, direction: np.ndarray | None
) -> np.ndarray:
    """Where each herder's driving policy sees itself, (..., 2) a.u.: :func:`observed_positions`,
    except that with ``observe: offset`` a herder driving backwards (``direction`` (...,) -1) sees
    the point it tracks, H - l e, behind the axle. ``direction`` None: all forwards."""
    if tracking.observe == "axle" or direction is None:
        return observed_positions(herders, yaw, tracking)
    return offset_points(herders, yaw, tracking.offset * np.asarray(direction, dtype=float))


def driving_headings(yaw: np.ndarray, direction: np.ndarray | None) -> np.ndarray:
    """The unit vectors d (..., 2) of the herders' driving directions: (cos yaw, sin yaw), reversed
    where ``direction`` (...,) is -1 (None: all forwards); what a ``frame_heading`` policy observes."""
    yaw = np.asarray(yaw, dtype=float)
    sign = 1.0 if direction is None else np.asarray(direction, dtype=float)
    return np.stack((sign * pm.cos(yaw), sign * pm.sin(yaw)), axis=-1)


def reversing_points(
    herders: np.ndarray, yaw: np.ndarray, tracking: TrackingConfig, direction: np.ndarray
) -> np.ndarray | None:
    """:func:`driving_points` where they can differ from :func:`observed_positions` (``reverse`` with
    ``observe: offset``), else None: the ``own`` positions of
    :func:`shepherd_core.selection.herder_commands`, computed only where a herder may be reversing."""
    if not tracking.reverse or tracking.observe == "axle":
        return None
    return driving_points(herders, yaw, tracking, direction)
