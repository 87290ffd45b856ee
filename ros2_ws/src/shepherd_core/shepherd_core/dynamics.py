"""Euler-Maruyama step of herders and targets (paper eqs. 3 and 6), batched over episodes.

Shapes: herders (B, N, 2), targets (B, M, 2), commands (B, N, 2), noise (B, M, 2) standard
normal. Units: a.u. and seconds. The step is a pure function: the caller draws the noise,
which keeps the physics independent of how random numbers are managed.
"""
from __future__ import annotations

import numpy as np

from shepherd_core.geometry import Obstacles, norm, obstacle_force, project_outside
from shepherd_core.params import Params


def saturate(v: np.ndarray, limit: float) -> np.ndarray:
    """Element-wise saturation {v}_a: each component clipped to [-a, a] (infinity norm <= a)."""
    return np.clip(v, -limit, limit)


def herder_repulsion(herders: np.ndarray, targets: np.ndarray, params: Params) -> np.ndarray:
    """beta * sum over herders within lambda of (lambda - |d|) d_hat, d = T - H; (B, M, 2)."""
    d = targets[:, :, None, :] - herders[:, None, :, :]  # (B, M, N, 2)
    dist = norm(d)
    lam = params.interaction_radius
    # Coincident points have no direction and get no push.
    gain = np.where((dist <= lam) & (dist > 0.0), (lam - dist) / np.where(dist > 0.0, dist, 1.0), 0.0)
    return params.beta * (gain[..., None] * d).sum(axis=2)


def target_drift(herders: np.ndarray, targets: np.ndarray, obstacles: Obstacles, params: Params) -> np.ndarray:
    """Saturated deterministic target velocity {beta sum(...) + F_o(T)}_{v_T}, (B, M, 2)."""
    force = herder_repulsion(herders, targets, params) + obstacle_force(targets, obstacles, params)
    return saturate(force, params.target_speed)


def herder_velocity(herders: np.ndarray, commands: np.ndarray, obstacles: Obstacles, params: Params) -> np.ndarray:
    """Herder velocity {u + F_o(H)}_{v_H} with u clipped to [-v_H, v_H]^2, (B, N, 2)."""
    u = saturate(commands, params.herder_speed)
    return saturate(u + obstacle_force(herders, obstacles, params), params.herder_speed)


def step(
    herders: np.ndarray,
    targets: np.ndarray,
    commands: np.ndarray,
    obstacles: Obstacles,
    noise: np.ndarray,
    params: Params,
) -> tuple[np.ndarray, np.ndarray]:
    """Advance every episode by one step dt; returns new (herders, targets).

    Targets: T += sqrt(2 D dt) xi + {beta sum(...) + F_o(T)}_{v_T} dt, xi = ``noise``.
    Herders: H += {u + F_o(H)}_{v_H} dt. Both use the positions at the start of the step.
    An agent that would end the step inside an obstacle (possible through the noise term,
    which the bounded repulsion cannot always cancel) is projected onto the boundary.
    """
    dt = params.dt
    new_targets = targets + np.sqrt(2.0 * params.diffusion * dt) * noise + target_drift(herders, targets, obstacles, params) * dt
    new_herders = herders + herder_velocity(herders, commands, obstacles, params) * dt
    return project_outside(new_herders, obstacles, params), project_outside(new_targets, obstacles, params)

