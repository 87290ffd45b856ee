"""PPO training throughput: env steps/s including updates, ours vs Stable-Baselines3 (the paper: 1.11e4 steps/s).

Each trainer learns the same 1H-1T driving task for ``--updates`` PPO updates, in alternation
within one run (``--repeats`` rounds, so load changes hit all of them alike), one torch thread:

  ours, Table II       shepherd_core.learn.ppo with the paper's settings: 8 envs x 4096 steps,
                       10 epochs x 128 minibatches, 5 x 64 ReLU actor and critic;
  ours, as trained     the settings the committed model was trained with (its sidecar's ppo
                       record): 128 envs x 256 steps (the same 32768 steps per update),
                       32 minibatches, gamma 0.995;
  SB3, Table II        stable_baselines3.PPO on shepherd_core.driving_env.DrivingEnv (the
                       Gymnasium env, 8 copies in a DummyVecEnv), the same Table II settings.

Steps/s = env steps / wall time of ``learn``/``train`` (rollouts + updates). Reports the median
over rounds and each trainer's ratio to SB3, computed per round. Needs ``stable-baselines3``
(not a project dependency: ``pip install stable-baselines3 -c <(echo torch==2.13.0)``).
Writes results/training_throughput.md (+ .json).

Usage: nice -n 10 python bench/training_throughput.py [--updates 2] [--repeats 3]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Callable

import numpy as np
import torch

from shepherd_core.driving_env import DrivingEnv
from shepherd_core.learn.ppo import PPOConfig, preset, train
from shepherd_core.machine import machine_info
from shepherd_core.params import load_params

PAPER_STEPS_PER_S = 1.11e4
SIDECAR = Path("models/driving_policy.json")


def table_ii() -> PPOConfig:
    """The paper's Table II (the trainer's ``--preset table2``), with the obstacle-frame features measured in
    results/training_throughput.md."""
    return dataclasses.replace(preset("table2"), obs_features="frame")


def as_trained() -> PPOConfig:
    """The committed model's training settings, read from its sidecar."""
    ppo = json.loads(SIDECAR.read_text())["ppo"]
    return PPOConfig(**{**ppo, "init_from": "", "polish_steps": 0})  # the main phase's throughput


def run_ours(config: PPOConfig, updates: int, seed: int) -> float:
    """Steps/s of our trainer over ``updates`` updates."""
    config.total_steps = updates * config.batch_size
    config.seed = seed
    config.checkpoint_every = 10**9  # only the final save, as in any run
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        train(config, Path(tmp), progress=False)
        return config.total_steps / (time.perf_counter() - t0)


def run_sb3(updates: int, seed: int) -> float:
    """Steps/s of Stable-Baselines3 PPO with Table II settings over ``updates`` updates."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    cfg = table_ii()
    params = load_params()
    env = make_vec_env(lambda: DrivingEnv(params), n_envs=cfg.num_envs, seed=seed)
    model = PPO(
        "MlpPolicy",
        env,
        learning_rate=cfg.learning_rate,
        n_steps=cfg.num_steps,
        batch_size=cfg.minibatch_size,
        n_epochs=cfg.update_epochs,
        gamma=cfg.gamma,
        gae_lambda=cfg.gae_lambda,
        clip_range=cfg.clip_coef,
        ent_coef=cfg.ent_coef,
        vf_coef=cfg.vf_coef,
        max_grad_norm=cfg.max_grad_norm,
        seed=seed,
        device="cpu",
        verbose=0,
        policy_kwargs={
            "net_arch": {"pi": [cfg.hidden_units] * cfg.hidden_layers, "vf": [cfg.hidden_units] * cfg.hidden_layers},
            "activation_fn": torch.nn.ReLU,
        },
    )
    steps = updates * cfg.batch_size
    t0 = time.perf_counter()
    model.learn(total_timesteps=steps)
    return steps / (time.perf_counter() - t0)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--updates", type=int, default=2, help="PPO updates per measurement (32768 env steps each; default 2)"
    )
    parser.add_argument("--repeats", type=int, default=3, help="rounds; each runs every trainer once (default 3)")
    parser.add_argument(
        "--out", type=Path, default=Path("results/training_throughput"), help="output path without extension"
    )
    args = parser.parse_args(argv)
    if args.updates < 1 or args.repeats < 1:
        print("error: --updates and --repeats must be >= 1", file=sys.stderr)
        return 2
    try:
        import stable_baselines3
    except ImportError:
        print(
            "training_throughput: error: stable-baselines3 is not installed (pip install "
            "stable-baselines3 -c <(echo torch==2.13.0))",
            file=sys.stderr,
        )
        return 2
    torch.set_num_threads(1)
    machine = machine_info()
    trainers: dict[str, Callable[[int], float]] = {
        "ours_table_ii": lambda seed: run_ours(table_ii(), args.updates, seed),
        "ours_as_trained": lambda seed: run_ours(as_trained(), args.updates, seed),
        "sb3_table_ii": lambda seed: run_sb3(args.updates, seed),
    }
    rounds: list[dict[str, float]] = []
    for r in range(args.repeats):
        rounds.append({name: fn(r) for name, fn in trainers.items()})
        print(
            f"round {r + 1}/{args.repeats}: " + ", ".join(f"{k} {v:.0f} steps/s" for k, v in rounds[-1].items()),
            flush=True,
        )
    summary = {
        name: {
            "median_steps_per_s": float(np.median([x[name] for x in rounds])),
            "median_ratio_to_sb3": float(np.median([x[name] / x["sb3_table_ii"] for x in rounds])),
        }
        for name in trainers
    }
    record = {
        "command": "nice -n 10 python bench/training_throughput.py " + " ".join(sys.argv[1:] if argv is None else argv),
        "updates": args.updates,
        "env_steps_per_measurement": args.updates * table_ii().batch_size,
        "torch_threads": 1,
        "sb3": stable_baselines3.__version__,
        "machine": machine,
        "rounds": rounds,
        "summary": summary,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.with_suffix(".json").write_text(json.dumps(record, indent=2) + "\n")
    args.out.with_suffix(".md").write_text(markdown(record))
    print(f"wrote {args.out.with_suffix('.md')}")
    return 0


def markdown(record: dict) -> str:
    m = record["machine"]
    labels = {
        "ours_table_ii": "ours (shepherd_core.learn.ppo), Table II: 8 envs x 4096, 128 minibatches",
        "ours_as_trained": "ours, as trained (models/driving_policy.json): 128 envs x 256, 32 minibatches",
        "sb3_table_ii": f"Stable-Baselines3 {record['sb3']} PPO, Table II, DummyVecEnv of 8 DrivingEnv",
    }
    lines = [
        "# PPO training throughput (env steps/s including updates)",
        "",
        f"- command: `{record['command']}`",
        f"- {record['env_steps_per_measurement']} env steps per measurement ({record['updates']} updates), "
        f"{len(record['rounds'])} rounds, trainers alternating within each round; 1 torch thread",
        f"- machine: {m['cpu']} ({m['cpu_count']} cores, load at start "
        f"{m['load_avg_at_start'][0]:.2f}, shared), torch {m['torch']}",
        "",
        "| trainer | median steps/s | ratio to SB3 (median of rounds) | vs the paper's 1.11e4 |",
        "|---|---:|---:|---:|",
    ]
    for name, s in record["summary"].items():
        lines.append(
            f"| {labels[name]} | {s['median_steps_per_s']:.0f} | {s['median_ratio_to_sb3']:.2f} | "
            f"{s['median_steps_per_s'] / PAPER_STEPS_PER_S:.2f} |"
        )
    lines += ["", "The paper: ~1.11e4 steps/s per PPO update on a MacBook Air M3 (its own implementation, not stated)."]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())
