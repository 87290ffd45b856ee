"""Compile cost of the core's numba kernels, cold (empty cache) and warm, for two source trees in one run.

``python bench/compile_cost.py OLD_TREE [--new NEW_TREE] [--rounds 3]``: each round runs, for the old
and the new tree alternately, ``python -m shepherd_core.kernels --warm`` in a fresh process with
an empty ``NUMBA_CACHE_DIR`` (cold: every kernel compiled) and then again with that cache (warm:
loaded), the tree's core first on ``PYTHONPATH``. Reports the medians of the process wall times in
s and names the CPU. A tree is a checkout (e.g. ``git worktree add /tmp/old 822f2d1``).
Writes results/compile_cost.json and .md.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from shepherd_core.machine import machine_info

ROOT = Path(__file__).resolve().parent.parent


def warm_seconds(tree: Path, cache: Path) -> float:
    """Wall time (s) of one ``python -m shepherd_core.kernels --warm`` with ``tree``'s core and ``cache``."""
    core = tree / "ros2_ws" / "src" / "shepherd_core"
    env = {
        **os.environ,
        "PYTHONPATH": f"{core}{os.pathsep}{os.environ.get('PYTHONPATH', '')}",
        "NUMBA_CACHE_DIR": str(cache),
    }
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "shepherd_core.kernels", "--warm"], env=env, check=True, capture_output=True)
    return time.perf_counter() - start


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old", type=Path, help="the old source tree")
    parser.add_argument("--new", type=Path, default=ROOT, help="the new source tree (default: this checkout)")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--out", type=Path, default=Path("results/compile_cost"))
    args = parser.parse_args(argv)
    machine = machine_info()
    times: dict[str, dict[str, list[float]]] = {"old": {"cold": [], "warm": []}, "new": {"cold": [], "warm": []}}
    for _ in range(args.rounds):
        for name, tree in (("old", args.old), ("new", args.new)):
            with tempfile.TemporaryDirectory() as cache:
                times[name]["cold"].append(warm_seconds(tree, Path(cache)))
                times[name]["warm"].append(warm_seconds(tree, Path(cache)))
    medians = {n: {k: statistics.median(v) for k, v in t.items()} for n, t in times.items()}
    command = "python bench/compile_cost.py " + " ".join(sys.argv[1:] if argv is None else argv)
    record = {
        "command": command,
        "machine": machine,
        "old": str(args.old),
        "new": str(args.new),
        "times_s": times,
        "median_s": medians,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.with_suffix(".json").write_text(json.dumps(record, indent=1) + "\n")
    lines = [
        "# Compile cost of the numba kernels: `python -m shepherd_core.kernels --warm` in a fresh process",
        "",
        f"Command: `{command}`; CPU **{machine['cpu']}**, load average at start {machine['load_avg_at_start']}; "
        f"medians of {args.rounds} rounds, old and new alternating.",
        "",
        "| tree | cold (empty cache) [s] | warm (cached) [s] |",
        "|---|---:|---:|",
        *(f"| {n} (`{record[n]}`) | {m['cold']:.1f} | {m['warm']:.1f} |" for n, m in medians.items()),
    ]
    args.out.with_suffix(".md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
