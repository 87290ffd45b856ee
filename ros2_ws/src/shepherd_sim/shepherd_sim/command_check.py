"""The world's check of herder commands (a.u./s; unicycles: a.u./s and rad/s) and its latency statistic."""

from __future__ import annotations

import numpy as np


def percentile_ms(samples: list[float], q: float) -> float | None:
    """The ``q``-th percentile of ``samples`` (s) in ms; None without samples."""
    return float(np.percentile(samples, q) * 1e3) if samples else None


class CommandCheck:
    """Validates herder commands: NaN/inf rejected (zero), out-of-range clamped; counted, logged once."""

    def __init__(self, num_herders: int, limit: np.ndarray, logger) -> None:
        self.limit = np.asarray(limit, dtype=float)  # (2,): v_H per axis, or (v_max a.u./s, omega_max rad/s)
        self.logger = logger
        self.rejected = np.zeros(num_herders, dtype=np.int64)
        self.clamped = np.zeros(num_herders, dtype=np.int64)

    def __call__(self, ids: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The commands (K, 2) a.u./s to use for herders ``ids`` (K,) distinct that sent ``u`` (K, 2)."""
        bad = ~np.isfinite(u).all(axis=1)
        out = np.clip(np.where(bad[:, None], 0.0, u), -self.limit, self.limit)
        clamped = ~bad & (out != u).any(axis=1)
        for i, v in zip(ids[bad], u[bad]):
            if self.rejected[i] == 0:
                self.logger.warning(
                    f"herder {i}: non-finite command {v.tolist()} rejected (counts as zero; logged once)"
                )
        for i, v in zip(ids[clamped], u[clamped]):
            if self.clamped[i] == 0:
                self.logger.warning(
                    f"herder {i}: command {v.tolist()} beyond {self.limit.tolist()} clamped (logged once)"
                )
        self.rejected[ids[bad]] += 1
        self.clamped[ids[clamped]] += 1
        return out
