"""The example learner: independent PPO with shared parameters on herding_v0, through the batched interface.

Every herder is one row of one policy (parameter sharing, the usual "independent PPO" baseline); each
acts on its own observation (:mod:`shepherd_core.marl.spaces`). The pieces are the project's trainer's:
the actor-critic (:class:`~shepherd_core.learn.networks.ActorCritic` with plain MLPs,
:func:`~shepherd_core.learn.networks.mlp`), time-limit bootstrapping and GAE
(:mod:`shepherd_core.learn.advantages`) and the update (:func:`shepherd_core.learn.update.ppo_update`).
Every ``--eval-every`` updates the mean action is evaluated on the seeds ``EVAL_SEED`` + 0..E-1, where
the committed rule (:mod:`shepherd_core.marl.rule`) is run too, as the reference line.

    python -m shepherd_core.marl.ippo --out results/marl.json   # docs/marl.md: the section "ippo" of OUT
"""

from __future__ import annotations

import argparse
import dataclasses
import shlex
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np
import torch

from shepherd_core.evaluation.record_files import write_section
from shepherd_core.learn.advantages import gae, step_and_bootstrap
from shepherd_core.learn.networks import ActorCritic, mlp
from shepherd_core.learn.ppo_config import PPOConfig
from shepherd_core.learn.update import RolloutBatch, agent_optimizer, ppo_update
from shepherd_core.machine import machine_info
from shepherd_core.marl.batch import HerdingBatch
from shepherd_core.marl.settings import load_marl
from shepherd_core.params import Params

EVAL_SEED = 1_000_000_000  # the evaluation episodes' seeds start here (training seeds count from seed * 10**6)


@dataclass(frozen=True)
class IPPOConfig:
    """The example's run: the scenario (N, M, C), its step cap and per-agent gains (marl.yaml keys),
    E episodes stepped together, PPO's settings, the evaluation's episodes and cadence."""

    herders: int = 2
    targets: int = 5
    obstacles: int = 0
    max_steps: int = 3000  # 30 s
    approach_gain: float = 0.01
    goal_gain: float = 0.01
    envs: int = 64
    num_steps: int = 128
    updates: int = 600
    update_epochs: int = 4
    num_minibatches: int = 8
    learning_rate: float = 3e-4
    gamma: float = 0.995
    gae_lambda: float = 0.95
    ent_coef: float = 0.0
    hidden_units: int = 64
    hidden_layers: int = 2
    eval_every: int = 100
    eval_episodes: int = 50
    seed: int = 0

    def ppo(self) -> PPOConfig:
        """The trainer's config of these settings: every herder of every episode is one of ``num_envs`` rows."""
        return PPOConfig(
            num_envs=self.envs * self.herders,
            num_steps=self.num_steps,
            update_epochs=self.update_epochs,
            num_minibatches=self.num_minibatches,
            learning_rate=self.learning_rate,
            gamma=self.gamma,
            gae_lambda=self.gae_lambda,
            ent_coef=self.ent_coef,
            seed=self.seed,
            polish_steps=0,
        )


class SharedAgent(ActorCritic):
    """The trainer's Gaussian actor-critic on the flat observation (D,): MLPs of ``layers`` x ``units``."""

    def __init__(self, params: Params, inputs: int, units: int, layers: int) -> None:
        super().__init__(params)
        self.frame = False  # plain MLPs on the observation: encode() passes it through
        self.actor = mlp((inputs, *(units,) * layers, 2), 0.01)
        self.critic = mlp((inputs, *(units,) * layers, 1), 1.0)


class HerderRows:
    """A :class:`HerdingBatch` as the trainer's rows (the interface of
    :func:`~shepherd_core.learn.advantages.step_and_bootstrap`): row b * N + n is herder n of episode b."""

    def __init__(self, batch: HerdingBatch) -> None:
        self.batch = batch

    def observations(self) -> np.ndarray:
        return self.batch.obs.reshape(-1, self.batch.obs.shape[-1])

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        b = self.batch
        result = b.step(np.asarray(actions).reshape(b.size, -1, 2))
        return result.reward.reshape(-1), result.terminated.reshape(-1), result.truncated.reshape(-1)


def make_batch(cfg: IPPOConfig) -> HerdingBatch:
    """The example's env: the packaged settings with its step cap and per-agent gains."""
    config = load_marl(max_steps=cfg.max_steps, approach_gain=cfg.approach_gain, goal_gain=cfg.goal_gain)
    return HerdingBatch(cfg.herders, cfg.targets, cfg.obstacles, config=config)


def run_episodes(batch: HerdingBatch, seeds: list[int], act: Callable[[HerdingBatch], np.ndarray]) -> dict[str, Any]:
    """Success rate, mean t_g s (successes), mean final chi and mean return (per herder) of ``seeds`` under ``act``."""
    batch.reset(seeds)
    ret = np.zeros(len(seeds))
    while not batch.done.all():
        ret += batch.step(act(batch)).reward.mean(axis=1)
    infos = [batch.info(b) for b in range(len(seeds))]
    t_g = [i["t_g"] for i in infos if i["t_g"] is not None]
    return {
        "success": len(t_g) / len(seeds),
        "t_g_mean_s": float(np.mean(t_g)) if t_g else None,
        "chi_mean": float(np.mean([i["chi"] for i in infos])),
        "return_mean": float(ret.mean()),
    }


def policy_actions(agent: SharedAgent) -> Callable[[HerdingBatch], np.ndarray]:
    """The agent's mean action of every herder, (B, N, 2) a.u./s."""

    def act(batch: HerdingBatch) -> np.ndarray:
        with torch.no_grad():
            obs = torch.as_tensor(batch.obs.reshape(-1, batch.obs.shape[-1]))
            return agent.to_env_action(agent.actor(obs)).numpy().astype(float).reshape(batch.size, -1, 2)

    return act


def train(cfg: IPPOConfig, progress: Callable[[dict], None] | None = None) -> dict[str, Any]:
    """Train for ``cfg.updates`` updates; returns the rule's reference and the curve (one point per evaluation)."""
    ppo = cfg.ppo()
    torch.set_num_threads(1)
    torch.manual_seed(cfg.seed)
    batch = make_batch(cfg)
    if batch.params.unicycle:
        raise ValueError("the example drives holonomic herders (herder_model: holonomic)")
    rows, width, n = HerderRows(batch), batch.observation_space.shape[0], cfg.herders
    agent = SharedAgent(batch.params, width, cfg.hidden_units, cfg.hidden_layers)
    flat, optimizer = agent_optimizer(agent, cfg.learning_rate)
    eval_seeds = [EVAL_SEED + i for i in range(cfg.eval_episodes)]
    rule = run_episodes(make_batch(cfg), eval_seeds, lambda b: b.rule_actions())
    next_seed = cfg.seed * 10**6
    batch.reset(list(range(next_seed, next_seed + cfg.envs)))
    next_seed += cfg.envs
    T, R = cfg.num_steps, cfg.envs * n
    bufs = {k: torch.zeros((T, R)) for k in ("logp", "rew", "done", "val")}
    obs_buf, act_buf, acting_buf = torch.zeros((T, R, width)), torch.zeros((T, R, 2)), torch.zeros((T, R), dtype=bool)
    curve, ended, start = [], [], time.perf_counter()
    for update in range(1, cfg.updates + 1):
        for t in range(T):
            obs = torch.as_tensor(rows.observations())
            obs_buf[t], acting_buf[t] = obs, torch.as_tensor(batch.alive.reshape(-1))
            with torch.no_grad():
                action, bufs["logp"][t] = agent.sample(obs)
                bufs["val"][t] = agent.value(obs)
            act_buf[t] = action
            env_action = agent.to_env_action(action).numpy().astype(float)
            _, train_reward, terminated, truncated = step_and_bootstrap(rows, env_action, agent.value, cfg.gamma)
            done = terminated | truncated
            bufs["rew"][t] = torch.as_tensor(train_reward, dtype=torch.float32)
            bufs["done"][t] = torch.as_tensor(done, dtype=torch.float32)
            finished = np.flatnonzero(batch.done)
            if finished.size:
                ended += [batch.info(b)["t_g"] is not None for b in finished]
                batch.reset_rows(finished, list(range(next_seed, next_seed + finished.size)))
                next_seed += finished.size
        with torch.no_grad():
            next_value = agent.value(torch.as_tensor(rows.observations()))
            adv, returns = gae(bufs["rew"], bufs["val"], bufs["done"], next_value, cfg.gamma, cfg.gae_lambda)
        rollout = RolloutBatch(
            obs_buf.reshape(-1, width),
            act_buf.reshape(-1, 2),
            bufs["logp"].reshape(-1),
            adv.reshape(-1),
            returns.reshape(-1),
            acting_buf.reshape(-1),
        )
        ppo_update(agent, optimizer, ppo, rollout, ppo.ent_coef, flat)
        if update % cfg.eval_every == 0 or update == cfg.updates:
            point = {
                "update": update,
                "env_steps": update * T * cfg.envs,
                "agent_steps": update * T * R,
                "wall_s": round(time.perf_counter() - start, 1),
                "train_episodes": len(ended),
                "train_success_recent": float(np.mean(ended[-100:])) if ended else None,
                **{f"eval_{k}": v for k, v in run_episodes(make_batch(cfg), eval_seeds, policy_actions(agent)).items()},
            }
            curve.append(point)
            if progress is not None:
                progress(point)
    return {"rule": rule, "curve": curve}


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = argparse.ArgumentParser(prog="python -m shepherd_core.marl.ippo", description=__doc__.splitlines()[0])
    for f in dataclasses.fields(IPPOConfig):
        parser.add_argument("--" + f.name.replace("_", "-"), type=type(f.default), default=f.default)
    parser.add_argument("--out", type=Path, default=Path("runs/marl.json"))
    args = parser.parse_args(argv)
    cfg = IPPOConfig(**{f.name: getattr(args, f.name) for f in dataclasses.fields(IPPOConfig)})
    if cfg.updates < 1 or cfg.eval_every < 1 or cfg.eval_episodes < 1 or cfg.envs < 1:
        print("ippo: error: --updates, --eval-every, --eval-episodes and --envs must be >= 1", file=sys.stderr)
        return 2
    report = {"command": "python -m shepherd_core.marl.ippo " + shlex.join(argv), "machine": machine_info()}
    try:
        result = train(cfg, lambda p: print(_line(p), file=sys.stderr, flush=True))
    except ValueError as exc:
        print(f"ippo: error: {exc}", file=sys.stderr)
        return 2
    write_section(args.out, "ippo", {**report, "config": dataclasses.asdict(cfg), **result})
    print(f"rule: success {result['rule']['success']:.2f}; wrote {args.out}")
    return 0


def _line(p: dict) -> str:
    return (
        f"update {p['update']}: {p['env_steps']} env steps, {p['wall_s']} s, eval success {p['eval_success']:.2f}, "
        f"chi {p['eval_chi_mean']:.2f}, return {p['eval_return_mean']:.1f}"
    )


if __name__ == "__main__":
    sys.exit(main())
