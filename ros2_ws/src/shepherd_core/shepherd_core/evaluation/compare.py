"""Committed episode records of a git revision against the working tree's, file by file.

``python -m shepherd_core.evaluation.compare REV [--root results]`` reads every evaluator or
validation results file (``results.json``, ``episodes.json``) under ``--root`` in the working
tree and the same file at ``REV``, and prints one Markdown row per file and controller: how many
per-episode records are identical bit for bit, and success and mean t_g (steps) old -> new with
the successes' 95% Wilson interval. Exit 0; files missing at ``REV`` are listed as new.
"""

from __future__ import annotations

import argparse
import gzip
import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any, Sequence

from shepherd_core.evaluation.record_files import GZ, read_json

from shepherd_core.evaluation.intervals import wilson_interval
from shepherd_core.paths import repo_root

RESULT_NAMES = ("results.json", "episodes.json", "results.json.gz", "episodes.json.gz")


def episodes_of(report: dict[str, Any]) -> dict[str, list[dict[str, Any]]]:
    """{controller: per-episode records} of a results file ("ppo" read as "policy")."""
    return {
        ("policy" if name == "ppo" else name): c["episodes"]
        for name, c in report.get("controllers", {}).items()
        if "episodes" in c
    }


def summary(records: list[dict[str, Any]]) -> tuple[int, int, float]:
    """(successes, episodes, mean t_g in steps over the successes)."""
    steps = [r["gathering_step"] for r in records if r["success"]]
    return len(steps), len(records), (sum(steps) / len(steps) if steps else math.nan)


def rate(s: int, n: int) -> str:
    lo, hi = wilson_interval(s, n)
    return f"{100 * s / n:.1f}% ({s}/{n}; {100 * lo:.1f}-{100 * hi:.1f})" if n else "-"


def at_revision(rev: str, path: Path) -> dict[str, Any] | None:
    """The JSON at ``rev`` of a repository record (stored plain or ``.gz`` there), None where it did not exist."""
    plain = path.as_posix().removesuffix(GZ)
    for name in (plain, plain + GZ):
        run = subprocess.run(["git", "show", f"{rev}:{name}"], cwd=repo_root(), capture_output=True)
        if run.returncode == 0:
            return json.loads(gzip.decompress(run.stdout) if name.endswith(GZ) else run.stdout)
    return None


def compare(rev: str, root: Path) -> list[str]:
    """Markdown table rows (header first) comparing every results file under ``root``."""
    rows = [
        "| file | controller | identical records | success old -> new (95% CI) | mean t_g [steps] old -> new |",
        "|---|---|---|---|---|",
    ]
    base = repo_root()
    for path in sorted(p for name in RESULT_NAMES for p in (base / root).rglob(name)):
        rel = path.relative_to(base)
        new = episodes_of(read_json(path))
        old_report = at_revision(rev, rel)
        old = episodes_of(old_report) if old_report is not None else {}
        for name, records in new.items():
            before = old.get(name)
            s1, n1, t1 = summary(records)
            if before is None:
                rows.append(f"| {rel.parent} | {name} | new file | {rate(s1, n1)} | {t1:.0f} |")
                continue
            same = sum(a == b for a, b in zip(before, records))
            s0, n0, t0 = summary(before)
            rows.append(
                f"| {rel.parent} | {name} | {same}/{len(records)} | {rate(s0, n0)} -> "
                f"{rate(s1, n1)} | {t0:.0f} -> {t1:.0f} |"
            )
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m shepherd_core.evaluation.compare", description=__doc__.splitlines()[0]
    )
    parser.add_argument("rev", help="git revision holding the old records (e.g. 822f2d1)")
    parser.add_argument("--root", type=Path, default=Path("results"), help="folder to search (default results)")
    args = parser.parse_args(argv)
    print("\n".join(compare(args.rev, args.root)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
