"""Training snapshots evaluated by the inference kernel: time to 99% and snapshot selection.

``scripts/validate_1h1t time-to-99 --run-dir RUN`` evaluates the run's ``agent_*.pt`` snapshots
(their deterministic actor in the inference kernel, as its export computes it, on fixed 1H-1T
episodes) and reports the env steps and training wall time at which the success rate first
reaches 99%; ``scripts/validate_1h1t select --run-dir RUN`` scores the run's last snapshots on
their own seeds and names the best.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import torch

from shepherd_core.controllers.policy import DeterministicActor, Policy, kernel_policy
from shepherd_core.evaluation.episodes_1h1t import P_OBS, run_episodes, success_count
from shepherd_core.learn.export import load_agent, progress_wall, run_snapshots, snapshot_steps
from shepherd_core.machine import machine_info
from shepherd_core.provenance import describe
from shepherd_core.params import Params, TrainingConfig, load_params, load_training

SNAPSHOT_SEED_BASE = 1_000_000
"""Seeds of the time-to-99 episodes: disjoint from the validation seeds 0..E-1."""


def snapshot_controller(run_dir: Path, snapshot: Path, params: Params) -> Policy:
    """The deterministic actor of a training snapshot in the inference kernel, as its export would compute it."""
    agent = load_agent(run_dir, snapshot, params)
    module = DeterministicActor(agent.actor, agent.action_scale).eval()
    return kernel_policy(module, {"sha256": None, "snapshot": snapshot.name}, snapshot)


def time_to_success(
    run_dir: Path,
    params: Params,
    training: TrainingConfig,
    episodes: int = 200,
    every: int = 5,
    threshold: float = 0.99,
    base_seed: int = SNAPSHOT_SEED_BASE,
    refine: bool = True,
    stop_at_first: bool = False,
    progress: bool = True,
) -> dict[str, Any]:
    """Success rate of every ``every``-th snapshot (and the last) on fixed episodes; the first to reach ``threshold``.

    With ``refine`` the snapshots skipped just before the first coarse hit are evaluated too,
    so the reported snapshot is the first one at or above the threshold in run order.
    """
    snaps = run_snapshots(run_dir)
    machine = machine_info()  # with the code's provenance
    walls = progress_wall(run_dir)
    seeds = list(range(base_seed, base_seed + episodes))
    coarse = sorted(set(range(every - 1, len(snaps), every)) | {len(snaps) - 1})
    rows: dict[int, dict[str, Any]] = {}

    def evaluate(i: int) -> bool:
        steps = snapshot_steps(snaps[i])
        ctrl = snapshot_controller(run_dir, snaps[i], params)
        wins = success_count(ctrl, params, training, seeds)
        rows[i] = {
            "snapshot": snaps[i].name,
            "env_steps": steps,
            "train_wall_s": walls.get(steps),
            "successes": wins,
            "episodes": episodes,
            "success_rate": wins / episodes,
        }
        if progress:
            print(f"{snaps[i].name}: {wins}/{episodes}", file=sys.stderr, flush=True)
        return wins / episodes >= threshold

    first, prev = None, -1
    for i in coarse:
        if evaluate(i) and first is None:
            first = i
            if refine:
                for j in range(prev + 1, i):
                    if evaluate(j):
                        first = j
                        break
            if stop_at_first:
                break
        prev = i
    table = [rows[i] for i in sorted(rows)]
    return {
        "machine": machine,
        "run_dir": str(run_dir),
        "threshold": threshold,
        "episodes": episodes,
        "seeds": [seeds[0], seeds[-1]],
        "p_obs": P_OBS,
        "every": every,
        "snapshots": table,
        "first": rows[first] if first is not None else None,
    }


SELECTION_SEED_BASE = 4_000_000
"""Seeds of snapshot selection (``select``): disjoint from validation (0..), time to 99% (1000000..) and held-out
(2000000..)."""


def snapshot_scores(
    run_dir: Path,
    params: Params,
    training: TrainingConfig,
    episodes: int = 2000,
    last: int = 10,
    base_seed: int = SELECTION_SEED_BASE,
    early_limit: int = 1200,
    progress: bool = True,
) -> dict[str, Any]:
    """Score the ``last`` snapshots of a run on selection episodes; the best by successes, then successes by
    ``early_limit``, then mean t_g.

    Selection uses its own seeds, so a run's validation figures stay an unbiased estimate.
    """
    snaps = run_snapshots(run_dir)[-last:]
    seeds = list(range(base_seed, base_seed + episodes))
    rows = []
    for snap in snaps:
        summaries = run_episodes(snapshot_controller(run_dir, snap, params), params, training, seeds, progress=False)
        t_g = [s.gathering_time for s in summaries if s.success]
        row = {
            "snapshot": snap.name,
            "successes": sum(s.success for s in summaries),
            f"successes_by_{early_limit}": sum(s.success and s.gathering_step < early_limit for s in summaries),
            "mean_t_g_s": float(np.mean(t_g)) if t_g else math.nan,
        }
        rows.append(row)
        if progress:
            print(
                f"{snap.name}: {row['successes']}/{episodes}, by {early_limit}: "
                f"{row[f'successes_by_{early_limit}']}, t_g {row['mean_t_g_s']:.3f} s",
                file=sys.stderr,
                flush=True,
            )
    best = max(rows, key=lambda r: (r["successes"], r[f"successes_by_{early_limit}"], -r["mean_t_g_s"]))
    return {
        "machine": machine_info(),
        "run_dir": str(run_dir),
        "episodes": episodes,
        "seeds": [seeds[0], seeds[-1]],
        "p_obs": P_OBS,
        "max_steps": training.episode_steps_1h1t,
        "early_limit": early_limit,
        "snapshots": rows,
        "best": best,
    }


def time_to_success_markdown(result: dict[str, Any], command: str) -> str:
    first = result["first"]
    lines = [
        f"# Time to {100 * result['threshold']:.0f}% 1H-1T success: `{result['run_dir']}`",
        "",
        f"- command: `{command}`",
        f"- each evaluated snapshot: deterministic actor on {result['episodes']} episodes, seeds "
        f"{result['seeds'][0]}..{result['seeds'][1]}, p_obs = {result['p_obs']}; every {result['every']} snapshot(s) "
        "in run order (and the last), then the skipped ones before the first hit",
        f"- machine: {result['machine']['cpu']}; {describe(result['machine']['provenance'])}",
        "",
    ]
    if first is None:
        lines.append(
            "**Not reached** by any evaluated snapshot (best "
            f"{max(r['success_rate'] for r in result['snapshots']):.3f})."
        )
    else:
        wall = (
            "n/a"
            if first["train_wall_s"] is None
            else f"{first['train_wall_s']:.0f} s ({first['train_wall_s'] / 60:.1f} min)"
        )
        lines.append(
            f"**First reached** at `{first['snapshot']}`: {first['env_steps']:.3e} env steps, training wall time "
            f"{wall} (from progress.csv), {first['successes']}/{first['episodes']} successes."
        )
    lines += ["", "| snapshot | env steps | train wall [s] | success |", "|---|---|---|---|"]
    for r in result["snapshots"]:
        wall = "" if r["train_wall_s"] is None else f"{r['train_wall_s']:.0f}"
        lines.append(f"| {r['snapshot']} | {r['env_steps']} | {wall} | {r['successes']}/{r['episodes']} |")
    return "\n".join(lines) + "\n"


def main_time_to_success(args: argparse.Namespace, command: str) -> int:
    from shepherd_core.evaluation import plots

    params, training = load_params(args.params), load_training(args.training)
    torch.set_num_threads(args.threads)
    result = time_to_success(
        args.run_dir,
        params,
        training,
        args.episodes,
        args.every,
        args.threshold,
        args.base_seed,
        not args.no_refine,
        args.stop_at_first,
        not args.no_progress,
    )
    result["command"] = command
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    (out / "time_to_99.json").write_text(json.dumps(result, indent=1) + "\n")
    (out / "time_to_99.md").write_text(time_to_success_markdown(result, command))
    fig = plots.snapshot_success(result, out / "fig_snapshot_success.png")
    first = result["first"]
    print(
        "not reached"
        if first is None
        else (
            f"first >= {args.threshold:g}: {first['snapshot']} at {first['env_steps']} env steps, train "
            f"wall {first['train_wall_s']} s"
        )
    )
    print(f"wrote {out / 'time_to_99.md'}, {fig}")
    return 0


def main_select(args: argparse.Namespace, command: str) -> int:
    params, training = load_params(args.params), load_training(args.training)
    torch.set_num_threads(args.threads)
    result = snapshot_scores(
        args.run_dir, params, training, args.episodes, args.last, args.base_seed, progress=not args.no_progress
    )
    result["command"] = command
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "selection.json").write_text(json.dumps(result, indent=1) + "\n")
    best = result["best"]
    print(
        f"best: {best['snapshot']} ({best['successes']}/{result['episodes']}, t_g {best['mean_t_g_s']:.3f} s); "
        f"wrote {args.out / 'selection.json'}"
    )
    return 0
