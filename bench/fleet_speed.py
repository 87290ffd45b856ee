"""The fleet-speed table: the ROS stack's rates at 10 and 100 herders, for one source tree.

Each configuration is one launch of ``python -m shepherd_bringup.launcher`` from ``--tree`` (a
checkout with its own scripts/env.sh and colcon build: this one, or an old revision's worktree),
on its own ROS_DOMAIN_ID, default layout (one herder process per core), the committed policy:

  10h_lockstep           10H-100T C=3 lockstep, no recorder, 3 episodes x 300 steps (seeds 0..2)
  10h_main_job           the main job: 10H-100T C=3 lockstep with the recorder, seed 0 to its end
  10h_realtime           10H-100T realtime at 100 Hz, 3 episodes x 300 steps
  10h_realtime_burners   the same with 2 CPU burners (`yes > /dev/null` x2) running throughout
  100h_lockstep          100H-1000T C=3 lockstep, 1 episode x 300 steps; also the startup time
  100h_realtime          100H-1000T C=3 realtime at 100 Hz, 3 episodes to their end (seeds 0..2)
  50h_recorder           50H-1000T C=3 lockstep with the recorder, 10 episodes x 1000 steps, RSS of
                         every process sampled each second (flat?), every state recorded (the analysis)

Per configuration: steps/s (median over episodes), missed periods, latency p50/p99 (world: state
published -> command received), success, the wall time from the launcher's start to episode 0's
first step (``startup_s``), and for 50h_recorder the RSS of each process at its first and last sample.
Results go to OUT.json (resumable: configurations already there are skipped unless --force).
``--report OLD.json NEW.json`` writes results/fleet_speed.md from two such files.

Usage (repository root; not a test, never in CI):
  python bench/fleet_speed.py --tree /path/to/checkout --label new --out results/fleet_speed/new.json [--only a,b]
  python bench/fleet_speed.py --report results/fleet_speed/old.json results/fleet_speed/new.json
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from fleet_run import descendants, name, rss_mb  # noqa: E402

BASE = ["--obstacles", "3", "--progress-every", "1", "--no-animate"]
TEN = ["--herders", "10", "--targets", "100"]
SHORT = ["--episodes", "3", "--max-steps", "300"]
HUNDRED = ["--herders", "100", "--targets", "1000", "--startup-timeout", "300"]
CONFIGS = {  # name: (launcher arguments, CPU burners)
    "10h_lockstep": ([*TEN, *SHORT, "--no-record"], 0),
    "10h_main_job": ([*TEN, "--episodes", "1"], 0),
    "10h_realtime": ([*TEN, *SHORT, "--mode", "realtime", "--no-record"], 0),
    "10h_realtime_burners": ([*TEN, *SHORT, "--mode", "realtime", "--no-record"], 2),
    "100h_lockstep": ([*HUNDRED, "--episodes", "1", "--max-steps", "300", "--no-record"], 0),
    "100h_realtime": ([*HUNDRED, "--episodes", "3", "--mode", "realtime", "--no-record"], 0),
    "50h_recorder": (
        ["--herders", "50", "--targets", "1000", "--episodes", "10", "--max-steps", "1000", "--startup-timeout", "300"],
        0,
    ),
}
LABELS = {
    "10h_lockstep": "10H-100T lockstep, no recorder [steps/s]",
    "10h_main_job": "10H-100T main job with recorder [steps/s]",
    "10h_realtime": "10H-100T realtime 100 Hz: missed, p99",
    "10h_realtime_burners": "10H-100T realtime with 2 CPU burners: missed, p99",
    "100h_lockstep": "100H-1000T lockstep [steps/s]",
    "100h_realtime": "100H-1000T realtime 100 Hz: missed, gathered",
    "50h_recorder": "50H-1000T with recorder, 10 episodes of 1000 steps",
    "startup": "startup to first step, 100 herders, 2 processes [s]",
}

TARGETS = {  # the targets (2-core machine, default layout)
    "10h_lockstep": ">= 500 steps/s",
    "10h_main_job": ">= 400 steps/s",
    "10h_realtime": "missed < 0.1 %, p99 <= 2 ms",
    "10h_realtime_burners": "missed < 0.1 %, p99 <= 5 ms",
    "100h_lockstep": ">= 100 steps/s",
    "100h_realtime": "missed < 1 %, 3 episodes gather",
    "50h_recorder": ">= 100 steps/s, RSS flat, every state recorded (old: 35-41 steps/s at 822f2d1)",
    "startup": "<= 10 s",
}


class RssSampler(threading.Thread):
    """Samples the RSS (MB) of every descendant of ``pid`` each second; ``mark()`` notes the moment
    (the first episode's end) from which growth counts. ``samples``: {name: [at mark, last, peak]}."""

    def __init__(self, pid: int) -> None:
        super().__init__(daemon=True)
        self.pid, self.samples, self.done, self.marked = pid, {}, threading.Event(), False

    def mark(self) -> None:
        self.marked = True

    def run(self) -> None:
        while not self.done.wait(1.0):
            for p in descendants(self.pid):
                mb, label = rss_mb(p), name(p)
                if mb is None or not label.startswith(("world", "herder", "recorder")) or not self.marked:
                    continue
                first, _, peak = self.samples.get(label, (mb, mb, mb))
                self.samples[label] = (first, mb, max(peak, mb))


def launch(tree: Path, args: list[str], burners: int, domain: int, out: Path) -> dict:
    """One launcher run from ``tree``: its records, exit code, wall and startup times, RSS samples."""
    env = {**os.environ, "SHEPHERD_TREE": str(tree)}
    for key in ("PYTHONPATH", "AMENT_PREFIX_PATH", "CMAKE_PREFIX_PATH", "COLCON_PREFIX_PATH", "VIRTUAL_ENV"):
        env.pop(key, None)
    launcher = " ".join(
        ["python", "-m", "shepherd_bringup.launcher", *BASE, *args, "--domain-id", str(domain), "--out", str(out)]
    )
    cmd = ["bash", "-c", f'source "$SHEPHERD_TREE/scripts/env.sh" && exec {launcher}']
    hogs = [subprocess.Popen(["bash", "-c", "exec yes > /dev/null"]) for _ in range(burners)]
    t0 = time.monotonic()
    startup = None
    try:
        proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=tree)
        sampler = RssSampler(proc.pid)
        sampler.start()
        tail = []
        for line in proc.stdout:
            tail = (tail + [line])[-40:]
            if startup is None and "[episode 0]" in line and " step " in line:
                startup = time.monotonic() - t0
            if "[episode 0 seed" in line and "done at step" in line:
                sampler.mark()
        rc = proc.wait()
        sampler.done.set()
    finally:
        for h in hogs:
            h.kill()
    wall = time.monotonic() - t0
    metrics = out / "metrics.jsonl"
    records = [json.loads(x) for x in metrics.read_text().splitlines() if x.strip()] if metrics.exists() else []
    return {
        "rc": rc,
        "wall_s": wall,
        "startup_s": startup,
        "records": records,
        "rss_mb": sampler.samples,
        "tail": "".join(tail)[-3000:],
    }


def summarize(run: dict) -> dict:
    recs = run["records"]

    def med(key):
        vals = [r[key] for r in recs if r.get(key) is not None]
        return statistics.median(vals) if vals else None

    return {
        "rc": run["rc"],
        "episodes": len(recs),
        "steps_per_s": med("steps_per_s"),
        "missed_fraction": med("missed_fraction"),
        "latency_ms_p50": med("latency_ms_p50"),
        "latency_ms_p99": med("latency_ms_p99"),
        "gathered": sum(bool(r.get("success")) for r in recs),
        "startup_s": run["startup_s"],
        "wall_s": run["wall_s"],
        "rss_mb": run["rss_mb"],
        "never_joined": sorted({i for r in recs for i in r.get("never_joined", [])}),
    }


def run_configs(args: argparse.Namespace) -> int:
    from shepherd_core.machine import machine_info

    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    data = json.loads(out.read_text()) if out.exists() else {"label": args.label, "tree": str(args.tree), "runs": {}}
    data["machine"] = machine_info()
    names = args.only.split(",") if args.only else list(CONFIGS)
    for i, key in enumerate(names):
        if key in data["runs"] and not args.force:
            print(f"{key}: done already (--force to rerun)")
            continue
        launcher_args, burners = CONFIGS[key]
        load = os.getloadavg()[0]
        with tempfile.TemporaryDirectory() as tmp:
            run = launch(Path(args.tree), launcher_args, burners, args.domain_id + i, Path(tmp) / "run")
        s = summarize(run)
        s["load_at_start"] = load
        data["runs"][key] = s
        out.write_text(json.dumps(data, indent=2) + "\n")
        print(
            f"{args.label} {key}: rc {s['rc']}, {s['steps_per_s'] or 0:.1f} steps/s, missed {s['missed_fraction']}, "
            f"p99 {s['latency_ms_p99']} ms, gathered {s['gathered']}/{s['episodes']}, startup {s['startup_s']} s",
            flush=True,
        )
        if s["rc"] != 0:
            print(run["tail"])
    return 0


def cell(key: str, s: dict | None) -> str:
    if s is None:
        return "not run"
    if s["rc"] != 0:
        return f"failed (exit {s['rc']})"
    rate = f"{s['steps_per_s']:.0f} steps/s" if s["steps_per_s"] else "-"
    missed = "-" if s["missed_fraction"] is None else f"{100 * s['missed_fraction']:.2f}% missed"
    p99 = "-" if s["latency_ms_p99"] is None else f"p99 {s['latency_ms_p99']:.1f} ms"
    if key in ("10h_realtime", "10h_realtime_burners"):
        return f"{missed}, {p99}"
    if key == "100h_realtime":
        return f"{missed}, {p99}, {s['gathered']}/{s['episodes']} gathered"
    if key == "50h_recorder":
        rss = ", ".join(
            f"{n} {a:.0f}->{b:.0f} MB" for n, (a, b, _) in sorted(s["rss_mb"].items()) if "ros2 run" not in n
        )
        return f"{rate}; RSS after episode 0 -> at the end: {rss}; exit {s['rc']} (0: every state recorded)"
    return rate


def report(old_path: str, new_path: str, out: str) -> int:
    old, new = (json.loads(Path(p).read_text()) for p in (old_path, new_path))
    m = new["machine"]
    lines = [
        "# Fleet speed: the ROS stack at 10 and 100 herders",
        "",
        f"Command: `python bench/fleet_speed.py --tree TREE --label L --out results/fleet_speed/L.json`, "
        f"old = {old['label']} ({old['tree']}), new = {new['label']} ({new['tree']}); table: "
        f"`python bench/fleet_speed.py --report {old_path} {new_path}`.  ",
        f"Machine: {m['cpu']}, {m['usable_cores']} cores, Python {m['python']}; default layout (one herder "
        "process per core), the committed policy, seeds from 0. 1-min load average at each run's start in "
        "the JSON files (a shared machine).",
        "",
        "| what | old | new | target |",
        "|---|---|---|---|",
    ]
    for key in CONFIGS:
        cells = f"{cell(key, old['runs'].get(key))} | {cell(key, new['runs'].get(key))}"
        lines.append(f"| {LABELS[key]} | {cells} | {TARGETS[key]} |")
    st = [d["runs"].get("100h_lockstep", {}).get("startup_s") for d in (old, new)]
    starts = " | ".join(f"{x:.1f} s" if x else "-" for x in st)
    lines.append(f"| {LABELS['startup']} | {starts} | {TARGETS['startup']} |")
    Path(out).write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tree", default=str(Path(__file__).resolve().parent.parent))
    ap.add_argument("--label", default="new")
    ap.add_argument("--out", default="results/fleet_speed/new.json")
    ap.add_argument("--only", default="", help="comma-separated configurations (default all)")
    ap.add_argument("--force", action="store_true")
    ap.add_argument("--domain-id", type=int, default=60)
    ap.add_argument("--report", nargs=2, metavar=("OLD", "NEW"))
    ap.add_argument("--report-out", default="results/fleet_speed.md")
    args = ap.parse_args(argv)
    if args.report:
        return report(*args.report, args.report_out)
    return run_configs(args)


if __name__ == "__main__":
    raise SystemExit(main())
