"""Shepherding metrics (Sec. III.C): chi(t), gathering time t_g, mean herder path length.

Batched over episodes: targets (B, M, 2), herders (B, N, 2). The updates are kernels of
:mod:`shepherd_core.kernels`, in place on the tracker's arrays.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from shepherd_core import kernels
from shepherd_core.geometry import as_points as _points
from shepherd_core.kernels.records import gathering_of
from shepherd_core.params import Params


def chi(targets: np.ndarray, goal_radius: float) -> np.ndarray:
    """Fraction of targets inside the closed goal disc, (B,)."""
    return kernels.chi(_points(targets), float(goal_radius))


@dataclass
class EpisodeSummary:
    """One episode's outcome. Times in s of simulated time; path length in a.u."""

    seed: int
    success: bool
    gathering_time: float  # t_g, NaN when chi* was never reached
    gathering_step: int  # step index at t_g, -1 when never reached
    mean_path_length: float  # d(t_end) averaged over herders
    path_length_at_gathering: float  # d(t_g), NaN when never reached
    steps: int
    final_chi: float
    hold: dict[str, Any] | None = field(default=None, compare=False)  # hold metrics (shepherd_core.hold), if held

    def as_dict(self) -> dict:
        """The record: the fields above, then the hold metrics where the episode had a hold phase."""
        out = asdict(self)
        hold = out.pop("hold")
        return {**out, **hold} if hold else out


class MetricsTracker:
    """Accumulates chi, t_g and path length over the steps of a batch of episodes."""

    def __init__(self, num_episodes: int, num_herders: int, params: Params) -> None:
        self.params = params
        self.steps = np.zeros(num_episodes, dtype=np.int64)
        self.path = np.zeros((num_episodes, num_herders))
        self.chi = np.zeros(num_episodes)
        self.gathering_step = np.full(num_episodes, -1, dtype=np.int64)
        self.path_at_gathering = np.full(num_episodes, np.nan)

    @property
    def state(self) -> tuple[np.ndarray, ...]:
        """(steps, path, chi, gathering_step, path_at_gathering): the arrays the kernels update in place."""
        return self.steps, self.path, self.chi, self.gathering_step, self.path_at_gathering

    def start(self, targets: np.ndarray) -> None:
        """Record the initial state (step 0): chi, and t_g = 0 where chi >= chi* already."""
        kernels.metrics_start(_points(targets), self.state, gathering_of(self.params))

    def update(
        self, old_herders: np.ndarray, new_herders: np.ndarray, targets: np.ndarray, active: np.ndarray | None = None
    ) -> None:
        """Account one step of the episodes in ``active`` (B,) bool (default: all): path += |H' - H|,
        steps += 1, chi, and t_g (with the mean path at t_g) the first time chi >= chi* - 1e-12."""
        active = np.ones(len(self.steps), dtype=bool) if active is None else np.ascontiguousarray(active, dtype=bool)
        kernels.metrics_update(
            _points(old_herders), _points(new_herders), _points(targets), active, self.state, gathering_of(self.params)
        )

    @property
    def gathered(self) -> np.ndarray:
        """(B,) bool, chi* reached at some step."""
        return self.gathering_step >= 0

    def summary(self, b: int, seed: int) -> EpisodeSummary:
        """The record of episode ``b``."""
        g = int(self.gathering_step[b])
        return EpisodeSummary(
            seed=int(seed),
            success=g >= 0,
            gathering_time=g * self.params.dt if g >= 0 else float("nan"),
            gathering_step=g,
            mean_path_length=float(self.path[b].mean()),
            path_length_at_gathering=float(self.path_at_gathering[b]),
            steps=int(self.steps[b]),
            final_chi=float(self.chi[b]),
        )
