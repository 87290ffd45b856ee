"""Figures of the 1H-1T validation (the paper's Figs. 2 and 3) as PNG files (matplotlib Agg).

Every function takes the data it draws and the output path, and returns the path.
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np

from shepherd_core import registry
from shepherd_core.evaluation.episodes_1h1t import COMPARED
from shepherd_core.learn.export import progress_wall
from shepherd_core.learn.ppo_config import POLISH_DIR
from shepherd_core.params import Params
from shepherd_core.plotting import draw_domain, draw_goal, draw_obstacles, pyplot, save_figure

COLORS = {"policy": "tab:blue", "vortex": "tab:orange"}

FIG3_ORDER = COMPARED[::-1]  # the paper's Fig. 3: the vortex baseline first, then the learned policy


def rolling_mean(x: np.ndarray, window: int) -> np.ndarray:
    """Trailing mean over up to ``window`` samples, (K,) -> (K,) (shorter windows at the start)."""
    c = np.cumsum(np.insert(np.asarray(x, dtype=float), 0, 0.0))
    idx = np.arange(1, len(x) + 1)
    lo = np.maximum(idx - window, 0)
    return (c[idx] - c[lo]) / (idx - lo)


def read_episodes(run_dir: Path) -> dict[str, np.ndarray]:
    """episodes.csv of a training run as arrays: env_steps, episode_return, length, success."""
    with open(run_dir / "episodes.csv") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise ValueError(f"{run_dir / 'episodes.csv'} has no finished episodes yet")
    return {k: np.array([float(r[k]) for r in rows]) for k in ("env_steps", "episode_return", "length", "success")}


def last_progress(run_dir: Path) -> tuple[float, float]:
    """Env steps and wall time [s] of a run's last progress.csv row."""
    walls = progress_wall(run_dir)
    steps = max(walls)
    return float(steps), walls[steps]


def training_curve(run_dir: Path, path: Path, window: int | None = None) -> Path:
    """Fig. 2: episode return (cumulative reward) and success rate vs training episodes, smoothed; a polish phase
    (run_dir/polish) follows the main run's episodes."""
    plt = pyplot()
    eps = read_episodes(run_dir)
    main_episodes = len(eps["episode_return"])
    steps, wall = last_progress(run_dir)
    polish_dir = run_dir / POLISH_DIR
    if (polish_dir / "episodes.csv").is_file():
        more = read_episodes(polish_dir)
        eps = {k: np.concatenate((eps[k], more[k])) for k in eps}
        steps, wall = (a + b for a, b in zip((steps, wall), last_progress(polish_dir)))
    n = len(eps["episode_return"])
    window = window or max(10, min(500, n // 50))
    x = np.arange(1, n + 1)
    fig, (ax_r, ax_s) = plt.subplots(2, 1, figsize=(7.0, 5.2), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    step = max(1, n // 5000)  # thin the raw scatter; the smoothed line uses every episode
    ax_r.plot(
        x[::step], eps["episode_return"][::step], ".", ms=1.5, color="0.75", label="episode return", rasterized=True
    )
    ax_r.plot(x, rolling_mean(eps["episode_return"], window), color="tab:blue", lw=1.5, label=f"mean of last {window}")
    ax_r.set_ylabel("cumulative reward per episode")
    ax_r.legend(loc="lower right", fontsize=8)
    ax_r.set_title(f"PPO training, 1H-1T ({run_dir.name}): {steps:.3g} env steps, {wall / 60:.0f} min", fontsize=10)
    if n > main_episodes:
        for ax in (ax_r, ax_s):
            ax.axvline(
                main_episodes + 0.5, color="tab:red", ls="--", lw=1.0, label="polish phase" if ax is ax_s else None
            )
    ax_s.plot(x, rolling_mean(eps["success"], window), color="tab:green", lw=1.5)
    ax_s.axhline(0.99, color="0.4", ls=":", lw=1.0, label="99%")
    ax_s.set_ylim(0, 1.02)
    ax_s.set_ylabel("success rate")
    ax_s.set_xlabel("training episodes")
    ax_s.legend(loc="lower right", fontsize=8)
    return save_figure(fig, path)


def metric_comparison(report: dict[str, Any], path: Path) -> Path:
    """Fig. 3a-b: box plots of t_g [s] and path length [a.u.] over each controller's successful episodes."""
    plt = pyplot()
    names = [n for n in FIG3_ORDER if n in report["controllers"]]
    fig, axes = plt.subplots(1, 2, figsize=(7.0, 3.4))
    for ax, key, label in zip(
        axes, ("gathering_time", "path_length_at_gathering"), ("gathering time $t_g$ [s]", "herder path length [a.u.]")
    ):
        data = [[e[key] for e in report["controllers"][n]["episodes"] if e["success"]] for n in names]
        box = ax.boxplot(
            data,
            showmeans=True,
            patch_artist=True,
            widths=0.55,
            flierprops={"markersize": 2},
            medianprops={"color": "k"},
        )
        ax.set_xticks(
            range(1, len(names) + 1), [f"{registry.CONTROLLERS[n].label}\n(n = {len(d)})" for n, d in zip(names, data)]
        )
        for patch, n in zip(box["boxes"], names):
            patch.set_facecolor(COLORS[n])
            patch.set_alpha(0.5)
        ax.set_ylabel(label)
        ax.grid(axis="y", alpha=0.3)
    axes[0].set_title("(a)", fontsize=10)
    axes[1].set_title("(b)", fontsize=10)
    fig.suptitle(f"{report['setup']['episodes']} episodes, successes only (triangle: mean)", fontsize=9)
    return save_figure(fig, path)


def trajectory_pair(trajs: dict[str, dict[str, Any]], params: Params, seed: int, path: Path) -> Path:
    """Fig. 3c-d: herder and target paths of both controllers from the same initial condition."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(8.0, 4.2))
    pts = np.concatenate([np.concatenate((t["herder"], t["target"])) for t in trajs.values()])
    lo, hi = pts.min(axis=0) - 3.0, pts.max(axis=0) + 3.0
    lo, hi = np.minimum(lo, -params.goal_radius - 1.0), np.maximum(hi, params.goal_radius + 1.0)
    for ax, name, letter in zip(axes, FIG3_ORDER, ("c", "d")):
        t = trajs[name]
        draw_domain(ax, params)
        draw_goal(ax, params)
        draw_obstacles(ax, t["center"][None], np.array([t["yaw"]]), params)
        ax.plot(t["herder"][:, 0], t["herder"][:, 1], color=COLORS[name], lw=1.2, label="herder")
        ax.plot(t["target"][:, 0], t["target"][:, 1], color="m", lw=1.2, label="target")
        ax.plot(*t["herder"][0], "s", color=COLORS[name], ms=6)
        ax.plot(*t["target"][0], "o", color="m", ms=6)
        s = t["summary"]
        outcome = (
            f"$t_g$ = {s.gathering_time:.2f} s, path {s.path_length_at_gathering:.1f}" if s.success else "not gathered"
        )
        ax.set_title(f"({letter}) {registry.CONTROLLERS[name].label}: {outcome}", fontsize=9)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
        ax.legend(loc="best", fontsize=7)
    fig.suptitle(f"same initial condition and noise (seed {seed}); square/circle: start", fontsize=9)
    return save_figure(fig, path)


def snapshot_success(result: dict[str, Any], path: Path) -> Path:
    """Success rate of the evaluated training snapshots vs env steps, with the threshold."""
    plt = pyplot()
    rows = result["snapshots"]
    fig, ax = plt.subplots(figsize=(6.5, 3.4))
    ax.plot([r["env_steps"] for r in rows], [r["success_rate"] for r in rows], "o-", ms=3, color="tab:blue")
    ax.axhline(result["threshold"], color="0.4", ls=":", lw=1.0, label=f"{100 * result['threshold']:.0f}%")
    if result["first"] is not None:
        ax.axvline(
            result["first"]["env_steps"],
            color="tab:green",
            ls="--",
            lw=1.0,
            label=f"first: {result['first']['env_steps']:.3g} steps",
        )
    ax.set_xlabel("training env steps")
    ax.set_ylabel(f"success ({result['episodes']} episodes)")
    ax.set_ylim(0, 1.02)
    ax.legend(loc="lower right", fontsize=8)
    return save_figure(fig, path)
