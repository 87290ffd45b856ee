"""Driving-policy inference cost per herder step (the paper: 0.451 +- 0.321 ms per herder).

Times, with ``torch.set_num_threads(1)`` (one herder node, one core):
  single        ``policy(obs)`` on one (1, 6) numpy row: the inference kernel as the herder node
                calls it (numpy in, numpy out), per call;
  module        the scripted TorchScript module alone on a (1, 6) tensor (the reference the
                kernel replaced; no numpy conversion);
  batch K       ``policy(obs)`` on (K, 6) rows, per row (K herders of a batched evaluation);
  torch batch K the TorchScript module on the same (K, 6) rows, per row;
  vortex        the heuristic baseline on one row, for scale.
Observations are real 1H-1T initial states (seeded), cycled. Reports median, mean +- std and
p95 over ``--calls`` timed calls after a warm-up. Writes results/policy_inference.md (+ .json).

Usage: nice -n 10 python bench/policy_inference.py [--model models/driving_policy.pt] [--calls 20000]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import torch

from shepherd_core.controllers.policy import PolicyError, load_policy
from shepherd_core.controllers.vortex import VortexController
from shepherd_core.machine import machine_info
from shepherd_core.params import load_params, load_training
from shepherd_core.sim import BatchSim

BATCHES = (10, 100, 1000, 10000)


def observations(count: int, seed: int = 0) -> np.ndarray:
    """Driving observations S = [H, T, P] (count, 6) of seeded 1H-1T initial conditions."""
    params = load_params()
    sim = BatchSim.sample_1h1t(params, load_training(), range(seed, seed + count))
    return np.concatenate((sim.herders[:, 0], sim.targets[:, 0], sim.obstacles.centers[:, 0]), axis=1)


def time_calls(fn, inputs: list, calls: int, warmup: int = 200) -> np.ndarray:
    """Seconds per call (calls,), cycling through ``inputs``."""
    for i in range(warmup):
        fn(inputs[i % len(inputs)])
    out = np.empty(calls)
    for i in range(calls):
        x = inputs[i % len(inputs)]
        t0 = time.perf_counter_ns()
        fn(x)
        out[i] = (time.perf_counter_ns() - t0) * 1e-9
    return out


def stats_ms(seconds: np.ndarray, per: int = 1) -> dict[str, float]:
    ms = seconds * 1e3 / per
    return {
        "median_ms": float(np.median(ms)),
        "mean_ms": float(ms.mean()),
        "std_ms": float(ms.std()),
        "p95_ms": float(np.percentile(ms, 95)),
        "calls": int(ms.size),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", type=Path, default=Path("models/driving_policy.pt"))
    parser.add_argument("--calls", type=int, default=20000, help="timed single-row calls (default 20000)")
    parser.add_argument(
        "--out", type=Path, default=Path("results/policy_inference"), help="output path without extension"
    )
    args = parser.parse_args(argv)
    if args.calls < 10:
        print("error: --calls must be >= 10", file=sys.stderr)
        return 2
    try:
        policy = load_policy(args.model)
    except PolicyError as exc:
        print(f"policy_inference: error: {exc}", file=sys.stderr)
        return 2
    torch.set_num_threads(1)
    params = load_params()
    obs = observations(1000)
    rows = [obs[i : i + 1].copy() for i in range(len(obs))]
    tensors = [torch.as_tensor(r, dtype=torch.float32) for r in rows]

    def module(x: torch.Tensor) -> None:
        with torch.no_grad():
            policy.module(x)

    results = {
        "single": stats_ms(time_calls(policy, rows, args.calls)),
        "module": stats_ms(time_calls(module, tensors, args.calls)),
        "vortex": stats_ms(time_calls(VortexController(params), rows, args.calls)),
    }
    for k in BATCHES:
        batch = np.resize(obs, (k, 6))
        results[f"batch_{k}"] = stats_ms(time_calls(policy, [batch], max(20, args.calls // k), warmup=10), per=k)
        results[f"torch_batch_{k}"] = stats_ms(
            time_calls(module, [torch.as_tensor(batch, dtype=torch.float32)], max(20, args.calls // k), warmup=10),
            per=k,
        )
    record = {
        "command": "nice -n 10 python bench/policy_inference.py " + " ".join(sys.argv[1:] if argv is None else argv),
        "model": str(args.model),
        "sha256": policy.sha256,
        "torch_threads": torch.get_num_threads(),
        "machine": machine_info(),
        "results": results,
    }
    out: Path = args.out
    out.parent.mkdir(parents=True, exist_ok=True)
    out.with_suffix(".json").write_text(json.dumps(record, indent=2) + "\n")
    out.with_suffix(".md").write_text(markdown(record))
    for name, r in results.items():
        print(f"{name}: median {r['median_ms']:.4f} ms, mean {r['mean_ms']:.4f} ± {r['std_ms']:.4f} ms per herder step")
    print(f"wrote {out.with_suffix('.md')}")
    return 0


def markdown(record: dict) -> str:
    m = record["machine"]
    labels = {
        "single": "policy(obs), 1 row (inference kernel, herder node path)",
        "module": "TorchScript module alone, 1 row",
        "vortex": "vortex heuristic, 1 row",
    }
    labels.update({f"batch_{k}": f"policy(obs), {k} rows, per row (inference kernel)" for k in BATCHES})
    labels.update({f"torch_batch_{k}": f"TorchScript module, {k} rows, per row" for k in BATCHES})
    lines = [
        "# Driving-policy inference cost per herder step",
        "",
        f"- command: `{record['command']}`",
        f"- model: `{record['model']}` sha256 {record['sha256'][:16]}; torch threads {record['torch_threads']}",
        f"- machine: {m['cpu']} ({m['cpu_count']} cores, load at start {m['load_avg_at_start'][0]:.2f}, shared with "
        f"other jobs), torch {m['torch']}, numpy {m['numpy']}",
        "",
        "| call | median [ms] | mean ± std [ms] | p95 [ms] | timed calls |",
        "|---|---:|---:|---:|---:|",
    ]
    for name, r in record["results"].items():
        lines.append(
            f"| {labels[name]} | {r['median_ms']:.4f} | {r['mean_ms']:.4f} ± {r['std_ms']:.4f} | "
            f"{r['p95_ms']:.4f} | {r['calls']} |"
        )
    lines += ["", "The paper reports 0.451 ± 0.321 ms per herder for single-step inference (MacBook Air M3)."]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())
