"""The hold study's report: ``python -m shepherd_core.studies.hold_report results/hold``.

Reads every ``<root>/<cell>/s<first>/results.json`` (blocks of seeds written by
``scripts/studies/hold``, one evaluator run each, controller ``policy``), merges each cell's
records by seed and writes ``<root>/hold.md`` (one row per cell: episodes held, hold min / mean
chi, escaped targets, t_g), ``<root>/hold.json`` and ``<root>/hold_quality.png`` (the
distributions of hold_min_chi and of hold_fraction_ge_0_99 per cell). It compares each cell's t_g
with the committed follow records of its size (hold 0: :data:`FOLLOW_RECORDS`) on the same seeds,
and says whether a cell's t_g records are those records unchanged (the follow cells: the hold
does not touch t_g).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from shepherd_core.hold import HELD_CHI, HELD_FRACTION, held
from shepherd_core.plotting import pyplot, save_figure
from shepherd_core.evaluation.evaluate import read_results
from shepherd_core.evaluation.pack import BUNDLE, iter_reports

FOLLOW_RECORDS = {  # (N, M) -> the committed follow records (C = 3, no hold) to compare t_g with
    (10, 100): Path("results/robust/ablation/10h100t_c3_follow/results.json"),  # E = 1000
    (20, 200): Path("results/robust/scale/20h200t_c3/results.json"),  # E = 200
    (50, 500): Path("results/robust/scale/50h500t_c3/results.json"),  # E = 100
}
TG_KEYS = ("success", "gathering_step", "path_length_at_gathering")


def load_cell(cell: Path) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """(setup of the first block, records of every block sorted by seed) of one cell folder."""
    setup, records = None, []
    for _, report in iter_reports(cell):
        setup = setup or report["setup"]
        records += report["controllers"]["policy"]["episodes"]
    if setup is None:
        raise ValueError(f"{cell}: no results.json or {BUNDLE} below it")
    return setup, sorted(records, key=lambda r: r["seed"])


def _mean_std(values: list[float]) -> str:
    a = np.asarray(values, dtype=float)
    return f"{a.mean():.0f} ± {a.std():.0f}" if a.size else "n/a"


def follow_records(herders: int, targets: int) -> dict[int, dict]:
    """{seed: record} of the committed follow records of N herders and M targets ({} where none)."""
    path = FOLLOW_RECORDS.get((herders, targets))
    if path is None:
        return {}
    try:
        report = read_results(path)
    except FileNotFoundError:
        return {}
    if report["setup"]["herding"]["idle_behavior"] != "follow" or report["setup"]["obstacles"] != 3:
        raise ValueError(f"{path}: not follow records with C = 3")
    return {r["seed"]: r for r in report["controllers"]["policy"]["episodes"]}


def cell_row(name: str, setup: dict[str, Any], records: list[dict[str, Any]]) -> dict:
    """The summary of one cell: held episodes (of all), hold metrics over the gathered ones, t_g."""
    follow = follow_records(setup["herders"], setup["targets"])
    wins = [r for r in records if r["success"]]
    seeds = [r["seed"] for r in records]
    tg = [r["gathering_step"] for r in wins]
    row: dict[str, Any] = {
        "cell": name,
        "herders": setup["herders"],
        "targets": setup["targets"],
        "idle_rule": setup["herding"]["idle_behavior"],
        "herding": setup["herding"],
        "hold_s": setup["hold_s"],
        "episodes": len(records),
        "seeds": [min(seeds), max(seeds)] if seeds else None,
        "contiguous_seeds": seeds == list(range(min(seeds), max(seeds) + 1)) if seeds else False,
        "gathered": len(wins),
        "held": sum(held(r) for r in records),
        "held_rate": sum(held(r) for r in records) / len(records) if records else None,
        "hold_min_chi_mean": float(np.mean([r["hold_min_chi"] for r in wins])) if wins else None,
        "hold_min_chi_min": float(np.min([r["hold_min_chi"] for r in wins])) if wins else None,
        "hold_mean_chi_mean": float(np.mean([r["hold_mean_chi"] for r in wins])) if wins else None,
        "hold_fraction_mean": float(np.mean([r["hold_fraction_ge_0_99"] for r in wins])) if wins else None,
        "escaped_mean": float(np.mean([r["escaped"] for r in wins])) if wins else None,
        "escaped_max": int(np.max([r["escaped"] for r in wins])) if wins else None,
        "t_g_steps": _mean_std(tg),
        "t_g_mean": float(np.mean(tg)) if tg else None,
    }
    paired = [(r["gathering_step"], follow[r["seed"]]["gathering_step"]) for r in wins if r["seed"] in follow]
    if paired:
        a, b = np.array(paired, dtype=float).T
        row["t_g_vs_follow"] = {"episodes": len(paired), "ratio_of_means": float(a.mean() / b.mean())}
        same = [all(r[k] == follow[r["seed"]][k] for k in TG_KEYS) for r in records if r["seed"] in follow]
        row["t_g_records_equal_follow"] = f"{sum(same)}/{len(same)}"
    return row


def markdown(rows: list[dict], command: str) -> str:
    holds = ", ".join(sorted({f"{r['hold_s']:g}" for r in rows}))
    lines = [
        f"# Hold phase: {holds} s past t_g",
        "",
        f"- command: `{command}` (the blocks: `scripts/studies/hold`)",
        f"- held: chi >= {HELD_CHI} on >= {100 * HELD_FRACTION:g}% of the hold's steps (shepherd_core/hold.py);"
        " the hold metrics are means over the gathered episodes; held: of all episodes",
        "- t_g vs follow: the mean t_g of the cell over the mean of the committed follow records of its size "
        "(hold 0; " + ", ".join(f"{n}H-{m}T: {p}" for (n, m), p in FOLLOW_RECORDS.items()) + ") on the same seeds; "
        "t_g records = follow: success, t_g step and path at t_g identical",
        "",
        "| cell | idle rule | E (seeds) | gathered | held | mean hold_min_chi (worst) | mean hold_mean_chi "
        "| mean fraction >= 0.99 | escaped (mean, max) | t_g [steps] | t_g vs follow | t_g records = follow |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        vs = r.get("t_g_vs_follow")
        lines.append(
            f"| {r['herders']}H-{r['targets']}T | {r['idle_rule']} | {r['episodes']} "
            f"({r['seeds'][0]}..{r['seeds'][1]}) | {r['gathered']} | "
            f"{100 * r['held_rate']:.1f}% ({r['held']}/{r['episodes']}) | "
            f"{r['hold_min_chi_mean']:.4f} ({r['hold_min_chi_min']:.2f}) | {r['hold_mean_chi_mean']:.5f} | "
            f"{r['hold_fraction_mean']:.4f} | {r['escaped_mean']:.2f}, {r['escaped_max']} | {r['t_g_steps']} | "
            + (f"{100 * (vs['ratio_of_means'] - 1):+.1f}% ({vs['episodes']} seeds)" if vs else "-")
            + f" | {r.get('t_g_records_equal_follow', '-')} |"
        )
    return "\n".join(lines) + "\n"


def plot_quality(cells: dict[str, list[dict]], path: Path) -> None:
    """ECDFs of hold_min_chi and hold_fraction_ge_0_99 over each cell's gathered episodes."""
    fig, axes = pyplot().subplots(1, 2, figsize=(10.0, 3.8))
    for name, records in cells.items():
        wins = [r for r in records if r["success"]]
        for ax, key in zip(axes, ("hold_min_chi", "hold_fraction_ge_0_99")):
            v = np.sort([r[key] for r in wins])
            ax.step(v, np.arange(1, v.size + 1) / v.size, where="post", label=f"{name} (E={len(records)})")
    axes[0].set_xlabel("hold_min_chi: min chi over the 60 s hold")
    axes[1].set_xlabel("hold_fraction_ge_0_99: fraction of hold steps with chi >= 0.99")
    axes[1].axvline(HELD_FRACTION, color="0.4", ls=":", lw=1.0, label="held: >= 0.99")
    for ax in axes:
        ax.set_ylabel("fraction of episodes <= x")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    fig.suptitle("hold quality: empirical CDFs (left of the dotted line: not held)", fontsize=10)
    save_figure(fig, path)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m shepherd_core.studies.hold_report", description=__doc__.splitlines()[0]
    )
    ap.add_argument("root", type=Path, help="folder of the cells (results/hold)")
    args = ap.parse_args(argv)
    command = "python -m shepherd_core.studies.hold_report " + " ".join(sys.argv[1:] if argv is None else argv)
    try:
        cells = {
            c.name: load_cell(c)
            for c in sorted(args.root.iterdir())
            if c.is_dir() and (any(c.glob("s*/results.json")) or (c / BUNDLE).is_file())
        }
    except (OSError, ValueError, KeyError) as exc:
        print(f"hold_report: error: {exc}", file=sys.stderr)
        return 2
    if not cells:
        print(f"hold_report: error: no cells with s*/results.json under {args.root}", file=sys.stderr)
        return 2
    rows = [cell_row(name, setup, recs) for name, (setup, recs) in cells.items()]
    (args.root / "hold.md").write_text(markdown(rows, command))
    (args.root / "hold.json").write_text(json.dumps({"command": command, "cells": rows}, indent=1) + "\n")
    plot_quality({name: recs for name, (_, recs) in cells.items()}, args.root / "hold_quality.png")
    print(f"hold_report: wrote {args.root / 'hold.md'}, hold.json and hold_quality.png ({len(rows)} cells)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
