"""Screen runs of the quick preset: one line per run, and the table of all of them.

  python experiments/training/screen_summary.py NAME SEED RUN_DIR   # one run: append its line
  python experiments/training/screen_summary.py --table SUMMARY_TSV  # the markdown table of the lines

A run's line (tab-separated, appended to RUN_DIR/../summary.tsv): name, seed, env steps/s (progress.csv's
last row), the most of the 200 held-out episodes any evaluated snapshot solved, and the first snapshot at
99% (env steps, training wall s) from RUN_DIR/t99/time_to_99.json (``scripts/validate_1h1t time-to-99``).
The table has a row per name and a column per seed: the env steps to 99% (or the best count of 200).
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path


def run_line(name: str, seed: str, run: Path) -> str:
    """The summary line of one screen run (see the module docstring)."""
    with open(run / "progress.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    t99 = json.loads((run / "t99" / "time_to_99.json").read_text())
    best = max(s["successes"] for s in t99["snapshots"])
    first = t99.get("first")
    hit = f"{first['env_steps']:.3g}\t{first['train_wall_s']:.1f}" if first else "-\t-"
    return f"{name}\t{seed}\t{float(rows[-1]['steps_per_s']):.0f}\t{best}\t{hit}"


def table(summary: Path) -> str:
    """The markdown table of a summary.tsv: env steps to 99% per name and seed."""
    cells: dict[str, dict[str, str]] = {}
    for line in summary.read_text().splitlines():
        name, seed, _, best, steps, _ = line.split("\t")
        cells.setdefault(name, {})[seed] = f"{float(steps):.2e}" if steps != "-" else f"not reached ({best}/200)"
    seeds = sorted({s for row in cells.values() for s in row}, key=int)
    out = ["| variant | " + " | ".join(f"seed {s}" for s in seeds) + " |", "|---" * (len(seeds) + 1) + "|"]
    for name, row in cells.items():
        out.append(f"| {name} | " + " | ".join(row.get(s, "") for s in seeds) + " |")
    return "\n".join(out)


def main() -> int:
    if sys.argv[1] == "--table":
        print(table(Path(sys.argv[2])))
        return 0
    name, seed, run = sys.argv[1], sys.argv[2], Path(sys.argv[3])
    line = run_line(name, seed, run)
    print(line)
    with open(run.parent / "summary.tsv", "a") as f:
        f.write(line + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
