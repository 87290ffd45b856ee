"""torch's profiler over one PPO update of the quick preset: which ops take the update's time.

The quick preset's agent and optimizer from seed 0 on a 32,768-row rollout (256 envs x 128 steps, 32
minibatches of 1024, the critic's epochs the actor's: the same work on trees before and after the preset's
64-step rollouts and its critic epochs), synthetic
and seeded,
one warm-up update, then one update under ``torch.profiler`` (CPU, 1 torch thread). Prints the
profiler's table by self CPU time (its overhead inflates short ops) and the wall time of the
profiled and an unprofiled update.

  python experiments/speed/update_profile.py [--rows 20]
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import torch
from torch.profiler import ProfilerActivity, profile

from shepherd_core.learn.networks import ActorCritic
from shepherd_core.learn.ppo_config import preset
from shepherd_core.learn.update import RolloutBatch, agent_optimizer, ppo_update
from shepherd_core.params import load_params


def setup(idle: bool = False) -> tuple:
    """(agent, optimizer, config, rollout, flat buffers) of the quick preset from seed 0 on a synthetic
    32,768-row rollout (seeded; 256 envs x 128 steps, 32 minibatches); ``idle``: every 7th row idle (a fleet's
    waiting herders)."""
    torch.set_num_threads(1)
    torch.manual_seed(0)
    cfg = dataclasses.replace(preset("quick"), num_envs=256, num_steps=128, num_minibatches=32)
    if hasattr(cfg, "critic_epochs"):  # the critic's epochs the actor's, as on trees before the field
        cfg = dataclasses.replace(cfg, critic_epochs=0)
    agent = ActorCritic(load_params(), cfg.hidden_layers, cfg.hidden_units, cfg.obs_features)
    flat, opt = agent_optimizer(agent, cfg.learning_rate, cfg.fused_adam)
    g = torch.Generator().manual_seed(1)
    n = cfg.batch_size
    acting = torch.ones(n, dtype=torch.bool)
    if idle:
        acting[::7] = False

    def draw(*shape: int) -> torch.Tensor:
        return torch.randn(*shape, generator=g)

    batch = RolloutBatch(draw(n, 6) * 10, draw(n, 2), draw(n) - 2, draw(n), draw(n), acting)
    return agent, opt, cfg, batch, flat


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rows", type=int, default=20, help="table rows")
    args = ap.parse_args()
    agent, opt, cfg, batch, flat = setup()
    ppo_update(agent, opt, cfg, batch, 0.01, flat)
    t0 = time.perf_counter()
    ppo_update(agent, opt, cfg, batch, 0.01, flat)
    plain = time.perf_counter() - t0
    with profile(activities=[ProfilerActivity.CPU]) as prof:
        t0 = time.perf_counter()
        ppo_update(agent, opt, cfg, batch, 0.01, flat)
        profiled = time.perf_counter() - t0
    print(prof.key_averages().table(sort_by="self_cpu_time_total", row_limit=args.rows))
    print(f"update wall: {plain:.3f} s unprofiled, {profiled:.3f} s profiled")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
