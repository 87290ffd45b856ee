"""Training curves of a run directory's ``progress.csv`` against env steps, as one PNG.

``python -m shepherd_core.learn.plot_curve RUN_DIR`` (or ``scripts/plot_training RUN_DIR``) writes
``RUN_DIR/progress.png``: one panel per column (default :data:`DEFAULT_COLUMNS`), a polish phase
(``RUN_DIR/polish/progress.csv``) after the main phase's rows, its env steps offset by the main
phase's last count and marked by a dashed line.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path
from typing import Sequence

import numpy as np

from shepherd_core.learn.ppo_config import POLISH_DIR
from shepherd_core.learn.progress import RECENT_EPISODES
from shepherd_core.plotting import pyplot, save_figure

# progress.csv's columns: (label with unit, log scale)
COLUMNS = {
    "success_rate_recent": (f"success rate, last {RECENT_EPISODES} episodes", False),
    "return_recent": (f"return, last {RECENT_EPISODES} episodes", False),
    "length_recent": (f"episode length, last {RECENT_EPISODES} [steps]", False),
    "policy_loss": ("policy loss", False),
    "value_loss": ("value loss", True),
    "entropy": ("entropy [nats]", False),
    "approx_kl": ("approx. KL [nats]", True),
    "std": ("exploration std [v_H]", False),
    "clip_fraction": ("clip fraction", False),
    "explained_variance": ("explained variance", False),
    "steps_per_s": ("env steps/s (mean since start)", False),
    "wall_s": ("wall time [s]", False),
    "episodes": ("episodes finished", False),
}
DEFAULT_COLUMNS = ("success_rate_recent", "return_recent", "policy_loss", "value_loss", "std", "steps_per_s")


def read_progress(run_dir: Path) -> dict[str, np.ndarray]:
    """``run_dir/progress.csv`` as float arrays by column (nan where empty), followed by the rows of
    ``run_dir/polish/progress.csv`` where there is one, their ``env_steps`` and ``wall_s`` [s] offset by the
    main phase's last row; the key ``phase`` holds 0 (main) or 1 (polish) per row."""
    parts = []
    for phase, path in enumerate((run_dir / "progress.csv", run_dir / POLISH_DIR / "progress.csv")):
        if phase == 0 or path.is_file():
            with open(path) as f:
                rows = list(csv.DictReader(f))
            if not rows:
                raise ValueError(f"{path} has no rows yet")
            cols = {k: np.array([float(r[k]) if r[k] else math.nan for r in rows]) for k in rows[0]}
            cols["phase"] = np.full(len(rows), float(phase))
            parts.append(cols)
    if len(parts) == 2:
        main, polish = parts
        for key in ("env_steps", "wall_s"):
            polish[key] = polish[key] + main[key][-1]
        return {k: np.concatenate((main[k], polish[k])) for k in main if k in polish}
    return parts[0]


def plot_progress(run_dir: Path, path: Path | None = None, columns: Sequence[str] = DEFAULT_COLUMNS) -> Path:
    """Draw ``columns`` of the run's progress.csv against env steps into ``path`` (default
    ``run_dir/progress.png``); returns the path."""
    data = read_progress(run_dir)
    missing = [c for c in columns if c not in data]
    if missing:
        raise ValueError(f"{run_dir / 'progress.csv'} has no column {', '.join(missing)}")
    plt = pyplot()
    ncols = 2 if len(columns) > 1 else 1
    nrows = math.ceil(len(columns) / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.0 * ncols, 2.4 * nrows), sharex=True, squeeze=False)
    steps = data["env_steps"]
    polish_at = steps[data["phase"] == 1][0] if (data["phase"] == 1).any() else None
    for ax, col in zip(axes.flat, columns):
        label, log = COLUMNS.get(col, (col, False))
        ax.plot(steps, data[col], color="tab:blue", lw=1.2)
        finite = data[col][np.isfinite(data[col])]
        if log and finite.size and finite.min() > 0:
            ax.set_yscale("log")
        if col == "success_rate_recent":
            ax.axhline(0.99, color="0.4", ls=":", lw=1.0)
            ax.set_ylim(0, 1.02)
        if polish_at is not None:
            ax.axvline(polish_at, color="tab:red", ls="--", lw=1.0)
        ax.set_ylabel(label, fontsize=8)
        ax.grid(alpha=0.3)
    for ax in axes.flat[len(columns) :]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("env steps")
    title = f"{run_dir.name}: {steps[-1]:.3g} env steps, {data['wall_s'][-1] / 60:.1f} min"
    fig.suptitle(title + (" (dashed: polish phase)" if polish_at is not None else ""), fontsize=10)
    return save_figure(fig, run_dir / "progress.png" if path is None else path)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="scripts/plot_training", description="Plot a training run's progress.csv against env steps."
    )
    parser.add_argument("run_dir", type=Path, help="the run directory (scripts/train --run-dir)")
    parser.add_argument("--out", type=Path, default=None, help="PNG path (default RUN_DIR/progress.png)")
    parser.add_argument(
        "--columns",
        default=",".join(DEFAULT_COLUMNS),
        help=f"comma-separated progress.csv columns, one panel each (default {','.join(DEFAULT_COLUMNS)})",
    )
    args = parser.parse_args(argv)
    try:
        path = plot_progress(args.run_dir, args.out, [c for c in args.columns.split(",") if c])
    except (OSError, ValueError) as exc:
        print(f"plot_training: error: {exc}", file=sys.stderr)
        return 2
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
