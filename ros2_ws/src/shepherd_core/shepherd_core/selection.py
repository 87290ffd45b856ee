"""Decentralized target selection (Sec. IV.B, the rule of Lama et al.) and driving observations.

Every herder computes this from the shared state alone: no herder reads another's choice.
Shapes: herders (B, N, 2), targets (B, M, 2); goal at the origin.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from shepherd_core.geometry import Obstacles, closest_obstacle, norm
from shepherd_core.params import Params

Controller = Callable[[np.ndarray], np.ndarray]
"""Maps driving observations (K, 6) = [H, T*, P] to commands (K, 2), a.u./s."""


def _pairwise(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances (B, A, K) between a (B, A, 2) and b (B, K, 2)."""
    return norm(a[:, :, None, :] - b[:, None, :, :])


def admissible_targets(herders: np.ndarray, targets: np.ndarray, params: Params, sensing_radius: float | None = None) -> np.ndarray:
    """Mask (B, N, M): target i is admissible for herder j.

    Admissible means outside the goal and strictly closer to herder j than to any other
    herder j can see (eq. 10). With ``sensing_radius`` xi, herder j only sees targets and
    herders within xi of itself; with None it sees everything.
    """
    d_ht = _pairwise(herders, targets)  # (B, N, M)
    outside = norm(targets) > params.goal_radius  # (B, M)
    n = herders.shape[1]
    if sensing_radius is None:
        # Strictly closest herder: the minimum over herders, and unique.
        if n == 1:
            return outside[:, None, :].copy()
        part = np.partition(d_ht, 1, axis=1)
        nearest, second = part[:, 0], part[:, 1]  # (B, M)
        return (d_ht == nearest[:, None]) & (nearest < second)[:, None] & outside[:, None, :]
    sees = _pairwise(herders, herders) <= sensing_radius  # (B, N, N)
    visible = (sees & ~np.eye(n, dtype=bool)[None])[..., None]  # (B, N, N, 1)
    competitor = np.where(visible, d_ht[:, None, :, :], np.inf).min(axis=2)  # (B, N, M)
    return (d_ht < competitor) & (d_ht <= sensing_radius) & outside[:, None, :]


def select_targets(herders: np.ndarray, targets: np.ndarray, params: Params, sensing_radius: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Each herder's target T*: the admissible target farthest from the goal.

    Returns ``chosen`` (B, N) target indices (-1 where none is admissible) and
    ``has_target`` (B, N) bool.
    """
    mask = admissible_targets(herders, targets, params, sensing_radius)
    radius = norm(targets)  # (B, M)
    score = np.where(mask, radius[:, None, :], -np.inf)
    chosen = np.argmax(score, axis=-1)
    has_target = mask.any(axis=-1)
    return np.where(has_target, chosen, -1), has_target


def driving_observations(herders: np.ndarray, targets: np.ndarray, chosen: np.ndarray, obstacles: Obstacles, params: Params, rng: np.random.Generator | None = None) -> np.ndarray:
    """Observation S = [H, T*, P] (B, N, 6) of every herder: itself, its target, its closest obstacle centre.

    Where a herder has no target (``chosen`` = -1) the target slot holds the herder's own
    position; such rows are not used for driving.
    """
    idx = np.maximum(chosen, 0)
    t_star = np.take_along_axis(targets, idx[..., None], axis=1)  # (B, N, 2)
    t_star = np.where((chosen >= 0)[..., None], t_star, herders)
    nearest = closest_obstacle(herders, obstacles, params, rng)  # (B, N)
    p = np.take_along_axis(obstacles.centers, nearest[..., None], axis=1)
    return np.concatenate((herders, t_star, p), axis=-1)


def idle_command(herders: np.ndarray, params: Params) -> np.ndarray:
    """Command (B, N, 2) of a herder without a target: toward the goal boundary at v_H.

    The speed drops to reach the boundary exactly instead of overshooting it in one step.
    """
    r = np.hypot(herders[..., 0], herders[..., 1])
    # Nearest point of the goal circle; a herder exactly at the centre heads along +x.
    direction = np.where(r[..., None] > 0, herders / np.where(r > 0, r, 1.0)[..., None], np.array([1.0, 0.0]))
    offset = params.goal_radius * direction - herders
    dist = np.hypot(offset[..., 0], offset[..., 1])
    speed = np.minimum(params.herder_speed, dist / params.dt)
    return np.where(dist[..., None] > 0, offset / np.where(dist > 0, dist, 1.0)[..., None] * speed[..., None], 0.0)


def herder_commands(
    controller: Controller,
    herders: np.ndarray,
    targets: np.ndarray,
    obstacles: Obstacles,
    params: Params,
    rng: np.random.Generator | None = None,
    sensing_radius: float | None = None,
) -> np.ndarray:
    """Commands (B, N, 2) for every herder: select, observe, drive (one controller call)."""
    chosen, has_target = select_targets(herders, targets, params, sensing_radius)
    obs = driving_observations(herders, targets, chosen, obstacles, params, rng)
    commands = idle_command(herders, params)
    if has_target.any():
        commands[has_target] = controller(obs[has_target])
    return commands


def single_herder_command(
    herder: int,
    controller: Controller,
    herders: np.ndarray,
    targets: np.ndarray,
    obstacles: Obstacles,
    params: Params,
    rng: np.random.Generator | None = None,
    sensing_radius: float | None = None,
) -> np.ndarray:
    """Command (2,) of herder index ``herder`` in one episode (herders (1, N, 2), targets (1, M, 2)).

    What a herder node computes from the shared state: the same selection and observation
    as :func:`herder_commands`, with the controller called on this herder's row only.
    """
    chosen, has_target = select_targets(herders, targets, params, sensing_radius)
    if not has_target[0, herder]:
        return idle_command(herders[:, herder : herder + 1], params)[0, 0]
    obs = driving_observations(herders, targets, chosen, obstacles, params, rng)
    return np.asarray(controller(obs[0, herder : herder + 1]), dtype=float)[0]
