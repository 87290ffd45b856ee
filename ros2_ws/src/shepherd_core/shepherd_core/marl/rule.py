"""The committed decentralized rule as the multi-agent env's per-agent policy: the baseline to beat.

Each herder's command is the evaluator's: the paper's target selection among what it senses, the
driving policy on its S = [H, T*, P], the idle rule (``herding.yaml``) without a target, the
collision guard and, for unicycles, the tracking law, all through
:func:`shepherd_core.rollout.closed_loop_commands`, the one closed loop of
:func:`shepherd_core.rollout.run_batch`, called with the same arguments in the same order. The
rule's own state (the idle rule's memory, a unicycle's driving direction) lives here, one row per
herder, so an env whose every step takes the rule's actions runs the evaluator's episode bit for bit.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

import numpy as np

from shepherd_core import registry
from shepherd_core.params import HerdingConfig, Params, TrackingConfig
from shepherd_core.paths import default_model_path
from shepherd_core.rollout import HerderLoss, fresh_slots, closed_loop_commands
from shepherd_core.selection import Controller
from shepherd_core.sim import BatchSim
from shepherd_core.unicycle import command_limit


@lru_cache(maxsize=8)
def rule_controller(params: Params, model: str, limit: str) -> Controller:
    """The driving controller of ``model`` (default: the committed policy) under ``params``, loaded once."""
    return registry.make_controller("policy", params, model, limit)[0]


class RuleState:
    """The rule's state for the (B, N) herders of a batch: the idle rule's memory, the driving directions."""

    def __init__(
        self,
        sim: BatchSim,
        herding: HerdingConfig,
        tracking: TrackingConfig | None,
        sensing_radius: float | None,
        model: str | None = None,
    ) -> None:
        p = sim.params
        self.herding, self.tracking, self.sensing_radius = herding, tracking, sensing_radius
        path = str(default_model_path() if model is None else model)
        self.controller = rule_controller(p, path, command_limit(p, tracking))
        self.memory: Any = registry.idle_memory(herding, sim.herders.shape[:2], p, sensing_radius)
        self.direction = np.ones(sim.herders.shape[:2]) if p.unicycle else None

    def load(self, rows: np.ndarray, sim: BatchSim) -> None:
        """Fresh state for the episodes just started in ``rows`` (K,)."""
        rows = np.asarray(rows, dtype=np.int64)
        fresh_slots(rows, sim, self.memory, self.direction, self.herding, self.sensing_radius)

    def commands(self, sim: BatchSim, loss: HerderLoss | None) -> np.ndarray:
        """Every herder's command (B, N, 2) in the state of ``sim`` (a.u./s, or (v, omega) for unicycles);
        rows of finished episodes are meaningless."""
        return closed_loop_commands(
            self.controller,
            sim.herders,
            sim.yaw,
            sim.targets,
            sim.obstacles,
            sim.params,
            sim.metrics.steps * sim.params.dt,
            self.direction,
            self.tracking,
            None,
            self.sensing_radius,
            loss.active(sim) if loss is not None else None,
            ~sim.done,
            self.herding,
            self.memory,
        )
