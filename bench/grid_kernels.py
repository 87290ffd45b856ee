"""The herder repulsion, the full pair loop against the binned one (kernels.grid), by swarm size.

Each size NH-(10 N)T C=3 is sampled as the evaluator samples an episode (16 seeds), then its
targets are drawn towards the goal (x 1, 0.5, 0.3: spread, converging, a dense herd). Both
kernels run inside one numba loop over the 16 episodes (no dispatch cost), medians of 5 repeats,
us per episode-step, so the threshold ``target_law.GRID_PAIRS`` can be read off the table.

  nice -n 10 python bench/grid_kernels.py [--repeats 5] [--sizes 10 16 32 50 100]

Prints a table only; the closing figures of a change cite its output with the machine.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from numba import njit

from shepherd_core.kernels.target_law import _repulsion_all, _repulsion_grid
from shepherd_core.machine import machine_info
from shepherd_core.params import load_params
from shepherd_core.sim import BatchSim


@njit(cache=False)
def _loop(binned, herders, targets, lam, reps):
    m = targets.shape[1]
    tx, ty, ax, ay = np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    for _ in range(reps):
        for b in range(targets.shape[0]):
            for i in range(m):
                tx[i], ty[i], ax[i], ay[i] = targets[b, i, 0], targets[b, i, 1], 0.0, 0.0
            if binned:
                _repulsion_grid(herders[b], tx, ty, lam, ax, ay)
            else:
                _repulsion_all(herders[b], tx, ty, lam, ax, ay)


def _us(binned: bool, herders: np.ndarray, targets: np.ndarray, lam: float, repeats: int) -> float:
    _loop(binned, herders, targets, lam, 1)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        _loop(binned, herders, targets, lam, 10)
        times.append(time.perf_counter() - start)
    return float(np.median(times)) / 10 / targets.shape[0] * 1e6


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument(
        "--sizes", type=int, nargs="+", default=[10, 16, 32, 50, 100], help="herder counts N (targets 10 N)"
    )
    args = parser.parse_args(argv)
    params = load_params()
    lam = float(params.interaction_radius)
    print(f"machine: {machine_info()}")
    print("| swarm | targets drawn in | pairs N*M | full loop us | binned us | binned / full |")
    print("|---|---:|---:|---:|---:|---:|")
    for n in args.sizes:
        sim = BatchSim.sample(params, n, 10 * n, 3, list(range(16)), 100)
        for scale in (1.0, 0.5, 0.3):
            targets = np.ascontiguousarray(sim.targets * scale)
            full = _us(False, sim.herders, targets, lam, args.repeats)
            binned = _us(True, sim.herders, targets, lam, args.repeats)
            print(f"| {n}H-{10 * n}T | x {scale:g} | {n * 10 * n} | {full:.2f} | {binned:.2f} | {binned / full:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
