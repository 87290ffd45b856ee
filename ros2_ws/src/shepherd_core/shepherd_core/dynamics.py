"""Euler-Maruyama step of herders and targets (paper eqs. 3 and 6), batched over episodes.

Shapes: herders (B, N, 2), targets (B, M, 2), commands (B, N, 2), noise (B, M, 2) standard
normal. Units: a.u. and seconds. The step is a pure function: the caller draws the noise,
which keeps the physics independent of how random numbers are managed.
"""

from __future__ import annotations

import numpy as np

from shepherd_core import kernels
from shepherd_core.geometry import Obstacles, as_points
from shepherd_core.kernels.records import force_of, gathering_of, motion_of, shape_of
from shepherd_core.metrics import MetricsTracker
from shepherd_core.params import Params


def saturate(v: np.ndarray, limit: float) -> np.ndarray:
    """Element-wise saturation {v}_a: each component clipped to [-a, a] (infinity norm <= a)."""
    return np.clip(v, -limit, limit)


def step(
    herders: np.ndarray,
    targets: np.ndarray,
    commands: np.ndarray,
    obstacles: Obstacles,
    noise: np.ndarray,
    params: Params,
) -> tuple[np.ndarray, np.ndarray]:
    """Advance every episode by one step dt; returns new (herders, targets).

    Targets: T += sqrt(2 D dt) xi + {beta sum_j (lambda - |d_j|) d_j/|d_j| + F_o(T)}_{v_T} dt,
    xi = ``noise``, d_j = T - H_j over the herders within lambda (a coincident herder adds nothing).
    Herders: H += {{u}_{v_H} + F_o(H)}_{v_H} dt. Both use the positions at the start of the step.
    An agent that would end the step inside an obstacle (possible through the noise term,
    which the bounded repulsion cannot always cancel) is projected onto the boundary.
    """
    return kernels.step(
        as_points(herders),
        as_points(targets),
        as_points(commands),
        *obstacles.arrays,
        as_points(noise),
        motion_of(params),
        force_of(params),
        shape_of(params),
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
) -> None:
    """:func:`step` of the episodes in ``episodes`` (B,) bool into ``out_herders`` (B, N, 2) and
    ``out_targets`` (B, M, 2) (the other episodes are copied unchanged), and their metrics update
    (path length, step count, chi, t_g) in ``metrics``, in one kernel call.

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
    )
