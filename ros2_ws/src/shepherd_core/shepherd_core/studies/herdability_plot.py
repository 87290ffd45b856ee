"""Heatmaps and tables of herdability maps (``shepherd_core.studies.herdability``).

``python -m shepherd_core.studies.herdability_plot DIR [DIR...] --out OUT`` reads every
``DIR/herdability_<controller>.json`` and writes, per DIR, ``OUT/herdability_<DIR name>.png`` (one
panel per controller: sqrt(M) across, N up; each probed cell coloured by its mean final chi over
the episodes it ran, or its mean peak chi under ``--criterion sincro``; unprobed cells left blank;
the boundary, smallest N per sqrt(M), as a line with its least-squares fit N = a sqrt(M) + b; the
SINCRO group's boundaries, dashed) and ``OUT/herdability_<DIR name>.md`` (the smallest N per sqrt(M)
for each controller, the fit, and theirs).

Their boundaries come from their comparison_plot.png (stefanocovone/shepherding), read back cell by
cell by their digitizer (:data:`THEIR_MAP`, package data next to this module): the smallest N whose
cell reaches mean peak chi 0.99, and their legend's line fits. The legend's fits (rule y = 0.84 x -
0.18, PPO y = 0.70 x - 0.46) are in the heatmap's index coordinates, x = sqrt(M) - 2 and y = N - 2
(their herdability_plot.py fits the contour of an imshow drawn without an extent), so in sqrt(M)
and N they are N = 0.84 sqrt(M) + 0.14 and N = 0.70 sqrt(M) + 0.14.
"""

from __future__ import annotations

import argparse
import functools
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

SINCRO_FITS = {"SINCRO rule": (0.84, 0.14), "SINCRO PPO": (0.70, 0.14)}
"""(slope, intercept) of N against sqrt(M): their legend's fits (index coordinates) in sqrt(M) and N."""

THEIR_MAP = Path(__file__).with_name("sincro_reference") / "their_map.json"
"""The SINCRO group's map digitized from their figure (package data; written by their digitizer)."""

SINCRO_KEYS = {"SINCRO rule": "rule", "SINCRO PPO": "ppo"}
"""Label of each of their controllers -> its key in :data:`THEIR_MAP`."""


@functools.cache
def sincro_smallest_n(path: Path = THEIR_MAP) -> dict[str, tuple[int, ...]]:
    """{label: their smallest N for sqrt(M) = 2, 3, ... (consecutive)} from the digitized map at ``path``.

    Their grid starts at N = 2 and sqrt(M) = 2. Raises ValueError when a controller's roots are not
    consecutive from 2."""
    digitized = json.loads(path.read_text())
    smallest = {}
    for label, key in SINCRO_KEYS.items():
        by_root = {int(root): int(n) for root, n in digitized[key]["smallest_n"].items()}
        if sorted(by_root) != list(range(2, 2 + len(by_root))):
            raise ValueError(f"{path}: {key} smallest_n has roots {sorted(by_root)}, not 2, 3, ... consecutive")
        smallest[label] = tuple(by_root[root] for root in sorted(by_root))
    return smallest


def sincro_smallest(label: str, root: int) -> int | None:
    """Their digitized smallest N at ``root`` = sqrt(M) (None outside their grid, 2..25)."""
    values = sincro_smallest_n()[label]
    return values[root - 2] if 2 <= root < 2 + len(values) else None


def read_maps(directory: Path) -> dict[str, dict[str, Any]]:
    """{controller: results} of the herdability files in ``directory``."""
    maps = {}
    for path in sorted(directory.glob("herdability_*.json")):
        report = json.loads(path.read_text())
        maps[report["setup"]["controller"]] = report
    return maps


def boundary(report: dict[str, Any]) -> list[tuple[int, int | None]]:
    """[(sqrt(M), smallest N or None when even --herders-max fails)] in sqrt(M) order."""
    return sorted((int(k), v) for k, v in report["smallest_team"].items())


def fit(points: list[tuple[int, int | None]]) -> tuple[float, float] | None:
    """Least-squares (slope, intercept) of N against sqrt(M) over the found boundary points (>= 2)."""
    found = [(r, n) for r, n in points if n is not None]
    if len(found) < 2:
        return None
    x, y = np.array(found, dtype=float).T
    slope, intercept = np.polyfit(x, y, 1)
    return float(slope), float(intercept)


def _colour_key(setup: dict[str, Any]) -> str:
    """What colours a cell: the mean peak chi under the sincro criterion, else the mean final chi."""
    return "mean_peak_chi" if setup.get("criterion", "all") == "sincro" else "mean_final_chi"


def _criterion_label(setup: dict[str, Any]) -> str:
    return "mean peak chi >= 0.99" if setup.get("criterion", "all") == "sincro" else "every episode chi = 1"


def _theirs(n: int | None) -> str:
    """Their smallest N as a table cell: their grid starts at N = 2, so 2 means "2 or fewer"."""
    return "" if n is None else "<= 2" if n == 2 else str(n)


def plot_map(maps: dict[str, dict[str, Any]], title: str, out: Path) -> None:
    """One panel per controller: probed cells (mean final chi), the boundary and the fits."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(maps), figsize=(5.2 * len(maps), 4.6), squeeze=False)
    image = None
    for ax, (name, report) in zip(axes[0], sorted(maps.items())):
        setup = report["setup"]
        grid = np.full((setup["herders_max"] + 1, 26), np.nan)
        for p in report["probes"]:
            root = int(round(np.sqrt(p["targets"])))
            if root < grid.shape[1]:
                grid[p["herders"], root] = p[_colour_key(setup)]
        image = ax.imshow(grid, origin="lower", cmap="jet", vmin=0.0, vmax=1.0, aspect="auto", interpolation="nearest")
        points = boundary(report)
        found = [(r, n) for r, n in points if n is not None]
        if found:
            ax.plot(*zip(*found), "w-o", lw=2, ms=4, label=f"smallest N ({_criterion_label(setup)})")
        line = fit(points)
        xs = np.array([2.0, 25.0])
        if line is not None:
            ax.plot(xs, line[0] * xs + line[1], "w:", lw=1.5, label=f"fit N = {line[0]:.2f} sqrt(M) {line[1]:+.2f}")
        for (label, (a, b)), style in zip(SINCRO_FITS.items(), ("k--", "m--")):
            steps = sincro_smallest_n()[label]  # sqrt(M) = 2, 3, ...
            ax.step(
                np.arange(2, 2 + len(steps)), steps, style, where="mid", lw=1.2,
                label=f"{label} (digitized; fit {a:.2f} sqrt(M) {b:+.2f})",
            )  # fmt: skip
        ax.set_facecolor("0.8")  # cells not probed
        ax.set_xlim(1.5, 25.5)
        ax.set_ylim(0.5, setup["herders_max"] + 0.5)
        ax.set_xlabel("sqrt(M)")
        ax.set_ylabel("N")
        model = f", {setup['model']}" if name == "policy" else ""
        ax.set_title(f"{name}{model}: E = {setup['episodes']}, cap {setup['max_steps']} steps", fontsize=9)
        ax.legend(fontsize=7, loc="upper left")
    fig.suptitle(title, fontsize=10)
    if image is not None:
        key = _colour_key(next(iter(maps.values()))["setup"])
        fig.colorbar(image, ax=axes[0].tolist(), label=f"{key.replace('_', ' ')} (probed cells)")
    fig.savefig(out, dpi=110)
    plt.close(fig)


def table(maps: dict[str, dict[str, Any]], title: str) -> str:
    """Markdown: smallest N per sqrt(M) for each controller, with the SINCRO fits' N for comparison."""
    names = sorted(maps)
    roots = sorted({r for m in maps.values() for r, _ in boundary(m)})
    lines = [f"# {title}", ""]
    for name in names:
        lines.append(f"- {name}: `{maps[name]['command']}`")
    lines += [
        "",
        "| sqrt(M) | M | " + " | ".join(f"N {n}" for n in names) + " | SINCRO rule: N (fit) | SINCRO PPO: N (fit) |",
    ]
    lines.append("|" + "---|" * (4 + len(names)))
    for r in roots:
        cells = []
        for name in names:
            n = dict(boundary(maps[name])).get(r, "")
            cells.append(f"> {maps[name]['setup']['herders_max']}" if n is None else str(n))
        sincro = [f"{_theirs(sincro_smallest(label, r))} ({a * r + b:.1f})" for label, (a, b) in SINCRO_FITS.items()]
        lines.append(f"| {r} | {r * r} | " + " | ".join(cells) + f" | {' | '.join(sincro)} |")
    lines.append("")
    for name in names:
        line = fit(boundary(maps[name]))
        probes = maps[name]["probes"]
        wall = sum(p["wall_s"] for p in probes)
        text = f"N = {line[0]:.2f} sqrt(M) {line[1]:+.2f}" if line else "too few points"
        lines.append(f"- {name}: least-squares fit {text}; {len(probes)} cells probed, {wall:.0f} s of wall time")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dirs", nargs="+", help="directories of herdability_<controller>.json")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for d in map(Path, args.dirs):
        maps = read_maps(d)
        if not maps:
            print(f"herdability_plot: no herdability_*.json in {d}", file=sys.stderr)
            return 2
        setup = next(iter(maps.values()))["setup"]
        physics = setup["params"]
        title = f"herdability, C = 0, {d.name}: {setup['params_file']} (dt {physics['dt']}, D {physics['diffusion']})"
        plot_map(maps, title, out / f"herdability_{d.name}.png")
        (out / f"herdability_{d.name}.md").write_text(table(maps, title))
        print(f"wrote {out / f'herdability_{d.name}.png'} and .md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
