"""Herding over ROS in realtime through simulated motion capture and the pose bridge: success and t_g
at several pose latencies with dropped poses (issue 22, item 5: 10H-100T C=3 at 0 / 20 / 50 ms, 1%).

Per episode (seed e, e = 0..E-1) and latency it starts, on a reserved ROS domain:
- the world (``mode:=realtime``, seed e, state and obstacles remapped to /truth/...): the physics;
- tests/mocap_sim.py: the true state -> per-agent PoseStamped in metres (``--noise-m``), sent
  ``latency`` late, each dropped with probability ``--drop-rate`` (seed e);
- ``ros2 run shepherd_sim pose_bridge`` with the episode's lab layout (the world's obstacles for seed
  e, in metres at the natural scale 0.22 / 8 m per a.u.): /swarm/state and /swarm/obstacles;
- the herders, unchanged (``realtime:=true``), in ``--herder-processes`` processes
  (``ros2 run shepherd_herder herders --ids ...``; 0: one ``herder`` process per herder).
The herders' cmd_vel goes to the world, which integrates it. Success and t_g are the world's
(true positions); the bridge's and the mocap's counts are kept with each record.

Resumable: every finished episode is appended to ``--out-json`` at once (keyed by latency and seed,
with the run's settings; a rerun with the same settings skips what is there), and
``--out-md`` is rewritten from it after each episode. Not run in CI (minutes per episode, all cores).

Usage: python bench/mocap_realtime.py [--episodes 10] [--latencies-ms 0,20,50] [--drop-rate 0.01]
       [--herders 10] [--targets 100] [--obstacles 3] [--max-steps 30000] [--noise-m 0]
       [--herder-model holonomic|unicycle] [--omega-max 2.84]
       [--out-json runs/mocap_realtime.json] [--out-md runs/mocap_realtime.md] [--idle-behavior RULE]
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from mocap_sim import write_world_layout  # noqa: E402  (tests/ helper, shared with the tests)
from ros_nodes_helpers import ros2_run, stop  # noqa: E402
from shepherd_core.machine import machine_info  # noqa: E402

SETTINGS = (
    "herders",
    "targets",
    "obstacles",
    "drop_rate",
    "noise_m",
    "max_steps",
    "stale_after_s",
    "controller",
    "herder_model",
    "omega_max",
)


def env_for(domain: int) -> dict:
    return dict(
        os.environ,
        ROS_DOMAIN_ID=str(domain),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        FASTDDS_BUILTIN_TRANSPORTS="UDPv4",
        PYTHONUNBUFFERED="1",
    )


def herder_commands(args) -> list[tuple[str, list[str]]]:
    """(executable, arguments) of each herder process."""
    common = ["--controller", args.controller, "--ros-args", "-p", "realtime:=true", *params_args(args)]
    if args.herder_model == "unicycle":  # robots: each herder on its own cmd_vel, as run_main does
        common += ["-p", "group_commands:=false"]
    if args.idle_behavior:
        common += ["-p", f"idle_behavior:={args.idle_behavior}"]
    if args.herder_processes == 0:
        return [("herder", ["--id", str(i), *common]) for i in range(args.herders)]
    k = min(args.herder_processes, args.herders)
    groups = [list(range(args.herders))[g::k] for g in range(k)]
    return [("herders", ["--ids", ",".join(map(str, ids)), *common]) for ids in groups]


def params_args(args) -> list[str]:
    """``-p params_file:=...`` for every process when the physics differs from shepherd.yaml's."""
    return ["-p", f"params_file:={args.params_file}"] if args.params_file else []


def write_params(args, tmp: Path) -> str | None:
    """A copy of shepherd.yaml with --herder-model and --omega-max (None: the packaged file is used)."""
    from shepherd_core.params import load_params, write_params

    if args.herder_model == "holonomic":
        return None
    return str(write_params(load_params(herder_model=args.herder_model, omega_max=args.omega_max), tmp / "params.yaml"))


def wait_for(paths: list[Path], text: str, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if all(p.exists() and text in p.read_text(errors="replace") for p in paths):
            return True
        time.sleep(0.5)
    return False


def run_episode(args, latency_ms: float, seed: int, domain: int, tmp: Path) -> dict:
    """One episode over ROS; its record (the world's metrics plus the bridge's and mocap's counts)."""
    env = env_for(domain)
    tag = f"l{latency_ms:g}_s{seed}"
    lab = write_world_layout(tmp / f"lab_{tag}.yaml", args.herders, args.targets, args.obstacles, seed)
    files = {name: tmp / f"{name}_{tag}.json" for name in ("bridge", "mocap")}
    metrics = tmp / f"metrics_{tag}.jsonl"
    procs = []
    t0 = time.monotonic()
    try:
        bridge_args = [
            f"layout_file:={lab}",
            f"stale_after_s:={args.stale_after_s}",
            f"startup_timeout_s:={args.timeout}",  # the first poses wait for the herders' and the world's startup
            f"summary_path:={files['bridge']}",
        ]
        procs.append(
            ros2_run(
                "shepherd_sim",
                "pose_bridge",
                ["--ros-args", *sum((["-p", p] for p in bridge_args), []), *params_args(args)],
                env,
                tmp / f"bridge_{tag}.log",
            )
        )
        mocap_args = [
            f"layout_file:={lab}",
            f"noise_m:={args.noise_m}",
            f"latency_s:={latency_ms / 1e3}",
            f"drop_rate:={args.drop_rate}",
            f"seed:={seed}",
            f"summary_path:={files['mocap']}",
        ]
        with open(tmp / f"mocap_{tag}.log", "wb") as log:
            procs.append(
                subprocess.Popen(
                    [sys.executable, str(ROOT / "tests" / "mocap_sim.py"), "--ros-args"]
                    + sum((["-p", p] for p in mocap_args), []),
                    env=env,
                    stdout=log,
                    stderr=subprocess.STDOUT,
                    start_new_session=True,
                )
            )
        logs = []
        for k, (exe, hargs) in enumerate(herder_commands(args)):
            logs.append(tmp / f"herders_{tag}_{k}.log")
            procs.append(ros2_run("shepherd_herder", exe, hargs, env, logs[-1]))
        if not wait_for(logs, "] [herder", args.timeout):  # [herder_<id>] or [herders_<first>]
            sys.exit(f"herders did not start: see {tmp}")
        world_args = [
            "mode:=realtime",
            f"num_herders:={args.herders}",
            f"num_targets:={args.targets}",
            f"num_obstacles:={args.obstacles}",
            f"seed:={seed}",
            f"max_steps:={args.max_steps}",
            "startup_timeout_s:=3.0",  # it waits for state readers of /truth/state that never come
            f"metrics_path:={metrics}",
        ]
        remap = ["-r", "/swarm/state:=/truth/state", "-r", "/swarm/obstacles:=/truth/obstacles"]
        world = ros2_run(
            "shepherd_sim",
            "world",
            ["--ros-args", *remap, *sum((["-p", p] for p in world_args), []), *params_args(args)],
            env,
            tmp / f"world_{tag}.log",
        )
        procs.append(world)
        try:
            world.wait(args.timeout)
        except subprocess.TimeoutExpired:
            sys.exit(f"episode {tag} ran past {args.timeout:g} s: see {tmp}")
        if world.returncode != 0:
            sys.exit(f"world exited {world.returncode}: see {tmp}/world_{tag}.log")
        if procs[0].poll() not in (None, 0):  # a bridge that died leaves the herders blind: no record
            sys.exit(f"the pose bridge exited {procs[0].returncode} during episode {tag}: see {tmp}/bridge_{tag}.log")
    finally:
        stop(procs)
    record = json.loads(metrics.read_text().splitlines()[-1])
    bridge, mocap = (json.loads(files[n].read_text()) for n in ("bridge", "mocap"))
    published = sum(mocap["herders_published"]) + sum(mocap["targets_published"])
    dropped = sum(mocap["herders_dropped"]) + sum(mocap["targets_dropped"])
    return {
        "latency_ms": latency_ms,
        "seed": seed,
        **{k: record[k] for k in ("success", "gathering_time", "steps", "final_chi", "missed_fraction", "wall_s")},
        "pose_age_ms": bridge["pose_age_ms"],
        "bridge_states": bridge["states"],
        "stale_events": sum(bridge["herders"]["stale_events"].values())
        + sum(bridge["targets"]["stale_events"].values()),
        "dropped_fraction": dropped / max(1, published + dropped),
        "episode_wall_s": time.monotonic() - t0,
    }


def fmt(values: list[float]) -> str:
    if not values:
        return "-"
    sd = statistics.stdev(values) if len(values) > 1 else 0.0
    return f"{statistics.mean(values):.2f} ± {sd:.2f} (median {statistics.median(values):.2f})"


def write_markdown(path: Path, data: dict) -> None:
    s = data["settings"]
    lines = [
        "# Herding through simulated motion capture and the pose bridge, realtime over ROS",
        "",
        f"{s['herders']}H-{s['targets']}T, C = {s['obstacles']}, unchanged herders ({s['controller']}, realtime, "
        + (f"unicycle, omega_max {s['omega_max']:g} rad/s" if s["herder_model"] == "unicycle" else "holonomic")
        + "), "
        f"world in realtime mode; poses in metres at 0.0275 m/a.u., {s['drop_rate']:.0%} dropped, "
        f"noise {s['noise_m']:g} m, stale after {s['stale_after_s']:g} s; episode limit {s['max_steps']} steps. "
        "Success and t_g from the world's true state. Made by `python bench/mocap_realtime.py` "
        f"({' '.join(data.get('argv', []))}).",
        "",
        "Machines (one per resumed run): "
        + "; ".join(
            f"{m['cpu']}, {m['usable_cores']} cores, load {m['load_avg_at_start']} at start" for m in data["machines"]
        )
        + ".",
        "",
        "| pose latency | episodes | success | t_g, s (successful) | pose age p50 / p99, ms | dropped poses | "
        "missed periods |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for latency in sorted({r["latency_ms"] for r in data["episodes"]}):
        rows = [r for r in data["episodes"] if r["latency_ms"] == latency]
        ok = [r["gathering_time"] for r in rows if r["success"]]
        age50 = statistics.median(r["pose_age_ms"]["p50"] or math.nan for r in rows)
        age99 = max(r["pose_age_ms"]["p99"] or math.nan for r in rows)
        lines.append(
            f"| {latency:g} ms | {len(rows)} | {len(ok)}/{len(rows)} | {fmt(ok)} | {age50:.1f} / {age99:.1f} | "
            f"{statistics.mean(r['dropped_fraction'] for r in rows):.2%} | "
            f"{statistics.mean(r['missed_fraction'] or 0.0 for r in rows):.2%} |"
        )
    path.write_text("\n".join(lines) + "\n")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=10, help="seeds 0..E-1 per latency")
    ap.add_argument("--seeds", default=None, help="comma-separated seeds instead of 0..E-1 (e.g. to rerun one)")
    ap.add_argument("--keep-logs", type=Path, default=None, help="keep every process's log in this folder")
    ap.add_argument("--latencies-ms", default="0,20,50")
    ap.add_argument("--drop-rate", type=float, default=0.01)
    ap.add_argument("--noise-m", type=float, default=0.0, help="Gaussian pose noise per axis, m")
    ap.add_argument("--stale-after-s", type=float, default=0.3)
    ap.add_argument("--herders", type=int, default=10)
    ap.add_argument("--targets", type=int, default=100)
    ap.add_argument("--obstacles", type=int, default=3)
    ap.add_argument("--max-steps", type=int, default=30000)
    ap.add_argument("--controller", default="policy")
    ap.add_argument("--herder-model", choices=("holonomic", "unicycle"), default="holonomic")
    ap.add_argument("--omega-max", type=float, default=2.84, help="unicycle turn-rate limit, rad/s")
    ap.add_argument("--herder-processes", type=int, default=2, help="0: one process per herder")
    ap.add_argument("--idle-behavior", default=None, help="the herders' idle rule (default: config/herding.yaml's)")
    ap.add_argument("--timeout", type=float, default=900.0, help="s per episode")
    ap.add_argument("--out-json", type=Path, default=ROOT / "runs" / "mocap_realtime.json")
    ap.add_argument("--out-md", type=Path, default=ROOT / "runs" / "mocap_realtime.md")
    args = ap.parse_args()
    from domain_coordinator import domain_id

    settings = {k: getattr(args, k) for k in SETTINGS}
    data = json.loads(args.out_json.read_text()) if args.out_json.exists() else {"settings": settings, "episodes": []}
    if data["settings"] != settings:
        sys.exit(f"{args.out_json} holds a run with other settings {data['settings']}: pick another --out-json")
    data["argv"] = sys.argv[1:]
    data.setdefault("machines", []).append(machine_info())  # one per (resumed) run, load at its start
    done = {(r["latency_ms"], r["seed"]) for r in data["episodes"]}
    seeds = [int(s) for s in args.seeds.split(",")] if args.seeds else list(range(args.episodes))
    if args.keep_logs is not None:
        args.keep_logs.mkdir(parents=True, exist_ok=True)
        logs = contextlib.nullcontext(str(args.keep_logs))
    else:
        logs = tempfile.TemporaryDirectory(prefix="mocap_realtime_")
    with logs as tmp, domain_id() as domain:
        args.params_file = write_params(args, Path(tmp))
        for latency in (float(x) for x in args.latencies_ms.split(",")):
            for seed in seeds:
                if (latency, seed) in done:
                    continue
                record = run_episode(args, latency, seed, domain, Path(tmp))
                print(json.dumps(record), flush=True)
                data["episodes"].append(record)
                args.out_json.parent.mkdir(parents=True, exist_ok=True)
                args.out_json.write_text(json.dumps(data, indent=1) + "\n")
                write_markdown(args.out_md, data)


if __name__ == "__main__":
    main()
