"""The multi-agent env's settings: ``config/marl.yaml`` (observation sizes, rewards, step cap)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from shepherd_core.params import CONFIG_DIR, Params, _load, _Validated

DEFAULT_MARL_FILE = CONFIG_DIR / "marl.yaml"


@dataclass(frozen=True)
class MarlConfig(_Validated):
    """What each herder observes (``observed_targets`` k_T and ``observed_herders`` k_H nearest, entries
    clipped to +-``observation_bound``), the team reward's gains (``chi_gain``, ``time_penalty`` 1/s,
    ``goal_bonus``), the per-agent approach and goal terms' gains and the step cap (``max_steps``; 0: the physics
    file's ``episode_steps_multi``)."""

    observed_targets: int
    observed_herders: int
    observation_bound: float
    chi_gain: float
    time_penalty: float
    goal_bonus: float
    approach_gain: float
    goal_gain: float
    max_steps: int

    RANGES = {
        "observed_targets": (0, 1000, True),
        "observed_herders": (0, 1000, True),
        "observation_bound": (0.0, math.inf, False),
        "chi_gain": (0.0, math.inf, True),
        "time_penalty": (0.0, math.inf, True),
        "goal_bonus": (0.0, math.inf, True),
        "approach_gain": (0.0, math.inf, True),
        "goal_gain": (0.0, math.inf, True),
        "max_steps": (0, 10**9, True),
    }

    def steps(self, params: Params) -> int:
        """The step cap: ``max_steps``, or the physics' ``episode_steps_multi`` where it is 0."""
        return self.max_steps or params.episode_steps_multi


def load_marl(path: str | Path | None = None, **overrides: Any) -> MarlConfig:
    """Load and validate the env's settings (default: the packaged ``marl.yaml``); ``overrides`` replace
    single keys and are validated the same way (ParamsError, a ValueError, with one line)."""
    return _load(MarlConfig, Path(path) if path is not None else DEFAULT_MARL_FILE, overrides)
