"""How far from the goal a 10H-100T C=3 episode's agents go: the lab arena a scale must fit.

    python experiments/time_scale/extent.py --episodes 40 --out runs/time_scale/extent.json
        [--herder-model unicycle --time-scale 2]

Runs the committed policy (the evaluator's closed loop, shepherd_core.rollout.run_batch, default
idle rule) on seeds 0..E-1 and records, per episode and until it ends (t_g or the step limit), the
largest |x| and |y| (a.u., goal at the origin) of any herder and of any target: the half side of the
smallest goal-centred square that held them. Prints the percentiles over the episodes and writes
them with the per-episode values as JSON. Agents start in the disc of radius R = 25 a.u.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from shepherd_core import registry
from shepherd_core.evaluation.eval_args import DEFAULT_MODEL
from shepherd_core.params import load_herding, load_params, load_tracking
from shepherd_core.rollout import StepHook, run_batch
from shepherd_core.sim import BatchSim
from shepherd_core.unicycle import command_limit


class Extent(StepHook):
    """Per episode (B,): the largest |x|, |y| of its herders and of its targets over its steps (a.u.)."""

    def start(self, sim: BatchSim) -> None:
        self.herders = np.zeros(len(sim.done))
        self.targets = np.zeros(len(sim.done))
        self.step(sim)

    def step(self, sim: BatchSim) -> None:
        # an episode that ended stands still (BatchSim steps only the unfinished): its maxima stay
        self.herders = np.maximum(self.herders, np.abs(sim.herders).max(axis=(1, 2)))
        self.targets = np.maximum(self.targets, np.abs(sim.targets).max(axis=(1, 2)))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="experiments/time_scale/extent.py", description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=40)
    ap.add_argument("--herder-model", choices=("holonomic", "unicycle"), default="holonomic")
    ap.add_argument("--time-scale", type=float, default=1.0)
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args(argv)
    if args.episodes < 1:
        print("extent.py: error: --episodes must be >= 1", file=sys.stderr)
        return 2
    params = load_params(herder_model=args.herder_model, time_scale=args.time_scale)
    tracking = load_tracking() if params.unicycle else None
    controller, _ = registry.make_controller("policy", params, str(DEFAULT_MODEL), command_limit(params, tracking))
    sim = BatchSim.sample(params, 10, 100, 3, list(range(args.episodes)))
    hook = Extent()
    run_batch(sim, controller, None, None, hook, load_herding(), None, tracking)
    q = (50, 90, 99, 100)
    out = {
        "command": "python experiments/time_scale/extent.py " + " ".join(sys.argv[1:] if argv is None else argv),
        "herder_model": args.herder_model,
        "time_scale": args.time_scale,
        "episodes": args.episodes,
        "percentiles": list(q),
        "herders_max_abs_au": np.percentile(hook.herders, q).round(2).tolist(),
        "targets_max_abs_au": np.percentile(hook.targets, q).round(2).tolist(),
        "per_episode": {"herders": hook.herders.round(3).tolist(), "targets": hook.targets.round(3).tolist()},
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(out, indent=1) + "\n")
    print(f"herders max |x|,|y| a.u. p{q}: {out['herders_max_abs_au']}")
    print(f"targets max |x|,|y| a.u. p{q}: {out['targets_max_abs_au']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
