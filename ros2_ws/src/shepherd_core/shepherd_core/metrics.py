"""Shepherding metrics (Sec. III.C): chi(t), gathering time t_g, mean herder path length, and the
bodies' contacts (minimum distance and contact steps per pair kind, :mod:`shepherd_core.kernels.bodies`).

Batched over episodes: targets (B, M, 2), herders (B, N, 2). The updates are kernels of
:mod:`shepherd_core.kernels`, in place on the tracker's arrays.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from shepherd_core.batch_rows import load_rows
from shepherd_core import kernels
from shepherd_core.geometry import as_points as _points
from shepherd_core.kernels.records import gathering_of
from shepherd_core.params import Params


def chi(targets: np.ndarray, goal_radius: float) -> np.ndarray:
    """Fraction of targets inside the closed goal disc, (B,)."""
    return kernels.chi(_points(targets), float(goal_radius))


CONTACT_KEYS = (
    "min_distance_hh",
    "min_distance_ht",
    "min_distance_tt",
    "contact_steps",
    "contact_steps_hh",
    "contact_steps_ht",
    "contact_steps_tt",
)
"""The contact fields of an episode record (records made before them lack them: readers tolerate that)."""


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
    # contacts over steps 1..steps, at the simulated positions (a unicycle's axle): the minimum of
    # centre distance - r_i - r_j per pair kind (herder-herder, herder-target, target-target; a.u.,
    # NaN where the kind has no pair or no step was made) and the steps with a pair closer than
    # r_i + r_j (any kind, then per kind); with point bodies the counts are 0
    min_distance_hh: float = float("nan")
    min_distance_ht: float = float("nan")
    min_distance_tt: float = float("nan")
    contact_steps: int = 0
    contact_steps_hh: int = 0
    contact_steps_ht: int = 0
    contact_steps_tt: int = 0
    hold: dict[str, Any] | None = field(default=None, compare=False)  # hold metrics (shepherd_core.hold), if held

    def as_dict(self) -> dict:
        """The record: the fields above, then the hold metrics where the episode had a hold phase."""
        out = asdict(self)
        hold = out.pop("hold")
        return {**out, **hold} if hold else out


class MetricsTracker:
    """Accumulates chi, t_g and path length over the steps of a batch of episodes."""

    ROWS = ("steps", "path", "chi", "gathering_step", "path_at_gathering", "min_d2", "contact_steps")
    """The per-episode arrays (:mod:`shepherd_core.batch_rows`)."""

    def __init__(self, num_episodes: int, num_herders: int, params: Params, num_targets: int | None = None) -> None:
        """``num_targets`` M: the size of the contact metrics' target order (None: taken from the
        first ``start`` or ``update``)."""
        self.params = params
        self.steps = np.zeros(num_episodes, dtype=np.int64)
        self.path = np.zeros((num_episodes, num_herders))
        self.chi = np.zeros(num_episodes)
        self.gathering_step = np.full(num_episodes, -1, dtype=np.int64)
        self.path_at_gathering = np.full(num_episodes, np.nan)
        self.min_d2 = np.full((num_episodes, 3), np.inf)
        """(B, 3) minimum squared centre distance so far per pair kind (hh, ht, tt), a.u.^2."""
        self.contact_steps = np.zeros((num_episodes, 4), dtype=np.int64)
        """(B, 4) steps with a pair in contact: any kind, hh, ht, tt."""
        p = params
        self.touch = np.array(
            [p.herder_radius + p.herder_radius, p.herder_radius + p.target_radius, p.target_radius + p.target_radius]
        )
        """(3,) the contact distances r_i + r_j per pair kind, a.u."""
        self._order: np.ndarray | None = None
        self._xs: np.ndarray | None = None
        if num_targets is not None:
            self._target_scratch(num_targets)

    def _target_scratch(self, num_targets: int) -> None:
        """The targets' x order (B, M) kept across steps, and the scratch (B, 2, M) of the sorted x and y."""
        if self._order is None or self._order.shape[1] != num_targets:
            self._order = np.tile(np.arange(num_targets, dtype=np.int64), (len(self.steps), 1))
            self._xs = np.empty((len(self.steps), 2, num_targets))

    @property
    def state(self) -> tuple:
        """(steps, path, chi, gathering_step, path_at_gathering, contact): the arrays the kernels update
        in place, contact = (min_d2, contact_steps, order, xs, touch) (kernels.bodies.contact_episode)."""
        contact = (self.min_d2, self.contact_steps, self._order, self._xs, self.touch)
        return self.steps, self.path, self.chi, self.gathering_step, self.path_at_gathering, contact

    def start(self, targets: np.ndarray) -> None:
        """Record the initial state (step 0): chi, and t_g = 0 where chi >= chi* already."""
        targets = _points(targets)
        self._target_scratch(targets.shape[1])
        kernels.metrics_start(targets, self.state, gathering_of(self.params))

    def update(
        self, old_herders: np.ndarray, new_herders: np.ndarray, targets: np.ndarray, active: np.ndarray | None = None
    ) -> None:
        """Account one step of the episodes in ``active`` (B,) bool (default: all): path += |H' - H|,
        steps += 1, chi, and t_g (with the mean path at t_g) the first time chi >= chi* - 1e-12."""
        active = np.ones(len(self.steps), dtype=bool) if active is None else np.ascontiguousarray(active, dtype=bool)
        targets = _points(targets)
        self._target_scratch(targets.shape[1])
        kernels.metrics_update(
            _points(old_herders), _points(new_herders), _points(targets), active, self.state, gathering_of(self.params)
        )

    def load(self, rows: np.ndarray, fresh: "MetricsTracker") -> None:
        """Episodes ``rows`` (K,) become those of ``fresh`` (a tracker of K episodes, started)."""
        load_rows(self, fresh, rows, self.ROWS)
        if self._order is not None and fresh._order is not None:
            self._order[rows] = fresh._order

    @property
    def gathered(self) -> np.ndarray:
        """(B,) bool, chi* reached at some step."""
        return self.gathering_step >= 0

    def min_distances(self, b: int) -> tuple[float, float, float]:
        """Episode b's minimum centre distance - r_i - r_j per pair kind (hh, ht, tt), a.u.; NaN
        where the kind had no pair (or no step)."""
        d2 = self.min_d2[b]
        return tuple(float(np.sqrt(d2[k]) - self.touch[k]) if d2[k] < np.inf else float("nan") for k in range(3))

    def summary(self, b: int, seed: int) -> EpisodeSummary:
        """The record of episode ``b``."""
        g = int(self.gathering_step[b])
        hh, ht, tt = self.min_distances(b)
        c = self.contact_steps[b]
        return EpisodeSummary(
            seed=int(seed),
            success=g >= 0,
            gathering_time=g * self.params.dt if g >= 0 else float("nan"),
            gathering_step=g,
            mean_path_length=float(self.path[b].mean()),
            path_length_at_gathering=float(self.path_at_gathering[b]),
            steps=int(self.steps[b]),
            final_chi=float(self.chi[b]),
            min_distance_hh=hh,
            min_distance_ht=ht,
            min_distance_tt=tt,
            contact_steps=int(c[0]),
            contact_steps_hh=int(c[1]),
            contact_steps_ht=int(c[2]),
            contact_steps_tt=int(c[3]),
        )
