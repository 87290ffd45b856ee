"""The multi-agent env's rewards (``config/marl.yaml``), per step.

Team reward of an episode (every herder alive at the step's start gets it):
``chi_gain (chi(t + dt) - chi(t)) - time_penalty dt + goal_bonus [chi* first reached this step]``,
0 once the episode has ended. Per-agent terms of herder n with a target T*_n (0 without one), eq. 9's
on its own target: ``- approach_gain |T*_n - H_n| / R`` and ``- goal_gain max(|T*_n| - rho_G, 0) / R``,
read from its observation.
"""

from __future__ import annotations

import numpy as np

from shepherd_core.marl.settings import MarlConfig
from shepherd_core.marl.spaces import target_offset_at


def team_reward(
    chi_before: np.ndarray,
    chi_after: np.ndarray,
    gathered_before: np.ndarray,
    gathered_after: np.ndarray,
    config: MarlConfig,
    dt: float,
) -> np.ndarray:
    """(B,) the team reward of one step from chi and whether chi* was reached, before and after (B,).
    Episodes that had ended before the step (chi unchanged, already gathered or capped) are given 0 by
    the caller's ``alive`` mask."""
    reached = np.asarray(gathered_after) & ~np.asarray(gathered_before)
    return config.chi_gain * (chi_after - chi_before) - config.time_penalty * dt + config.goal_bonus * reached


def herder_rewards(
    team: np.ndarray, obs: np.ndarray, has_target: np.ndarray, config: MarlConfig, unicycle: bool, rho_over_r: float
) -> np.ndarray:
    """(B, N) each herder's reward: the team's (B,) plus its approach and goal terms, read from its
    observation (B, N, D) (its position and target offset, in units of R) where it has a target (B, N)."""
    out = np.repeat(np.asarray(team, dtype=float)[:, None], obs.shape[1], axis=1)
    if config.approach_gain > 0 or config.goal_gain > 0:
        at = target_offset_at(unicycle)
        offset = obs[..., at : at + 2].astype(float)
        target = obs[..., 0:2].astype(float) + offset
        outside = np.maximum(np.hypot(target[..., 0], target[..., 1]) - rho_over_r, 0.0)
        shaping = config.approach_gain * np.hypot(offset[..., 0], offset[..., 1]) + config.goal_gain * outside
        out -= np.where(has_target, shaping, 0.0)
    return out
