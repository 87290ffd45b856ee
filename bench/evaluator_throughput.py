"""The evaluator's wall time end to end, an old source tree against this one, alternating in one run.

Each run is one ``python -m shepherd_core.evaluation.evaluate`` process (interpreter start, kernel
cache load, workers, report), timed from its start to its exit, with the same arguments for both
trees except what ``--old-args`` / ``--new-args`` add. The rounds alternate old and new, so a
change of the machine's load falls on both. After the runs the per-episode records of every run
are compared: they must be identical (the speed-up must not change a bit of a record).

The old tree is a checkout of an older commit: ``git worktree add /tmp/old COMMIT`` (its kernels
compile into its own cache on the warm-up run, which is not counted; the same run fills this tree's
cache of the policy's packed weights, as any earlier run on the machine would).

Usage (repository root, after source scripts/env.sh):
  nice -n 10 python bench/evaluator_throughput.py --old-tree /tmp/old [--rounds 3] [--episodes 1000]
      [--herders 10 --targets 100 --obstacles 3] [--workers 2] [--old-args "--chunk 32"] [--new-args ""] [--out OUT]
Writes OUT.md and OUT.json (default runs/evaluator_throughput).
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from shepherd_core.machine import machine_info

ROOT = Path(__file__).resolve().parent.parent
CORE = Path("ros2_ws/src/shepherd_core")


def _run(tree: Path, args: list[str], out: Path) -> tuple[float, list[dict]]:
    """Wall s of one evaluator process of ``tree`` and its policy records."""
    env = dict(os.environ, PYTHONPATH=f"{tree / CORE}:{os.environ.get('PYTHONPATH', '')}")
    cmd = [sys.executable, "-m", "shepherd_core.evaluation.evaluate", *args, "--no-progress", "--out", str(out)]
    start = time.perf_counter()
    done = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - start
    if done.returncode != 0:
        raise SystemExit(f"evaluator_throughput: {tree} failed: {done.stderr.strip().splitlines()[-1:]}")
    report = json.loads((out / "results.json").read_text())
    return wall, report["controllers"]["policy"]["episodes"]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--old-tree", type=Path, required=True)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--herders", type=int, default=10)
    parser.add_argument("--targets", type=int, default=100)
    parser.add_argument("--obstacles", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=2, help="the evaluator's --workers (1: its start-up alone)")
    parser.add_argument("--old-args", default="", help="extra evaluator arguments of the old tree's runs")
    parser.add_argument("--new-args", default="", help="extra evaluator arguments of this tree's runs")
    parser.add_argument("--out", type=Path, default=Path("runs/evaluator_throughput"))
    args = parser.parse_args(argv)
    if args.rounds < 1 or args.workers < 1 or not (args.old_tree / CORE).is_dir():
        error = "evaluator_throughput: error: --rounds and --workers must be >= 1, --old-tree a checkout"
        print(error, file=sys.stderr)
        return 2
    base = [
        *("--herders", str(args.herders), "--targets", str(args.targets), "--obstacles", str(args.obstacles)),
        *("--episodes", str(args.episodes), "--seed", str(args.seed), "--controller", "policy"),
        *("--workers", str(args.workers)),
    ]
    trees = {"old": (args.old_tree.resolve(), shlex.split(args.old_args)), "new": (ROOT, shlex.split(args.new_args))}
    walls: dict[str, list[float]] = {"old": [], "new": []}
    records: dict[str, list] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, (tree, extra) in trees.items():  # warm-up: compile or load each tree's kernel cache
            warm = [a if a != str(args.episodes) else "2" for a in base]
            _run(tree, [*warm, "--max-steps", "50", *extra], Path(tmp) / f"warm_{name}")
        for r in range(args.rounds):
            for name, (tree, extra) in trees.items():
                wall, recs = _run(tree, [*base, *extra], Path(tmp) / f"{name}_{r}")
                walls[name].append(wall)
                records.setdefault(name, recs)
                if recs != records["old"]:
                    print(f"evaluator_throughput: {name} round {r}: records differ from old's", file=sys.stderr)
                    return 1
                print(f"round {r + 1}/{args.rounds} {name}: {wall:.1f} s", file=sys.stderr, flush=True)
    steps = sum(rec["steps"] for rec in records["old"])
    old_commit = subprocess.run(
        ["git", "-C", str(args.old_tree), "rev-parse", "HEAD"], capture_output=True, text=True
    ).stdout.strip()
    med = {k: statistics.median(v) for k, v in walls.items()}
    result = {
        "command": "python bench/evaluator_throughput.py " + shlex.join(sys.argv[1:] if argv is None else argv),
        "machine": machine_info(),
        "setup": {"evaluator_args": base, "old_args": args.old_args, "new_args": args.new_args},
        "old_commit": old_commit,
        "episode_steps": steps,
        "walls_s": walls,
        "median_s": med,
        "us_per_episode_step": {k: v / steps * 1e6 for k, v in med.items()},
        "ratio_new_to_old": med["new"] / med["old"],
        "records_identical": True,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.with_suffix(".json").write_text(json.dumps(result, indent=2) + "\n")
    m = result["machine"]
    lines = [
        f"# Evaluator wall time, {args.herders}H-{args.targets}T C={args.obstacles}, {args.episodes} episodes",
        "",
        f"- command: `{result['command']}`",
        f"- machine: {m.get('cpu', '?')}, {m.get('usable_cores', '?')} cores, load at start "
        f"{m.get('load_avg_at_start', ['?'])[0]}; {args.rounds} rounds alternating old and new",
        f"- evaluator: `{' '.join(base)}`; old adds `{args.old_args}`, new adds `{args.new_args}`",
        f"- old tree: {old_commit}; new: this checkout ({result['machine']['provenance']['git_commit'][:10]})",
        f"- records: identical in every run ({len(records['old'])} episodes, {steps} episode-steps)",
        "- warm-up, not counted: one 2-episode run of each tree first (its numba kernel cache and, in a tree that "
        "has one, its cache of the policy's packed weights, controllers/policy_cache.py)",
        "",
        "| tree | median wall s (start to exit) | runs | us per episode-step |",
        "|---|---:|---|---:|",
    ]
    for k in ("old", "new"):
        runs = ", ".join(f"{w:.1f}" for w in walls[k])
        lines.append(f"| {k} | {med[k]:.1f} | {runs} | {result['us_per_episode_step'][k]:.2f} |")
    lines += ["", f"new / old: {result['ratio_new_to_old']:.3f}"]
    args.out.with_suffix(".md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
