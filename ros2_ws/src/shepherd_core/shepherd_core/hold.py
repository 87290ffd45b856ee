"""The hold phase: an episode that runs ``hold_steps`` steps past its gathering time t_g.

"Gathered" is the paper's criterion, unchanged: t_g is the first step with chi >= chi*
(:mod:`shepherd_core.metrics`). With a hold of S s the episode goes on for round(S / dt) more
steps after t_g (the episode limit ``max_steps`` bounds the search for t_g only, not the hold),
and the :class:`HoldTracker` accounts chi over the hold's steps t_g + 1 .. t_g + S/dt:

- ``hold_min_chi``, ``hold_mean_chi``: the minimum and the mean of chi over those steps;
- ``hold_fraction_ge_0_99``: the fraction of them with chi >= 0.99 (at most 1 target in 100
  outside the goal);
- ``escaped``: the targets inside the goal at t_g that are outside it at the hold's end (left and
  not brought back; with chi* = 1 every target is inside at t_g, so this is M (1 - final chi)).

"Held" (an episode whose swarm the herders hold) is ``hold_fraction_ge_0_99 >= 0.99``: chi >= 0.99
on at least 99% of the hold's steps. With ``hold_steps`` = 0 nothing changes: the episode ends
at t_g, as before, and its record has no hold fields. Shapes: targets (B, M, 2) a.u.; per-episode
arrays (B,).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from shepherd_core.batch_rows import load_rows

HELD_CHI = 0.99  # chi of a held step: at most 1 target in 100 outside
HELD_FRACTION = 0.99  # fraction of held steps of a held episode
EPS = 1e-12  # as the gathering criterion (chi >= chi* - 1e-12)


def hold_steps_of(hold_s: float, dt: float) -> int:
    """Steps of a hold of ``hold_s`` s at step ``dt`` s; ValueError (one line) when negative or not finite."""
    if not (math.isfinite(hold_s) and hold_s >= 0):
        raise ValueError(f"hold_s must be a finite number of seconds >= 0, got {hold_s}")
    return int(round(hold_s / dt))


def inside_goal(targets: np.ndarray, goal_radius: float) -> np.ndarray:
    """(..., M) bool: in the closed goal disc, as the chi kernel counts (sqrt(x*x + y*y) <= rho_G)."""
    x, y = targets[..., 0], targets[..., 1]
    return np.sqrt(x * x + y * y) <= goal_radius


class HoldTracker:
    """chi over the hold phase of B episodes; updated by :class:`shepherd_core.sim.BatchSim` after each step."""

    ROWS = ("inside_at_tg", "count", "count_held", "chi_sum", "chi_min")
    """The per-episode arrays (:mod:`shepherd_core.batch_rows`)."""

    def __init__(self, num_episodes: int, num_targets: int, hold_steps: int, goal_radius: float) -> None:
        self.hold_steps = int(hold_steps)
        self.goal_radius = float(goal_radius)
        self.inside_at_tg = np.zeros((num_episodes, num_targets), dtype=bool)
        self.count = np.zeros(num_episodes, dtype=np.int64)  # hold steps accounted
        self.count_held = np.zeros(num_episodes, dtype=np.int64)  # of them with chi >= 0.99
        self.chi_sum = np.zeros(num_episodes)
        self.chi_min = np.full(num_episodes, np.inf)

    def _mark(self, targets: np.ndarray, metrics: Any, episodes: np.ndarray) -> None:
        new = episodes & (metrics.gathering_step == metrics.steps)
        for b in np.flatnonzero(new):
            self.inside_at_tg[b] = inside_goal(targets[b], self.goal_radius)

    def start(self, targets: np.ndarray, metrics: Any) -> None:
        """Step 0: episodes gathered already remember which targets are inside."""
        if self.hold_steps:
            self._mark(targets, metrics, np.ones(len(self.count), dtype=bool))

    def update(self, targets: np.ndarray, metrics: Any, episodes: np.ndarray) -> None:
        """After a step of the episodes ``episodes`` (B,) bool: account the chi of those in their hold."""
        if not self.hold_steps:
            return
        self._mark(targets, metrics, episodes)
        held = episodes & (metrics.gathering_step >= 0) & (metrics.steps > metrics.gathering_step)
        chi = metrics.chi[held]
        self.count[held] += 1
        self.count_held[held] += chi >= HELD_CHI - EPS
        self.chi_sum[held] += chi
        self.chi_min[held] = np.minimum(self.chi_min[held], chi)

    def load(self, rows: np.ndarray, fresh: "HoldTracker") -> None:
        """Episodes ``rows`` (K,) become those of ``fresh`` (a tracker of K episodes, started)."""
        load_rows(self, fresh, rows, self.ROWS)

    def done(self, metrics: Any) -> np.ndarray:
        """(B,) bool: gathered and held for ``hold_steps`` steps."""
        return (metrics.gathering_step >= 0) & (metrics.steps >= metrics.gathering_step + self.hold_steps)

    def record(self, b: int, targets: np.ndarray, dt: float, gathered: bool) -> dict[str, Any]:
        """Episode ``b``'s hold metrics (targets (M, 2) its current positions); NaN / -1 where it never gathered."""
        n = int(self.count[b])
        escaped = int((self.inside_at_tg[b] & ~inside_goal(targets, self.goal_radius)).sum()) if gathered else -1
        return {
            "hold_s": self.hold_steps * dt,
            "hold_steps": n,
            "hold_min_chi": float(self.chi_min[b]) if n else math.nan,
            "hold_mean_chi": float(self.chi_sum[b] / n) if n else math.nan,
            "hold_fraction_ge_0_99": float(self.count_held[b] / n) if n else math.nan,
            "escaped": escaped,
        }


HOLD_KEYS = ("hold_min_chi", "hold_mean_chi", "hold_fraction_ge_0_99", "escaped")


def held(record: dict[str, Any]) -> bool:
    """An episode record whose swarm was held: gathered, and chi >= 0.99 on >= 99% of its hold steps."""
    f = record.get("hold_fraction_ge_0_99")
    return f is not None and not (isinstance(f, float) and math.isnan(f)) and f >= HELD_FRACTION - EPS


def hold_summary(records: list[dict[str, Any]]) -> dict[str, Any] | None:
    """Over the gathered episodes of ``records`` (evaluator records with hold fields): how many were
    held, and mean / std / min of each hold metric; None when the records have no hold."""
    if not records or "hold_min_chi" not in records[0]:
        return None
    wins = [r for r in records if r["success"] and r.get("hold_steps")]

    def stat(key: str) -> dict[str, float | None]:
        a = np.asarray([r[key] for r in wins], dtype=float)
        if not a.size:
            return {"mean": None, "std": None, "min": None, "n": 0}
        return {"mean": float(a.mean()), "std": float(a.std()), "min": float(a.min()), "n": int(a.size)}

    n_held = sum(held(r) for r in wins)
    return {
        "hold_s": records[0]["hold_s"],
        "episodes_held": n_held,
        "held_rate": n_held / len(records),  # of all episodes: one never gathered is not held
        **{k: stat(k) for k in HOLD_KEYS},
    }
