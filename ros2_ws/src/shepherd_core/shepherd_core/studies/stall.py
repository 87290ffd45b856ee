"""Why a large swarm stalls at chi < 1: who is near the last targets outside the goal.

Replays one seeded episode with the batch evaluator's code path (idle rule, sensing radius xi)
and, over the steps where at most ``--last`` targets are outside the goal, averages for each such
target the herders within the interaction radius lambda, how many of them are idle (no
admissible target: by the paper's rule they wait on the goal boundary, where their repulsion
pushes targets back out), how many herders see it (within xi; unlimited sensing: all), the
fraction of such target-steps that no herder sees, and the idle herders' distance from the goal
centre.

Usage: python -m shepherd_core.studies.stall --herders 20 --targets 200 --obstacles 1 --seed 0 [--steps 8000]
       [--sensing-radius XI] [--idle-behavior goal_rim|follow]
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

import numpy as np

from shepherd_core.geometry import norm
from shepherd_core import registry
from shepherd_core.params import HerdingConfig, ParamsError, load_herding, load_params
from shepherd_core.provenance import provenance
from shepherd_core.rollout import StepHook, run_batch
from shepherd_core.scenario import ScenarioError, check_scenario_args
from shepherd_core.selection import Controller, select_targets
from shepherd_core.sim import BatchSim

from shepherd_core.controllers.policy import PolicyError
from shepherd_core.paths import default_model_path


class StallCounter(StepHook):
    """Per step with 0 < (targets outside the goal) <= ``last`` in episode 0: the counts of the module docstring."""

    def __init__(self, last: int, sensing_radius: float | None = None) -> None:
        self.last, self.sensing_radius = last, sensing_radius
        self.steps = 0
        self.near: list[int] = []
        self.idle: list[int] = []
        self.seen_by: list[int] = []
        self.idle_radius: list[float] = []

    def step(self, sim: BatchSim) -> None:
        params = sim.params
        outside = np.flatnonzero(norm(sim.targets[0]) > params.goal_radius)
        if not 0 < len(outside) <= self.last:
            return
        self.steps += 1
        _, has = select_targets(sim.herders, sim.targets, params, self.sensing_radius)
        xi = np.inf if self.sensing_radius is None else self.sensing_radius
        for i in outside:
            dist = norm(sim.herders[0] - sim.targets[0, i])
            close = dist < params.interaction_radius
            self.near.append(int(close.sum()))
            self.idle.append(int((close & ~has[0]).sum()))
            self.seen_by.append(int((dist <= xi).sum()))
        if (~has[0]).any():
            self.idle_radius.append(float(norm(sim.herders[0][~has[0]]).mean()))


def stall_stats(
    sim: BatchSim,
    controller: Controller,
    last: int,
    sensing_radius: float | None = None,
    herding: HerdingConfig | None = None,
) -> dict[str, Any]:
    """Run ``sim`` (one episode) to its end with xi = ``sensing_radius`` and the idle rule
    ``herding`` (None: the paper's goal rim); the averages described in the module docstring."""
    counter = StallCounter(last, sensing_radius)
    summary = run_batch(sim, controller, sensing_radius=sensing_radius, on_step=counter, herding=herding)[0]
    mean = lambda v: float(np.mean(v)) if v else None  # noqa: E731
    return {
        "success": bool(summary.success),
        "final_chi": float(summary.final_chi),
        "steps_with_few_outside": counter.steps,
        "herders_within_lambda": mean(counter.near),
        "idle_herders_within_lambda": mean(counter.idle),
        "herders_seeing_it": mean(counter.seen_by),
        "unseen_fraction": mean([float(n == 0) for n in counter.seen_by]),
        "idle_herder_radius": mean(counter.idle_radius),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--herders", type=int, default=20)
    parser.add_argument("--targets", type=int, default=200)
    parser.add_argument("--obstacles", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--steps", type=int, default=8000, help="episode limit (default 8000)")
    parser.add_argument(
        "--last", type=int, default=2, help="count steps with at most this many targets outside (default 2)"
    )
    parser.add_argument("--controller", choices=registry.controller_names(), default="policy")
    parser.add_argument("--model", default=str(default_model_path()))
    parser.add_argument("--sensing-radius", type=float, default=None, help="xi in a.u. (default: unlimited)")
    parser.add_argument(
        "--idle-behavior", choices=registry.idle_rule_names(), default=None, help="idle rule (default: herding.yaml's)"
    )
    args = parser.parse_args(argv)
    try:
        params = load_params()
        herding = load_herding() if args.idle_behavior is None else load_herding(idle_behavior=args.idle_behavior)
        if args.sensing_radius is not None and not args.sensing_radius > 0:
            raise ValueError(f"--sensing-radius must be > 0, got {args.sensing_radius}")
        check_scenario_args(args.herders, args.targets, args.obstacles, params, args.seed)
        if args.steps < 1 or args.last < 1:
            raise ValueError(f"--steps and --last must be >= 1, got {args.steps} and {args.last}")
        controller, _ = registry.make_controller(args.controller, params, args.model)
        sim = BatchSim.sample(params, args.herders, args.targets, args.obstacles, [args.seed], args.steps)
    except (PolicyError, ParamsError, ScenarioError, ValueError) as exc:
        print(f"stall: error: {exc}", file=sys.stderr)
        return 2
    print(
        json.dumps(
            {
                "setup": vars(args),
                "provenance": provenance(),
                "idle_behavior": herding.idle_behavior,
                **stall_stats(sim, controller, args.last, args.sensing_radius, herding),
            },
            indent=1,
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
