"""The idle-rule call and the ``follow`` rule (registered in :mod:`shepherd_core.registry`).

An idle rule tells a herder without an admissible target what to do. Each is a function
``rule(commands, herders, targets, idle, times, params, herding, sensing_radius[, memory])`` that
overwrites the commands (B, N, 2) a.u./s of the herders marked in ``idle`` (B, N) bool, from what
each herder sees alone (its position, the targets within its sensing radius, its own index) and,
for a rule with a memory (``search``), what that herder has seen before (``memory``: the object
its spec's ``memory`` factory made, updated by the caller every step, passed only when there is one);
``times`` (B,) is each episode's time in s. The arrays are float64 C-contiguous.
"""

from __future__ import annotations

import numpy as np

from shepherd_core import kernels
from shepherd_core.kernels.records import FollowSettings, Motion, Sensing, motion_of, sensing_of
from shepherd_core.params import HerdingConfig, Params


def follow_settings(params: Params, herding: HerdingConfig, sensing: Sensing) -> FollowSettings:
    """``follow``'s standoff and sweep (its orbit between rho_G + xi/2 and R + xi) as a kernel record."""
    limited = sensing.limited
    sweep_min = params.goal_radius + (sensing.radius / 2 if limited else 0.0)
    sweep_max = params.domain_radius + (sensing.radius if limited else 0.0)
    return FollowSettings(
        float(herding.follow_standoff), float(herding.sweep_period), float(sweep_min), float(sweep_max)
    )


def follow(
    commands: np.ndarray,
    herders: np.ndarray,
    targets: np.ndarray,
    idle: np.ndarray,
    times: np.ndarray,
    params: Params,
    herding: HerdingConfig,
    sensing_radius: float | None,
) -> None:
    """``follow``: wait behind the nearest visible target outside the goal (at ``follow_standoff``,
    each herder at its own offset); with a sensing radius xi and nothing visible, sweep about the
    goal on an orbit breathing between rho_G + xi/2 and R + xi (period ``sweep_period``)."""
    sensing = sensing_of(params, sensing_radius)
    settings = follow_settings(params, herding, sensing)
    kernels.follow_idle(herders, targets, idle, times, commands, sensing, motion_of(params), settings)


def warm_follow() -> None:
    """Compile the follow kernel for unlimited and limited sensing."""
    h, t = np.zeros((1, 2, 2)), np.ones((1, 3, 2)) * 9.0
    for sensing in (Sensing(5.0, np.inf, False), Sensing(5.0, 6.0, True)):
        kernels.follow_idle(
            h,
            t,
            np.ones((1, 2), dtype=np.bool_),
            np.zeros(1),
            np.zeros((1, 2, 2)),
            sensing,
            Motion(1.0, 0.05, 2.5, 5.0, 1.0, 0.01, 0.0),
            FollowSettings(3.0, 20.0, 8.0, 31.0),
        )
