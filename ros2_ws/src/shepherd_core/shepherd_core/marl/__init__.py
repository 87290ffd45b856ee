"""The multi-agent shepherding env (PettingZoo): ``shepherd_core.marl.herding_v0`` and its pieces.

settings      config/marl.yaml: observation sizes, reward gains, step cap
spaces        each herder's observation layout and action space, computed for a batch
rewards       the team reward and the per-agent term
batch         HerdingBatch: B episodes over BatchSim, arrays (B, N, ...)
rule          the committed decentralized rule as a per-agent policy (the baseline)
parallel      HerdingParallelEnv: the PettingZoo ParallelEnv, a batch of one
render        rgb_array frames through the animation's renderer
herding_v0    parallel_env / env / raw_env / batch_env, PettingZoo's module convention
ippo          the example: independent PPO with shared parameters, through the batched interface
"""

from __future__ import annotations

from typing import Any


def parallel_env(herders: int = 10, targets: int = 100, obstacles: int = 3, **kwargs: Any):
    """:func:`shepherd_core.marl.herding_v0.parallel_env` (imported on first use)."""
    from shepherd_core.marl import herding_v0

    return herding_v0.parallel_env(herders, targets, obstacles, **kwargs)


def env(herders: int = 10, targets: int = 100, obstacles: int = 3, **kwargs: Any):
    """:func:`shepherd_core.marl.herding_v0.env`: the AEC env."""
    from shepherd_core.marl import herding_v0

    return herding_v0.env(herders, targets, obstacles, **kwargs)
