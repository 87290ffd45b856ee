"""Pool evaluator results written in pieces (runs of consecutive seeds) into one table.

``python -m shepherd_core.evaluation.pieces ROOT --out ROOT/summary.md`` reads every
``results.json`` under ROOT (written by ``scripts/evaluate``), groups the per-episode records by
(N, M, C, controller), refuses a seed that appears twice in a group, and writes one Markdown row per
group: episodes and seed range, success (with its 95% Wilson interval), t_g in steps over the
successes (mean +- population std, median), and the pieces' commands.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np

from shepherd_core.evaluation.pack import iter_reports
from shepherd_core.evaluation.intervals import wilson_interval


def pool(root: Path) -> dict[tuple[int, int, int, str], dict[str, Any]]:
    """{(N, M, C, controller): {"episodes": records sorted by seed, "commands": [...]}} of ROOT's files."""
    groups: dict[tuple[int, int, int, str], dict[str, Any]] = {}
    for path, report in iter_reports(root):
        setup = report["setup"]
        for name, result in report["controllers"].items():
            key = (setup["herders"], setup["targets"], setup["obstacles"], name)
            group = groups.setdefault(key, {"episodes": [], "commands": []})
            group["episodes"] += result["episodes"]
            group["commands"].append(report.get("command", str(path)))
    for key, group in groups.items():
        seeds = [r["seed"] for r in group["episodes"]]
        if len(seeds) != len(set(seeds)):
            raise ValueError(f"{key}: a seed appears in two pieces under {root}")
        group["episodes"].sort(key=lambda r: r["seed"])
    return groups


def table(groups: dict[tuple[int, int, int, str], dict[str, Any]]) -> str:
    """The Markdown table of the pooled groups."""
    lines = [
        "| cell | controller | episodes (seeds) | success (95% CI) | t_g [steps] mean ± std | median |",
        "|---|---|---|---|---|---|",
    ]
    for (n, m, c, name), group in sorted(groups.items()):
        records = group["episodes"]
        ok = [r["gathering_step"] for r in records if r["success"]]
        low, high = wilson_interval(len(ok), len(records))
        seeds = [r["seed"] for r in records]
        tg = f"{np.mean(ok):.0f} ± {np.std(ok):.0f}" if ok else "n/a"
        med = f"{np.median(ok):.0f}" if ok else "n/a"
        lines.append(
            f"| {n}H-{m}T C={c} | {name} | {len(records)} ({min(seeds)}..{max(seeds)}) | "
            f"{100 * len(ok) / len(records):.1f}% ({len(ok)}/{len(records)}; {100 * low:.1f}-{100 * high:.1f}) "
            f"| {tg} | {med} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("root", help="directory searched for results.json")
    ap.add_argument("--out", required=True, help="Markdown file")
    args = ap.parse_args(argv)
    try:
        groups = pool(Path(args.root))
    except ValueError as exc:
        print(f"pieces: {exc}", file=sys.stderr)
        return 2
    if not groups:
        print(f"pieces: no results.json under {args.root}", file=sys.stderr)
        return 2
    commands = sorted({c for g in groups.values() for c in g["commands"]})
    text = f"# Pooled evaluations under {args.root}\n\n" + table(groups) + "\nCommands:\n\n"
    text += "".join(f"- `{c}`\n" for c in commands)
    Path(args.out).write_text(text)
    print(table(groups), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
