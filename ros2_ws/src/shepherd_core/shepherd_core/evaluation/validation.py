"""1H-1T validation of the driving policy against the vortex baseline (Sec. VI.A, Figs. 2-3).

``python -m shepherd_core.evaluation.validation validate --episodes 1000 --run-dir RUN``
(or ``scripts/validate_1h1t validate ...``; RUN is a training run folder, e.g.
results/training/recipe2) runs E episodes seeded S..S+E-1 with the training curriculum
(p_obs = 0.5, the 1H-1T episode limit ``episode_steps_1h1t`` of training.yaml) for the learned
policy (the inference kernel) and for
:class:`~shepherd_core.controllers.vortex.VortexController`. Each episode owns its generator and the
herder never draws from it, so both controllers see identical initial conditions and noise.
Writes under ``--out`` (default runs/1h1t): ``episodes.json`` (per-episode records),
``summary.md``, ``fig2_training.png`` (with ``--run-dir``), ``fig3ab_metrics.png`` and
``fig3cd_trajectories.png``. ``--update-sidecar`` adds ``validation`` and ``regression_50``
to the model's sidecar JSON (the sha256 is of the .pt file, so it stays valid).

``time-to-99 --run-dir RUN`` and ``select --run-dir RUN`` evaluate a run's snapshots
(:mod:`shepherd_core.evaluation.snapshots`) and write into RUN unless ``--out`` says otherwise (a run
under results/ or models/ needs ``--out``).
"""

from __future__ import annotations

import argparse
import json
import math
import shlex
import sys
import time
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import torch

from shepherd_core import registry
from shepherd_core.machine import machine_info
from shepherd_core.provenance import describe
from shepherd_core.params import (
    Params,
    ParamsError,
    TrackingConfig,
    TrainingConfig,
    load_params,
    load_tracking,
    load_training,
)
from shepherd_core.scenario import ScenarioError, cone_half_angle
from shepherd_core.selection import Controller

from shepherd_core.evaluation.episodes_1h1t import (
    COMPARED,
    P_OBS,
    initial_conditions,
    record_trajectory,
    run_episodes,
    success_count,
)
from shepherd_core.evaluation import record_files
from shepherd_core.evaluation.intervals import wilson_interval
from shepherd_core.evaluation.evaluate import episode_record, warn_tracking_mismatch
from shepherd_core.evaluation.report import format_stat, summarize
from shepherd_core.controllers.policy import Policy, PolicyError, load_policy, sidecar_path
from shepherd_core.controllers.vortex import VortexController
from shepherd_core.paths import RUNS_DIR, committed_dir_of, default_model_path

DEFAULT_MODEL = default_model_path()
PAPER_SUCCESS = {"policy": 0.993, "vortex": 0.965}
REGRESSION_SEEDS = list(range(50))  # the committed-model regression guard (tests/test_committed_model.py)
LIMITS = (1200, 1500, 2000, 2500, 3000)  # episode limits [steps] of the summary's success-by-limit table


# --- statistics ------------------------------------------------------------------------------


def paired_t_g(policy: list[dict[str, Any]], vortex: list[dict[str, Any]]) -> dict[str, Any]:
    """t_g [s] of both controllers on the episodes both solve."""
    both = [(p["gathering_time"], v["gathering_time"]) for p, v in zip(policy, vortex) if p["success"] and v["success"]]
    if not both:
        return {"n": 0}
    a = np.asarray(both)
    return {
        "n": len(both),
        "policy_mean": float(a[:, 0].mean()),
        "vortex_mean": float(a[:, 1].mean()),
        "policy_faster_fraction": float((a[:, 0] < a[:, 1]).mean()),
    }


# --- validation ------------------------------------------------------------------------------


def validate(
    policy: Policy,
    params: Params,
    training: TrainingConfig,
    episodes: int,
    base_seed: int = 0,
    chunk: int = 250,
    progress: bool = True,
    tracking: TrackingConfig | None = None,
) -> dict[str, Any]:
    """Both controllers on seeds base_seed..base_seed+episodes-1; the JSON-ready report. ``tracking``:
    the unicycles' law for both (None: the packaged unicycle.yaml)."""
    seeds = list(range(base_seed, base_seed + episodes))
    report: dict[str, Any] = {
        "setup": {
            "episodes": episodes,
            "seeds": [seeds[0], seeds[-1]],
            "p_obs": P_OBS,
            "max_steps": training.episode_steps_1h1t,
            "chunk": chunk,
            "tracking": tracking.as_dict() if tracking is not None and params.unicycle else None,
        },
        "model": {
            "path": str(policy.path),
            "sha256": policy.sha256,
            "env_steps": policy.sidecar.get("env_steps"),
            "training_command": policy.sidecar.get("training_command"),
        },
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "machine": machine_info(),  # with the code's provenance
        "initial": initial_conditions(params, training, seeds),
        "controllers": {},
    }
    for name, controller in (("policy", policy), ("vortex", VortexController(params))):
        start = time.perf_counter()
        summaries = run_episodes(
            controller, params, training, seeds, chunk=chunk, desc=name, progress=progress, tracking=tracking
        )
        records = [episode_record(s) for s in summaries]
        report["controllers"][name] = {
            "wall_s": time.perf_counter() - start,
            "summary": summarize(records, 0, params),
            "episodes": records,
        }
    report["paired"] = paired_t_g(
        report["controllers"]["policy"]["episodes"], report["controllers"]["vortex"]["episodes"]
    )
    return report


def trajectory_seed(report: dict[str, Any], params: Params, training: TrainingConfig) -> int | None:
    """An in-cone episode both controllers solve, the target deepest behind the obstacle's middle."""
    best, best_score = None, math.inf
    ctrl = report["controllers"]
    for init, p, v in zip(report["initial"], ctrl["policy"]["episodes"], ctrl["vortex"]["episodes"]):
        if not (init["in_cone"] and p["success"] and v["success"]):
            continue
        t, c = np.asarray(init["target"]), np.asarray(init["obstacle"])
        angle = math.acos(np.clip(t @ c / (np.linalg.norm(t) * np.linalg.norm(c)), -1.0, 1.0))
        score = angle / cone_half_angle(c, params, training.cone_scale)
        if score < best_score:
            best, best_score = init["seed"], score
    return best


def _rate(summary: dict[str, Any]) -> str:
    lo, hi = wilson_interval(summary["successes"], summary["episodes"])
    return (
        f"{100 * summary['success_rate']:.1f}% ({summary['successes']}/{summary['episodes']}; 95% CI "
        f"{100 * lo:.1f}-{100 * hi:.1f}%)"
    )


def _cone_split(report: dict[str, Any], name: str) -> str:
    eps = report["controllers"][name]["episodes"]
    parts = []
    for flag, label in ((True, "in cone"), (False, "outside")):
        sel = [e["success"] for e, i in zip(eps, report["initial"]) if i["in_cone"] == flag]
        parts.append(f"{label} {sum(sel)}/{len(sel)}")
    return ", ".join(parts)


def success_by_limit(report: dict[str, Any], limits: Sequence[int] = LIMITS) -> dict[str, list[tuple[int, float]]]:
    """Per controller: the success rate each shorter episode limit (steps) would have given, from the gathering
    steps."""
    out = {}
    for name, c in report["controllers"].items():
        steps = [e["gathering_step"] for e in c["episodes"] if e["success"]]
        n = len(c["episodes"])
        out[name] = [
            (limit, sum(k <= limit for k in steps) / n) for limit in limits if limit <= report["setup"]["max_steps"]
        ]
    return out


def summary_markdown(report: dict[str, Any], command: str, figures: list[str]) -> str:
    """The validation table and how it was made."""
    s, m, mach = report["setup"], report["model"], report["machine"]
    ctrl = report["controllers"]
    lines = [
        f"# 1H-1T validation: learned policy vs vortex heuristic, {s['episodes']} episodes",
        "",
        f"- command: `{command}`",
        f"- seeds {s['seeds'][0]}..{s['seeds'][1]}, p_obs = {s['p_obs']}, limit {s['max_steps']} steps; both "
        "controllers on identical initial conditions and noise",
        f"- model: `{m['path']}` sha256 {m['sha256'][:16]}, {m['env_steps']} training env steps",
        f"- machine: {mach['cpu']} ({mach['cpu_count']} cores, load at start {mach['load_avg_at_start'][0]:.2f}), "
        f"torch {mach['torch']}; {describe(mach['provenance'])}; {report['created']}",
        "",
        "| controller | success rate | paper | t_g [s], successes | path length [a.u.], successes | success "
        "in cone / outside | wall [s] |",
        "|---|---|---|---|---|---|---|",
    ]
    for name in COMPARED:
        label = registry.CONTROLLERS[name].label
        c = ctrl[name]
        sm = c["summary"]
        lines.append(
            f"| {label} | {_rate(sm)} | {100 * PAPER_SUCCESS[name]:.1f}% | {format_stat(sm['t_g_s'], 1, 2)} | "
            f"{format_stat(sm['path_length_at_t_g'], 1, 1)} | {_cone_split(report, name)} | {c['wall_s']:.1f} |"
        )
    pr = report["paired"]
    lines += [
        "",
        "Mean ± std (population) over each controller's successful episodes; t_g = first step with "
        "the target in the goal, times dt.",
    ]
    if pr["n"]:
        lines.append(
            f"On the {pr['n']} episodes both solve: mean t_g {pr['policy_mean']:.2f} s (policy) vs "
            f"{pr['vortex_mean']:.2f} s (vortex); the policy faster in "
            f"{100 * pr['policy_faster_fraction']:.1f}% of them."
        )
    by_limit = success_by_limit(report)
    if len(by_limit["policy"]) > 1:
        lines += [
            "",
            "Success had the episode limit been shorter (same episodes, from the gathering steps):",
            "",
            "| limit [steps] | " + " | ".join(str(k) for k, _ in by_limit["policy"]) + " |",
            "|---|" + "---:|" * len(by_limit["policy"]),
        ]
        for name in COMPARED:
            lines.append(f"| {name} | " + " | ".join(f"{100 * r:.1f}%" for _, r in by_limit[name]) + " |")
        lines.append("")
    for name in COMPARED:
        failed = ctrl[name]["summary"]["failed_seeds"]
        lines.append(f"- {name} failed seeds ({len(failed)}): {failed[:40]}{' ...' if len(failed) > 40 else ''}")
    if figures:
        lines += ["", "Figures: " + ", ".join(f"`{f}`" for f in figures)]
    return "\n".join(lines) + "\n"


def update_sidecar(policy: Policy, report: dict[str, Any], regression: dict[str, Any], command: str) -> Path:
    """Write ``validation`` and ``regression_50`` into the policy's sidecar JSON (atomically)."""
    path = sidecar_path(policy.path)
    sidecar = json.loads(path.read_text())
    if sidecar.get("sha256") != policy.sha256:
        raise PolicyError(f"{path} changed since the policy was loaded; not updating it")
    ctrl = report["controllers"]
    sidecar["validation"] = {
        "command": command,
        "created": report["created"],
        "machine": report["machine"]["cpu"],
        "provenance": report["machine"]["provenance"],
        **report["setup"],
        **{
            name: {
                k: ctrl[name]["summary"][k]
                for k in ("episodes", "successes", "success_rate", "t_g_s", "path_length_at_t_g")
            }
            for name in COMPARED
        },
        "paper_success_rate": PAPER_SUCCESS,
    }
    sidecar["regression_50"] = regression
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(sidecar, indent=2) + "\n")
    tmp.replace(path)
    return path


def regression_record(policy: Controller, params: Params, training: TrainingConfig) -> dict[str, Any]:
    """Successes of ``policy`` on the fixed regression episodes (what the committed-model test re-checks)."""
    return {
        "seeds": REGRESSION_SEEDS,
        "p_obs": P_OBS,
        "max_steps": training.episode_steps_1h1t,
        "successes": success_count(policy, params, training, REGRESSION_SEEDS),
    }


# --- command line ----------------------------------------------------------------------------


def _command(argv: list[str] | None) -> str:
    return "scripts/validate_1h1t " + shlex.join(sys.argv[1:] if argv is None else argv)


def _main_validate(args: argparse.Namespace, command: str) -> int:
    from shepherd_core.evaluation import plots

    params, training = load_params(args.params), load_training(args.training)
    if args.max_steps is not None:
        training = training.replace(episode_steps_1h1t=args.max_steps)
    policy = load_policy(args.model)
    torch.set_num_threads(args.threads)
    tracking = load_tracking(args.tracking) if params.unicycle else None
    if tracking is not None:
        warn_tracking_mismatch({"path": str(args.model), "sidecar": policy.sidecar}, tracking)
    report = validate(
        policy, params, training, args.episodes, args.base_seed, args.chunk, not args.no_progress, tracking
    )
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    figures = []
    if not args.no_figures:
        if args.run_dir is not None:
            figures.append(plots.training_curve(args.run_dir, out / "fig2_training.png"))
        figures.append(plots.metric_comparison(report, out / "fig3ab_metrics.png"))
        seed = args.trajectory_seed if args.trajectory_seed is not None else trajectory_seed(report, params, training)
        if seed is None:
            print("validate_1h1t: no in-cone episode solved by both controllers; no trajectory figure", file=sys.stderr)
        else:
            trajs = {
                "vortex": record_trajectory(VortexController(params), params, training, seed, tracking=tracking),
                "policy": record_trajectory(policy, params, training, seed, tracking=tracking),
            }
            figures.append(plots.trajectory_pair(trajs, params, seed, out / "fig3cd_trajectories.png"))
            report["trajectory_seed"] = seed
    report["command"] = command
    record_files.write_json(out / "episodes.json", report)
    (out / "summary.md").write_text(summary_markdown(report, command, [str(f) for f in figures]))
    if args.update_sidecar:
        path = update_sidecar(policy, report, regression_record(policy, params, training), command)
        print(f"updated {path}")
    for name in COMPARED:
        sm = report["controllers"][name]["summary"]
        print(
            f"{name}: success {_rate(sm)}, t_g {format_stat(sm['t_g_s'], 1, 2)} s, path "
            f"{format_stat(sm['path_length_at_t_g'])} a.u."
        )
    print(f"wrote {out / 'summary.md'}, {out / 'episodes.json'}" + "".join(f", {f}" for f in figures))
    return 0


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    from shepherd_core.evaluation.snapshots import SELECTION_SEED_BASE, SNAPSHOT_SEED_BASE

    parser = argparse.ArgumentParser(
        prog="scripts/validate_1h1t", description="1H-1T validation of the driving policy against the vortex baseline."
    )
    sub = parser.add_subparsers(dest="cmd", required=True)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--params", type=Path, default=None, help="physics YAML (default: the packaged shepherd.yaml)")
    common.add_argument(
        "--training",
        type=Path,
        default=None,
        help="curriculum/episode-limit YAML (default: the packaged training.yaml)",
    )
    common.add_argument(
        "--out", type=Path, default=None, help="output folder (default: validate runs/1h1t, time-to-99 and select RUN)"
    )
    common.add_argument("--threads", type=int, default=1, help="torch intra-op threads (default 1)")
    common.add_argument("--no-progress", action="store_true")
    v = sub.add_parser("validate", parents=[common], help="E episodes, both controllers, table and figures")
    v.add_argument("--model", type=Path, default=DEFAULT_MODEL)
    v.add_argument(
        "--tracking", type=Path, default=None, help="unicycle tracking-law YAML (default: the packaged unicycle.yaml)"
    )
    v.add_argument("--episodes", type=int, default=1000, help="E (default 1000)")
    v.add_argument("--base-seed", type=int, default=0, help="episodes use seeds S..S+E-1 (default 0)")
    v.add_argument(
        "--max-steps", type=int, default=None, help="episode limit (default training.yaml's episode_steps_1h1t)"
    )
    v.add_argument("--chunk", type=int, default=250, help="episodes per BatchSim (default 250)")
    v.add_argument("--run-dir", type=Path, default=None, help="training run for Fig. 2 (episodes.csv, progress.csv)")
    v.add_argument(
        "--trajectory-seed", type=int, default=None, help="episode for Fig. 3c-d (default: picked from the results)"
    )
    v.add_argument("--no-figures", action="store_true")
    v.add_argument(
        "--update-sidecar",
        action="store_true",
        help="record the result (and regression_50) in the model's sidecar JSON",
    )
    t = sub.add_parser("time-to-99", parents=[common], help="evaluate training snapshots; first to reach the threshold")
    t.add_argument("--run-dir", type=Path, required=True)
    t.add_argument("--episodes", type=int, default=200, help="episodes per snapshot (default 200)")
    t.add_argument(
        "--base-seed",
        type=int,
        default=SNAPSHOT_SEED_BASE,
        help=f"snapshot episodes use seeds S..S+E-1 (default {SNAPSHOT_SEED_BASE})",
    )
    t.add_argument("--every", type=int, default=5, help="evaluate every k-th snapshot (default 5)")
    t.add_argument("--threshold", type=float, default=0.99)
    t.add_argument(
        "--no-refine", action="store_true", help="do not evaluate the snapshots skipped before the first hit"
    )
    t.add_argument(
        "--stop-at-first", action="store_true", help="stop after the first snapshot that reaches the threshold"
    )
    c = sub.add_parser("select", parents=[common], help="score a run's last snapshots on selection seeds; the best")
    c.add_argument("--run-dir", type=Path, required=True)
    c.add_argument("--episodes", type=int, default=2000, help="episodes per snapshot (default 2000)")
    c.add_argument(
        "--base-seed",
        type=int,
        default=SELECTION_SEED_BASE,
        help=f"selection episodes use seeds S..S+E-1 (default {SELECTION_SEED_BASE})",
    )
    c.add_argument("--last", type=int, default=10, help="score the last N snapshots (default 10)")
    args = parser.parse_args(argv)
    for name in ("episodes", "last", "chunk", "every", "threads", "max_steps"):
        if (getattr(args, name, 1) or 1) < 1:
            parser.error(f"--{name.replace('_', '-')} must be >= 1")
    if args.cmd == "time-to-99" and not 0.0 < args.threshold <= 1.0:
        parser.error("--threshold must be in (0, 1]")
    if args.out is None:
        args.out = RUNS_DIR / "1h1t" if args.cmd == "validate" else args.run_dir
        committed = committed_dir_of(args.out)
        if committed is not None:
            parser.exit(2, f"validate_1h1t: error: {args.out} is in {committed}/: name the output folder with --out\n")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    command = _command(argv)
    try:
        if args.cmd == "validate":
            return _main_validate(args, command)
        from shepherd_core.evaluation import snapshots

        return (snapshots.main_select if args.cmd == "select" else snapshots.main_time_to_success)(args, command)
    except (PolicyError, ParamsError, ScenarioError, OSError, KeyError, ValueError) as exc:
        print(f"validate_1h1t: error: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
