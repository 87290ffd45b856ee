"""Why a large swarm stalls at chi < 1: who is near the last targets outside the goal.

Replays one seeded episode with the batch evaluator's code path and, over the steps where at
most ``--last`` targets are outside the goal, averages for each such target the herders within
the interaction radius lambda, how many of them are idle (no admissible target: by the paper's
rule they wait on the goal boundary, where their repulsion pushes targets back out) and the
idle herders' distance from the goal centre.

Usage: python -m shepherd_core.evaluation.stall --herders 20 --targets 200 --obstacles 1 --seed 0 [--steps 8000]
"""
from __future__ import annotations

import argparse
import json
import sys
from typing import Any

import numpy as np

from shepherd_core.geometry import norm
from shepherd_core.params import ParamsError, load_params
from shepherd_core.provenance import provenance
from shepherd_core.rollout import StepHook, run_batch
from shepherd_core.scenario import ScenarioError, check_scenario_args
from shepherd_core.selection import Controller, select_targets
from shepherd_core.sim import BatchSim

from shepherd_core.evaluation.evaluate import CONTROLLERS, make_controller
from shepherd_core.controllers.policy import PolicyError
from shepherd_core.paths import default_model_path


class StallCounter(StepHook):
    """Per step with 0 < (targets outside the goal) <= ``last`` in episode 0: the counts of the module docstring."""

    def __init__(self, last: int) -> None:
        self.last = last
        self.steps = 0
        self.near: list[int] = []
        self.idle: list[int] = []
        self.idle_radius: list[float] = []

    def step(self, sim: BatchSim) -> None:
        params = sim.params
        outside = np.flatnonzero(norm(sim.targets[0]) > params.goal_radius)
        if not 0 < len(outside) <= self.last:
            return
        self.steps += 1
        _, has = select_targets(sim.herders, sim.targets, params)
        for i in outside:
            close = norm(sim.herders[0] - sim.targets[0, i]) < params.interaction_radius
            self.near.append(int(close.sum()))
            self.idle.append(int((close & ~has[0]).sum()))
        if (~has[0]).any():
            self.idle_radius.append(float(norm(sim.herders[0][~has[0]]).mean()))


def stall_stats(sim: BatchSim, controller: Controller, last: int) -> dict[str, Any]:
    """Run ``sim`` (one episode) to its end; the averages described in the module docstring."""
    counter = StallCounter(last)
    summary = run_batch(sim, controller, on_step=counter)[0]
    mean = lambda v: float(np.mean(v)) if v else None  # noqa: E731
    return {
        "success": bool(summary.success), "final_chi": float(summary.final_chi), "steps_with_few_outside": counter.steps,
        "herders_within_lambda": mean(counter.near), "idle_herders_within_lambda": mean(counter.idle), "idle_herder_radius": mean(counter.idle_radius),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--herders", type=int, default=20)
    parser.add_argument("--targets", type=int, default=200)
    parser.add_argument("--obstacles", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--steps", type=int, default=8000, help="episode limit (default 8000)")
    parser.add_argument("--last", type=int, default=2, help="count steps with at most this many targets outside (default 2)")
    parser.add_argument("--controller", choices=CONTROLLERS, default="policy")
    parser.add_argument("--model", default=str(default_model_path()))
    args = parser.parse_args(argv)
    try:
        params = load_params()
        check_scenario_args(args.herders, args.targets, args.obstacles, params, args.seed)
        if args.steps < 1 or args.last < 1:
            raise ValueError(f"--steps and --last must be >= 1, got {args.steps} and {args.last}")
        controller, _ = make_controller(args.controller, params, args.model)
        sim = BatchSim.sample(params, args.herders, args.targets, args.obstacles, [args.seed], args.steps)
    except (PolicyError, ParamsError, ScenarioError, ValueError) as exc:
        print(f"stall: error: {exc}", file=sys.stderr)
        return 2
    print(json.dumps({"setup": vars(args), "provenance": provenance(), **stall_stats(sim, controller, args.last)}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
