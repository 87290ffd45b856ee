"""Where one PPO training iteration of the fast preset (``scripts/train --preset fast``) spends its time.

The trainer itself runs (``shepherd_core.learn.ppo.train`` on ``preset("fast")``, the packaged physics
and training YAMLs, the same torch threads setting), for 1 + ``--repeats`` updates; timers are wrapped
around the functions it calls (bench/breakdown_timers.py), so its arithmetic is unchanged. Pieces
(exclusive wall time; a piece nested in another is charged only to itself):

  env step           DrivingBatch.step (physics, reward, termination) of the 256 envs
  env observations   DrivingBatch.observations (after every step, and for truncated envs)
  env reset          DrivingBatch.reset of the finished envs
  policy sample      ActorCritic.sample + to_env_action under no_grad (one call of 256 rows per step)
  value              ActorCritic.value under no_grad: V(s_t) per step and V of the last observation
  value (bootstrap)  V of truncated envs' final observations in step_and_bootstrap
  GAE                advantages.gae over the 128 x 256 rollout
  minibatch forward  ActorCritic.dist_of and .value_of with gradients (update_epochs x num_minibatches calls)
                     and the rollout's feature step they read (ActorCritic.encode, once per update)
  backward           Tensor.backward of the loss
  grad clip          nn.utils.clip_grad_norm_ (actor, critic)
  optimizer step     Adam.step and zero_grad
  checkpoint save    save_checkpoint + the agent_*.pt snapshot (every checkpoint_every updates;
                     reported per save and amortised)
  rest               the iteration's wall minus the pieces: buffer copies, loss arithmetic, .item(),
                     episode CSV rows, the progress row

The timed run takes the critic's minibatch pass in the trainer's thread (``critic_thread`` off: the
timers of two threads would overlap; the same bits either way); the run without timers is the preset's
as it trains (the critic's pass in a second thread). The first update (numba compilation, torch
warm-up) is not counted; each of the others is one repeat
and the table gives medians over them. The trainer does not evaluate snapshots: the time-to-99
evaluation (``scripts/validate_1h1t time-to-99``) scores every 5th snapshot afterwards on 200 1H-1T
episodes; its cost per snapshot is measured here on the run's last snapshot and amortised per update
(one snapshot per checkpoint_every updates, one in 5 evaluated). ``--total-steps`` is set to the
updates run, which only changes the annealing schedule's slope, not the work per update.

Usage (repository root, after source scripts/env.sh):
  nice -n 10 python bench/training_breakdown.py [--repeats 5] [--snapshot-repeats 3] [--out runs/training_breakdown]
Writes OUT.md and OUT.json.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import os
import shlex
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))

from breakdown_timers import Pieces, medians, write_outputs  # noqa: E402
from shepherd_core.driving_env import DrivingBatch  # noqa: E402
from shepherd_core.evaluation import snapshots  # noqa: E402
from shepherd_core.evaluation.episodes_1h1t import success_count  # noqa: E402
from shepherd_core.learn import ppo, run_files  # noqa: E402
from shepherd_core.learn.networks import ActorCritic  # noqa: E402
from shepherd_core.learn.ppo_config import preset  # noqa: E402
from shepherd_core.machine import machine_info  # noqa: E402
from shepherd_core.params import load_params, load_tracking, load_training  # noqa: E402

ORDER = [
    "env step",
    "env observations",
    "env reset",
    "policy sample",
    "value",
    "value (bootstrap)",
    "GAE",
    "minibatch forward",
    "backward",
    "grad clip",
    "optimizer step",
    "checkpoint save",
]
EVERY_EVALUATED = 5  # time-to-99 scores every 5th snapshot (validation.py --every default)
SNAPSHOT_EPISODES = 200  # ... on 200 episodes each (validation.py time-to-99 --episodes default)


class Iterations:
    """Splits the run into updates: an update begins at the first policy sample after a progress row."""

    def __init__(self, pieces: Pieces) -> None:
        self.pieces = pieces
        self.rows: list[dict[str, Any]] = []
        self._open: tuple[float, float] | None = None
        self._flushed = True

    def mark(self) -> None:
        """Called before each policy sample: closes the previous update if a progress row came since."""
        if not self._flushed:
            return
        self.close()
        self._open, self._flushed = (time.perf_counter(), time.process_time()), False

    def flushed(self) -> None:
        """Called at each progress row (Logger.flush)."""
        self._flushed = True

    def close(self) -> None:
        """End the open update (if any): its wall and CPU seconds and the pieces' seconds since it began."""
        if self._open is not None:
            wall, cpu = time.perf_counter() - self._open[0], time.process_time() - self._open[1]
            self.rows.append(
                {"wall": wall, "cpu": cpu, "pieces": dict(self.pieces.wall), "calls": dict(self.pieces.calls)}
            )
        self.pieces.reset()


def instrument(pieces: Pieces, its: Iterations) -> None:
    """Wrap the functions ppo.train calls with timers (see the module docstring for the pieces)."""
    state = {"bootstrap": 0}

    def sample_label(*_: Any) -> str:
        its.mark()
        return "policy sample"

    def value_label(*_: Any) -> str:
        if torch.is_grad_enabled():
            return "minibatch forward"
        return "value (bootstrap)" if state["bootstrap"] else "value"

    original_sab = ppo.step_and_bootstrap

    def step_and_bootstrap(*args: Any, **kwargs: Any) -> Any:
        state["bootstrap"] += 1
        try:
            return original_sab(*args, **kwargs)
        finally:
            state["bootstrap"] -= 1

    pieces._undo.append((ppo, "step_and_bootstrap", original_sab))
    ppo.step_and_bootstrap = step_and_bootstrap
    pieces.wrap(DrivingBatch, "step", "env step")
    pieces.wrap(DrivingBatch, "observations", "env observations")
    pieces.wrap(DrivingBatch, "reset", "env reset")
    pieces.wrap(ActorCritic, "sample", sample_label)
    pieces.wrap(ActorCritic, "to_env_action", "policy sample")
    pieces.wrap(ActorCritic, "value", value_label)
    pieces.wrap(ActorCritic, "encode", "minibatch forward")
    pieces.wrap(ActorCritic, "dist_of", "minibatch forward")
    pieces.wrap(ActorCritic, "value_of", "minibatch forward")
    pieces.wrap(ppo, "gae", "GAE")
    pieces.wrap(torch.Tensor, "backward", "backward")
    pieces.wrap(torch.nn.utils, "clip_grad_norm_", "grad clip")
    pieces.wrap(torch.optim.Adam, "step", "optimizer step")
    pieces.wrap(torch.optim.Adam, "zero_grad", "optimizer step")
    pieces.wrap(ppo, "save_checkpoint", "checkpoint save")
    pieces.wrap(torch, "save", "checkpoint save")
    original_flush = run_files.Logger.flush

    def flush(self: run_files.Logger) -> None:
        original_flush(self)
        its.flushed()

    pieces._undo.append((run_files.Logger, "flush", original_flush))
    run_files.Logger.flush = flush


def run_training(repeats: int, run_dir: Path) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Run the fast preset for 1 + ``repeats`` updates under the timers, the critic's pass in this thread; the
    counted updates' rows and the config."""
    config = preset("fast")
    config = dataclasses.replace(config, total_steps=(1 + repeats) * config.batch_size, critic_thread=False)
    params, training = load_params(), load_training()
    tracking = load_tracking() if params.unicycle else None
    pieces = Pieces()
    its = Iterations(pieces)
    instrument(pieces, its)
    try:
        ppo.train(config, run_dir, params, training, progress=False, tracking=tracking)
        its.close()
    finally:
        pieces.unwrap()
    info = dataclasses.asdict(config)
    info.update(
        batch_size=config.batch_size,
        minibatch_size=config.minibatch_size,
        torch_threads_set=config.torch_threads,
        torch_threads_after=torch.get_num_threads(),
        fleet_herders=training.fleet_herders,
    )
    return its.rows[1:], info


def uninstrumented(repeats: int, run_dir: Path) -> tuple[list[float], float]:
    """Wall s of each update after the first of the preset's run without timers (differences of progress.csv's
    wall_s, which has 0.1 s resolution), and the run's CPU time over its wall time (warm-up included)."""
    config = preset("fast")
    config = dataclasses.replace(config, total_steps=(1 + repeats) * config.batch_size)
    params, training = load_params(), load_training()
    tracking = load_tracking() if params.unicycle else None
    cpu0, wall0 = time.process_time(), time.perf_counter()
    ppo.train(config, run_dir, params, training, progress=False, tracking=tracking)
    cpu_over_wall = (time.process_time() - cpu0) / (time.perf_counter() - wall0)
    with open(run_dir / "progress.csv") as f:
        walls = [float(row["wall_s"]) for row in csv.DictReader(f)]
    return [b - a for a, b in zip(walls, walls[1:])][:-1], cpu_over_wall  # the last update also saves a checkpoint


def snapshot_cost(run_dir: Path, repeats: int) -> list[float]:
    """Wall s of one time-to-99 snapshot evaluation (200 1H-1T episodes) of the run's last snapshot, per repeat."""
    params, training = load_params(), load_training()
    snap = sorted(run_dir.glob("agent_*.pt"))[-1]
    seeds = list(range(snapshots.SNAPSHOT_SEED_BASE, snapshots.SNAPSHOT_SEED_BASE + SNAPSHOT_EPISODES))
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        success_count(snapshots.snapshot_controller(run_dir, snap, params), params, training, seeds)
        out.append(time.perf_counter() - t0)
    return out


def summarize(rows: list[dict[str, Any]], config: dict[str, Any], snap_s: list[float]) -> dict[str, Any]:
    """Medians per update and per env step, shares, steps/s, amortised save and snapshot-evaluation costs."""
    steps = config["batch_size"]
    saves = [r["pieces"].get("checkpoint save", 0.0) for r in rows if r["calls"].get("checkpoint save")]
    plain = [r for r in rows if not r["calls"].get("checkpoint save")] or rows  # updates without a save
    per_update: list[dict[str, float]] = []
    for r in plain:
        p = {k: v for k, v in r["pieces"].items() if k != "checkpoint save"}
        p["rest"] = r["wall"] - sum(p.values())
        p["total"] = r["wall"]
        p["cpu"] = r["cpu"]
        per_update.append(p)
    med = medians(per_update)
    save_s = sorted(saves)[len(saves) // 2] if saves else float("nan")
    snap_med = sorted(snap_s)[len(snap_s) // 2] if snap_s else float("nan")
    every = config["checkpoint_every"]
    return {
        "updates_counted": len(rows),
        "updates_without_save": len(plain),
        "env_steps_per_update": steps,
        "median_s_per_update": med,
        "median_us_per_env_step": {k: v / steps * 1e6 for k, v in med.items()},
        "env_steps_per_s": steps / med["total"],
        "update_wall_range_s": [min(p["total"] for p in per_update), max(p["total"] for p in per_update)],
        "cpu_over_wall": med["cpu"] / med["total"],
        "checkpoint_save_s": save_s,
        "checkpoint_save_s_all": saves,
        "checkpoint_every_updates": every,
        "checkpoint_save_amortised_s_per_update": save_s / every,
        "snapshot_eval_s": snap_med,
        "snapshot_eval_s_all": snap_s,
        "snapshot_eval_amortised_s_per_update": snap_med / (every * EVERY_EVALUATED),
        "calls_per_update": medians([{k: float(v) for k, v in r["calls"].items()} for r in plain]),
    }


def markdown(res: dict[str, Any], config: dict[str, Any], machine: dict[str, Any], command: str) -> list[str]:
    """The OUT.md lines: the per-update table and the notes."""
    med, us, calls = res["median_s_per_update"], res["median_us_per_env_step"], res["calls_per_update"]
    total = med["total"]
    lines = [
        "# One PPO training iteration of the fast preset, by piece",
        "",
        f"- command: `{command}`",
        f"- machine: {machine['cpu']}, {machine['cpu_count']} cores ({machine['usable_cores']} usable), load at "
        f"start {machine['load_avg_at_start'][0]:.2f}, nice {machine['nice']}; torch {machine['torch']}, "
        f"numba {machine['numba']}",
        f"- preset fast: {config['num_envs']} envs x {config['num_steps']} steps = {res['env_steps_per_update']} env "
        f"steps per update, {config['update_epochs']} epochs x {config['num_minibatches']} minibatches of "
        f"{config['minibatch_size']}; torch threads {config['torch_threads_set']} (trainer's torch.set_num_threads); "
        "the pieces timed with the critic's pass in the trainer's thread, the run without timers with it in a "
        f"second thread as the preset trains (critic_thread {preset('fast').critic_thread})",
        f"- medians over {res['updates_without_save']} updates without a checkpoint (of {res['updates_counted']} "
        "counted; the first update is warm-up and not counted)",
        "",
        "| piece | ms per update | us per env step | share | calls per update |",
        "|---|---:|---:|---:|---:|",
    ]
    for k in [*ORDER, "rest"]:
        if k in med and k != "checkpoint save":
            lines.append(
                f"| {k} | {med[k] * 1e3:.1f} | {us[k]:.2f} | {100 * med[k] / total:.1f}% | {calls.get(k, 0):.0f} |"
            )
    lines += [
        f"| **update (wall)** | **{total * 1e3:.1f}** | **{us['total']:.2f}** | 100% | |",
        f"| checkpoint save, amortised (1 per {res['checkpoint_every_updates']} updates; "
        f"{res['checkpoint_save_s'] * 1e3:.1f} ms each) | {res['checkpoint_save_amortised_s_per_update'] * 1e3:.2f} "
        f"| {res['checkpoint_save_amortised_s_per_update'] / res['env_steps_per_update'] * 1e6:.3f} | | |",
        f"| snapshot evaluation, amortised (offline time-to-99: 1 in {EVERY_EVALUATED} snapshots, "
        f"{SNAPSHOT_EPISODES} episodes; {res['snapshot_eval_s']:.2f} s each) | "
        f"{res['snapshot_eval_amortised_s_per_update'] * 1e3:.1f} | "
        f"{res['snapshot_eval_amortised_s_per_update'] / res['env_steps_per_update'] * 1e6:.2f} | | |",
        "",
        f"- env steps/s overall (update wall, no checkpoint): {res['env_steps_per_s']:.0f}; the preset's run without "
        f"timers: {res['uninstrumented_s_per_update'] * 1e3:.0f} ms per update (median of progress.csv wall "
        f"differences, 0.1 s resolution), {res['env_steps_per_update'] / res['uninstrumented_s_per_update']:.0f} "
        f"env steps/s (range over updates: with timers {res['update_wall_range_s'][0]:.2f}-"
        f"{res['update_wall_range_s'][1]:.2f} s, without {min(res['uninstrumented_s_per_update_all'], default=0):.1f}-"
        f"{max(res['uninstrumented_s_per_update_all'], default=0):.1f} s)",
        f"- CPU time / wall time of the timed update: {res['cpu_over_wall']:.2f} (1.0 = one core busy; the trainer "
        "sets "
        f"{config['torch_threads_set']} torch thread, torch.get_num_threads() = {config['torch_threads_after']}; "
        f"above 1 would mean a second core is used); of the preset's run without timers: "
        f"{res['uninstrumented_cpu_over_wall']:.2f}",
        "- snapshot evaluation is not part of the trainer: it runs afterwards (scripts/validate_1h1t time-to-99); "
        "the amortised row says what it adds per update if counted",
    ]
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=5, help="updates counted after the warm-up update")
    parser.add_argument("--snapshot-repeats", type=int, default=3, help="timed snapshot evaluations")
    parser.add_argument("--out", type=Path, default=Path("runs/training_breakdown"), help="writes OUT.md, OUT.json")
    args = parser.parse_args(argv)
    command = "nice -n 10 python bench/training_breakdown.py " + shlex.join(sys.argv[1:] if argv is None else argv)
    machine = machine_info()
    with tempfile.TemporaryDirectory() as tmp:
        rows, config = run_training(args.repeats, Path(tmp))
        snap_s = snapshot_cost(Path(tmp), args.snapshot_repeats)
    with tempfile.TemporaryDirectory() as tmp:
        plain_s, plain_cpu = uninstrumented(args.repeats, Path(tmp))
    res = summarize(rows, config, snap_s)
    res["uninstrumented_s_per_update_all"] = plain_s
    res["uninstrumented_cpu_over_wall"] = plain_cpu
    res["uninstrumented_s_per_update"] = sorted(plain_s)[len(plain_s) // 2] if plain_s else float("nan")
    record = {
        "command": command.strip(),
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "machine": machine,
        "omp_wait_policy": os.environ.get("OMP_WAIT_POLICY"),
        "config": config,
        "result": res,
        "updates": rows,
    }
    write_outputs(args.out, markdown(res, config, machine, command.strip()), record)
    return 0


if __name__ == "__main__":
    sys.exit(main())
