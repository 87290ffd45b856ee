"""ROS 2 stack speed for 10H-100T with 3 obstacles: lockstep steps/s by executor, realtime misses and latency.

Runs the main job's launcher (world + N herder processes, the learned policy, no recording
unless --record) on its own ROS_DOMAIN_ID, once per configuration, with E short episodes of K
steps each (one process start per configuration; each episode is one repeat) and reads the
world's per-episode metrics:
  lockstep/events, lockstep/single  simulated steps/s (and the ratio to real time at dt), state-to-
                                    command latency p50/p99, with rclpy.experimental.EventsExecutor
                                    vs SingleThreadedExecutor in the world and every herder
  lockstep/events+record            the same with the MCAP recorder running (the main job)
  realtime/events                   fraction of missed 1/dt periods, latency p50/p99
Reports medians over the episodes; writes results/ros_benchmark.md and .json with the machine.

Usage: nice -n 10 python bench/ros_lockstep.py [--model models/driving_policy.pt] [--episodes 3] [--steps 300]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from shepherd_core.machine import machine_info

ROOT = Path(__file__).resolve().parent.parent
CONFIGS = {
    "lockstep/events": ["--mode", "lockstep", "--executor", "events", "--no-record"],
    "lockstep/single": ["--mode", "lockstep", "--executor", "single", "--no-record"],
    "lockstep/events+record": ["--mode", "lockstep", "--executor", "events", "--no-analyze"],
    "realtime/events": ["--mode", "realtime", "--executor", "events", "--no-record"],
}


def run(name: str, extra: list[str], args: argparse.Namespace, out: Path) -> list[dict]:
    cmd = [
        sys.executable,
        "-m",
        "shepherd_bringup.launcher",
        "--herders",
        str(args.herders),
        "--targets",
        str(args.targets),
        "--obstacles",
        "3",
        "--seed",
        str(args.seed),
        "--episodes",
        str(args.episodes),
        "--max-steps",
        str(args.steps),
        "--out",
        str(out),
        "--progress-every",
        "1e9",
        *extra,
    ]
    if args.model:
        cmd += ["--model", args.model]
    t0 = time.monotonic()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    print(f"{name}: exit {proc.returncode} after {time.monotonic() - t0:.0f} s", flush=True)
    if proc.returncode != 0:
        print(proc.stdout[-2000:], proc.stderr[-2000:], file=sys.stderr)
        return []
    return [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]


def median(records: list[dict], key: str) -> float | None:
    values = [r[key] for r in records if r.get(key) is not None]
    return statistics.median(values) if values else None


def summarize(records: list[dict]) -> dict:
    keys = ("steps_per_s", "realtime_factor", "latency_ms_p50", "latency_ms_p99", "missed_fraction")
    return {
        "episodes": len(records),
        **{k: median(records, k) for k in keys},
        "per_episode_steps_per_s": [r["steps_per_s"] for r in records],
    }


def fmt(v, spec: str) -> str:
    return "n/a" if v is None else format(v, spec)


def write_report(results: dict, info: dict, args: argparse.Namespace, path: Path) -> None:
    path.with_suffix(".json").write_text(
        json.dumps({"machine": info, "args": vars(args), "results": results}, indent=2) + "\n"
    )
    lines = [
        "# ROS 2 stack benchmark (world + herder processes)",
        "",
        f"Command: `nice -n 10 python bench/ros_lockstep.py --episodes {args.episodes} --steps "
        f"{args.steps}{' --model ' + args.model if args.model else ''}` "
        f"({args.herders}H-{args.targets}T, 3 obstacles, seeds "
        f"{args.seed}..{args.seed + args.episodes - 1}, dt = 0.01 s, "
        f"policy {args.model or 'models/driving_policy.pt'}).",
        f"Machine: {info['cpu']}, {info['cpu_count']} cores, Python {info['python']}; 1-min load average at start "
        f"{info['load_avg_at_start'][0]:.1f} "
        "(a shared machine: absolute numbers are noisy; compare runs made on the same machine).",
        f"Each configuration is one launch of the world and {args.herders} herders (the launcher's default: one "
        "herder process per core); the figures are medians over its "
        f"{args.episodes} episodes of {args.steps} steps (each episode is one repeat).",
        "",
        "| configuration | steps/s | x real time | latency p50 [ms] | latency p99 [ms] | missed periods |",
        "|---|---|---|---|---|---|",
    ]
    for name, r in results.items():
        lines.append(
            f"| {name} | {fmt(r['steps_per_s'], '.0f')} | {fmt(r['realtime_factor'], '.2f')} | "
            f"{fmt(r['latency_ms_p50'], '.1f')} | "
            f"{fmt(r['latency_ms_p99'], '.1f')} | "
            f"{fmt(r['missed_fraction'], '.1%') if name.startswith('realtime') else '-'} |"
        )
    lines += [
        "",
        "Latency: wall time from the world publishing a SwarmState to receiving a herder's command stamped "
        "with it (all herders pooled). "
        "Missed periods: 1/dt timer periods that passed without a step, over all periods (realtime mode).",
        "",
    ]
    path.with_suffix(".md").write_text("\n".join(lines))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default=None, help="TorchScript policy (default models/driving_policy.pt)")
    ap.add_argument("--herders", type=int, default=10)
    ap.add_argument("--targets", type=int, default=100)
    ap.add_argument("--episodes", type=int, default=3)
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--only", nargs="*", default=list(CONFIGS), choices=list(CONFIGS))
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "ros_benchmark")
    args = ap.parse_args(argv)
    info = machine_info()
    results = {}
    with tempfile.TemporaryDirectory(prefix="ros_bench_") as tmp:
        for name in args.only:
            records = run(name, CONFIGS[name], args, Path(tmp) / name.replace("/", "_").replace("+", "_"))
            if records:
                results[name] = summarize(records)
                print(f"  {json.dumps(results[name])}", flush=True)
    args.out = str(args.out)
    write_report(results, info, args, Path(args.out))
    print(f"wrote {args.out}.md / .json")
    return 0 if len(results) == len(args.only) else 1


if __name__ == "__main__":
    sys.exit(main())
