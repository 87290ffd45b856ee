"""The files of a training run directory: ``progress.csv`` and ``episodes.csv`` (:class:`Logger`),
``checkpoint.pt``, agent snapshots, and ``config.json`` with the command that trains the run."""

from __future__ import annotations

import csv
import dataclasses
import json
import shlex
import warnings
from pathlib import Path
from typing import Any, Sequence

import torch

from shepherd_core.learn.networks import ActorCritic
from shepherd_core.learn.ppo_config import PPOConfig
from shepherd_core.params import HerdingConfig, Params, TrackingConfig, TrainingConfig, load_tracking

TRAIN_SCRIPT = "scripts/train"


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
    """Write the resumable state (agent, optimizer and ``state``: counters, generators, episodes) to ``path``."""
    tmp = path.with_suffix(".tmp")
    torch.save({"agent": agent.state_dict(), "optimizer": optimizer.state_dict(), **state}, tmp)
    tmp.replace(path)  # atomic: an interrupted save never corrupts the previous checkpoint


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
