"""Time the evaluator's per-step kernels on one captured state, for an A/B of two trees.

Runs the evaluator's own chunk (10H-100T C=3, the committed policy, 128 slots, seed 0) to step
``--step``, keeps the arguments of that step's kernels.observe, kernels.step_measure and
policy_kernel.policy_actions_into, then times each call alone (median of 7 x 200 calls) and
kernels.select_targets on the observation's state. Prints us per episode (per row for the
policy), and kernels.step of the trainer's env (the quick preset's 256 1H-1T episodes of
DrivingBatch, seed 0, after 50 steps of seeded random commands). Run it once per tree, the old one
through PYTHONPATH, alternating:

  python experiments/speed/kernel_calls.py
  PYTHONPATH=/tmp/old/ros2_ws/src/shepherd_core:$PYTHONPATH python experiments/speed/kernel_calls.py
"""

from __future__ import annotations

import argparse
import copy
import time
from typing import Any, Callable

import numpy as np

import shepherd_core
from shepherd_core import kernels
from shepherd_core import dynamics
from shepherd_core.controllers import policy_kernel
from shepherd_core.driving_env import DrivingBatch
from shepherd_core.evaluation import evaluate
from shepherd_core.learn.ppo import load_training
from shepherd_core.params import load_params

CAPTURED = {"observe": (kernels, "observe"), "step_measure": (kernels, "step_measure")}
CAPTURED["policy"] = (policy_kernel, "policy_actions_into")


class _Captured(Exception):
    pass


def capture(step: int) -> dict[str, tuple]:
    """The arguments of each kernel's ``step``-th call in a real chunk (copies: some are written in place)."""
    got: dict[str, tuple] = {}
    originals = {name: getattr(mod, attr) for name, (mod, attr) in CAPTURED.items()}

    def wrap(name: str, fn: Callable) -> Callable:
        calls = [0]

        def wrapped(*args: Any) -> Any:
            calls[0] += 1
            if calls[0] == step:
                got[name] = copy.deepcopy(args)
                if len(got) == len(CAPTURED):
                    raise _Captured
            return fn(*args)

        return wrapped

    for name, (mod, attr) in CAPTURED.items():
        setattr(mod, attr, wrap(name, originals[name]))
    argv = "--herders 10 --targets 100 --obstacles 3 --episodes 128 --seed 0 --controller policy --workers 1"
    try:
        evaluate.main([*argv.split(), "--no-progress", "--out", "runs/kernel_calls"])
    except _Captured:
        pass
    finally:
        for name, (mod, attr) in CAPTURED.items():
            setattr(mod, attr, originals[name])
    return got


def driving_step_args(envs: int = 256) -> tuple:
    """The arguments of kernels.step in DrivingBatch.step for ``envs`` 1H-1T training episodes after 50 steps."""
    params = load_params()
    batch = DrivingBatch(envs, params, load_training(), np.random.default_rng(0))
    batch.reset()
    commands = np.random.default_rng(1).uniform(-1.0, 1.0, (envs, 2)) * params.herder_speed
    for _ in range(50):
        batch.step(commands)
    got: list[tuple] = []
    original = dynamics.kernels.step

    def wrapped(*args: Any) -> Any:
        got.append(copy.deepcopy(args))
        return original(*args)

    dynamics.kernels.step = wrapped
    try:
        batch.step(commands)
    finally:
        dynamics.kernels.step = original
    return got[0]


def median_us(fn: Callable, args: tuple, calls: int = 200) -> float:
    fn(*args)
    times = []
    for _ in range(7):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn(*args)
        times.append((time.perf_counter() - t0) / calls)
    return float(np.median(times)) * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--step", type=int, default=300, help="the batch step whose state is timed")
    args = parser.parse_args()
    got = capture(args.step)
    obs, step, pol = got["observe"], got["step_measure"], got["policy"]
    episodes, rows = obs[0].shape[0], int(pol[1].sum())
    print(f"tree {shepherd_core.__file__}; step {args.step}, {episodes} episodes, {rows} policy rows")
    print(f"observe {median_us(kernels.observe, obs) / episodes:.2f} us an episode")
    select = (obs[0], obs[1], obs[5], obs[7])
    print(f"select_targets {median_us(kernels.select_targets, select) / episodes:.2f} us an episode")
    print(f"step_measure {median_us(kernels.step_measure, step) / episodes:.2f} us an episode")
    print(f"policy_actions_into {median_us(policy_kernel.policy_actions_into, pol) / rows:.3f} us a row")
    driving = driving_step_args()
    print(f"step (1H-1T training env) {median_us(kernels.step, driving) / driving[0].shape[0]:.2f} us an episode")


if __name__ == "__main__":
    main()
