"""The kernels' pair loops in isolation: the selection's running two-minimum written with a
conditional store of the argmin against a read-then-select, and the batch noise against numpy.

  python experiments/speed/pair_loops.py [--repeats 7]

One 100H-1000T episode sampled as the evaluator samples it (seed 0); ns per herder-target pair
of the min-2 update over every pair, in one numba loop (no dispatch cost), medians of repeats.
Then kernels.noise.fill_normals on 128 episodes x 100 targets x 2 against each generator's own
``standard_normal(out=...)``, ns per normal. Prints only (experiments/speed/README.md).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from numba import njit

from shepherd_core.kernels.noise import fill_normals, state_addresses
from shepherd_core.kernels.numeric import _less_nan_last
from shepherd_core.params import load_params
from shepherd_core.sim import BatchSim

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))
from core_steps import median_per_call  # noqa: E402


@njit(cache=False, error_model="numpy")
def _two_min(h, tx, ty, m1, m2, k1, read_first):
    """m1, m2 (M,): the two smallest squared distances of each target to the herders h (N, 2);
    k1 the argmin, stored conditionally (read_first False) or read before a select (True)."""
    m1[:] = np.inf
    m2[:] = np.inf
    for j in range(h.shape[0]):
        hx, hy = h[j, 0], h[j, 1]
        if read_first:
            for i in range(tx.shape[0]):
                dx, dy = hx - tx[i], hy - ty[i]
                v, a, bb, k = dx * dx + dy * dy, m1[i], m2[i], k1[i]
                lt1, lt2 = _less_nan_last(v, a), _less_nan_last(v, bb)
                m2[i] = a if lt1 else (v if lt2 else bb)
                m1[i] = v if lt1 else a
                k1[i] = j if lt1 else k
        else:
            for i in range(tx.shape[0]):
                dx, dy = hx - tx[i], hy - ty[i]
                v, a, bb = dx * dx + dy * dy, m1[i], m2[i]
                lt1, lt2 = _less_nan_last(v, a), _less_nan_last(v, bb)
                m2[i] = a if lt1 else (v if lt2 else bb)
                m1[i] = v if lt1 else a
                k1[i] = j if lt1 else k1[i]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args(argv)
    sim = BatchSim.sample(load_params(), 100, 1000, 3, [0], 100)
    h, t = sim.herders[0], sim.targets[0]
    tx, ty = np.ascontiguousarray(t[:, 0]), np.ascontiguousarray(t[:, 1])
    m1, m2, k1 = np.empty(1000), np.empty(1000), np.empty(1000, dtype=np.int64)
    for read_first, label in ((False, "conditional store of the argmin"), (True, "read, then select")):
        s = median_per_call(lambda: _two_min(h, tx, ty, m1, m2, k1, read_first), 0.2, args.repeats)
        print(f"two-minimum, {label}: {s / 1e5 * 1e9:.2f} ns per pair")
    rngs = [np.random.default_rng(i) for i in range(128)]
    out, mask, at = np.empty((128, 100, 2)), np.ones(128, dtype=bool), state_addresses(rngs)
    s = median_per_call(lambda: fill_normals(at, mask, out), 0.2, args.repeats)
    print(f"noise, fill_normals: {s / out.size * 1e9:.2f} ns per normal")
    s = median_per_call(lambda: [g.standard_normal(out=out[b]) for b, g in enumerate(rngs)], 0.2, args.repeats)
    print(f"noise, numpy per generator: {s / out.size * 1e9:.2f} ns per normal")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
