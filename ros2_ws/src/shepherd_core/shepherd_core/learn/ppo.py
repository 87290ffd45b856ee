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
import dataclasses
import math
import sys
import time
from pathlib import Path
from typing import Sequence

import numpy as np
import torch

from shepherd_core.driving_env import DrivingBatch
from shepherd_core.fleet_env import FleetBatch
from shepherd_core.learn.advantages import explained_variance, gae, step_and_bootstrap
from shepherd_core.learn.networks import ActorCritic
from shepherd_core.learn.ppo_config import POLISH_DIR, PRESETS, ROLLOUTS, PPOConfig, polish_config, preset
from shepherd_core.learn.rollout_kernel import KernelNetworks, ValuesBehind, noise_generator
from shepherd_core.learn.update import RolloutBatch, agent_optimizer, critic_thread, ppo_update
from shepherd_core.learn.progress import RECENT_EPISODES, Progress
from shepherd_core.learn.run_files import (
    TRAIN_SCRIPT,
    Logger,
    SnapshotError,
    load_snapshot,
    save_checkpoint,
    write_run_config,
)
from shepherd_core.network import FEATURES, Architecture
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
    progress_every_s: float = 10.0,
) -> ActorCritic:
    """Train with PPO; returns the final agent. Resumes from ``run_dir/checkpoint.pt`` if asked.

    With ``config.polish_steps`` > 0 the polish phase follows in ``run_dir/polish``
    (:func:`polish_config`; resumed from its own checkpoint) and its agent is returned.

    ``params`` and ``training`` default to the packaged shepherd.yaml and training.yaml, ``tracking``
    (unicycle herders: the law the env drives with) to the packaged unicycle.yaml, ``herding`` (the
    idle rule of the fleet task, ``training.fleet_herders`` > 0) to the packaged herding.yaml.
    ``argv`` (the trainer's command-line arguments, if it was started from one) is recorded
    in ``config.json`` so that the export can write the command that made the run.

    ``progress`` shows env steps / total, env steps/s, the recent episodes' success and the ETA on stderr
    (:class:`~shepherd_core.learn.progress.Progress`: a bar on a terminal, else a line every
    ``progress_every_s`` seconds); ``progress.csv`` is written either way.
    """
    if config.rollout not in ROLLOUTS:
        raise ValueError(f"unknown rollout '{config.rollout}' (use one of {', '.join(ROLLOUTS)})")
    params = params if params is not None else load_params()
    training = training if training is not None else load_training()
    run_dir.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(config.torch_threads)
    torch.manual_seed(config.seed)
    rng = np.random.default_rng(config.seed)
    noise_rng = noise_generator(config.seed)  # the kernel rollout's action noise
    agent = ActorCritic(params, config.hidden_layers, config.hidden_units, config.obs_features)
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
        start_update, global_step, wall_before, episodes_done = (
            ck["update"] + 1,
            ck["global_step"],
            ck["wall_s"],
            ck["episodes"],
        )
        rng.bit_generator.state = ck["rng"]
        if "noise_rng" in ck:  # (checkpoints of runs before the kernel rollout have none: its seeded start)
            noise_rng.bit_generator.state = ck["noise_rng"]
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
    flat, optimizer = agent_optimizer(agent, config.learning_rate, config.fused_adam)
    if resuming:
        saved = ck["optimizer"]
        optimizer.load_state_dict(saved if config.fused_adam else flat.adam_state(saved, list(agent.parameters())))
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

    shown = Progress(str(run_dir), num_updates * config.batch_size, global_step, progress, progress_every_s)
    t0 = time.time()
    next_obs = torch.as_tensor(envs.observations(), dtype=torch.float32)
    for update in range(start_update, num_updates + 1):
        remaining = 1.0 - (update - 1.0) / num_updates
        if config.anneal_lr:
            optimizer.param_groups[0]["lr"] = config.learning_rate * remaining
        ent_coef = config.ent_coef * remaining if config.anneal_ent else config.ent_coef
        # rollout kernel: this update's weights, packed once for its steps, the bootstraps and GAE's last value
        kernel = KernelNetworks(agent) if config.rollout == "kernel" else None
        value = agent.value if kernel is None else kernel.value
        # the kernel rollout's V(s_t): in the critic's thread, a few steps behind (the same bits)
        behind = None if kernel is None else ValuesBehind(kernel, obs_buf, val_buf, critic_thread())
        for t in range(T):
            obs_buf[t] = next_obs
            acting_buf[t] = torch.as_tensor(envs.acting)
            with torch.no_grad():
                if kernel is None:
                    action, logp_buf[t] = agent.sample(next_obs)
                    val_buf[t] = agent.value(next_obs)
                else:
                    noise = torch.from_numpy(noise_rng.standard_normal((B, 2), dtype=np.float32))
                    action, logp_buf[t] = agent.perturb(kernel.mean(next_obs), noise)
                    behind.stepped(t)
            act_buf[t] = action
            reward, train_reward, terminated, truncated = step_and_bootstrap(
                envs, agent.to_env_action(action, envs.command_limit).numpy().astype(float), value, config.gamma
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
        if behind is not None:
            behind.finish()

        with torch.no_grad():
            adv, returns = gae(rew_buf, val_buf, done_buf, value(next_obs), config.gamma, config.gae_lambda)

        rollout = RolloutBatch(
            obs_buf.reshape(-1, width),
            act_buf.reshape(-1, 2),
            logp_buf.reshape(-1),
            adv.reshape(-1),
            returns.reshape(-1),
            acting_buf.reshape(-1),
        )
        b_val, b_ret = val_buf.reshape(-1), rollout.ret
        stats = ppo_update(agent, optimizer, config, rollout, ent_coef, flat)

        wall = wall_before + time.time() - t0
        window = recent[-RECENT_EPISODES:]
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
                f"{stats.pg_loss:.5f}",
                f"{stats.v_loss:.4f}",
                f"{stats.entropy:.4f}",
                f"{np.mean(stats.kls):.5f}",
                f"{agent.log_std.exp().mean().item():.4f}",
                f"{np.mean(stats.clip_fracs):.4f}",
                f"{explained_variance(b_val, b_ret):.4f}",
            ]
        )
        log.flush()
        shown.update(global_step, succ, ret, episodes_done, len(window))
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
                    "noise_rng": noise_rng.bit_generator.state,
                    "torch_rng": torch.get_rng_state(),
                    "envs": envs_state,
                },
            )
            torch.save(agent.state_dict(), run_dir / f"agent_{global_step:011d}.pt")
    shown.close()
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
            progress_every_s=progress_every_s,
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
            "start from a preset instead of the recipe (table2: the paper's Table II; fast: minutes to 99%%; "
            "quick: fast with the kernel rollout, fused Adam and 6 critic epochs); "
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
            choices=tuple(FEATURES) if field.name == "obs_features" else ROLLOUTS if field.name == "rollout" else None,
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
    parser.add_argument("--no-progress", action="store_true", help="show no progress (progress.csv is written)")
    parser.add_argument(
        "--progress-every",
        type=float,
        default=10.0,
        metavar="S",
        help="seconds between progress lines where stderr is not a terminal (default 10; 0: every update)",
    )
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
        if config.epochs_problem(config.fused_adam):
            raise ParamsError(
                f"--critic-epochs {config.critic_epochs} needs the critic's steps apart from the actor's: "
                "--fused-adam true (the quick preset)"
            )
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
        progress_every_s=args.progress_every,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
