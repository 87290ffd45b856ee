"""Episode rows of batched state: how a running batch takes in new episodes (:class:`shepherd_core.feed.Feed`).

Every per-episode state class of a batch (BatchSim, MetricsTracker, HoldTracker, TargetRobots,
SearchMemory) names its arrays whose first axis is the episode (or the episode's herders) in a
``ROWS`` tuple; :func:`load_rows` overwrites the rows of some episodes with those of a fresh
batch of as many episodes, which is then the state a batch of those episodes alone would have.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def load_rows(dst: Any, src: Any, rows: np.ndarray, names: tuple[str, ...]) -> None:
    """dst.<name>[rows] = src.<name> for every name: ``src`` holds len(rows) episodes, in the order of ``rows``."""
    for name in names:
        getattr(dst, name)[rows] = getattr(src, name)
