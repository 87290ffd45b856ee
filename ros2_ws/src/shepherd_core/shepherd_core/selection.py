"""Decentralized target selection (Sec. IV.B, the rule of Lama et al.) and driving observations.

Every herder computes this from the shared state alone: no herder reads another's choice.
Shapes: herders (B, N, 2), targets (B, M, 2); goal at the origin. ``active`` (B, N) bool
(default: all) marks the herders taking part: an inactive herder is no competitor of the others
and gets no target. The computations are the kernels of :mod:`shepherd_core.kernels`.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

from shepherd_core import kernels, registry
from shepherd_core.geometry import Obstacles, as_points, break_ties, closest_obstacle
from shepherd_core.guard import body_observation
from shepherd_core.kernels.records import motion_of, sensing_of, shape_of
from shepherd_core.open_field import fill_open_field
from shepherd_core.params import HerdingConfig, Params

Controller = Callable[[np.ndarray], np.ndarray]
"""Maps driving observations (K, 6) = [H, T*, P] to commands (K, 2), a.u./s."""


def _active(active: np.ndarray | None, herders: np.ndarray) -> np.ndarray:
    if active is None:
        return np.ones(herders.shape[:2], dtype=bool)
    active = np.ascontiguousarray(active, dtype=bool)
    if active.shape != herders.shape[:2]:
        raise ValueError(f"active mask has shape {active.shape}, expected {herders.shape[:2]} (episodes, herders)")
    return active


def admissible_targets(
    herders: np.ndarray,
    targets: np.ndarray,
    params: Params,
    sensing_radius: float | None = None,
    active: np.ndarray | None = None,
) -> np.ndarray:
    """Mask (B, N, M): target i is admissible for herder j.

    Admissible means outside the goal and strictly closer to herder j than to any other
    active herder j can see (eq. 10). With ``sensing_radius`` xi, herder j only sees targets and
    herders within xi of itself; with None it sees everything. Inactive herders have no
    admissible target.
    """
    herders = as_points(herders)
    return kernels.admissible_targets(
        herders, as_points(targets), _active(active, herders), sensing_of(params, sensing_radius)
    )


def select_targets(
    herders: np.ndarray,
    targets: np.ndarray,
    params: Params,
    sensing_radius: float | None = None,
    active: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Each herder's target T*: the admissible target farthest from the goal.

    Returns ``chosen`` (B, N) target indices (-1 where none is admissible) and
    ``has_target`` (B, N) bool.
    """
    herders = as_points(herders)
    return kernels.select_targets(
        herders, as_points(targets), _active(active, herders), sensing_of(params, sensing_radius)
    )


def driving_observations(
    herders: np.ndarray,
    targets: np.ndarray,
    chosen: np.ndarray,
    obstacles: Obstacles,
    params: Params,
    rng: np.random.Generator | None = None,
) -> np.ndarray:
    """Observation S = [H, T*, P] (B, N, 6) of every herder: itself, its target, its closest obstacle centre.

    Where a herder has no target (``chosen`` = -1) the target slot holds the herder's own
    position; such rows are not used for driving. With no obstacle (C = 0) P is the virtual
    obstacle of :mod:`shepherd_core.open_field`.
    """
    idx = np.maximum(chosen, 0)
    t_star = np.take_along_axis(targets, idx[..., None], axis=1)  # (B, N, 2)
    t_star = np.where((chosen >= 0)[..., None], t_star, herders)
    if obstacles.count == 0:
        return fill_open_field(np.concatenate((herders, t_star, np.zeros_like(herders)), axis=-1), params)
    nearest = closest_obstacle(herders, obstacles, params, rng)  # (B, N)
    p = np.take_along_axis(obstacles.centers, nearest[..., None], axis=1)
    return np.concatenate((herders, t_star, p), axis=-1)


def idle_command(herders: np.ndarray, params: Params) -> np.ndarray:
    """Command (B, N, 2) of a herder without a target: toward the goal boundary at v_H.

    The speed drops to reach the boundary exactly instead of overshooting it in one step; a
    herder exactly at the centre heads along +x.
    """
    return kernels.idle_command(
        as_points(herders), float(params.goal_radius), float(params.herder_speed), float(params.dt)
    )


def apply_idle_rule(
    commands: np.ndarray,
    herders: np.ndarray,
    targets: np.ndarray,
    idle: np.ndarray,
    t: np.ndarray | float,
    params: Params,
    herding: HerdingConfig | None,
    sensing_radius: float | None = None,
    memory: Any = None,
    seeing: np.ndarray | None = None,
) -> None:
    """Overwrite the commands (B, N, 2) of the ``idle`` (B, N) herders with ``herding``'s idle rule.

    The rule is looked up in :mod:`shepherd_core.registry` (``goal_rim``, the paper's rule, or
    ``herding`` None keeps :func:`idle_command`; ``follow``: :func:`shepherd_core.idle_rules.follow`).
    ``t``: each episode's time in s ((B,) or scalar). Every herder decides from its own view: its
    position, the targets it sees, its own index, and (``search``) its own ``memory``
    (:func:`shepherd_core.registry.idle_memory`), which first records what the herders marked in
    ``seeing`` (B, N) bool see now (None: none).
    """
    rule = registry.idle_rule_apply(herding.idle_behavior) if herding is not None else None
    herders, targets = as_points(herders), as_points(targets)
    # a copy: a broadcast view is read-only, and a read-only array is another numba signature (compiled in the
    # herder node at its first idle command instead of loaded from the warmed cache)
    times = np.array(np.broadcast_to(np.asarray(t, dtype=float), herders.shape[:1]))
    if memory is not None and seeing is not None:
        memory.see(herders, seeing, times, targets)
    if rule is None or not idle.any():
        return
    idle = np.ascontiguousarray(idle, dtype=bool)
    args = (commands, herders, targets, idle, times, params, herding, sensing_radius)
    if memory is None:
        rule(*args)
    else:  # only a rule with a memory factory takes one
        rule(*args, memory)


def observe(
    herders: np.ndarray,
    targets: np.ndarray,
    obstacles: Obstacles,
    params: Params,
    episodes: np.ndarray | None = None,
    rng: np.random.Generator | None = None,
    sensing_radius: float | None = None,
    active: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Selection, observations and idle commands of the episodes in ``episodes`` (B,) bool (default all).

    Returns ``obs`` (B, N, 6) = [H, T*, P] (see :func:`driving_observations`), ``has_target``
    (B, N) (False outside ``episodes``) and ``idle`` (B, N, 2), the :func:`idle_command` of every
    herder without a target (0 where it has one: the controller's command goes there).
    Closest-obstacle ties are broken with ``rng`` over the computed episodes, row-major, as
    :func:`closest_obstacle` on their sub-batch would. With no obstacle (C = 0) P is the virtual
    obstacle of :mod:`shepherd_core.open_field`.
    """
    herders, targets = as_points(herders), as_points(targets)
    episodes = np.ones(herders.shape[0], dtype=bool) if episodes is None else np.ascontiguousarray(episodes, dtype=bool)
    p = params
    centers, cos, sin = obstacles.arrays
    obs, _, has, nearest, ntied, idle = kernels.observe(
        herders,
        targets,
        centers,
        cos,
        sin,
        _active(active, herders),
        episodes,
        sensing_of(p, sensing_radius),
        shape_of(p),
        motion_of(p),
    )
    if obstacles.count == 0:
        fill_open_field(obs, p)
    elif rng is not None and (ntied > 1).any():
        idx = np.flatnonzero(episodes)
        sub = break_ties(nearest[idx], ntied[idx], herders[idx], obstacles.take(idx), p, rng)
        obs[idx, :, 4:6] = np.take_along_axis(centers[idx], sub[..., None], axis=1)
    return obs, has, idle


def with_heading(controller: Controller, obs: np.ndarray, heading: np.ndarray | None) -> np.ndarray:
    """``obs`` (..., 6) as the controller reads it: with its driving directions ``heading`` (..., 2)
    appended (..., 8) for a controller with 8 inputs (a unicycle policy), else unchanged.
    ValueError if such a controller gets no heading (holonomic herders)."""
    if getattr(controller, "inputs", 6) != 8:
        return obs
    if heading is None:
        raise ValueError("this policy observes its driving direction: it drives unicycle herders only")
    return np.concatenate((obs, np.asarray(heading, dtype=float).reshape(obs.shape[:-1] + (2,))), axis=-1)


def drive(controller: Controller, obs: np.ndarray, rows: np.ndarray, commands: np.ndarray) -> None:
    """commands[rows] = controller(obs[rows]) (obs (B, N, inputs), rows (B, N) bool, commands (B, N, 2)
    a.u./s), in one call of the controller's ``act_into`` where it has one (the inference kernel
    reads and writes the rows in place)."""
    act_into = getattr(controller, "act_into", None)
    if act_into is not None and commands.dtype == np.float64 and commands.flags.c_contiguous:
        act_into(obs, rows, commands)
    else:
        commands[rows] = np.asarray(controller(obs[rows]), dtype=float)


def herder_commands(
    controller: Controller,
    herders: np.ndarray,
    targets: np.ndarray,
    obstacles: Obstacles,
    params: Params,
    rng: np.random.Generator | None = None,
    sensing_radius: float | None = None,
    active: np.ndarray | None = None,
    episodes: np.ndarray | None = None,
    herding: HerdingConfig | None = None,
    t: np.ndarray | float = 0.0,
    memory: Any = None,
    own: np.ndarray | None = None,
    heading: np.ndarray | None = None,
) -> np.ndarray:
    """Commands (B, N, 2) for every herder: select, observe, drive (one controller call on the
    rows with a target, in row-major order; the idle rule of ``herding`` elsewhere, the paper's
    goal rim when None; zero for inactive herders). With ``episodes`` (B,) bool only those
    episodes are computed (the other rows are meaningless). ``t``: episode time(s) in s.
    ``memory``: the idle rule's per-herder state (B, N) (:func:`shepherd_core.registry.idle_memory`),
    updated here from every computed active herder. ``own`` (B, N, 2): where each herder's driving
    observation puts itself, H (None: ``herders``; a reversing unicycle tracks a point behind it,
    :func:`shepherd_core.unicycle.driving_points`). ``heading`` (B, N, 2): each herder's driving
    direction (:func:`shepherd_core.unicycle.driving_headings`), what a controller with 8 inputs
    (a unicycle policy, ``frame_heading``) observes besides S."""
    obs, has, commands = observe(herders, targets, obstacles, params, episodes, rng, sensing_radius, active)
    if own is not None:
        obs[..., 0:2] = own
    body_observation(obs, params, herding)
    if has.any():
        drive(controller, with_heading(controller, obs, heading), has, commands)
    working = _active(active, as_points(herders))
    live = working if episodes is None else working & np.asarray(episodes, dtype=bool)[:, None]
    apply_idle_rule(commands, herders, targets, live & ~has, t, params, herding, sensing_radius, memory, live)
    commands[~working] = 0.0
    return commands


def group_commands(
    rows: np.ndarray,
    controller: Controller,
    herders: np.ndarray,
    targets: np.ndarray,
    obstacles: Obstacles,
    params: Params,
    sensing_radius: float | None = None,
    active: np.ndarray | None = None,
    herding: HerdingConfig | None = None,
    t: float = 0.0,
    memory: Any = None,
    own: np.ndarray | None = None,
    heading: np.ndarray | None = None,
) -> np.ndarray:
    """Commands (K, 2) a.u./s of the herders at indices ``rows`` (K,) of one episode (herders (1, N, 2),
    targets (1, M, 2)): what K herder nodes compute, each from the shared state and its own index.
    ``memory``: the idle rule's state of this episode's herders (1, N); only the ``rows`` (those
    active) record what they see. ``own`` (1, N, 2) and ``heading`` (1, N, 2): as in
    :func:`herder_commands` (only the ``rows`` are read).

    One selection for the episode, one controller call on the rows that have a target and one idle
    rule call on the others. Every herder's command equals :func:`single_herder_command` of its
    row alone: the selection is per herder, the inference kernel row-independent, the idle rules
    per herder (tests/test_group_commands.py).
    """
    herders = as_points(herders)
    rows = np.asarray(rows, dtype=np.int64).reshape(-1)
    obs, has_target, command = observe(
        herders, targets, obstacles, params, sensing_radius=sensing_radius, active=active
    )
    if own is not None:
        obs[0, rows, 0:2] = np.asarray(own, dtype=float).reshape(obs.shape[:2] + (2,))[0, rows]
    body_observation(obs, params, herding)
    mine = np.zeros(has_target.shape, dtype=bool)
    mine[0, rows] = True
    driving = mine & has_target
    if driving.any():
        drive(controller, with_heading(controller, obs, heading), driving, command)
    seeing = mine & _active(active, herders)
    apply_idle_rule(command, herders, targets, mine & ~has_target, t, params, herding, sensing_radius, memory, seeing)
    return command[0, rows]


def single_herder_command(
    herder: int,
    controller: Controller,
    herders: np.ndarray,
    targets: np.ndarray,
    obstacles: Obstacles,
    params: Params,
    rng: np.random.Generator | None = None,
    sensing_radius: float | None = None,
    active: np.ndarray | None = None,
    herding: HerdingConfig | None = None,
    t: float = 0.0,
) -> np.ndarray:
    """Command (2,) of herder index ``herder`` in one episode (herders (1, N, 2), targets (1, M, 2)).

    What a herder node computes from the shared state: the same selection, observation and
    idle rule as :func:`herder_commands`, with the controller called on this herder's row only.
    A herder without a target takes its idle command and draws nothing from ``rng``.
    """
    if rng is None:
        return group_commands(
            np.array([herder]), controller, herders, targets, obstacles, params, sensing_radius, active, herding, t
        )[0]
    herders = as_points(herders)
    obs, has_target, command = observe(
        herders, targets, obstacles, params, sensing_radius=sensing_radius, active=active
    )
    body_observation(obs, params, herding)
    if not has_target[0, herder]:
        idle = np.zeros(has_target.shape, dtype=bool)
        idle[0, herder] = True
        apply_idle_rule(command, herders, targets, idle, t, params, herding, sensing_radius)
        return command[0, herder]
    if obstacles.count == 0:
        return np.asarray(controller(obs[0, herder : herder + 1]), dtype=float)[0]
    # closest-obstacle ties drawn as before: one draw per tied herder, row-major
    nearest = closest_obstacle(herders, obstacles, params, rng)
    obs[..., 4:6] = np.take_along_axis(obstacles.centers, nearest[..., None], axis=1)
    return np.asarray(controller(obs[0, herder : herder + 1]), dtype=float)[0]
