"""The ``search`` idle rule (registered in :mod:`shepherd_core.registry`): ``contain`` that, under
limited sensing, looks for what it cannot see. Same call as every idle rule
(:mod:`shepherd_core.idle_rules`): commands (B, N, 2) a.u./s overwritten in place for ``idle`` (B, N).
"""

from __future__ import annotations

import numpy as np

from shepherd_core.contain import contain, fence
from shepherd_core.idle_rules import follow, follow_settings
from shepherd_core.kernels.contain import FAR, sight
from shepherd_core.kernels.records import (
    FollowSettings,
    Motion,
    SearchGrid,
    SearchSettings,
    Sensing,
    motion_of,
    sensing_of,
)
from shepherd_core.kernels.search import search_idle, search_see
from shepherd_core.params import HerdingConfig, Params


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
    """``search``: ``contain`` that, under limited sensing, looks for what it cannot see.

    Unlimited sensing: exactly ``contain`` (:func:`shepherd_core.contain.contain`). With a
    sensing radius xi, an idle herder that sees a target outside the goal farther than
    ``contain_radius`` follows it (``follow``); any other (it sees no target outside the goal,
    or only nearer ones, which their drivers bring in) first explores its own sector, then
    visits the stale cells of its own coverage map (``memory``, a
    :class:`~shepherd_core.search_memory.SearchMemory` of the same (B, N)) in the outer half of
    its cycle (:func:`shepherd_core.kernels.search.search_idle`), and otherwise fences
    (``contain``'s slot and gate): the fence keeps the gathered targets in while the searchers
    are out."""
    sensing = sensing_of(params, sensing_radius)
    if not sensing.limited:
        contain(commands, herders, targets, idle, times, params, herding, sensing_radius)
        return
    if memory is None:
        raise ValueError("the search idle rule needs its memory (registry.idle_memory) with a sensing radius")
    if memory.shape != herders.shape[:2]:
        raise ValueError(f"search memory holds {memory.shape} herders, the state {herders.shape[:2]}")
    seen = sight(herders, targets, idle, sensing, float(herding.contain_radius))
    following = np.ascontiguousarray(idle & (seen & FAR != 0))
    if following.any():
        follow(commands, herders, targets, following, times, params, herding, sensing_radius)
    searching = np.ascontiguousarray(idle & ~following)  # targets outside, if any, all near the goal
    fencing = np.zeros_like(searching)
    search_idle(
        herders,
        searching,
        times,
        commands,
        fencing,
        motion_of(params),
        follow_settings(params, herding, sensing),
        memory.keep,
        memory.maps,
        memory.grid,
        memory.settings,
    )
    fence(commands, herders, targets, fencing, params, herding, sensing)


def warm_search() -> None:
    """Compile the search kernels (the rest are follow's and contain's)."""
    h, t = np.zeros((1, 2, 2)), np.ones((1, 3, 2)) * 9.0
    idle = np.ones((1, 2), dtype=np.bool_)
    last_seen = np.zeros((1, 2, 4, 4))
    grid = SearchGrid(-4.0, 2.0, 4, 1.0)
    search_see(h, idle, np.zeros(1), last_seen, grid)
    sight(h, t, idle, Sensing(5.0, 6.0, True), 8.0)
    search_idle(
        h,
        idle,
        np.zeros(1),
        np.zeros((1, 2, 2)),
        np.zeros((1, 2), dtype=np.bool_),
        Motion(1.0, 0.05, 2.5, 5.0, 1.0, 0.01, 0.0),
        FollowSettings(3.0, 20.0, 8.0, 31.0),
        7.5,
        (
            last_seen,
            *np.zeros((2, 4, 4)),
            np.zeros((1, 2)),
            np.full((1, 2, 2), -1),
            *np.zeros((4, 1, 2)),
            np.zeros((1, 2), dtype=np.bool_),
        ),
        grid,
        SearchSettings(1.0, 10.0, 60.0, 1.0),
    )
