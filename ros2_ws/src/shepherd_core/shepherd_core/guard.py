"""The collision guard on every herder's command: the one call of the evaluator and the herder node.

:func:`guard_commands` sits between the holonomic command (the controller's or the idle rule's,
:func:`shepherd_core.selection.herder_commands`) and the unicycle tracking law
(:func:`shepherd_core.rollout.robot_commands`, the herder node's ``track``). The guard is the
herding file's ``collision_guard`` (:mod:`shepherd_core.registry`): ``none`` leaves the command
untouched (the same array, the same bits), ``barrier`` runs the barrier certificates of
:mod:`shepherd_core.kernels.guard` for every guarded herder from the poses it senses.

Unicycle herders (``Params.herder_model: unicycle``): the guard acts on the holonomic command of
the point the tracking law moves, P = axle + l d e (``point_offset``, offset l, driving direction
d), with every herder's radius grown by l: each herder sees the others' forward points
axle + l e (from their poses; their driving direction is their own state), and a disc of radius
r_H + l about either point contains the body, so keeping those discs apart keeps the axles
r_i + r_j apart. The tracked point follows the command exactly until omega_max saturates.
"""

from __future__ import annotations

import numpy as np

from shepherd_core import registry
from shepherd_core.kernels.guard import guard_herders
from shepherd_core.geometry import Obstacles
from shepherd_core.kernels.records import (
    Force,
    GuardSettings,
    Motion,
    Sensing,
    Shape,
    force_of,
    motion_of,
    sensing_of,
    shape_of,
)
from shepherd_core.params import HerdingConfig, Params, TrackingConfig
from shepherd_core.unicycle import driving_points, offset_points


def guard_settings(params: Params, herding: HerdingConfig | None) -> GuardSettings:
    """The barrier's kernel record from the herding settings (None: the registered defaults); the box
    is the paper's per-axis v_H (unicycles: their v_max); the gain is capped by the lab's loop delay
    (``Params.delay_gain_cap``)."""
    values = {k: d for k, (_, d) in registry.guard_settings().items()}
    if herding is not None:
        values.update({k: v for k, v in herding.settings if k in values})
    speed = params.unicycle_v_max if params.unicycle else params.herder_speed
    return GuardSettings(
        float(values["guard_margin"]),
        min(float(values["guard_gain"]), params.delay_gain_cap),
        float(values["guard_range"]),
        float(speed),
        float(values["guard_target_drift"]),
        float(values["guard_target_slack"]),
        float(values["guard_observe_bodies"]),
    )


def guard_name(params: Params, herding: HerdingConfig | None) -> str:
    """The guard that runs: ``herding.collision_guard`` resolved (``auto``: barrier with bodies);
    ``none`` where ``herding`` is None (no herding settings: the paper's herders, as the idle rule)."""
    return "none" if herding is None else registry.resolve_guard(herding.collision_guard, params)


def body_observation(obs: np.ndarray, params: Params, herding: HerdingConfig | None) -> None:
    """With the ``barrier`` guard, the driving observations (..., 6+) = [H, T*, P, ...] in place with T*
    moved toward H by ``guard_observe_bodies`` x (r_H + r_T + guard_margin) a.u. (never past H):
    the driving policy, trained on points, sees the gap to the barrier as the distance to its
    target, so it closes in and pushes as it would on points while the guard keeps the bodies
    apart (the push beta (lambda - d) is still the true distance's). ``none``: untouched."""
    if guard_name(params, herding) != "barrier":
        return
    settings = guard_settings(params, herding)
    shift = settings.observe_bodies * (params.herder_radius + params.target_radius + settings.margin)
    if shift <= 0.0:
        return
    rel = obs[..., 2:4] - obs[..., 0:2]
    dist = np.sqrt(rel[..., 0] * rel[..., 0] + rel[..., 1] * rel[..., 1])[..., None]
    obs[..., 2:4] -= np.minimum(shift, dist) / np.where(dist > 0.0, dist, 1.0) * rel


def guard_commands(
    commands: np.ndarray,
    herders: np.ndarray,
    yaw: np.ndarray,
    targets: np.ndarray,
    params: Params,
    herding: HerdingConfig | None,
    sensing_radius: float | None = None,
    active: np.ndarray | None = None,
    guarded: np.ndarray | None = None,
    tracking: TrackingConfig | None = None,
    direction: np.ndarray | None = None,
    obstacles: Obstacles | None = None,
) -> np.ndarray:
    """The guarded holonomic commands (B, N, 2) a.u./s (``commands`` itself, changed in place).

    herders (B, N, 2) a.u. (axle centres), yaw (B, N) rad, targets (B, M, 2); ``active`` (B, N)
    the herders at work (None: all); ``guarded`` (B, N) those whose command is guarded (None: the
    active ones); ``tracking`` and ``direction`` (B, N) for unicycle herders; ``obstacles`` the
    episodes' obstacles (their force is in a target's predicted drift; None: no obstacles). With
    the guard ``none``, or ``herding`` None (the paper's herders), nothing is read or changed."""
    apply = None if herding is None else registry.guard_apply(herding.collision_guard, params)
    if apply is None:
        return commands
    apply(
        commands,
        herders,
        yaw,
        targets,
        params,
        herding,
        sensing_radius,
        active,
        guarded,
        tracking,
        direction,
        obstacles,
    )
    return commands


def guard_group(
    rows: np.ndarray,
    commands: np.ndarray,
    herders: np.ndarray,
    yaw: np.ndarray,
    targets: np.ndarray,
    params: Params,
    herding: HerdingConfig | None,
    sensing_radius: float | None,
    active: np.ndarray | None,
    tracking: TrackingConfig | None = None,
    direction: np.ndarray | None = None,
    obstacles: Obstacles | None = None,
) -> np.ndarray:
    """:func:`guard_commands` for the herders at ``rows`` (K,) of one episode (herders (1, N, 2),
    yaw (1, N), targets (1, M, 2), active (1, N), direction (1, N), obstacles a batch of 1): commands
    (K, 2) -> (K, 2), what the herder node sends (each herder's row equals the evaluator's)."""
    rows = np.asarray(rows, dtype=np.int64).reshape(-1)
    n = herders.shape[1]
    full = np.zeros((1, n, 2))
    full[0, rows] = commands
    guarded = np.zeros((1, n), dtype=bool)
    guarded[0, rows] = True
    working = np.ones((1, n), dtype=bool) if active is None else np.asarray(active, dtype=bool).reshape(1, n)
    guard_commands(
        full,
        herders,
        yaw,
        targets,
        params,
        herding,
        sensing_radius,
        working,
        guarded & working,
        tracking,
        direction,
        obstacles,
    )
    return full[0, rows]


def barrier(
    commands: np.ndarray,
    herders: np.ndarray,
    yaw: np.ndarray,
    targets: np.ndarray,
    params: Params,
    herding: HerdingConfig | None,
    sensing_radius: float | None,
    active: np.ndarray | None,
    guarded: np.ndarray | None,
    tracking: TrackingConfig | None,
    direction: np.ndarray | None,
    obstacles: Obstacles | None = None,
) -> None:
    """The ``barrier`` guard (registered ``apply``): see :mod:`shepherd_core.kernels.guard`."""
    herders = np.ascontiguousarray(herders, dtype=float)
    working = np.ones(herders.shape[:2], dtype=bool) if active is None else np.ascontiguousarray(active, dtype=bool)
    guarded = working if guarded is None else np.ascontiguousarray(guarded, dtype=bool) & working
    grow = 0.0
    own = points = herders
    if params.unicycle and tracking is not None and tracking.law == "point_offset":
        grow = float(tracking.offset)
        own = np.ascontiguousarray(driving_points(herders, yaw, tracking.replace(observe="offset"), direction))
        points = np.ascontiguousarray(offset_points(herders, yaw, grow))
    radii = (float(params.herder_radius) + grow, float(params.target_radius))
    out = np.ascontiguousarray(commands, dtype=float)
    guard_herders(
        own,
        points,
        herders,
        np.ascontiguousarray(targets, dtype=float),
        out,
        guarded,
        working,
        radii,
        sensing_of(params, sensing_radius),
        motion_of(params),
        guard_settings(params, herding),
        _world(obstacles, herders.shape[0], params),
    )
    if out is not commands:
        commands[...] = out


def _world(obstacles: Obstacles | None, num_episodes: int, params: Params) -> tuple:
    """The kernel's obstacles: (centers (B, C, 2), cos, sin (B, C), shape inflated by r_T, force)."""
    shape = shape_of(params)
    shape = Shape(shape.half_l, shape.half_s, shape.radius + float(params.target_radius))
    if obstacles is None:
        none = np.zeros((num_episodes, 0))
        return np.zeros((num_episodes, 0, 2)), none, none, shape, force_of(params)
    return (*obstacles.arrays, shape, force_of(params))


def warm() -> None:
    """Compile the guard kernels (batch and per body) for unlimited and limited sensing."""
    from shepherd_core.kernels.guard import guard_body

    rng = np.random.default_rng(0)
    h, t = rng.uniform(-2, 2, (1, 3, 2)), rng.uniform(-2, 2, (1, 4, 2))
    settings = GuardSettings(0.2, 20.0, 3.0, 8.0, 1.0, 0.0)
    for sensing in (Sensing(5.0, np.inf, False), Sensing(5.0, 6.0, True)):
        guard_herders(
            h,
            h,
            h,
            t,
            np.ones((1, 3, 2)),
            np.ones((1, 3), dtype=np.bool_),
            np.ones((1, 3), dtype=np.bool_),
            (0.3, 0.3),
            sensing,
            Motion(3.0, 0.1, 2.5, 8.0, 7.5, 0.01, 0.0),
            settings,
            (np.zeros((1, 1, 2)), np.ones((1, 1)), np.zeros((1, 1)), Shape(4.75, 0.25, 0.55), Force(3.0, 3.0, 0.05)),
        )
    guard_body(np.zeros(2), np.ones(2), t[0], np.full(4, 0.3), np.ones(4), np.zeros((4, 2)), np.zeros(4), 0.3, settings)


__all__ = ["barrier", "body_observation", "guard_commands", "guard_group", "guard_name", "guard_settings", "warm"]
