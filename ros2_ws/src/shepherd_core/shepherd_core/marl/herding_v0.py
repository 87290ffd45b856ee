"""``herding_v0``: the multi-agent shepherding env in PettingZoo's module convention (as ``simple_spread_v3``).

``parallel_env(herders=10, targets=100, obstacles=3, **kwargs)`` gives the ParallelEnv
(:class:`~shepherd_core.marl.parallel.HerdingParallelEnv`), ``env(**kwargs)`` the AEC env through
PettingZoo's ``parallel_to_aec``, ``raw_env`` the same; ``batch_env`` the batched interface
(:class:`~shepherd_core.marl.batch.HerdingBatch`). docs/marl.md describes them.
"""

from __future__ import annotations

from typing import Any

from pettingzoo.utils.conversions import parallel_to_aec

from shepherd_core.marl.batch import HerdingBatch
from shepherd_core.marl.parallel import HerdingParallelEnv

metadata = HerdingParallelEnv.metadata


def parallel_env(herders: int = 10, targets: int = 100, obstacles: int = 3, **kwargs: Any) -> HerdingParallelEnv:
    """The ParallelEnv of one episode (keyword arguments: :class:`HerdingBatch`'s and ``render_mode``)."""
    return HerdingParallelEnv(herders, targets, obstacles, **kwargs)


def env(herders: int = 10, targets: int = 100, obstacles: int = 3, **kwargs: Any):
    """The AEC env: :func:`parallel_env` through ``pettingzoo.utils.conversions.parallel_to_aec``."""
    return parallel_to_aec(parallel_env(herders, targets, obstacles, **kwargs))


raw_env = env


def batch_env(herders: int = 10, targets: int = 100, obstacles: int = 3, **kwargs: Any) -> HerdingBatch:
    """B episodes at once (arrays (B, N, ...)); ``reset(seeds)`` sets B."""
    return HerdingBatch(herders, targets, obstacles, **kwargs)
