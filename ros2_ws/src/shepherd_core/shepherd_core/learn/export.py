"""Export a trained PPO agent to ``models/driving_policy.pt`` with its sidecar JSON.

``scripts/export_policy --run-dir RUN [--agent agent_00010158080.pt]`` (or
``python -m shepherd_core.learn.export``) takes the latest (or the named) agent snapshot of
a training run; the sidecar records the command that trained the run, runnable as written.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import sys
from pathlib import Path

import torch

from shepherd_core.params import Params, TrainingConfig, load_params, load_tracking

from shepherd_core.controllers.policy import export_policy, sidecar_path
from shepherd_core.network import Architecture
from shepherd_core.learn.networks import ActorCritic
from shepherd_core.learn.ppo_config import POLISH_DIR
from shepherd_core.learn.run_files import training_command
from shepherd_core.paths import default_model_path, repo_root

DEFAULT_MODEL = default_model_path()


def run_snapshots(run_dir: Path) -> list[Path]:
    """The run's ``agent_<env steps>.pt`` snapshots in training order; FileNotFoundError if none."""
    snapshots = sorted(run_dir.glob("agent_*.pt"))
    if not snapshots:
        raise FileNotFoundError(f"no agent_*.pt snapshot in {run_dir}")
    return snapshots


def latest_agent(run_dir: Path) -> Path:
    """The run's last snapshot: its polish phase's last if it has one (``run_dir/polish``)."""
    return (sorted((run_dir / POLISH_DIR).glob("agent_*.pt")) or run_snapshots(run_dir))[-1]


def run_training_settings(config: dict) -> dict:
    """The training.yaml values a run used, from its ``config.json`` (older runs kept them among ``params``)."""
    if "training" in config:
        return config["training"]
    return {f.name: config["params"][f.name] for f in dataclasses.fields(TrainingConfig) if f.name in config["params"]}


def progress_wall(run_dir: Path) -> dict[int, float]:
    """Training wall time [s] at each logged env-step count (progress.csv)."""
    with open(run_dir / "progress.csv") as f:
        return {int(r["env_steps"]): float(r["wall_s"]) for r in csv.DictReader(f)}


def snapshot_steps(snapshot: Path | str) -> int:
    """Env steps of an ``agent_<steps>.pt`` snapshot, from its name; ValueError for any other name."""
    prefix, _, steps = Path(snapshot).stem.partition("_")
    if prefix != "agent" or not steps.isdigit():
        raise ValueError(f"{snapshot}: a snapshot is named agent_<env steps>.pt (the steps go into the sidecar)")
    return int(steps)


def training_record(run_dir: Path, agent_path: Path) -> dict:
    """What the sidecar says about training: the command, PPO config, training settings, env steps and wall time at
    the snapshot.

    A snapshot of the polish phase (``run_dir/polish``) counts the main run's steps and wall
    time too; ``polish`` then records the phase's own config and steps.
    """
    config = json.loads((run_dir / "config.json").read_text())
    steps = snapshot_steps(agent_path)
    ppo = config["ppo"]
    main_walls = progress_wall(run_dir)
    record = {
        "training_command": training_command(config, run_dir),
        "seed": ppo["seed"],
        "env_steps": steps,
        "train_wall_s": main_walls.get(steps),
        "ppo": ppo,
        "training": run_training_settings(config),
        "snapshot": agent_path.name,
        "herder_model": config["params"].get("herder_model", "holonomic"),
    }
    if record["herder_model"] == "unicycle":  # runs from before config.json kept it: the packaged file
        record["omega_max"] = config["params"]["omega_max"]
        record["tracking"] = config.get("tracking") or load_tracking().as_dict()
    if agent_path.parent.resolve() == (run_dir / POLISH_DIR).resolve():
        polish = json.loads((run_dir / POLISH_DIR / "config.json").read_text())
        main_steps = snapshot_steps(polish["ppo"]["init_from"])
        walls = (main_walls.get(main_steps), progress_wall(run_dir / POLISH_DIR).get(steps))
        record.update(
            env_steps=main_steps + steps,
            train_wall_s=None if None in walls else round(sum(walls), 1),
            snapshot=f"{POLISH_DIR}/{agent_path.name}",
            polish={
                "env_steps": steps,
                "main_env_steps": main_steps,
                "ppo": polish["ppo"],
                "training": polish["training"],
            },
        )
    return record


def load_agent(run_dir: Path, snapshot: Path, params: Params | None = None) -> ActorCritic:
    """The ActorCritic of a training run (architecture from run_dir/config.json) with the weights of ``snapshot``."""
    params = load_params() if params is None else params
    arch = Architecture.of(json.loads((run_dir / "config.json").read_text())["ppo"])
    agent = ActorCritic(params, arch.hidden_layers, arch.hidden_units, arch.features)
    agent.load_state_dict(torch.load(snapshot, weights_only=True))
    return agent


def export_run(run_dir: Path, agent_path: Path | None = None, model_path: Path = DEFAULT_MODEL) -> dict:
    agent_path = agent_path if agent_path is not None else latest_agent(run_dir)
    agent = load_agent(run_dir, agent_path)
    meta = training_record(run_dir, agent_path)
    return export_policy(agent.actor, agent.action_scale, model_path, meta)


def committed_file_in_the_way(model_path: Path) -> Path | None:
    """The existing file under ``<repo>/models/`` (the model or its sidecar JSON) that exporting to
    ``model_path`` would overwrite; None when there is none."""
    models = (repo_root() / "models").resolve()
    for path in (model_path, sidecar_path(model_path)):
        if path.exists() and path.resolve().is_relative_to(models):
            return path
    return None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="scripts/export_policy", description="Export a PPO snapshot to TorchScript + sidecar JSON."
    )
    parser.add_argument("--run-dir", type=Path, required=True)
    parser.add_argument("--agent", type=Path, default=None, help="snapshot file (default: latest in run-dir)")
    parser.add_argument(
        "--out", type=Path, default=DEFAULT_MODEL, help="model file (default models/driving_policy.pt; see --force)"
    )
    parser.add_argument("--force", action="store_true", help="overwrite an existing model (or sidecar) in models/")
    args = parser.parse_args(argv)
    in_the_way = None if args.force else committed_file_in_the_way(args.out)
    if in_the_way is not None:
        parser.exit(2, f"export_policy: error: {in_the_way} exists in models/: pass --force to overwrite it\n")
    agent = (
        args.agent
        if args.agent is None or args.agent.is_absolute() or args.agent.exists()
        else args.run_dir / args.agent
    )
    if agent is not None and not agent.is_file():
        parser.exit(2, f"export_policy: no snapshot {agent}\n")
    if not (args.run_dir / "config.json").is_file():
        parser.exit(2, f"export_policy: {args.run_dir} is not a training run (no config.json)\n")
    try:
        sidecar = export_run(args.run_dir, agent, args.out)
    except (FileNotFoundError, ValueError) as e:
        parser.exit(2, f"export_policy: {e}\n")
    print(f"exported {args.out} (sha256 {sidecar['sha256'][:12]}..., {sidecar['env_steps']} env steps)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
