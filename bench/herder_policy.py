"""Time of a herder's single-row policy call: TorchScript vs the numba kernel (shepherd_herder.fast_policy).

``python bench/herder_policy.py [--calls 5000] [--out results/fleet/herder_policy.json]``: the
committed policy, single-row calls on probe observations (the same rows for both), median of 5
repetitions in microseconds per call; also checks the two give the same actions bit for bit.
"""
from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np
import torch

from shepherd_core.controllers.policy import load_policy
from shepherd_core.paths import default_model_path
from shepherd_herder.fast_policy import fast_policy, probe_observations


def per_call_us(policy, obs: np.ndarray) -> float:
    policy(obs[:1])
    t = time.perf_counter()
    for i in range(len(obs)):
        policy(obs[i : i + 1])
    return (time.perf_counter() - t) / len(obs) * 1e6


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=5000)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    torch.set_num_threads(1)
    scripted = load_policy(default_model_path())
    fast = fast_policy(scripted)
    obs = probe_observations(args.calls, seed=11)
    same = bool(np.array_equal(np.concatenate([fast(obs[i : i + 1]) for i in range(len(obs))]), np.concatenate([scripted(obs[i : i + 1]) for i in range(len(obs))])))
    result = {"command": f"python bench/herder_policy.py --calls {args.calls}", "same_actions": same,
              "torchscript_us": statistics.median(per_call_us(scripted, obs) for _ in range(5)),
              "kernel_us": statistics.median(per_call_us(fast, obs) for _ in range(5)),
              "loadavg": Path("/proc/loadavg").read_text().split()[:3]}
    print(json.dumps(result, indent=1))
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(result, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
