"""Run the launcher and sample the memory of every process it started (bench for results/reliability.md).

``python bench/fleet_run.py OUT.json -- <launcher args>`` runs ``python -m shepherd_bringup.launcher
<launcher args>`` and, every second, the RSS (VmRSS) of each descendant process (the ros2 wrappers,
herder processes, world, recorder, not the analysis). Writes OUT.json: the launcher's exit code and
wall time, peak total RSS (MB), the RSS of each process at its first and its last sample (MB), the
number of processes, the RSS of each when the first episode's record appeared, `uptime` before and after,
and the metrics records. Linux only (/proc).
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path


def children(pid: int) -> list[int]:
    out = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            out += [int(c) for c in (task / "children").read_text().split()]
        except OSError:
            pass
    return out


def descendants(pid: int) -> list[int]:
    todo, seen = children(pid), []
    while todo:
        p = todo.pop()
        seen.append(p)
        todo += children(p)
    return seen


def rss_mb(pid: int) -> float | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    except OSError:
        return None
    return None


def name(pid: int) -> str:
    try:
        args = Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace").split("\0")
    except OSError:
        return "?"
    text = " ".join(args)
    for key in ("--ids", "--id"):
        if key in args:
            return (
                f"{'herders' if key == '--ids' else 'herder'} "
                f"{args[args.index(key) + 1]}{' (ros2 run)' if 'ros2 run' in text else ''}"
            )
    for key in ("world", "recorder", "analyze"):
        if key in text:
            return key + (" (ros2 run)" if "ros2 run" in text else "")
    return args[0]


def main() -> int:
    out = Path(sys.argv[1])
    args = sys.argv[sys.argv.index("--") + 1 :]
    uptime0 = Path("/proc/loadavg").read_text().split()[:3]
    t0 = time.monotonic()
    proc = subprocess.Popen([sys.executable, "-m", "shepherd_bringup.launcher", *args])
    first: dict[str, float] = {}
    last: dict[str, float] = {}
    after_first_episode: dict[str, float] = {}  # RSS when metrics.jsonl got its first record
    run_out = Path(args[args.index("--out") + 1]) if "--out" in args else None
    peak = 0.0
    while proc.poll() is None:
        total = 0.0
        for pid in descendants(proc.pid):
            mb = rss_mb(pid)
            if mb is None:
                continue
            key = f"{name(pid)} [{pid}]"
            if "analyze" in key:
                continue
            first.setdefault(key, mb)
            last[key] = mb
            total += mb
        peak = max(peak, total)
        if (
            not after_first_episode
            and run_out
            and (run_out / "metrics.jsonl").is_file()
            and (run_out / "metrics.jsonl").read_text().strip()
        ):
            after_first_episode = dict(last)
        time.sleep(1.0)
    wall = time.monotonic() - t0
    records = (
        [json.loads(x) for x in (run_out / "metrics.jsonl").read_text().splitlines()]
        if run_out and (run_out / "metrics.jsonl").is_file()
        else []
    )
    result = {
        "command": "python -m shepherd_bringup.launcher " + " ".join(args),
        "rc": proc.returncode,
        "wall_s": wall,
        "peak_total_rss_mb": peak,
        "processes": len(first),
        "rss_first_mb": first,
        "rss_after_episode_0_mb": after_first_episode,
        "rss_last_mb": last,
        "loadavg_before": uptime0,
        "loadavg_after": Path("/proc/loadavg").read_text().split()[:3],
        "records": [
            {
                k: r.get(k)
                for k in (
                    "episode",
                    "seed",
                    "steps",
                    "success",
                    "gathering_step",
                    "steps_per_s",
                    "never_joined",
                    "inactive_events",
                    "duplicate_ids",
                    "latency_ms_p50",
                    "latency_ms_p99",
                )
            }
            for r in records
        ],
    }
    out.write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps({k: v for k, v in result.items() if k not in ("rss_first_mb", "rss_last_mb")}, indent=1))
    return proc.returncode


if __name__ == "__main__":
    sys.exit(main())
