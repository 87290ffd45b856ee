"""PPO for the 1H-1T driving policy (Sec. IV.A, Table II), in the style of CleanRL's ppo_continuous_action.

Run ``python -m shepherd_core.learn.ppo --help`` (or ``scripts/train``). The defaults of
:class:`PPOConfig` are the committed model's recipe (``scripts/train --run-dir RUN`` retrains
it); ``--preset table2`` gives the paper's Table II. A run directory holds ``config.json``
(the PPO config, physics and training settings, and the command line), ``progress.csv`` (one
row per update), ``episodes.csv`` (one row per finished episode), ``checkpoint.pt``
(resumable state) and ``agent_<env steps>.pt`` snapshots; ``scripts/export_policy`` turns a
snapshot into the deployed TorchScript module.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import math
import shlex
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np
import torch
from torch import nn

from shepherd_core.driving_env import DrivingBatch
from shepherd_core.fleet_env import FleetBatch
from shepherd_core.learn.networks import ActorCritic
from shepherd_core.network import FEATURES, PAPER, Architecture
from shepherd_core.scenario import ScenarioError, check_scenario_args
from shepherd_core.params import (
    HerdingConfig,
    Params,
    ParamsError,
    TrackingConfig,
    TrainingConfig,
    load_herding,
    load_params,
    load_tracking,
    load_training,
)


@dataclass
class PPOConfig:
    """Hyperparameters. The defaults are the committed model's recipe (models/driving_policy.json).

    They equal Table II (see :data:`PRESETS`) except where marked as a departure; docs/training.md's
    "departures from Table II" table gives each one's reason.
    """

    learning_rate: float = 5e-4
    gamma: float = 0.995  # departure (Table II: 0.98): the detour around an obstacle must pay within the horizon
    gae_lambda: float = 0.95
    clip_coef: float = 0.2
    ent_coef: float = 0.01
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    # Departure: 128 x 256 (Table II: 8 x 4096) and 32 minibatches of 1024 (Table II: 128 of
    # 256): the same 32,768-step batch with 4x fewer, cheaper-per-row gradient steps.
    num_envs: int = 128
    num_steps: int = 256
    update_epochs: int = 10
    num_minibatches: int = 32
    hidden_layers: int = PAPER.hidden_layers
    hidden_units: int = PAPER.hidden_units
    obs_features: str = (
        PAPER.features
    )  # departure: the obstacle frame (see ObstacleFrame); "scaled" is the paper's S/R input
    # 310 updates of 32,768 steps: the committed snapshot agent_00010158080.pt is the run's last.
    # (That run was started with --total-steps 60000000 and stopped after this snapshot;
    # total_steps only sets the number of updates, so the updates up to it are the same.)
    total_steps: int = 10_158_080
    seed: int = 3
    norm_adv: bool = True  # departure: per-minibatch advantage normalisation (CleanRL default)
    anneal_lr: bool = False
    # Entropy coefficient linearly from ent_coef to 0 over the run (the deployed actor is the mean: less noise
    # late in training).
    anneal_ent: bool = False
    checkpoint_every: int = 10  # updates between checkpoints
    init_from: str = ""  # agent snapshot to start from (a second training phase), "" = fresh
    # > 0: the exploration std (units of v_H) held at this value instead of learned (the
    # polish phase below; no entropy bonus then).
    fixed_std: float = 0.0
    # Departure: a second, low-noise phase of this many env steps from the last snapshot,
    # with the settings of POLISH below and training.yaml's polish_p_obs, polish_p_face (0 = none). The
    # deployed actor is the mean: this phase trains on the states that mean visits.
    polish_steps: int = 6_000_000
    torch_threads: int = 1

    @property
    def batch_size(self) -> int:
        return self.num_envs * self.num_steps

    @property
    def minibatch_size(self) -> int:
        return self.batch_size // self.num_minibatches


PRESETS: dict[str, dict[str, Any]] = {  # neither has the polish phase (as measured)
    # The paper's Table II, its S/R input and its 1.2e8 training steps (the reward gains k_a,
    # k_s, k_c of Table II are training.yaml's; effort_scale and the episode limit are there too).
    "table2": dict(
        learning_rate=5e-4,
        gamma=0.98,
        gae_lambda=0.95,
        clip_coef=0.2,
        ent_coef=0.01,
        vf_coef=0.5,
        max_grad_norm=0.5,
        num_envs=8,
        num_steps=4096,
        update_epochs=10,
        num_minibatches=128,
        hidden_layers=5,
        hidden_units=64,
        obs_features="scaled",
        total_steps=120_000_000,
        polish_steps=0,
    ),
    # Minutes to 99%: the recipe's 1024-row minibatches in 4 epochs instead of 10 over 256 envs x
    # 128 steps, learning rate and entropy bonus annealed to 0. An update's cost is per row and
    # epoch, nearly independent of the minibatch size, so fewer epochs are what saves time; small
    # minibatches give 4x the gradient steps of 4096-row ones for the same cost, which reach 99%
    # in fewer env steps (results/training/fast_preset.md, docs/training.md).
    "fast": dict(
        num_envs=256,
        num_steps=128,
        update_epochs=4,
        num_minibatches=32,
        anneal_lr=True,
        anneal_ent=True,
        total_steps=20_000_000,
        polish_steps=0,
    ),
}

POLISH: dict[str, Any] = dict(
    num_envs=256,
    num_steps=128,
    update_epochs=4,
    num_minibatches=8,
    learning_rate=2e-4,
    anneal_lr=True,
    anneal_ent=False,
    ent_coef=0.0,
    fixed_std=0.3,
    gamma=0.998,
)
"""The polish phase's settings over the main run's (docs/training.md): 256 envs
x 128 steps in 4 epochs of 8 minibatches, a learning rate annealed from 2e-4 to 0, the exploration
std fixed at 0.3 v_H (the main phase ends near 0.7), gamma 0.998 (a 5 s horizon: the slow detours
count); its episodes start in the cone with training.yaml's polish_p_obs and, of those, at the
obstacle's face with its polish_p_face (results/training/polish.md)."""
POLISH_DIR = "polish"
"""Sub-folder of a run directory that holds its polish phase (a run directory of its own)."""


def polish_config(config: PPOConfig, snapshot: Path) -> PPOConfig:
    """The polish phase of ``config``: :data:`POLISH` over it, ``polish_steps`` long, starting from ``snapshot``."""
    return dataclasses.replace(
        config, **POLISH, total_steps=config.polish_steps, polish_steps=0, init_from=str(snapshot)
    )


def preset(name: str) -> PPOConfig:
    """The defaults with a named preset applied (``"table2"``: the paper's Table II)."""
    return PPOConfig(**PRESETS[name])


class Logger:
    """CSV logs of updates and finished episodes (appending on resume)."""

    def __init__(self, run_dir: Path, resume: bool) -> None:
        mode = "a" if resume else "w"
        self._upd = open(run_dir / "progress.csv", mode, newline="")
        self._eps = open(run_dir / "episodes.csv", mode, newline="")
        self.updates = csv.writer(self._upd)
        self.episodes = csv.writer(self._eps)
        if not resume:
            self.updates.writerow(
                [
                    "update",
                    "env_steps",
                    "wall_s",
                    "steps_per_s",
                    "episodes",
                    "success_rate_recent",
                    "return_recent",
                    "length_recent",
                    "policy_loss",
                    "value_loss",
                    "entropy",
                    "approx_kl",
                    "std",
                    "clip_fraction",
                    "explained_variance",
                ]
            )
            self.episodes.writerow(["env_steps", "episode_return", "length", "success"])

    def flush(self) -> None:
        self._upd.flush()
        self._eps.flush()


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


class SnapshotError(ValueError):
    """An ``--init-from`` file that is not an agent snapshot the trainer can start from."""


def load_snapshot(path: Path) -> dict[str, torch.Tensor]:
    """The agent state dict in ``path`` (an ``agent_<steps>.pt`` of a run dir); SnapshotError if it
    is missing, a TorchScript export (models/*.pt) or not a state dict."""
    if not path.is_file():
        raise SnapshotError(f"--init-from {path}: no such file")
    try:
        with warnings.catch_warnings():  # torch warns before refusing a TorchScript archive
            warnings.simplefilter("ignore", UserWarning)
            state = torch.load(path, weights_only=True)
    except Exception as exc:  # torch raises RuntimeError, UnpicklingError, EOFError, ... by cause
        hint = " (a TorchScript export; pass a run dir's agent_<steps>.pt)" if "TorchScript" in str(exc) else ""
        raise SnapshotError(f"--init-from {path}: not an agent snapshot{hint}") from None
    if not isinstance(state, dict) or not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise SnapshotError(f"--init-from {path}: not an agent state dict")
    return state


def save_checkpoint(path: Path, agent: ActorCritic, optimizer: torch.optim.Optimizer, state: dict) -> None:
    tmp = path.with_suffix(".tmp")
    torch.save({"agent": agent.state_dict(), "optimizer": optimizer.state_dict(), **state}, tmp)
    tmp.replace(path)  # atomic: an interrupted save never corrupts the previous checkpoint


TRAIN_SCRIPT = "scripts/train"


def write_run_config(
    path: Path,
    config: PPOConfig,
    params: Params,
    training: TrainingConfig,
    argv: Sequence[str] | None,
    resuming: bool,
    tracking: TrackingConfig | None = None,
    herding: HerdingConfig | None = None,
) -> None:
    """Write ``config.json``: the PPO config, both settings files' values and the trainer's argv (or null);
    for unicycle herders also the tracking law's settings (``tracking``, default ``config/unicycle.yaml``).

    A resumed run with the same PPO config keeps the argv that started it.
    """
    record = {
        "ppo": dataclasses.asdict(config),
        "params": params.as_dict(),
        "training": training.as_dict(),
        "argv": None if argv is None else list(argv),
    }
    if params.unicycle:  # the tracking law the env drove the unicycle with
        record["tracking"] = (tracking if tracking is not None else load_tracking()).as_dict()
    if herding is not None:  # the fleet task's idle rule
        record["herding"] = herding.as_dict()
    if resuming and path.exists():
        before = json.loads(path.read_text())
        if before.get("ppo") == record["ppo"] and before.get("argv") is not None:
            record["argv"] = before["argv"]
    path.write_text(json.dumps(record, indent=2))


def config_argv(config: PPOConfig) -> list[str]:
    """Trainer arguments that give ``config`` whatever the defaults are: one flag per field."""
    argv: list[str] = []
    for field in dataclasses.fields(PPOConfig):
        argv += ["--" + field.name.replace("_", "-"), str(getattr(config, field.name))]
    return argv


def training_command(run_config: dict[str, Any], run_dir: Path) -> str:
    """The shell command that trains a run, from its ``config.json`` (runs as written).

    The recorded argv if the trainer was started from its command line; otherwise (a run
    from :func:`train` called in Python, or one older than the argv record) every PPO flag
    and ``--run-dir``. Settings passed as Python objects rather than files cannot be named
    on a command line: ``config.json`` records their values.
    """
    argv = run_config.get("argv")
    if argv is None:
        argv = config_argv(PPOConfig(**run_config["ppo"])) + ["--run-dir", str(run_dir)]
    return shlex.join([TRAIN_SCRIPT, *argv])


def train(
    config: PPOConfig,
    run_dir: Path,
    params: Params | None = None,
    training: TrainingConfig | None = None,
    resume: bool = False,
    progress: bool = True,
    argv: Sequence[str] | None = None,
    tracking: TrackingConfig | None = None,
    herding: HerdingConfig | None = None,
) -> ActorCritic:
    """Train with PPO; returns the final agent. Resumes from ``run_dir/checkpoint.pt`` if asked.

    With ``config.polish_steps`` > 0 the polish phase follows in ``run_dir/polish``
    (:func:`polish_config`; resumed from its own checkpoint) and its agent is returned.

    ``params`` and ``training`` default to the packaged shepherd.yaml and training.yaml, ``tracking``
    (unicycle herders: the law the env drives with) to the packaged unicycle.yaml, ``herding`` (the
    idle rule of the fleet task, ``training.fleet_herders`` > 0) to the packaged herding.yaml.
    ``argv`` (the trainer's command-line arguments, if it was started from one) is recorded
    in ``config.json`` so that the export can write the command that made the run.
    """
    params = params if params is not None else load_params()
    training = training if training is not None else load_training()
    run_dir.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(config.torch_threads)
    torch.manual_seed(config.seed)
    rng = np.random.default_rng(config.seed)
    agent = ActorCritic(params, config.hidden_layers, config.hidden_units, config.obs_features)
    optimizer = torch.optim.Adam(agent.parameters(), lr=config.learning_rate, eps=1e-5)
    ckpt_path = run_dir / "checkpoint.pt"
    num_updates = max(1, config.total_steps // config.batch_size)
    start_update, global_step, wall_before, episodes_done = 1, 0, 0.0, 0
    arch = Architecture(config.obs_features)
    width = arch.inputs  # 8: the driving direction too (frame_heading)
    if training.fleet_herders > 0:
        batch = FleetBatch
        envs = FleetBatch(config.num_envs, params, training, rng, tracking, arch.heading, herding)
    else:
        batch = DrivingBatch
        envs = DrivingBatch(config.num_envs, params, training, rng, tracking, heading_obs=arch.heading)
    resuming = resume and ckpt_path.exists()
    if resuming:
        ck = torch.load(ckpt_path, weights_only=False)
        agent.load_state_dict(ck["agent"])
        optimizer.load_state_dict(ck["optimizer"])
        start_update, global_step, wall_before, episodes_done = (
            ck["update"] + 1,
            ck["global_step"],
            ck["wall_s"],
            ck["episodes"],
        )
        rng.bit_generator.state = ck["rng"]
        torch.set_rng_state(ck["torch_rng"])
        for name in batch.STATE:  # checkpoints before the unicycle's yaw and direction lack them
            if name in ck["envs"]:
                setattr(envs, name, ck["envs"][name])
    else:
        if config.init_from:
            agent.load_state_dict(load_snapshot(Path(config.init_from)))
        envs.reset()
    if config.fixed_std > 0:
        with torch.no_grad():
            agent.log_std.fill_(math.log(config.fixed_std))
        agent.log_std.requires_grad_(False)
    fleet_herding = envs.herding if batch is FleetBatch else None
    write_run_config(run_dir / "config.json", config, params, training, argv, resuming, envs.tracking, fleet_herding)
    log = Logger(run_dir, resuming)

    T, B = config.num_steps, config.num_envs
    obs_buf = torch.zeros((T, B, width))
    act_buf = torch.zeros((T, B, 2))
    logp_buf = torch.zeros((T, B))
    acting_buf = torch.ones((T, B), dtype=torch.bool)  # fleet: rows whose herder drove with the policy
    rew_buf = torch.zeros((T, B))
    done_buf = torch.zeros((T, B))
    val_buf = torch.zeros((T, B))
    ep_return = np.zeros(B)
    recent: list[tuple[float, int, bool]] = []
    actor_params = list(agent.actor.parameters()) + ([agent.log_std] if agent.log_std.requires_grad else [])
    critic_params = list(agent.critic.parameters())

    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(
            total=num_updates * config.batch_size, initial=global_step, unit="step", unit_scale=True, dynamic_ncols=True
        )
    t0 = time.time()
    next_obs = torch.as_tensor(envs.observations(), dtype=torch.float32)
    for update in range(start_update, num_updates + 1):
        remaining = 1.0 - (update - 1.0) / num_updates
        if config.anneal_lr:
            optimizer.param_groups[0]["lr"] = config.learning_rate * remaining
        ent_coef = config.ent_coef * remaining if config.anneal_ent else config.ent_coef
        for t in range(T):
            obs_buf[t] = next_obs
            acting_buf[t] = torch.as_tensor(envs.acting)
            with torch.no_grad():
                action, logp_buf[t] = agent.sample(next_obs)
                val_buf[t] = agent.value(next_obs)
            act_buf[t] = action
            reward, train_reward, terminated, truncated = step_and_bootstrap(
                envs, agent.to_env_action(action, envs.command_limit).numpy().astype(float), agent.value, config.gamma
            )
            ep_return += reward
            done = terminated | truncated
            rew_buf[t] = torch.as_tensor(train_reward, dtype=torch.float32)
            done_buf[t] = torch.as_tensor(done, dtype=torch.float32)
            if done.any():
                idx = np.flatnonzero(done)
                for i in idx:
                    recent.append((ep_return[i], int(envs.steps[i]), bool(terminated[i])))
                    log.episodes.writerow(
                        [global_step + (t + 1) * B, f"{ep_return[i]:.4f}", int(envs.steps[i]), int(terminated[i])]
                    )
                ep_return[idx] = 0.0
                episodes_done += len(idx)
                envs.reset(idx)
            next_obs = torch.as_tensor(envs.observations(), dtype=torch.float32)
        global_step += T * B

        with torch.no_grad():
            adv, returns = gae(rew_buf, val_buf, done_buf, agent.value(next_obs), config.gamma, config.gae_lambda)

        b_obs, b_act, b_logp = obs_buf.reshape(-1, width), act_buf.reshape(-1, 2), logp_buf.reshape(-1)
        b_adv, b_ret, b_val = adv.reshape(-1), returns.reshape(-1), val_buf.reshape(-1)
        b_acting = acting_buf.reshape(-1)
        kls, clip_fracs = [], []
        for _ in range(config.update_epochs):
            perm = torch.randperm(config.batch_size)
            for start in range(0, config.batch_size, config.minibatch_size):
                mb = perm[start : start + config.minibatch_size]
                pi = mb[b_acting[mb]]  # the policy's rows (all but a fleet's idle herders)
                if len(pi) == 0:
                    continue
                dist = agent.dist(b_obs[pi])
                logp = dist.log_prob(b_act[pi]).sum(-1)
                entropy = dist.entropy().sum(-1).mean()
                ratio = (logp - b_logp[pi]).exp()
                with torch.no_grad():
                    kls.append(((ratio - 1) - (logp - b_logp[pi])).mean().item())
                    clip_fracs.append(((ratio - 1.0).abs() > config.clip_coef).float().mean().item())
                mb_adv = b_adv[pi]
                if config.norm_adv:
                    mb_adv = (mb_adv - mb_adv.mean()) / (mb_adv.std() + 1e-8)
                pg_loss = torch.max(
                    -mb_adv * ratio, -mb_adv * ratio.clamp(1 - config.clip_coef, 1 + config.clip_coef)
                ).mean()
                v_loss = 0.5 * ((agent.value(b_obs[mb]) - b_ret[mb]) ** 2).mean()
                loss = pg_loss - ent_coef * entropy + config.vf_coef * v_loss
                optimizer.zero_grad()
                loss.backward()
                # Separate networks, separate clipping: the critic's large early gradients
                # must not shrink the actor's step through a shared norm.
                nn.utils.clip_grad_norm_(actor_params, config.max_grad_norm)
                nn.utils.clip_grad_norm_(critic_params, config.max_grad_norm)
                optimizer.step()

        wall = wall_before + time.time() - t0
        window = recent[-200:]
        succ = float(np.mean([w[2] for w in window])) if window else float("nan")
        ret = float(np.mean([w[0] for w in window])) if window else float("nan")
        length = float(np.mean([w[1] for w in window])) if window else float("nan")
        log.updates.writerow(
            [
                update,
                global_step,
                f"{wall:.1f}",
                f"{global_step / max(wall, 1e-9):.0f}",
                episodes_done,
                f"{succ:.4f}",
                f"{ret:.3f}",
                f"{length:.1f}",
                f"{pg_loss.item():.5f}",
                f"{v_loss.item():.4f}",
                f"{entropy.item():.4f}",
                f"{np.mean(kls):.5f}",
                f"{agent.log_std.exp().mean().item():.4f}",
                f"{np.mean(clip_fracs):.4f}",
                f"{explained_variance(b_val, b_ret):.4f}",
            ]
        )
        log.flush()
        if bar is not None:
            bar.update(T * B)
            bar.set_postfix(success=f"{succ:.3f}", ret=f"{ret:.1f}", eps=episodes_done)
        if update % config.checkpoint_every == 0 or update == num_updates:
            envs_state = {n: getattr(envs, n).copy() for n in batch.STATE}
            # Unfinished episodes' returns are not saved: after a resume they restart at 0.
            save_checkpoint(
                ckpt_path,
                agent,
                optimizer,
                {
                    "update": update,
                    "global_step": global_step,
                    "wall_s": wall,
                    "episodes": episodes_done,
                    "rng": rng.bit_generator.state,
                    "torch_rng": torch.get_rng_state(),
                    "envs": envs_state,
                },
            )
            torch.save(agent.state_dict(), run_dir / f"agent_{global_step:011d}.pt")
    if bar is not None:
        bar.close()
    if config.polish_steps > 0:
        polish = polish_config(config, run_dir / f"agent_{global_step:011d}.pt")
        return train(
            polish,
            run_dir / POLISH_DIR,
            params,
            training.replace(p_obs=training.polish_p_obs, p_face=training.polish_p_face),
            resume,
            progress,
            tracking=tracking,
            herding=herding,
        )
    return agent


def _boolean(text: str) -> bool:
    lowered = text.lower()
    if lowered in ("1", "true", "yes"):
        return True
    if lowered in ("0", "false", "no"):
        return False
    raise argparse.ArgumentTypeError(f"expected true or false, got {text!r}")


def build_parser(defaults: PPOConfig | None = None) -> argparse.ArgumentParser:
    """The trainer's command line: one flag per :class:`PPOConfig` field (default from ``defaults``), and the run
    options."""
    defaults = PPOConfig() if defaults is None else defaults
    parser = argparse.ArgumentParser(
        prog=TRAIN_SCRIPT,
        description="Train the 1H-1T driving policy with PPO (defaults: the committed model's recipe).",
    )
    parser.add_argument(
        "--preset",
        choices=sorted(PRESETS),
        default=None,
        help=(
            "start from a preset instead of the recipe (table2: the paper's Table II; fast: minutes to 99%%); "
            "other flags override it"
        ),
    )
    for field in dataclasses.fields(PPOConfig):
        value = getattr(defaults, field.name)
        flag = "--" + field.name.replace("_", "-")
        parser.add_argument(
            flag,
            type=_boolean if isinstance(value, bool) else type(value),
            default=value,
            choices=tuple(FEATURES) if field.name == "obs_features" else None,
            help=f"(default {value})",
        )
    parser.add_argument("--run-dir", type=Path, default=Path("runs/ppo"), help="where logs and checkpoints go")
    parser.add_argument("--params", type=Path, default=None, help="physics YAML (default: the packaged shepherd.yaml)")
    parser.add_argument(
        "--training", type=Path, default=None, help="reward/curriculum YAML (default: the packaged training.yaml)"
    )
    parser.add_argument(
        "--tracking",
        type=Path,
        default=None,
        help="unicycle tracking-law YAML the env drives with (default: the packaged unicycle.yaml)",
    )
    parser.add_argument(
        "--herding",
        type=Path,
        default=None,
        help="idle-rule YAML of the fleet task (training.yaml fleet_herders > 0; default: the packaged herding.yaml)",
    )
    parser.add_argument("--resume", action="store_true", help="continue from run-dir/checkpoint.pt")
    parser.add_argument("--no-progress", action="store_true")
    return parser


def parse_args(argv: Sequence[str] | None = None) -> tuple[PPOConfig, argparse.Namespace]:
    """PPOConfig and the run options from the trainer's arguments (``--preset`` first sets the defaults)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    first = argparse.ArgumentParser(prog=TRAIN_SCRIPT, add_help=False)
    first.add_argument("--preset", choices=sorted(PRESETS), default=None)
    known, _ = first.parse_known_args(argv)
    defaults = PPOConfig() if known.preset is None else preset(known.preset)
    args = build_parser(defaults).parse_args(argv)
    config = PPOConfig(**{f.name: getattr(args, f.name) for f in dataclasses.fields(PPOConfig)})
    return config, args


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    config, args = parse_args(argv)
    try:
        params, training = load_params(args.params), load_training(args.training)
        tracking = load_tracking(args.tracking) if params.unicycle else None
        herding = load_herding(args.herding)
        if args.herding is not None and training.fleet_herders == 0:
            raise ParamsError(
                f"--herding {args.herding}: only the fleet task has idle herders (fleet_herders in --training)"
            )
        if training.fleet_herders and config.num_envs % training.fleet_herders:
            raise ParamsError(
                f"--num-envs {config.num_envs} is not a multiple of fleet_herders {training.fleet_herders} (--training)"
            )
        if training.fleet_herders:
            check_scenario_args(training.fleet_herders, training.fleet_targets, training.fleet_obstacles, params)
        if args.tracking is not None and not params.unicycle:
            raise ParamsError(f"--tracking {args.tracking}: the herders are holonomic (herder_model in --params)")
        if Architecture(config.obs_features).heading and not params.unicycle:
            raise ParamsError(f"--obs-features {config.obs_features} needs unicycle herders (herder_model in --params)")
        if config.init_from and not args.resume:
            load_snapshot(Path(config.init_from))
    except (ParamsError, ScenarioError, SnapshotError) as exc:
        print(f"{TRAIN_SCRIPT}: error: {exc}", file=sys.stderr)
        return 2
    train(
        config,
        args.run_dir,
        params,
        training,
        resume=args.resume,
        progress=not args.no_progress,
        argv=argv,
        tracking=tracking,
        herding=herding if training.fleet_herders else None,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
