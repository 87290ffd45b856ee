"""Episodes waiting for a slot of a running batch (ROS-free).

A :class:`~shepherd_core.sim.BatchSim` of B slots steps its episodes together, and a step costs
about the same whether B or a few of its episodes are still running. A :class:`Feed` keeps the
batch full: when an episode ends, its record is kept and the next waiting episode takes its slot
(:meth:`BatchSim.load`). Every episode depends on its own seed only, so the records are those
of the episodes run alone, or in chunks of any size: only the wall time changes.
"""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

from shepherd_core.metrics import EpisodeSummary
from shepherd_core.sim import BatchSim

Sampler = Callable[[list[int]], "BatchSim | None"]
"""The batch of the feasible episodes among some seeds (None: none of them is), not yet stepped."""
Source = Callable[[int], list[int]]
"""Up to n more seeds to run ([] once there are none): a list's next ones, or a queue that workers share."""


def list_source(seeds: Sequence[int]) -> Source:
    """The seeds of ``seeds``, in order."""
    waiting = list(seeds)

    def take(n: int) -> list[int]:
        nonlocal waiting
        out, waiting = waiting[:n], waiting[n:]
        return out

    return take


class Feed:
    """The seeds still to run and the records of the episodes that ended.

    ``seeds`` a sequence (run in order) or a :data:`Source`; ``sample(seeds)`` builds the episodes of
    ``seeds`` (dropping infeasible ones); ``report(newly_recorded, mean_chi)``, if given, is called
    whenever episodes end.
    """

    def __init__(
        self, seeds: Sequence[int] | Source, sample: Sampler, report: Callable[[int, float], None] | None = None
    ) -> None:
        self.next_seeds = seeds if callable(seeds) else list_source(seeds)
        self.sample = sample
        self.report = report
        self.records: list[EpisodeSummary] = []
        self._recorded: np.ndarray | None = None  # (B,) the slot's episode is recorded: the slot is free

    def _take(self, n: int) -> BatchSim | None:
        """A batch of at most ``n`` waiting episodes (None when no waiting seed is feasible)."""
        while seeds := self.next_seeds(n):
            fresh = self.sample(seeds)
            if fresh is not None:
                return fresh
        return None

    def first(self, slots: int) -> BatchSim | None:
        """The running batch: the first ``slots`` feasible waiting episodes at most (None if there is none)."""
        return self._take(slots)

    def swap(self, sim: BatchSim) -> np.ndarray:
        """Record the episodes of ``sim`` that ended and load waiting ones into free slots, until no
        loaded episode has ended at its start; returns the slots loaded (K,), in load order."""
        if self._recorded is None:
            self._recorded = np.zeros(sim.size, dtype=bool)
        loaded: list[np.ndarray] = []
        while True:
            ended = np.flatnonzero(sim.done & ~self._recorded)
            if ended.size:
                self.records += sim.summaries(ended)
                self._recorded[ended] = True
                if self.report is not None:
                    self.report(int(ended.size), float(sim.chi.mean()))
            free = np.flatnonzero(self._recorded)
            fresh = self._take(free.size) if free.size else None
            if fresh is None:
                break
            rows = free[: fresh.size]
            sim.load(rows, fresh)
            self._recorded[rows] = False
            loaded.append(rows)
        return np.concatenate(loaded) if loaded else np.zeros(0, dtype=np.int64)
