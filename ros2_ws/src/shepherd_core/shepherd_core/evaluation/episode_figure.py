"""The paper's Fig. 4 for one episode: radial distance of targets and herders over time.

``python -m shepherd_core.evaluation.episode_figure --representative results/multi/paper_10h100t_ppo/results.json``
replays the successful episode whose t_g is closest to the median of that evaluation (same
seed, setup and controller, so the same episode bit for bit) and plots mean ± std of |T_i|
and |H_j| against time with the goal radius, and the initial configuration beside it.
``--seed S`` with ``--herders/--targets/--obstacles`` picks an episode directly. ``--animate``
also writes an animation of the episode next to the PNG (``<out>.gif``, and ``<out>.mp4`` where
an ffmpeg is installed; :mod:`shepherd_core.animation`), each herder's chosen target recomputed
from the recorded states with the herders' selection rule (same sensing radius).
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path
from typing import Any

import numpy as np

from shepherd_core.animation import (
    EpisodeFrames,
    add_animation_arguments,
    animation_options,
    chosen_targets,
    write_animation,
)
from shepherd_core import registry
from shepherd_core.hold import hold_steps_of
from shepherd_core.params import HerdingConfig, Params, ParamsError, load_herding, load_params
from shepherd_core.plotting import COLORS, draw_environment, draw_radial, pyplot, radial_profile, save_figure
from shepherd_core.provenance import provenance
from shepherd_core.rollout import Record, run_batch
from shepherd_core.scenario import ScenarioError, check_scenario_args
from shepherd_core.selection import Controller
from shepherd_core.sim import BatchSim

from shepherd_core.evaluation.eval_args import DEFAULT_MODEL, parse_radius
from shepherd_core.evaluation.evaluate import episode_record, read_results
from shepherd_core.controllers.policy import PolicyError
from shepherd_core.paths import RUNS_DIR


def record_episode(
    params: Params,
    herders: int,
    targets: int,
    obstacles: int,
    seed: int,
    controller: Controller,
    max_steps: int | None = None,
    sensing_radius: float | None = None,
    herding: HerdingConfig | None = None,
    hold_steps: int = 0,
) -> dict[str, Any]:
    """Run one episode (idle rule ``herding``, None: the paper's goal rim): positions ``herders`` (K+1, N, 2),
    ``targets`` (K+1, M, 2) and ``chi`` (K+1,) from step 0, their radial statistics (K+1,), initial scene, summary
    record. ``hold_steps``: steps run past t_g (:mod:`shepherd_core.hold`)."""
    sim = BatchSim.sample(params, herders, targets, obstacles, [seed], max_steps, hold_steps)
    initial = {
        "herders": sim.herders[0].copy(),
        "targets": sim.targets[0].copy(),
        "centers": sim.obstacles.centers[0].copy(),
        "yaw": sim.obstacles.yaw[0].copy(),
    }
    states = Record(lambda s: (s.herders[0].copy(), s.targets[0].copy(), float(s.chi[0])))
    summary = run_batch(sim, controller, None, sensing_radius, states, herding)[0]
    h, t = (np.stack([v[i] for v in states.values]) for i in (0, 1))
    (t_mean, t_std), (h_mean, h_std) = radial_profile(t), radial_profile(h)
    return {
        "summary": episode_record(summary, params.time_scale),
        "initial": initial,
        "target_mean": t_mean,
        "target_std": t_std,
        "herder_mean": h_mean,
        "herder_std": h_std,
        "herders": h,
        "targets": t,
        "chi": np.array([v[2] for v in states.values]),
    }


def episode_frames(rec: dict[str, Any], params: Params, sensing_radius: float | None, title: str) -> EpisodeFrames:
    """The recorded episode as :class:`EpisodeFrames`: every herder active (the evaluator has no dropouts),
    chosen targets by the herders' selection rule with ``sensing_radius``."""
    init = rec["initial"]
    t = np.arange(len(rec["chi"])) * params.dt
    chosen = chosen_targets(rec["herders"], rec["targets"], params, sensing_radius)
    s = rec["summary"]
    t_g = s["gathering_time"] if s.get("hold_steps") else None
    return EpisodeFrames(
        t, rec["herders"], rec["targets"], rec["chi"], init["centers"], init["yaw"], None, chosen, title, t_g
    )


def plot_episode(rec: dict[str, Any], params: Params, path: Path, title: str) -> None:
    """Fig. 4 (:func:`shepherd_core.plotting.draw_radial`) with the initial scene on the right."""
    plt = pyplot()
    t = np.arange(len(rec["target_mean"])) * params.dt
    fig, (ax, scene) = plt.subplots(1, 2, figsize=(9.5, 4.0), gridspec_kw={"width_ratios": (2.2, 1.0)})
    s = rec["summary"]
    draw_radial(
        ax,
        t,
        (rec["target_mean"], rec["target_std"]),
        (rec["herder_mean"], rec["herder_std"]),
        params,
        s["gathering_time"] if s["success"] else None,
        rec["chi"] if s.get("hold_steps") else None,
    )
    fig.suptitle(title, fontsize=10)

    init = rec["initial"]
    draw_environment(scene, init["centers"], init["yaw"], params)
    scene.scatter(init["targets"][:, 0], init["targets"][:, 1], s=3, c=COLORS["targets"], zorder=3)
    scene.scatter(init["herders"][:, 0], init["herders"][:, 1], s=10, c=COLORS["herders"], marker="s", zorder=4)
    lim = params.domain_radius * 1.05
    scene.set_xlim(-lim, lim)
    scene.set_ylim(-lim, lim)
    scene.set_title("initial configuration", fontsize=9)
    scene.tick_params(labelsize=7)
    save_figure(fig, path)


def representative(results_path: Path, controller: str) -> tuple[dict[str, Any], int]:
    """Setup of an evaluation and the seed of its successful episode with t_g closest to the median."""
    report = read_results(results_path)
    if controller not in report["controllers"]:
        raise ValueError(f"{results_path} has no {controller} results (it has {sorted(report['controllers'])})")
    wins = [r for r in report["controllers"][controller]["episodes"] if r["success"]]
    if not wins:
        raise ValueError(f"{results_path}: no successful {controller} episode to show")
    median = float(np.median([r["gathering_step"] for r in wins]))
    best = min(wins, key=lambda r: (abs(r["gathering_step"] - median), r["seed"]))
    return report["setup"], int(best["seed"])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="scripts/plot_episode", description="Fig. 4: radial distances of targets and herders in one episode."
    )
    parser.add_argument(
        "--representative",
        type=Path,
        default=None,
        help="results.json of an evaluation: replay its median-t_g successful episode",
    )
    parser.add_argument("--herders", type=int, default=10)
    parser.add_argument("--targets", type=int, default=100)
    parser.add_argument("--obstacles", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--controller", choices=registry.controller_names(), default="policy")
    parser.add_argument("--model", default=str(DEFAULT_MODEL))
    parser.add_argument(
        "--max-steps", type=int, default=None, help="episode limit (default params.episode_steps_multi)"
    )
    parser.add_argument("--sensing-radius", type=parse_radius, default=None)
    parser.add_argument(
        "--idle-behavior",
        choices=registry.idle_rule_names(),
        default=None,
        help="idle rule (default: config/herding.yaml's, search; goal_rim: the paper's)",
    )
    parser.add_argument(
        "--hold-s", type=float, default=0.0, help="s past t_g: Fig. 4 then shows chi(t) over the hold (default 0)"
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=RUNS_DIR / "multi" / "fig4_episode.png",
        help="figure (default runs/multi/fig4_episode.png)",
    )
    parser.add_argument(
        "--animate",
        action="store_true",
        help="also write an animation of the episode: <out>.gif and <out>.mp4 (options below)",
    )
    add_animation_arguments(parser)
    args = parser.parse_args(argv)
    command = "scripts/plot_episode " + shlex.join(sys.argv[1:] if argv is None else argv)
    try:
        params = load_params()
        n, m, c, seed, max_steps, xi, idle = (
            args.herders,
            args.targets,
            args.obstacles,
            args.seed,
            args.max_steps,
            args.sensing_radius,
            args.idle_behavior,
        )
        if args.representative is not None:
            setup, seed = representative(args.representative, args.controller)
            n, m, c, max_steps, xi = (
                setup["herders"],
                setup["targets"],
                setup["obstacles"],
                setup["max_steps"],
                setup["sensing_radius"],
            )
            # results written before the idle rule existed used the paper's goal rim
            idle = idle or setup.get("herding", {}).get("idle_behavior", "goal_rim")
        check_scenario_args(n, m, c, params, seed)
        if max_steps is not None and max_steps < 1:
            raise ValueError(f"--max-steps must be >= 1, got {max_steps}")
        anim = animation_options(args) if args.animate else None
        controller, model = registry.make_controller(args.controller, params, args.model)
        herding = load_herding() if idle is None else load_herding(idle_behavior=idle)
        hold = hold_steps_of(args.hold_s, params.dt)
        rec = record_episode(params, n, m, c, seed, controller, max_steps, xi, herding, hold)
    except (ValueError, OSError, ParamsError, PolicyError, ScenarioError) as exc:
        print(f"plot_episode: error: {exc}", file=sys.stderr)
        return 2
    s = rec["summary"]
    outcome = (
        f"t_g = {s['gathering_step']} steps" if s["success"] else f"not gathered, final chi = {s['final_chi']:.2f}"
    )
    if s.get("hold_steps"):
        outcome += f"; hold {s['hold_s']:g} s: min chi {s['hold_min_chi']:.2f}, {s['escaped']} escaped"
    plot_episode(rec, params, args.out, f"{args.controller}, {n}H-{m}T, C={c}, seed {seed}: {outcome}")
    meta = {
        "command": command,
        "provenance": provenance(),
        "controller": args.controller,
        "model_sha256": model["sha256"] if model else None,
        "herders": n,
        "targets": m,
        "obstacles": c,
        "seed": seed,
        "max_steps": max_steps,
        "sensing_radius": xi,
        "idle_behavior": herding.idle_behavior,
        "episode": s,
    }
    args.out.with_suffix(".json").write_text(json.dumps(meta, indent=1) + "\n")
    print(f"wrote {args.out} ({outcome})")
    if anim is not None:
        title = f"{args.controller} {n}H-{m}T C={c} seed {seed}"
        written, notes = write_animation(episode_frames(rec, params, xi, title), params, args.out.with_suffix(""), anim)
        for path in written:
            print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB)")
        for note in notes:
            print(f"plot_episode: {note}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
