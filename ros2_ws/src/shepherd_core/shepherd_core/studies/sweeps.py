"""Studies beyond the paper, built on the batch evaluator: scaling in (N, M, C), limited sensing
and robust herding (``robust``: herder loss, scale to 100H-1000T, sensing, idle-rule ablation).

``python -m shepherd_core.studies.sweeps scaling --episodes 100`` evaluates every (N, M) x C cell;
``python -m shepherd_core.studies.sweeps sensing --episodes 100`` evaluates 10H-100T C=3 for each
sensing radius xi. Each cell is one evaluator run, written to ``OUT/<study>/<cell>/``
(results.json + summary.md) and reused on a rerun by the same code with the same setup, params
and model (``--force`` recomputes), so a long study can be resumed. The study writes ``OUT/<study>.md``,
``OUT/<study>.json`` (the per-cell summaries) and PNG plots.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path
from typing import Any

from shepherd_core.params import Params, ParamsError, load_params
from shepherd_core.plotting import pyplot, save_figure
from shepherd_core.provenance import provenance, source_sha256
from shepherd_core.scenario import ScenarioError

from shepherd_core.evaluation.eval_args import add_common_args, controllers_of, parse_radius
from shepherd_core.evaluation.evaluate import EvalConfig, read_results, run_evaluation
from shepherd_core.evaluation.report import format_stat, write_report
from shepherd_core.controllers.policy import PolicyError, sha256_of
from shepherd_core.paths import RUNS_DIR

PAPER_CELLS = "5x50,10x100,20x200,50x500"
SENSING_RADII = "2.5,5,10,20,50,inf"
_SETUP_KEYS = (
    "herders",
    "targets",
    "obstacles",
    "episodes",
    "seed",
    "controllers",
    "max_steps",
    "sensing_radius",
    "idle_behavior",
    "kill",
    "kill_at",
    "revive_at",
)


def cached_report(cell_dir: Path, cfg: EvalConfig, params: Params) -> dict[str, Any] | None:
    """The cell's earlier report if it was made by the same code (source hash) with the same
    setup (_SETUP_KEYS), params and policy file: everything a result depends on. Chunk size and
    workers are left out: results do not depend on them."""
    try:
        report = read_results(cell_dir / "results.json")
    except (OSError, ValueError):
        return None
    want = {
        "controllers": list(cfg.controllers),
        "max_steps": params.episode_steps_multi if cfg.max_steps is None else cfg.max_steps,
    }
    setup = report.get("setup", {})
    if (
        any(setup.get(k) != want.get(k, getattr(cfg, k)) for k in _SETUP_KEYS)
        or report.get("params") != params.as_dict()
    ):
        return None
    if report.get("machine", {}).get("provenance", {}).get("source_sha256") != source_sha256():
        return None
    policy = report.get("controllers", {}).get("policy")
    if policy is not None and (
        not Path(cfg.model).is_file() or policy["model"]["sha256"] != sha256_of(Path(cfg.model))
    ):
        return None
    return report


def run_cells(
    cells: list[tuple[str, EvalConfig]], study_dir: Path, params: Params, command: str, force: bool, progress: bool
) -> list[dict[str, Any]]:
    """Evaluate (or reuse) every cell; returns their reports in order."""
    reports = []
    for label, cfg in cells:
        cell_dir = study_dir / label
        report = None if force else cached_report(cell_dir, cfg, params)
        if report is None:
            report = run_evaluation(cfg, params, progress, command=f"{command}  # cell {label}")
            write_report(report, cell_dir)
        else:
            print(f"{label}: reusing {cell_dir / 'results.json'}", file=sys.stderr)
        reports.append(report)
    return reports


def cell_row(report: dict[str, Any]) -> dict[str, Any]:
    """The per-controller summaries of one cell, with its setup."""
    return {
        "setup": report["setup"],
        "controllers": {n: {"wall_s": c["wall_s"], **c["summary"]} for n, c in report["controllers"].items()},
    }


def _success(s: dict[str, Any]) -> str:
    if s["episodes"] == 0:
        return "infeasible"
    return f"{100 * s['success_rate']:.1f}% ({s['successes']}/{s['episodes']})"


def study_markdown(
    title: str, rows: list[dict[str, Any]], key_cols: list[tuple[str, Any]], command: str, notes: list[str]
) -> str:
    """One table: key columns, then success / t_g / infeasible per controller."""
    names = list(rows[0]["controllers"])
    head = [k for k, _ in key_cols] + ["E"]
    for n in names:
        head += [f"{n} success", f"{n} t_g [steps]", f"{n} path/herder at t_g"]
    head += ["infeasible layouts", "wall [s]"]
    lines = [
        f"# {title}",
        "",
        f"- command: `{command}`",
        *[f"- {n}" for n in notes],
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    for row in rows:
        cells = [fmt(row["setup"]) for _, fmt in key_cols] + [str(row["setup"]["episodes"])]
        for n in names:
            s = row["controllers"][n]
            cells += [_success(s), format_stat(s["t_g_steps"], 1, 0), format_stat(s["path_length_at_t_g"])]
        first = row["controllers"][names[0]]
        cells += [str(first["infeasible"]), " + ".join(f"{row['controllers'][n]['wall_s']:.0f}" for n in names)]
        lines.append("| " + " | ".join(cells) + " |")
    lines += [
        "",
        "t_g and path length: mean ± std over successful episodes. Per-episode records: "
        "the cell folders' results.json.",
    ]
    return "\n".join(lines) + "\n"


def _nan(v: float | None) -> float:
    return float("nan") if v is None else float(v)


def plot_scaling(rows: list[dict[str, Any]], out_dir: Path) -> list[Path]:
    """scaling_success.png (success vs C per (N, M)) and scaling_tg.png (t_g vs N per C)."""
    plt = pyplot()
    names = list(rows[0]["controllers"])
    styles = {"policy": "-", "vortex": "--"}
    sizes = sorted({(r["setup"]["herders"], r["setup"]["targets"]) for r in rows})
    counts = sorted({r["setup"]["obstacles"] for r in rows})
    at = {(r["setup"]["herders"], r["setup"]["targets"], r["setup"]["obstacles"]): r["controllers"] for r in rows}
    paths = [out_dir / "scaling_success.png", out_dir / "scaling_tg.png"]

    fig, ax = plt.subplots(figsize=(6, 4))
    for i, (n, m) in enumerate(sizes):
        for name in names:
            y = [100 * _nan(at[(n, m, c)][name]["success_rate"]) if (n, m, c) in at else float("nan") for c in counts]
            ax.plot(counts, y, styles.get(name, ":"), marker="o", color=f"C{i}", label=f"{name} {n}H-{m}T")
    ax.set_xlabel("obstacles C")
    ax.set_ylabel("success rate [%]")
    ax.set_xticks(counts)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    save_figure(fig, paths[0])

    fig, ax = plt.subplots(figsize=(6, 4))
    for i, c in enumerate(counts):
        for name in names:
            keys = [(n, m) for n, m in sizes if (n, m, c) in at]
            stats = [at[(n, m, c)][name]["t_g_steps"] for n, m in keys]
            ax.errorbar(
                [n for n, _ in keys],
                [_nan(s["mean"]) for s in stats],
                yerr=[_nan(s["std"]) for s in stats],
                fmt=styles.get(name, ":"),
                marker="o",
                capsize=3,
                color=f"C{i}",
                label=f"{name} C={c}",
            )
    ax.set_xscale("log")
    ax.set_xticks([n for n, _ in sizes], [f"{n}H-{m}T" for n, m in sizes])
    ax.set_xlabel("herders N (targets M = 10 N)")
    ax.set_ylabel("t_g [steps], successes (mean ± std)")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    save_figure(fig, paths[1])
    return paths


def plot_sensing(rows: list[dict[str, Any]], out_dir: Path) -> Path:
    """sensing.png: success and t_g vs xi (unlimited sensing drawn at the right end)."""
    plt = pyplot()
    names = list(rows[0]["controllers"])
    radii = [r["setup"]["sensing_radius"] for r in rows]
    finite = [x for x in radii if x is not None]
    far = (max(finite) * 2.0) if finite else 1.0
    xs = [far if x is None else x for x in radii]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.6))
    for name in names:
        a1.plot(xs, [100 * _nan(r["controllers"][name]["success_rate"]) for r in rows], marker="o", label=name)
        st = [r["controllers"][name]["t_g_steps"] for r in rows]
        a2.errorbar(
            xs, [_nan(s["mean"]) for s in st], yerr=[_nan(s["std"]) for s in st], marker="o", capsize=3, label=name
        )
    for ax in (a1, a2):
        ax.set_xscale("log")
        ax.set_xticks(xs, ["inf" if x is None else f"{x:g}" for x in radii])
        ax.minorticks_off()
        ax.set_xlabel("sensing radius xi [a.u.]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    a1.set_ylabel("success rate [%]")
    a2.set_ylabel("t_g [steps], successes")
    s = rows[0]["setup"]
    fig.suptitle(f"{s['herders']}H-{s['targets']}T, C={s['obstacles']}, {s['episodes']} episodes per xi", fontsize=10)
    return save_figure(fig, out_dir / "sensing.png")


def _ints(text: str) -> list[int]:
    return [int(v) for v in text.split(",") if v.strip()]


def _sizes(text: str) -> list[tuple[int, int, int | None]]:
    """'5x50,50x500:20' -> [(5, 50, None), (50, 500, 20)]: N x M, optionally :E episodes for that size."""
    out = []
    try:
        for item in (v.strip().lower() for v in text.split(",") if v.strip()):
            size, _, episodes = item.partition(":")
            n, m = size.split("x")
            out.append((int(n), int(m), int(episodes) if episodes else None))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--cells wants NxM[:E] items like {PAPER_CELLS},50x500:20, got {text!r}"
        ) from None
    return out


def _base(args: argparse.Namespace, **kw: Any) -> EvalConfig:
    kw.setdefault("episodes", args.episodes)
    kw.setdefault("idle_behavior", args.idle_behavior)
    return EvalConfig(
        seed=args.seed,
        controllers=controllers_of(args.controller),
        model=args.model,
        max_steps=args.max_steps,
        chunk=args.chunk,
        workers=args.workers,
        **kw,
    )


def scaling(args: argparse.Namespace, params: Params, command: str) -> list[Path]:
    cells = [
        (f"{n}h{m}t_c{c}", _base(args, herders=n, targets=m, obstacles=c, episodes=e or args.episodes))
        for n, m, e in args.cells
        for c in args.obstacle_counts
    ]
    reports = run_cells(cells, args.out / "scaling", params, command, args.force, not args.no_progress)
    rows = [cell_row(r) for r in reports]
    per_cell = sorted({r["setup"]["episodes"] for r in rows})
    notes = [
        f"{'/'.join(map(str, per_cell))} episodes per cell (see the table), seeds {args.seed}..{args.seed}+E-1 in "
        f"every cell; episode limit {rows[0]['setup']['max_steps']} steps",
        "infeasible: no obstacle layout met the spacing rule within layout_max_tries for that seed",
    ]
    md = args.out / "scaling.md"
    md.write_text(
        study_markdown(
            "Scaling: success and t_g vs (N, M) and C",
            rows,
            [
                ("N", lambda s: str(s["herders"])),
                ("M", lambda s: str(s["targets"])),
                ("C", lambda s: str(s["obstacles"])),
            ],
            command,
            notes,
        )
    )
    (args.out / "scaling.json").write_text(
        json.dumps({"command": command, "provenance": provenance(), "cells": rows}, indent=1) + "\n"
    )
    return [md, *plot_scaling(rows, args.out)]


def sensing(args: argparse.Namespace, params: Params, command: str) -> list[Path]:
    radii = [parse_radius(v) for v in args.radii.split(",") if v.strip()]
    label = lambda xi: "xi_inf" if xi is None else f"xi_{xi:g}"  # noqa: E731
    cells = [
        (
            label(xi),
            _base(args, herders=args.herders, targets=args.targets, obstacles=args.obstacles, sensing_radius=xi),
        )
        for xi in radii
    ]
    reports = run_cells(cells, args.out / "sensing", params, command, args.force, not args.no_progress)
    rows = [cell_row(r) for r in reports]
    notes = [
        f"{args.episodes} episodes per xi, seeds {args.seed}..{args.seed + args.episodes - 1} for every xi; episode "
        f"limit {rows[0]['setup']['max_steps']} steps",
        "xi: herders see targets and other herders only within xi (selection.admissible_targets); obstacle "
        "sensing unchanged (closest obstacle)",
    ]
    md = args.out / "sensing.md"
    md.write_text(
        study_markdown(
            f"Limited sensing: {args.herders}H-{args.targets}T, C={args.obstacles}",
            rows,
            [("xi", lambda s: "inf" if s["sensing_radius"] is None else f"{s['sensing_radius']:g}")],
            command,
            notes,
        )
    )
    (args.out / "sensing.json").write_text(
        json.dumps({"command": command, "provenance": provenance(), "cells": rows}, indent=1) + "\n"
    )
    return [md, plot_sensing(rows, args.out)]


ROBUST_PARTS = ("loss", "scale", "sensing", "ablation")


def robust_cells(args: argparse.Namespace) -> dict[str, list[tuple[str, EvalConfig]]]:
    """The robust-herding cells (issue figures): E per cell times ``args.fraction`` (at least 2)."""
    e = lambda n: max(2, round(n * args.fraction))  # noqa: E731
    base = dict(herders=10, targets=100, obstacles=3)
    return {
        "loss": [(f"10h100t_c3_k{k}", _base(args, **base, episodes=e(200), kill=k, kill_at=10.0)) for k in (1, 2, 5)],
        "scale": [
            (f"{n}h{m}t_c{c}", _base(args, herders=n, targets=m, obstacles=c, episodes=e(ep)))
            for n, m, cs, ep in ((20, 200, (1, 3, 5), 200), (50, 500, (1, 3, 5), 100), (100, 1000, (3,), 50))
            for c in cs
        ],
        "sensing": [
            (f"10h100t_c3_xi{xi:g}", _base(args, **base, episodes=e(200), sensing_radius=xi)) for xi in (5.0, 2.5)
        ],
        "ablation": [
            (f"10h100t_c3_{rule}", _base(args, **base, episodes=e(1000), idle_behavior=rule))
            for rule in ("goal_rim", "follow")
        ],
    }


def plot_robust(rows: dict[str, list[dict[str, Any]]], out_dir: Path) -> list[Path]:
    """robust_<part>.png: success and t_g against N (scale), k (loss) and xi (sensing)."""
    plt = pyplot()
    axes_of = {
        "scale": ("herders N (targets M = 10 N)", lambda s: s["herders"], lambda s: f"C={s['obstacles']}"),
        "loss": ("herders lost at t = 10 s, k of 10", lambda s: s["kill"], lambda s: ""),
        "sensing": ("sensing radius xi [a.u.]", lambda s: s["sensing_radius"], lambda s: ""),
    }
    paths = []
    for part, (xlabel, xof, group) in axes_of.items():
        if not rows.get(part):
            continue
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.6))
        names = list(rows[part][0]["controllers"])
        for gi, g in enumerate(sorted({group(r["setup"]) for r in rows[part]})):
            sel = sorted((r for r in rows[part] if group(r["setup"]) == g), key=lambda r: xof(r["setup"]))
            xs = [xof(r["setup"]) for r in sel]
            for name in names:
                style = "-" if name == "policy" else "--"
                label = f"{name} {g}".strip()
                a1.plot(
                    xs,
                    [100 * _nan(r["controllers"][name]["success_rate"]) for r in sel],
                    style,
                    marker="o",
                    color=f"C{gi}",
                    label=label,
                )
                st = [r["controllers"][name]["t_g_steps"] for r in sel]
                a2.errorbar(
                    xs,
                    [_nan(s["mean"]) for s in st],
                    yerr=[_nan(s["std"]) for s in st],
                    fmt=style,
                    marker="o",
                    capsize=3,
                    color=f"C{gi}",
                    label=label,
                )
        for ax in (a1, a2):
            ax.set_xlabel(xlabel)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
        if part == "scale":
            for ax in (a1, a2):
                ax.set_xscale("log")
        a1.set_ylabel("success rate [%]")
        a2.set_ylabel("t_g [steps], successes (mean ± std)")
        paths.append(save_figure(fig, out_dir / f"robust_{part}.png"))
    return paths


def earlier_robust_parts(path: Path) -> tuple[dict[str, list[dict[str, Any]]], dict[str, str]]:
    """The rows and command of every part in an earlier robust.json (empty if none): a run of
    some ``--parts`` keeps the others in the report."""
    if not path.is_file():
        return {}, {}
    earlier = json.loads(path.read_text())
    rows = earlier.get("parts", {})
    commands = earlier.get("commands") or {part: earlier["command"] for part in rows}
    return rows, commands


def robust(args: argparse.Namespace, params: Params, command: str) -> list[Path]:
    parts = [p for p in args.parts.split(",") if p]
    bad = [p for p in parts if p not in ROBUST_PARTS]
    if bad:
        raise ValueError(f"unknown --parts {bad}: choose from {', '.join(ROBUST_PARTS)}")
    cells = robust_cells(args)
    keys = {
        "loss": [
            ("N-M", lambda s: f"{s['herders']}-{s['targets']}"),
            ("C", lambda s: str(s["obstacles"])),
            ("lost k at 10 s", lambda s: str(s["kill"])),
        ],
        "scale": [
            ("N", lambda s: str(s["herders"])),
            ("M", lambda s: str(s["targets"])),
            ("C", lambda s: str(s["obstacles"])),
        ],
        "sensing": [
            ("N-M", lambda s: f"{s['herders']}-{s['targets']}"),
            ("C", lambda s: str(s["obstacles"])),
            ("xi", lambda s: f"{s['sensing_radius']:g}"),
        ],
        "ablation": [
            ("N-M", lambda s: f"{s['herders']}-{s['targets']}"),
            ("C", lambda s: str(s["obstacles"])),
            ("idle rule", lambda s: s["herding"]["idle_behavior"]),
        ],
    }
    titles = {
        "loss": "Herder loss",
        "scale": "Scale",
        "sensing": "Limited sensing",
        "ablation": "Idle rule: the paper's goal rim vs follow",
    }
    rows, commands = earlier_robust_parts(args.out / "robust.json")
    for part in parts:
        rows[part] = [
            cell_row(r)
            for r in run_cells(
                cells[part], args.out / "robust" / part, params, command, args.force, not args.no_progress
            )
        ]
        commands[part] = command
    sections = []
    for part in (p for p in ROBUST_PARTS if p in rows):
        notes = [
            f"seeds {rows[part][0]['setup']['seed']}..+E-1 in every cell; limit "
            f"{rows[part][0]['setup']['max_steps']} steps; idle rule "
            f"{rows[part][0]['setup']['herding']['idle_behavior']} unless the table says otherwise"
        ]
        sections.append(
            study_markdown(titles[part], rows[part], keys[part], commands[part], notes).replace("# ", "## ", 1)
        )
    md = args.out / "robust.md"
    md.write_text("# Robust herding: herder loss, scale, limited sensing, idle rule\n\n" + "\n".join(sections))
    (args.out / "robust.json").write_text(
        json.dumps({"command": command, "commands": commands, "provenance": provenance(), "parts": rows}, indent=1)
        + "\n"
    )
    return [md, *plot_robust(rows, args.out)]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m shepherd_core.studies.sweeps",
        description="Scaling and limited-sensing studies with the batch evaluator.",
    )
    sub = parser.add_subparsers(dest="study", required=True)
    p_scale = sub.add_parser("scaling", prog="scripts/scaling_study", help="success and t_g for (N, M) x C")
    p_scale.add_argument(
        "--cells",
        type=_sizes,
        default=_sizes(PAPER_CELLS),
        help=f"NxM[:E] items, E overriding --episodes for that size (default {PAPER_CELLS})",
    )
    p_scale.add_argument("--obstacle-counts", type=_ints, default=[1, 3, 5], help="C values (default 1,3,5)")
    p_sense = sub.add_parser("sensing", prog="scripts/sensing_study", help="success vs sensing radius xi")
    p_sense.add_argument("--radii", default=SENSING_RADII, help=f"xi values, inf = unlimited (default {SENSING_RADII})")
    p_sense.add_argument("--herders", type=int, default=10)
    p_sense.add_argument("--targets", type=int, default=100)
    p_sense.add_argument("--obstacles", type=int, default=3)
    p_robust = sub.add_parser(
        "robust",
        prog="scripts/robust_study",
        help="herder loss, scale to 100H-1000T, limited sensing, idle-rule ablation",
    )
    p_robust.add_argument(
        "--parts", default=",".join(ROBUST_PARTS), help=f"which parts (default {','.join(ROBUST_PARTS)})"
    )
    p_robust.add_argument(
        "--fraction",
        type=float,
        default=1.0,
        help="scale every cell's episode count (default 1: E = 200/100/50/1000 as in the issue)",
    )
    for p in (p_scale, p_sense, p_robust):
        p.add_argument(
            "--episodes", type=int, default=20, help="episodes per cell (default 20; robust: see --fraction)"
        )
        p.add_argument(
            "--out",
            type=Path,
            default=RUNS_DIR / "multi",
            help="folder for <study>.md/.json/.png and the cell folders (default runs/multi)",
        )
        p.add_argument("--force", action="store_true", help="recompute cells that have results with the same setup")
        add_common_args(p)
    args = parser.parse_args(argv)
    script = {"scaling": "scripts/scaling_study", "sensing": "scripts/sensing_study", "robust": "scripts/robust_study"}[
        args.study
    ]
    command = f"{script} " + shlex.join((sys.argv[2:] if argv is None else argv[1:]))
    try:
        params = load_params()
        args.out.mkdir(parents=True, exist_ok=True)
        written = {"scaling": scaling, "sensing": sensing, "robust": robust}[args.study](args, params, command)
    except (ValueError, ParamsError, PolicyError, ScenarioError, OSError) as exc:
        print(f"{args.study}: error: {exc}", file=sys.stderr)
        return 2
    print("wrote " + ", ".join(map(str, written)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
