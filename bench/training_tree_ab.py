"""PPO updates of the fast preset (``--preset quick``: that one), an old source tree against this one, alternating in
the same run.

Each round runs ``bench/training_rollout_ab.py --threads 1 --rounds 1`` (this checkout's bench script) once
with the old tree's core first on PYTHONPATH and once with this checkout's, in an order that alternates
from round to round; each run times both rollouts (``--rollout torch`` and ``kernel``) over ``--updates``
counted updates. A tree's figure per rollout is the median over the rounds of each run's median total ms
per update (rollout and update). Both trees must give the same trajectories for the ratio to be a speed
ratio alone (tests/test_ppo.py and the commit messages say which changes keep the bits).

Usage (repository root, after source scripts/env.sh; OLD a checkout, e.g. git worktree add --detach OLD REV):
  nice -n 19 python bench/training_tree_ab.py --old-tree OLD [--preset fast] [--rounds 4] [--updates 4]
      [--out runs/training_tree_ab]
Writes OUT.md and OUT.json.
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
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "ros2_ws/src/shepherd_core"))

from shepherd_core.machine import machine_info  # noqa: E402

CORE = "ros2_ws/src/shepherd_core"


def git_rev(tree: Path) -> str:
    out = subprocess.run(["git", "-C", str(tree), "rev-parse", "HEAD"], capture_output=True, text=True)
    return out.stdout.strip() or "unknown"


def run_once(tree: Path, updates: int, name: str = "fast") -> dict[str, float]:
    """One run of the rollout bench with ``tree``'s core: median total ms per update of each rollout."""
    env = dict(os.environ, PYTHONPATH=f"{tree / CORE}{os.pathsep}{os.environ.get('PYTHONPATH', '')}")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "ab"
        cmd = [
            sys.executable,
            str(ROOT / "bench/training_rollout_ab.py"),
            "--preset",
            name,
            "--threads",
            "1",
            "--rounds",
            "1",
        ]
        subprocess.run([*cmd, "--updates", str(updates), "--out", str(out)], env=env, check=True, capture_output=True)
        res = json.loads(out.with_suffix(".json").read_text())["result"]
    return {v["rollout"]: v["median"]["total_s"] * 1e3 for v in res.values()}


def markdown(rec: dict[str, Any]) -> list[str]:
    m = rec["machine"]
    lines = [
        f"# PPO updates of the {rec['preset']} preset: an old tree against this one",
        "",
        f"- command: `{rec['command']}`",
        f"- machine: {m['cpu']}, {m['cpu_count']} cores, load at start {m['load_avg_at_start'][0]:.2f}; 1 torch thread",
        f"- old: {rec['old_rev']}; new: {rec['new_rev']}",
        f"- {rec['rounds']} rounds alternating old and new, {rec['updates']} counted updates per run",
        "",
        "| rollout | old ms per update | new ms per update | new / old | old runs | new runs |",
        "|---|---:|---:|---:|---|---|",
    ]
    for rollout, row in rec["rollouts"].items():
        lines.append(
            f"| {rollout} | {row['old_ms']:.0f} | {row['new_ms']:.0f} | {row['new_ms'] / row['old_ms']:.3f} | "
            + ", ".join(f"{x:.0f}" for x in row["old_runs"])
            + " | "
            + ", ".join(f"{x:.0f}" for x in row["new_runs"])
            + " |"
        )
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--old-tree", type=Path, required=True, help="a checkout of the old revision")
    parser.add_argument("--preset", choices=("fast", "quick"), default="fast", help="the preset timed (default fast)")
    parser.add_argument("--rounds", type=int, default=4)
    parser.add_argument("--updates", type=int, default=4, help="counted updates per run after the warm-up update")
    parser.add_argument("--out", type=Path, default=Path("runs/training_tree_ab"), help="writes OUT.md, OUT.json")
    args = parser.parse_args(argv)
    if not (args.old_tree / CORE / "shepherd_core/learn/ppo.py").is_file():
        print(f"training_tree_ab: error: {args.old_tree} is not a checkout of this repository", file=sys.stderr)
        return 2
    command = "nice -n 19 python bench/training_tree_ab.py " + shlex.join(sys.argv[1:] if argv is None else argv)
    machine = machine_info()
    runs: dict[str, list[dict[str, float]]] = {"old": [], "new": []}
    for r in range(args.rounds):
        order = [("old", args.old_tree), ("new", ROOT)]
        for name, tree in order if r % 2 == 0 else order[::-1]:
            runs[name].append(run_once(tree, args.updates, args.preset))
            print(f"round {r + 1}: {name}: {runs[name][-1]}", file=sys.stderr)
    rollouts = {}
    for rollout in runs["new"][0]:
        old = [x[rollout] for x in runs["old"]]
        new = [x[rollout] for x in runs["new"]]
        rollouts[rollout] = {
            "old_ms": statistics.median(old),
            "new_ms": statistics.median(new),
            "old_runs": old,
            "new_runs": new,
        }
    rec = {
        "command": command,
        "machine": machine,
        "old_rev": git_rev(args.old_tree),
        "new_rev": git_rev(ROOT),
        "preset": args.preset,
        "rounds": args.rounds,
        "updates": args.updates,
        "rollouts": rollouts,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.with_suffix(".json").write_text(json.dumps(rec, indent=1) + "\n")
    args.out.with_suffix(".md").write_text("\n".join(markdown(rec)) + "\n")
    print("\n".join(markdown(rec)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
