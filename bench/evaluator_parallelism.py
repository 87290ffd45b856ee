"""Both cores for the evaluator: worker processes vs kernel threads, in one run.

Closed loop 10H-100T C=3 with the committed policy, us per episode step: 2 worker processes
with 32 episodes each, 2 numba threads on 64 episodes (parallel variants of the fused kernels,
``njit(parallel=True)(kernel.py_func)``), one thread on 64 episodes, and the numpy oracle on
2 worker processes. The same measurement is the "2 cores" row of bench/core_steps.py; this
runs it alone (prints, writes nothing).

Usage: nice -n 10 python bench/evaluator_parallelism.py [--repeats 5] [--seconds 0.5]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import core_steps as cs  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=0.5)
    args = parser.parse_args(argv)
    if args.repeats < 1 or args.seconds <= 0:
        print("error: --repeats must be >= 1 and --seconds > 0", file=sys.stderr)
        return 2
    import torch

    torch.set_num_threads(1)
    params = cs.load_params()
    policy = cs.load_policy(cs.default_model_path())
    serial = cs.closed_loop_row(params, policy, 10, 100, 3, 32, args.seconds, args.repeats)
    row = cs.two_cores_row(params, policy, args.seconds, args.repeats, serial["new_us"])
    print(f"1 process chunk 32: {serial['new_us']:.1f} us per episode step (numpy oracle {serial['old_us']:.1f})")
    for key in ("processes_us", "threads_us", "serial_chunk64_us", "old_processes_us"):
        print(f"{key}: {row[key]:.1f}")
    print(f"faster on 2 cores: {row['faster']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
