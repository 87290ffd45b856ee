"""Euler-Maruyama step of herders and targets (paper eqs. 3 and 6), batched over episodes.

Shapes: herders (B, N, 2), targets (B, M, 2), commands (B, N, 2), noise (B, M, 2) standard
normal, headings yaw (B, N) rad (unicycle herders; ``Params.herder_model``).
Units: a.u. and seconds. The step is a pure function: the caller draws the noise,
which keeps the physics independent of how random numbers are managed.
"""

from __future__ import annotations

import numpy as np

from shepherd_core import kernels
from shepherd_core.geometry import Obstacles, as_points
from shepherd_core.kernels.records import bodies_of, drive_of, force_of, gathering_of, motion_of, shape_of
from shepherd_core.metrics import MetricsTracker
from shepherd_core.params import Params


def saturate(v: np.ndarray, limit: float) -> np.ndarray:
    """Element-wise saturation {v}_a: each component clipped to [-a, a] (infinity norm <= a)."""
    return np.clip(v, -limit, limit)


def limit_command(v: np.ndarray, limit: float, command_limit: str = "box") -> np.ndarray:
    """Velocities v (..., 2) limited to ``limit``: ``box`` is :func:`saturate`; ``disc`` scales each
    row whose norm exceeds ``limit`` down to it, keeping its direction (NaN passes)."""
    if command_limit == "box":
        return saturate(v, limit)
    norm = np.hypot(v[..., 0], v[..., 1])[..., None]
    return np.where(norm > limit, v * (limit / np.where(norm > limit, norm, 1.0)), v)


def step(
    herders: np.ndarray,
    targets: np.ndarray,
    commands: np.ndarray,
    obstacles: Obstacles,
    noise: np.ndarray,
    params: Params,
    yaw: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Advance every episode by one step dt; returns new (herders, targets).

    Holonomic herders (``params.herder_model``, the default) take commands in a.u./s and ignore
    ``yaw``; unicycle herders take (v a.u./s, omega rad/s) and need their headings ``yaw``
    (B, N) rad, which this function does not return: :func:`step_unicycle` does.

    Targets: T += sqrt(2 D dt) xi + {beta sum_j (lambda - |d_j|) d_j/|d_j| + F_o(T)}_{v_T} dt,
    xi = ``noise``, d_j = T - H_j over the herders within lambda (a coincident herder adds nothing).
    Herders: H += {{u}_{v_H} + F_o(H)}_{v_H} dt. Both use the positions at the start of the step.
    Bodies (``params.herder_radius``, ``target_radius`` > 0): F_o and the projection of each kind
    are those of the obstacles inflated by its radius, and targets add the contact repulsion
    k_c (r_i + r_j + m - d) d_hat from targets and herders within r_i + r_j + m to F_o(T)
    (:mod:`shepherd_core.kernels.bodies`); herders feel none (their guard is on the command).
    An agent that would end the step inside an obstacle (possible through the noise term,
    which the bounded repulsion cannot always cancel) is projected onto the boundary.
    """
    h, t, _ = step_unicycle(herders, targets, commands, obstacles, noise, params, yaw)
    return h, t


def step_unicycle(
    herders: np.ndarray,
    targets: np.ndarray,
    commands: np.ndarray,
    obstacles: Obstacles,
    noise: np.ndarray,
    params: Params,
    yaw: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`step` that also returns the herders' new headings (B, N) rad (``yaw`` None: zeros;
    unchanged for holonomic herders)."""
    h = as_points(herders)
    yaw = np.zeros(h.shape[:2]) if yaw is None else np.ascontiguousarray(yaw, dtype=float).reshape(h.shape[:2])
    return kernels.step(
        h,
        as_points(targets),
        as_points(commands),
        *obstacles.arrays,
        as_points(noise),
        motion_of(params),
        force_of(params),
        shape_of(params),
        yaw,
        drive_of(params),
        bodies_of(params),
    )


def step_and_measure(
    herders: np.ndarray,
    targets: np.ndarray,
    commands: np.ndarray,
    obstacles: Obstacles,
    noise: np.ndarray,
    episodes: np.ndarray,
    out_herders: np.ndarray,
    out_targets: np.ndarray,
    metrics: MetricsTracker,
    params: Params,
    yaw: np.ndarray,
    out_yaw: np.ndarray,
) -> None:
    """:func:`step` of the episodes in ``episodes`` (B,) bool into ``out_herders`` (B, N, 2) and
    ``out_targets`` (B, M, 2) (the other episodes are copied unchanged), and their metrics update
    (path length, step count, chi, t_g) in ``metrics``, in one kernel call.

    ``yaw`` (B, N) rad the herders' headings, their new ones into ``out_yaw`` (unchanged for
    holonomic herders; commands are (v, omega) for unicycles, see :func:`step`).
    All arrays are float64 C-contiguous over the whole batch; the outputs must not alias the inputs.
    """
    m = metrics
    kernels.step_measure(
        herders,
        targets,
        as_points(commands),
        *obstacles.arrays,
        noise,
        episodes,
        out_herders,
        out_targets,
        m.state,
        motion_of(params),
        force_of(params),
        shape_of(params),
        gathering_of(params),
        yaw,
        out_yaw,
        drive_of(params),
        bodies_of(params),
    )
