"""One PPO update of the quick preset, an old source tree against this one: wall time and the parameters' bits.

Each run is a fresh process (the old tree through PYTHONPATH, e.g. ``git worktree add /tmp/old COMMIT``)
that builds the quick preset's agent and optimizer from seed 0 and a synthetic 32,768-row rollout
(``update_profile.setup``; every row acting, or every 7th idle with ``--idle``), runs ``--updates`` updates
(``learn.update.ppo_update``, 1 torch thread) and prints the wall time of each and a hash of the
parameters after the last. The trees alternate over ``--rounds``; the first update of a run is its
warm-up and not counted.

  python experiments/speed/update_ab.py --old-tree /tmp/old [--rounds 4] [--updates 4] [--idle] [--new-config JSON]

Prints a table only (medians over the counted updates of all rounds, per tree) and whether the
hashes agree.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CORE = "ros2_ws/src/shepherd_core"

CHILD = """
import dataclasses, hashlib, json, sys, time
sys.path.insert(0, sys.argv[3])
from update_profile import setup
from shepherd_core.learn.update import ppo_update
agent, opt, cfg, batch, flat = setup(sys.argv[2] == "idle")
cfg = dataclasses.replace(cfg, **json.loads(sys.argv[4]))
for _ in range(int(sys.argv[1])):
    t0 = time.perf_counter()
    ppo_update(agent, opt, cfg, batch, 0.01, flat)
    print("wall", time.perf_counter() - t0)
print("hash", hashlib.sha256(b"".join(p.detach().numpy().tobytes() for p in agent.parameters())).hexdigest()[:16])
"""


def run(tree: Path, updates: int, idle: bool, overrides: dict) -> tuple[list[float], str]:
    """Walls (s) of the counted updates and the parameter hash of one child process on ``tree``, the
    quick preset's config with ``overrides`` (PPOConfig fields)."""
    env = dict(os.environ, PYTHONPATH=f"{tree / CORE}:{os.environ.get('PYTHONPATH', '')}")
    args = [sys.executable, "-c", CHILD, str(updates + 1), "idle" if idle else "all", str(Path(__file__).parent)]
    args.append(json.dumps(overrides))
    out = subprocess.run(args, env=env, capture_output=True, text=True, check=True).stdout.split("\n")
    walls = [float(line.split()[1]) for line in out if line.startswith("wall")]
    return walls[1:], next(line.split()[1] for line in out if line.startswith("hash"))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--old-tree", type=Path, required=True)
    ap.add_argument("--rounds", type=int, default=4)
    ap.add_argument("--updates", type=int, default=4)
    ap.add_argument("--idle", action="store_true", help="every 7th row idle (a fleet's waiting herders)")
    ap.add_argument(
        "--new-config",
        default="{}",
        help="PPOConfig fields for this tree's runs, JSON (e.g. '{\"critic_thread\": true}')",
    )
    args = ap.parse_args()
    walls: dict[str, list[float]] = {"old": [], "new": []}
    hashes: dict[str, set[str]] = {"old": set(), "new": set()}
    for _ in range(args.rounds):
        for name, tree in (("old", args.old_tree), ("new", ROOT)):
            w, h = run(tree, args.updates, args.idle, json.loads(args.new_config) if name == "new" else {})
            walls[name] += w
            hashes[name].add(h)
    print("| tree | median s per update | updates counted |\n|---|---:|---:|")
    for name in ("old", "new"):
        print(f"| {name} | {statistics.median(walls[name]):.3f} | {len(walls[name])} |")
    ratio = statistics.median(walls["new"]) / statistics.median(walls["old"])
    print(
        f"\nnew / old: {ratio:.3f}; parameters after the updates: old {sorted(hashes['old'])}, "
        f"new {sorted(hashes['new'])}, {'identical' if hashes['old'] == hashes['new'] else 'DIFFERENT'}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
