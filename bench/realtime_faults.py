"""Realtime mode under command faults: missed periods, state-to-command latency, stale and
unanswered commands and success, for herders that drop a fraction of their commands.

Starts the world (``mode:=realtime``) and one ``ros2 run shepherd_herder herder`` process per herder
(``realtime:=true``, TEST-ONLY ``fault_drop_rate`` / ``fault_delay_s``) on a reserved domain, runs
``--episodes`` episodes per drop rate and prints one row per rate from the world's metrics records.

Usage: python bench/realtime_faults.py [--herders 10] [--targets 100] [--episodes 3] [--drops 0,0.1,0.3]
       [--delay 0] [--max-steps 3000] [--controller policy] [--out results/realtime_faults.json]
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def run_rate(args, drop: float, did: int, tmp: Path) -> list[dict]:
    env = dict(
        os.environ,
        ROS_DOMAIN_ID=str(did),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        FASTDDS_BUILTIN_TRANSPORTS="UDPv4",
        PYTHONUNBUFFERED="1",
    )
    metrics = tmp / f"metrics_{drop:g}.jsonl"
    herders = []
    for i in range(args.herders):
        log = open(tmp / f"herder_{i}_{drop:g}.log", "wb")
        herders.append(
            subprocess.Popen(
                [
                    "ros2",
                    "run",
                    "shepherd_herder",
                    "herder",
                    "--id",
                    str(i),
                    "--controller",
                    args.controller,
                    "--ros-args",
                    "-p",
                    "realtime:=true",
                    "-p",
                    f"fault_drop_rate:={drop}",
                    "-p",
                    f"fault_delay_s:={args.delay}",
                ],
                env=env,
                stdout=log,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        )
    world_cmd = [
        "ros2",
        "run",
        "shepherd_sim",
        "world",
        "--ros-args",
        "-p",
        "mode:=realtime",
        "-p",
        f"num_herders:={args.herders}",
        "-p",
        f"num_targets:={args.targets}",
        "-p",
        f"num_obstacles:={args.obstacles}",
        "-p",
        f"seed:={args.seed}",
        "-p",
        f"episodes:={args.episodes}",
        "-p",
        f"max_steps:={args.max_steps}",
        "-p",
        f"metrics_path:={metrics}",
    ]
    with open(tmp / f"world_{drop:g}.log", "wb") as log:
        world = subprocess.run(world_cmd, env=env, stdout=log, stderr=subprocess.STDOUT, timeout=args.timeout)
    for p in herders:
        p.send_signal(signal.SIGINT)
    for p in herders:
        try:
            p.wait(10)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
    if world.returncode != 0:
        sys.exit(f"world exited {world.returncode}: see {tmp}/world_{drop:g}.log")
    return [json.loads(line) for line in metrics.read_text().splitlines() if line.strip()]


def row(drop: float, records: list[dict]) -> dict:
    periods = sum(r["missed_periods"] + r["steps"] for r in records)
    published = sum(r["published_states"] for r in records)
    return {
        "drop_rate": drop,
        "episodes": len(records),
        "success": sum(bool(r["success"]) for r in records),
        "gathering_time_s": [r["gathering_time"] for r in records],
        "missed_fraction": sum(r["missed_periods"] for r in records) / periods,
        "latency_ms_p50_median": statistics.median(r["latency_ms_p50"] for r in records),
        "latency_ms_p99_max": max(r["latency_ms_p99"] for r in records),
        "unanswered_fraction": sum(sum(r["unanswered_states"]) for r in records)
        / (published * len(records[0]["unanswered_states"])),
        "stale_fraction": sum(sum(r["stale_commands"]) for r in records)
        / (sum(r["steps"] for r in records) * len(records[0]["stale_commands"])),
        "late_commands": sum(sum(r["late_commands"]) for r in records),
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--herders", type=int, default=10)
    ap.add_argument("--targets", type=int, default=100)
    ap.add_argument("--obstacles", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--episodes", type=int, default=3)
    ap.add_argument("--max-steps", type=int, default=3000)
    ap.add_argument("--drops", default="0,0.1,0.3")
    ap.add_argument("--delay", type=float, default=0.0)
    ap.add_argument("--controller", default="policy")
    ap.add_argument("--timeout", type=float, default=900.0)
    ap.add_argument("--out")
    args = ap.parse_args()
    from domain_coordinator import domain_id

    rows = []
    with tempfile.TemporaryDirectory() as tmp, domain_id() as did:
        for drop in (float(d) for d in args.drops.split(",")):
            t0 = time.monotonic()
            rows.append(row(drop, run_rate(args, drop, did, Path(tmp))))
            rows[-1]["wall_s"] = time.monotonic() - t0
            print(json.dumps(rows[-1]), flush=True)
    with open("/proc/loadavg") as f:
        load = f.read().split()[:3]
    result = {"args": vars(args), "loadavg_after": load, "rows": rows}
    if args.out:
        Path(args.out).write_text(json.dumps(result, indent=1) + "\n")


if __name__ == "__main__":
    main()
