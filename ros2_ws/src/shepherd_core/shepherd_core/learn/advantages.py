"""PPO's rollout arithmetic: stepping with time-limit bootstrapping, GAE(lambda) advantages and
the critic's explained variance. Tensors are float32, (T, B) over T rollout steps of B episodes."""

from __future__ import annotations

from typing import Callable

import numpy as np
import torch

from shepherd_core.driving_env import DrivingBatch


def step_and_bootstrap(
    envs: DrivingBatch, actions: np.ndarray, value: Callable[[torch.Tensor], torch.Tensor], gamma: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Step every episode with ``actions`` (B, 2) a.u./s; returns reward, training reward, terminated, truncated (B,).

    A time-limit end is not a terminal state: a truncated (not terminated) episode's
    training reward adds gamma V(s_T), the value of its final observation (taken here, after
    the step and before any reset). A terminated episode's return ends with its reward.
    """
    reward, terminated, truncated = envs.step(actions)
    train_reward = reward
    if truncated.any():
        with torch.no_grad():
            v_last = value(torch.as_tensor(envs.observations()[truncated], dtype=torch.float32)).numpy()
        train_reward = reward.copy()
        train_reward[truncated] += gamma * v_last
    return reward, train_reward, terminated, truncated


def gae(
    rewards: torch.Tensor, values: torch.Tensor, dones: torch.Tensor, next_value: torch.Tensor, gamma: float, lam: float
) -> tuple[torch.Tensor, torch.Tensor]:
    """Advantages and returns (T, B) by GAE(lambda) over a rollout of T steps of B episodes.

    rewards (T, B): training rewards (truncations already bootstrapped, see
    :func:`step_and_bootstrap`); values (T, B): V(s_t); dones (T, B): 1 where an episode
    ended at step t (terminated or truncated), so no advantage looks past an episode's end;
    next_value (B,): V of the observation after the last step.
    """
    steps = rewards.shape[0]
    adv = torch.zeros_like(rewards)
    last = torch.zeros_like(next_value)
    for t in reversed(range(steps)):
        nv = next_value if t == steps - 1 else values[t + 1]
        nonterminal = 1.0 - dones[t]
        delta = rewards[t] + gamma * nv * nonterminal - values[t]
        last = delta + gamma * lam * nonterminal * last
        adv[t] = last
    return adv, adv + values


def explained_variance(predicted: torch.Tensor, target: torch.Tensor) -> float:
    """1 - Var(target - predicted) / Var(target) (CleanRL's diagnostic of the critic); nan if Var(target) = 0."""
    y_pred, y_true = predicted.numpy(), target.numpy()
    var_y = np.var(y_true)
    return float("nan") if var_y == 0 else float(1.0 - np.var(y_true - y_pred) / var_y)
