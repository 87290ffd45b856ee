"""Core step throughput: how many simulation steps per second the ROS-free core sustains.

Configurations:
  a) 1024 1H-1T episodes in one batch (N = M = C = 1),
  b) one 10H-100T episode with 3 obstacles,
  c) 64 10H-100T episodes with 3 obstacles in one batch.
For each, three paths are timed:
  physics     dynamics.step on the whole batch, noise drawn by one generator call;
  batchsim    BatchSim.step (each episode draws its noise from its own generator: the
              reproducible path used by the evaluator and the world node);
  closed_loop selection.herder_commands (target selection, observations, a trivial numpy
              controller) + BatchSim.step, i.e. one evaluator step without the policy network.
Each timing is the median over ``--repeats`` runs of ``steps`` steps. Writes
results/core_benchmark.json and results/core_benchmark.md.

Usage: nice -n 10 python bench/core_steps.py [--repeats 7] [--seconds 0.3] [--out results/core_benchmark]
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from shepherd_core import dynamics
from shepherd_core.machine import machine_info
from shepherd_core.params import load_params
from shepherd_core.selection import herder_commands
from shepherd_core.sim import BatchSim

CONFIGS = [
    ("a_1h1t_b1024", "1024 x 1H-1T, C=1", dict(batch=1024, herders=1, targets=1, obstacles=1)),
    ("b_10h100t_b1", "1 x 10H-100T, C=3", dict(batch=1, herders=10, targets=100, obstacles=3)),
    ("c_10h100t_b64", "64 x 10H-100T, C=3", dict(batch=64, herders=10, targets=100, obstacles=3)),
]


def toward_target(obs: np.ndarray) -> np.ndarray:
    """Trivial controller (K, 6) -> (K, 2): straight at T* at v_H (stands in for the policy)."""
    return dynamics.saturate(20.0 * (obs[:, 2:4] - obs[:, :2]), 8.0)


def median_seconds_per_step(run_steps, steps: int, repeats: int) -> float:
    """Median over ``repeats`` of (wall time of ``run_steps(steps)``) / steps."""
    run_steps(max(1, steps // 10))  # warm-up
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        run_steps(steps)
        times.append((time.perf_counter() - t0) / steps)
    return float(np.median(times))


def calibrate(run_steps, seconds: float) -> int:
    """Steps per repeat so that one repeat lasts about ``seconds``."""
    t0 = time.perf_counter()
    run_steps(5)
    per_step = (time.perf_counter() - t0) / 5
    return max(10, int(seconds / max(per_step, 1e-9)))


def bench_config(params, batch: int, herders: int, targets: int, obstacles: int, repeats: int, seconds: float) -> dict:
    seeds = list(range(batch))
    # Effectively endless episodes: nothing freezes while we time.
    make = lambda: BatchSim.sample(params, herders, targets, obstacles, seeds, max_steps=10**9)
    sim = make()
    rng = np.random.default_rng(0)
    commands = rng.uniform(-params.herder_speed, params.herder_speed, (batch, herders, 2))
    state = {"h": sim.herders.copy(), "t": sim.targets.copy()}

    def physics(n: int) -> None:
        h, t = state["h"], state["t"]
        for _ in range(n):
            h, t = dynamics.step(h, t, commands, sim.obstacles, rng.standard_normal(t.shape), params)
        state["h"], state["t"] = h, t

    def batchsim(n: int) -> None:
        for _ in range(n):
            sim.step(commands)

    loop_sim = make()

    def closed_loop(n: int) -> None:
        for _ in range(n):
            cmd = herder_commands(toward_target, loop_sim.herders, loop_sim.targets, loop_sim.obstacles, params)
            loop_sim.step(cmd)

    out = {}
    for name, fn, runner in (("physics", physics, None), ("batchsim", batchsim, sim), ("closed_loop", closed_loop, loop_sim)):
        steps = calibrate(fn, seconds)
        sec = median_seconds_per_step(fn, steps, repeats)
        # Episodes that reach the goal freeze and cost (almost) nothing: report how many stayed active.
        active = 1.0 if runner is None else float((~runner.done).mean())
        out[name] = {
            "steps_per_repeat": steps,
            "batch_steps_per_s": 1.0 / sec,
            "episode_steps_per_s": batch / sec,
            "ms_per_batch_step": 1e3 * sec,
            "us_per_episode_step": 1e6 * sec / batch,
            "active_fraction_at_end": active,
        }
    return out


def write_markdown(path: Path, record: dict) -> None:
    m = record["machine"]
    lines = [
        "# Core step benchmark",
        "",
        f"Command: `{record['command']}`  ",
        f"Machine: {m['cpu']}, {m['usable_cores']} usable / {m['cpu_count']} logical cores, "
        f"load average at start {m['load_avg_at_start']} (shared with other jobs), nice {m['nice']}; "
        f"Python {m['python']}, NumPy {m['numpy']}, {m['platform']}.  ",
        f"Median of {record['repeats']} repeats of ~{record['seconds_per_repeat']} s each, after a warm-up. "
        "On a machine shared with a training job the figures move by up to ~2x between runs.",
        "",
        "| configuration | path | batch steps/s | episode steps/s | ms per batch step | us per episode step | active at end |",
        "|---|---|---:|---:|---:|---:|---:|",
    ]
    for key, label, _ in CONFIGS:
        for path_name, r in record["results"][key].items():
            lines.append(
                f"| {label} | {path_name} | {r['batch_steps_per_s']:,.0f} | {r['episode_steps_per_s']:,.0f} | "
                f"{r['ms_per_batch_step']:.3f} | {r['us_per_episode_step']:.2f} | {r['active_fraction_at_end']:.3f} |"
            )
    a = record["results"]["a_1h1t_b1024"]
    lines += [
        "",
        "Paths: *physics* = `dynamics.step` on the batch with one noise draw; *batchsim* = `BatchSim.step` "
        "(per-episode generators, the reproducible evaluator/world-node path); *closed_loop* = "
        "`selection.herder_commands` with a trivial numpy controller + `BatchSim.step` (no policy network).",
        "",
        f"Issue 3 asks that a step of a 1024-batch cost well under a millisecond per episode: here "
        f"{a['physics']['us_per_episode_step']:.2f} us per episode (physics) and "
        f"{a['batchsim']['us_per_episode_step']:.2f} us per episode (BatchSim.step).",
        "",
    ]
    path.write_text("\n".join(lines))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7, help="timed repeats per measurement (median reported)")
    parser.add_argument("--seconds", type=float, default=0.3, help="approximate wall time of one repeat")
    parser.add_argument("--out", default="results/core_benchmark", help="output path without extension")
    args = parser.parse_args(argv)
    if args.repeats < 1 or args.seconds <= 0:
        print("error: --repeats must be >= 1 and --seconds > 0", file=sys.stderr)
        return 2
    params = load_params()
    record = {
        "command": " ".join(["nice -n 10 python bench/core_steps.py", *(argv if argv is not None else sys.argv[1:])]),
        "machine": machine_info(),
        "repeats": args.repeats,
        "seconds_per_repeat": args.seconds,
        "results": {},
    }
    for key, label, cfg in CONFIGS:
        record["results"][key] = bench_config(params, repeats=args.repeats, seconds=args.seconds, **cfg)
        print(label, {k: round(v["us_per_episode_step"], 2) for k, v in record["results"][key].items()}, "us/episode-step", flush=True)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.with_suffix(".json").write_text(json.dumps(record | {"configs": {k: c for k, _, c in CONFIGS}}, indent=2) + "\n")
    write_markdown(out.with_suffix(".md"), record)
    print(f"wrote {out.with_suffix('.md')} and {out.with_suffix('.json')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
