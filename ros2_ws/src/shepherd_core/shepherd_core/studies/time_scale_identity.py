"""Is an episode at time scale k the same trajectory as at k = 1, step for step? (docs/real-robots.md)

    python -m shepherd_core.studies.time_scale_identity --time-scale 3 --episodes 20 --out runs/time_scale_k3.json

Runs the same seeds through the evaluator's closed loop (:func:`shepherd_core.rollout.run_batch`)
at k = 1 and at k, holonomic herders, and hashes every step's herder and target positions of every
episode (SHA-256 over the float64 bytes, one running digest per episode). Equal digests and equal
step counts mean bit-identical trajectories; the lab-time t_g of each episode is k x its t_g. The
digests depend on the CPU's floating point (they are this machine's), the comparison does not.
"""

from __future__ import annotations

import argparse
import hashlib
import sys
from pathlib import Path
from typing import Any

import numpy as np

from shepherd_core import registry
from shepherd_core.evaluation.record_files import write_json
from shepherd_core.machine import machine_info
from shepherd_core.params import Params, load_herding, load_params
from shepherd_core.paths import default_model_path
from shepherd_core.rollout import StepHook, run_batch
from shepherd_core.sim import BatchSim


class TrajectoryDigest(StepHook):
    """One running SHA-256 per episode over the herders' and targets' positions at step 0 and after
    every step the episode took (a finished episode adds nothing more)."""

    def __init__(self) -> None:
        self.digests: list[Any] = []
        self.seen = np.zeros(0, dtype=np.int64)

    def start(self, sim: BatchSim) -> None:
        self.digests = [hashlib.sha256() for _ in range(sim.size)]
        self.seen = np.full(sim.size, -1, dtype=np.int64)
        self.step(sim)

    def step(self, sim: BatchSim) -> None:
        for b in np.flatnonzero(sim.metrics.steps != self.seen):
            self.digests[b].update(sim.herders[b].tobytes())
            self.digests[b].update(sim.targets[b].tobytes())
        self.seen = sim.metrics.steps.copy()

    def hexdigests(self) -> list[str]:
        return [d.hexdigest() for d in self.digests]


def run(params: Params, herders: int, targets: int, obstacles: int, seeds: list[int], model: str) -> dict[str, Any]:
    """Per-episode digests, steps and t_g (policy s, lab s) of the policy controller under ``params``."""
    controller, _ = registry.make_controller("policy", params, model)
    sim = BatchSim.sample(params, herders, targets, obstacles, seeds)
    digest = TrajectoryDigest()
    summaries = run_batch(sim, controller, None, None, digest, load_herding())
    return {
        "time_scale": params.time_scale,
        "episodes": [
            {
                "seed": s.seed,
                "steps": s.steps,
                "t_g_s": s.gathering_time if s.success else None,
                "t_g_lab_s": params.time_scale * s.gathering_time if s.success else None,
                "digest": d,
            }
            for s, d in zip(summaries, digest.hexdigests())
        ],
    }


def compare(base: dict[str, Any], scaled: dict[str, Any]) -> dict[str, Any]:
    """How many episodes and steps of ``scaled`` equal ``base`` bit for bit."""
    pairs = list(zip(base["episodes"], scaled["episodes"]))
    same = [a["digest"] == b["digest"] and a["steps"] == b["steps"] for a, b in pairs]
    return {
        "episodes": len(pairs),
        "identical_episodes": sum(same),
        "steps_compared": sum(a["steps"] + 1 for a, _ in pairs),
        "identical": all(same),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m shepherd_core.studies.time_scale_identity", description=__doc__)
    ap.add_argument("--time-scale", type=float, default=3.0, help="k to compare with k = 1 (default 3)")
    ap.add_argument("--herders", type=int, default=10)
    ap.add_argument("--targets", type=int, default=100)
    ap.add_argument("--obstacles", type=int, default=3)
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    ap.add_argument("--model", default=str(default_model_path()))
    ap.add_argument("--out", default="runs/time_scale_identity.json")
    args = ap.parse_args(argv)
    try:
        base_params = load_params()
        scaled_params = base_params.replace(time_scale=args.time_scale)
    except ValueError as exc:
        print(f"time_scale_identity: error: {exc}", file=sys.stderr)
        return 2
    seeds = list(range(args.seed, args.seed + args.episodes))
    base = run(base_params, args.herders, args.targets, args.obstacles, seeds, args.model)
    scaled = run(scaled_params, args.herders, args.targets, args.obstacles, seeds, args.model)
    result = {
        "command": "python -m shepherd_core.studies.time_scale_identity " + " ".join(argv or sys.argv[1:]),
        "machine": machine_info(),
        "setup": {"herders": args.herders, "targets": args.targets, "obstacles": args.obstacles, "seeds": seeds},
        "comparison": compare(base, scaled),
        "k1": base,
        "k": scaled,
    }
    write_json(Path(args.out), result)
    c = result["comparison"]
    print(
        f"time scale {args.time_scale:g} vs 1: {c['identical_episodes']} of {c['episodes']} episodes identical "
        f"over {c['steps_compared']} steps; wrote {args.out}"
    )
    return 0 if c["identical"] else 1


if __name__ == "__main__":
    sys.exit(main())
