"""One ROS lockstep launch of 10H-100T and its rate: the step of bench/lockstep_ab.sh and
bench/lockstep_per_process.sh.

Runs ``python -m shepherd_bringup.launcher --episodes 3 --max-steps 300 --no-record --no-analyze
--no-animate --out OUT [extra launcher args]`` (its log in OUT.log) and prints ``LABEL: <median
steps/s> steps/s, latency p99 <median> ms`` over the 3 episodes. Exits with the launcher's code.

Usage: python bench/lockstep_launch.py LABEL OUT [launcher args ...]
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
from pathlib import Path


def main(argv: list[str]) -> int:
    label, out, extra = argv[0], Path(argv[1]), argv[2:]
    cmd = [
        sys.executable,
        "-m",
        "shepherd_bringup.launcher",
        "--episodes",
        "3",
        "--max-steps",
        "300",
        "--no-record",
        "--no-analyze",
        "--no-animate",
        "--progress-every",
        "1e9",
        "--out",
        str(out),
        *extra,
    ]
    with open(f"{out}.log", "wb") as log:
        rc = subprocess.call(cmd, stdout=log, stderr=subprocess.STDOUT)
    if rc != 0:
        print(f"{label}: launcher exit {rc} (log {out}.log)")
        return rc
    records = [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]
    rate = statistics.median(r["steps_per_s"] for r in records)
    p99 = statistics.median(r["latency_ms_p99"] for r in records)
    print(f"{label}: {rate:.1f} steps/s, latency p99 {p99:.2f} ms", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
