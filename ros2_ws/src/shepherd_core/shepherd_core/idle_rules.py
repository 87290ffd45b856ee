"""The idle rules beyond the paper's goal rim (registered in :mod:`shepherd_core.registry`).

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
from shepherd_core.kernels.records import (
    FollowSettings,
    Motion,
    SearchGrid,
    SearchSettings,
    Sensing,
    motion_of,
    sensing_of,
)
from shepherd_core.kernels.search import search_idle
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
            Motion(1.0, 0.05, 2.5, 5.0, 1.0, 0.01),
            FollowSettings(3.0, 20.0, 8.0, 31.0),
        )


# A map with no searchable cell, for the search kernel's arguments under unlimited sensing
# (where a herder always sees every target and never searches).
_NO_MAP = (
    (np.full((1, 1, 1, 1), np.inf), *np.zeros((3, 1, 1)), np.full((1, 1, 2), -1), *np.zeros((4, 1, 1))),
    SearchGrid(0.0, 1.0, 1, 0.0),
)


def search(
    commands: np.ndarray,
    herders: np.ndarray,
    targets: np.ndarray,
    idle: np.ndarray,
    times: np.ndarray,
    params: Params,
    herding: HerdingConfig,
    sensing_radius: float | None,
    memory=None,
) -> None:
    """``search``: ``follow`` while a target outside the goal is visible; seeing none (only with a
    sensing radius), go to a cell of the herder's own coverage map (``memory``, a
    :class:`~shepherd_core.search_memory.SearchMemory` of the same (B, N)) that it has not seen
    for ``search_stale`` s, weighed by age, distance and bearing from its own
    (:func:`shepherd_core.kernels.search.search_waypoint`); with no such cell, ``follow``'s sweep."""
    sensing = sensing_of(params, sensing_radius)
    if sensing.limited:
        if memory is None:
            raise ValueError("the search idle rule needs its memory (registry.idle_memory) with a sensing radius")
        if memory.shape != herders.shape[:2]:
            raise ValueError(f"search memory holds {memory.shape} herders, the state {herders.shape[:2]}")
        maps, grid, settings, keep = memory.maps, memory.grid, memory.settings, memory.keep
    else:
        (maps, grid), settings, keep = _NO_MAP, SearchSettings(1.0, 0.0, 0.0), 0.0
    search_idle(
        herders,
        targets,
        idle,
        times,
        commands,
        sensing,
        motion_of(params),
        follow_settings(params, herding, sensing),
        keep,
        maps,
        grid,
        settings,
    )


def warm_search() -> None:
    """Compile the search kernels for unlimited and limited sensing."""
    from shepherd_core.kernels.search import search_see

    h, t = np.zeros((1, 2, 2)), np.ones((1, 3, 2)) * 9.0
    last_seen = np.zeros((1, 2, 4, 4))
    grid = SearchGrid(-4.0, 2.0, 4, 1.0)
    search_see(h, np.ones((1, 2), dtype=np.bool_), np.zeros(1), last_seen, grid)
    for sensing in (Sensing(5.0, np.inf, False), Sensing(5.0, 6.0, True)):
        search_idle(
            h,
            t,
            np.ones((1, 2), dtype=np.bool_),
            np.zeros(1),
            np.zeros((1, 2, 2)),
            sensing,
            Motion(1.0, 0.05, 2.5, 5.0, 1.0, 0.01),
            FollowSettings(3.0, 20.0, 8.0, 31.0),
            7.5,
            (last_seen, *np.zeros((2, 4, 4)), np.zeros((1, 2)), np.full((1, 2, 2), -1), *np.zeros((4, 1, 2))),
            grid,
            SearchSettings(1.0, 10.0, 60.0),
        )
