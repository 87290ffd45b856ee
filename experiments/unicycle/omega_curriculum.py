"""results/unicycle: scripts/train with omega_max as a curriculum, screened and not kept.

The turn rate of the training env's unicycles falls geometrically from ``--omega-start`` (rad/s)
to the params file's omega_max over the first ``--anneal-steps`` env steps, then stays there:
a policy that starts where the conversion is nearly holonomic (fast turning) and adapts its push
as turning gets slower (experiments/unicycle/README.md, "Where the turn rate costs"). Every other
argument goes to ``scripts/train`` unchanged. It patches ``DrivingBatch.step`` for this process,
so it lives here, not in the trainer.

Usage: python experiments/unicycle/omega_curriculum.py --omega-start 20 --anneal-steps 8000000 TRAIN_ARGS...
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from shepherd_core import driving_env
from shepherd_core.learn.ppo import main as train_main


def anneal_omega(start: float, steps: float) -> None:
    """Make every DrivingBatch of this process turn at most start * (end / start)^min(1, n / steps)
    rad/s after n env steps (end: its params' omega_max at its first step)."""
    step = driving_env.DrivingBatch.step
    seen = {"steps": 0}

    def annealed(self, actions: np.ndarray, noise: np.ndarray | None = None):
        end = seen.setdefault("end", self.params.omega_max)
        seen["steps"] += len(actions)
        omega = start * (end / start) ** min(1.0, seen["steps"] / steps)
        if abs(self.params.omega_max - omega) > 0.005 * omega:  # a new Params only every 0.5%
            self.params = self.params.replace(omega_max=omega)
        return step(self, actions, noise)

    driving_env.DrivingBatch.step = annealed


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--omega-start", type=float, required=True, help="rad/s at step 0")
    ap.add_argument("--anneal-steps", type=float, required=True, help="env steps to reach the params' omega_max")
    args, train_args = ap.parse_known_args()
    anneal_omega(args.omega_start, args.anneal_steps)
    return train_main(train_args)


if __name__ == "__main__":
    sys.exit(main())
