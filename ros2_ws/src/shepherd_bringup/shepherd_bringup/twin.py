"""The lab twin (`scripts/twin`, `ros2 run shepherd_bringup twin`): a lab rehearsed with no robots.

For each episode (seed S + e) it writes the physics file (time scale, radii, kinematics) and the lab
layout YAML of that seed (goal, obstacles in metres, ids, scale), then starts, on its own
ROS_DOMAIN_ID, each as `ros2 run ...` in its own process group: the e-stop owner (released, ``estop
serve --state off``), the twin ``robot_sim`` (robots and motion capture; it reads only cmd_vel), N
herder nodes (``realtime``, ``metres_per_au`` = the scale), the target driver (``--static-targets``:
none, the targets stand still) and, once every herder has started, ``pose_bridge``: robot_sim ->
pose_bridge -> herders and target driver -> cmd_vel -> robot_sim, no world node. It reads the
bridge's /swarm/state and stops the episode when chi >= chi* or after ``--timeout-s`` lab seconds,
stops every process (SIGINT, then SIGTERM, SIGKILL) and prints t_g (lab s and policy steps, t_g_lab /
(k dt)) and robot_sim's contacts. Progress: t and chi every ``--log-every-s`` s.

Output (``--out``, default runs/twin/<UTC time>_<N>h<M>t_c<C>_s<seed>): per episode ep<e>/
(params.yaml, lab.yaml, logs/<process>.log, robot_sim.json, bridge.json) and episodes.jsonl (one record
per episode: seed, gathered, t_g_lab_s, t_g_steps, contacts, faults). Exit: 0 when every episode
gathered with 0 contacts and no process faulted, 1 otherwise (a process that died or exited non-zero,
robot_sim's faults, not gathered, contacts), 2 on bad arguments, 130 when interrupted.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import signal
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

import yaml
from domain_coordinator import domain_id as reserve_domain_id

from shepherd_bringup.launcher import Proc, dds_env, ros_params, stop
from shepherd_bringup.twin_drills import DRILLS, Drill
from shepherd_core.params import DEFAULT_HERDING_FILE, Params, ParamsError, load_herding, load_params, write_params
from shepherd_core.paths import repo_root
from shepherd_core.scenario import ScenarioError, check_scenario_args
from shepherd_core.time_scale import lab_time, to_lab_speed
from shepherd_sim import topics
from shepherd_sim.twin_scenario import episode_layout_dict

PROG = "twin"
GOAL_M = (0.0, 0.0)  # the goal's place in the twin's frame, m
OMNI_ACCEL = 10.0  # m/s^2: the default acceleration limit of omni bases (per axis)
# With omni herders the targets are robots that turn fast: unicycles (the target driver's law) that
# turn 11 x 2.84 = 31.24 rad per policy second (omega_max = 31.24 / k rad/s of lab time), the policy-time
# turn rate of a Burger at k = 11, whose noise gain is calibrated (shepherd.yaml: 1.23), with an
# angular acceleration that reaches it in about 0.1 s.
OMNI_TARGET_OMEGA = 31.24  # rad per policy second
OMNI_TARGET_ALPHA = 300.0  # rad/s^2
OMNI_TARGET_NOISE_GAIN = 1.23
UNICYCLE_ACCEL = 1.0  # m/s^2: a Burger-like base
UNICYCLE_ALPHA = 10.0  # rad/s^2
READY_TEXT = "] [herder_"  # a herder's first log line: its node is up
# The herders' guard credits a target's predicted drift away from them (herding.yaml
# guard_target_drift, 1 in the evaluator, whose robot targets have no acceleration limit). The twin's
# bases reach a command only after v / a (0.11 s at 1.1 m/s and 10 m/s^2), so a target flees later
# than predicted: the twin's herders credit half (screen: seed 2 at 50 ms, ht gap -1 mm at 1, +67 mm at 0.5).
LAB_TARGET_DRIFT = 0.5


class TwinError(ValueError):
    """A bad argument or setting (one line)."""


class StartError(RuntimeError):
    """A process of the episode could not be started (one line)."""


class OneLineParser(argparse.ArgumentParser):
    def error(self, message: str):  # noqa: D102
        self.exit(2, f"{PROG}: error: {message}\n")


def parse_args(argv: list[str]) -> argparse.Namespace:
    ap = OneLineParser(
        prog=PROG, description="Rehearse a lab with no robots: robot_sim, pose_bridge, herders, target driver."
    )
    ap.add_argument("--herders", type=int, default=3, help="N (default 3)")
    ap.add_argument("--targets", type=int, default=6, help="M (default 6)")
    ap.add_argument("--obstacles", type=int, default=1, help="C (default 1)")
    ap.add_argument("--seed", type=int, default=0, help="seed of episode 0; episode e uses seed+e (default 0)")
    ap.add_argument("--episodes", type=int, default=1, help="E (default 1)")
    ap.add_argument("--scale", type=float, default=0.3, help="m per a.u. (default 0.3)")
    ap.add_argument("--time-scale", type=float, default=1.0, help="k >= 1: lab time = k x the policy's (default 1)")
    ap.add_argument("--kinematics", choices=("omni", "unicycle"), default="omni", help="robot bases (default omni)")
    ap.add_argument("--radius-m", type=float, default=None, help="body radius of every robot, m (default: --radius-au)")
    ap.add_argument("--radius-au", type=float, default=0.3, help="body radius of every robot, a.u. (default 0.3)")
    ap.add_argument(
        "--accel",
        type=float,
        default=None,
        help=f"linear acceleration limit, m/s^2 (omni {OMNI_ACCEL:g}, unicycle {UNICYCLE_ACCEL:g})",
    )
    ap.add_argument(
        "--alpha",
        type=float,
        default=None,
        help=f"angular acceleration limit, rad/s^2 (unicycles {UNICYCLE_ALPHA:g}; omni: targets {OMNI_TARGET_ALPHA:g})",
    )
    ap.add_argument(
        "--omega-max",
        type=float,
        default=None,
        help=f"unicycles' turn rate limit, rad/s (default: the params file's; omni: targets {OMNI_TARGET_OMEGA:g} / k)",
    )
    ap.add_argument(
        "--target-noise-gain",
        type=float,
        default=None,
        help=f"robot targets' noise gain (default: the params file's; omni {OMNI_TARGET_NOISE_GAIN:g})",
    )
    ap.add_argument("--latency-ms", type=float, default=0.0, help="pose latency, ms (default 0)")
    ap.add_argument("--drop-rate", type=float, default=0.0, help="fraction of poses dropped (default 0)")
    ap.add_argument("--noise-mm", type=float, default=0.0, help="pose noise per axis, mm (default 0)")
    ap.add_argument("--mocap-hz", type=float, default=100.0, help="pose rate, Hz (default 100)")
    ap.add_argument(
        "--command-timeout-s", type=float, default=0.5, help="robot bases' command timeout, s (default 0.5)"
    )
    ap.add_argument("--timeout-s", type=float, default=120.0, help="lab s per episode before it counts as not gathered")
    ap.add_argument("--static-targets", action="store_true", help="no target driver: the targets stand still")
    ap.add_argument("--controller", choices=("policy", "vortex"), default="policy", help="herder controller")
    ap.add_argument("--drill", choices=DRILLS, default="none", help="a fault drill in every episode (default none)")
    ap.add_argument("--drill-at-s", type=float, default=8.0, help="lab s at which the drill acts (default 8)")
    ap.add_argument("--drill-hold-s", type=float, default=3.0, help="s the stop or the freeze lasts (default 3)")
    ap.add_argument("--params-file", default=None, help="physics file to start from (default: the packaged one)")
    ap.add_argument("--herding-file", default=None, help="the herders' herding file (default: the packaged one)")
    ap.add_argument(
        "--guard-target-drift",
        type=float,
        default=LAB_TARGET_DRIFT,
        help=f"the herders' guard_target_drift, 0..1 (default {LAB_TARGET_DRIFT:g}: robot targets lag their commands)",
    )
    ap.add_argument("--out", default=None, help="output directory (default runs/twin/<time>_...)")
    ap.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID (default: reserve a free one)")
    ap.add_argument("--startup-timeout-s", type=float, default=120.0, help="s to wait for the herders' nodes")
    ap.add_argument("--log-every-s", type=float, default=5.0, help="progress line period, s of wall time")
    ap.add_argument("--grace", type=float, default=10.0, help="s each stop signal waits")
    args = ap.parse_args(argv)
    positive = (
        "scale",
        "mocap_hz",
        "command_timeout_s",
        "timeout_s",
        "startup_timeout_s",
        "log_every_s",
        "drill_hold_s",
    )
    optional = ("accel", "alpha", "omega_max", "target_noise_gain")
    for name in positive + tuple(n for n in optional if getattr(args, n) is not None):
        v = getattr(args, name)
        if not (math.isfinite(v) and v > 0):
            ap.error(f"--{name.replace('_', '-')} must be > 0, got {v}")
    for name in ("latency_ms", "noise_mm", "radius_au", "drill_at_s") + (
        ("radius_m",) if args.radius_m is not None else ()
    ):
        v = getattr(args, name)
        if not (math.isfinite(v) and v >= 0):
            ap.error(f"--{name.replace('_', '-')} must be >= 0, got {v}")
    if not 0 <= args.guard_target_drift <= 1:
        ap.error(f"--guard-target-drift must be in [0, 1], got {args.guard_target_drift}")
    if not 0 <= args.drop_rate < 1:
        ap.error(f"--drop-rate must be in [0, 1), got {args.drop_rate}")
    if args.episodes < 1:
        ap.error(f"--episodes must be >= 1, got {args.episodes}")
    return args


def twin_params(args: argparse.Namespace) -> Params:
    """The physics every process reads: the time scale, the radii in a.u., the herders' kinematics
    (omni: holonomic; unicycle), robot targets, their turn limit and noise gain."""
    radius_au = args.radius_m / args.scale if args.radius_m is not None else args.radius_au
    omni = args.kinematics == "omni"
    changes = {
        "time_scale": args.time_scale,
        "herder_radius": radius_au,
        "target_radius": radius_au,
        "herder_model": "holonomic" if omni else "unicycle",
        "target_model": "unicycle_robots",
    }
    omega = OMNI_TARGET_OMEGA / args.time_scale if omni and args.omega_max is None else args.omega_max
    gain = OMNI_TARGET_NOISE_GAIN if omni and args.target_noise_gain is None else args.target_noise_gain
    changes.update({k: v for k, v in (("omega_max", omega), ("target_noise_gain", gain)) if v is not None})
    params = load_params(args.params_file).replace(**changes)
    return params.replace(loop_delay_s=loop_delay(args, params))


def loop_delay(args: argparse.Namespace, params: Params) -> float:
    """The twin's loop delay, lab s (shepherd.yaml ``loop_delay_s``): the pose latency, one pose
    period, one herder step (k dt) and the bases' braking from top speed, v / (2 a)."""
    v = to_lab_speed(params.unicycle_speed or params.herder_speed, params.time_scale) * args.scale
    accel = (OMNI_ACCEL if args.kinematics == "omni" else UNICYCLE_ACCEL) if args.accel is None else args.accel
    return args.latency_ms * 1e-3 + 1.0 / args.mocap_hz + lab_time(params.dt, params.time_scale) + v / (2.0 * accel)


def write_herding(args: argparse.Namespace, path: Path) -> Path:
    """The herders' herding file: ``--herding-file`` (default: the packaged one) with
    ``guard_target_drift`` = ``--guard-target-drift``."""
    src = Path(args.herding_file) if args.herding_file else DEFAULT_HERDING_FILE
    try:
        data = yaml.safe_load(src.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise TwinError(f"--herding-file {src}: {str(exc).splitlines()[0]}") from None
    if not isinstance(data, dict):
        raise TwinError(f"--herding-file {src}: not a mapping of settings")
    data["guard_target_drift"] = args.guard_target_drift
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    load_herding(path)  # a bad --herding-file fails here, in one line (ParamsError)
    return path


def robot_sim_params(args: argparse.Namespace, params: Params, seed: int, layout: Path, summary: Path) -> dict:
    """robot_sim's parameters: the bases' limits in m/s and rad/s, the stack's at the scale and time
    scale (omni herders: v_H per axis; unicycles, the targets included: v_max and omega_max)."""
    k, s = params.time_scale, args.scale
    omni = args.kinematics == "omni"
    out = {"layout_file": layout, "seed": seed, "herder_kinematics": args.kinematics, "target_kinematics": "unicycle"}
    v = params.unicycle_speed or params.herder_speed  # a.u. per policy second; omni per axis: v_H
    accel = (OMNI_ACCEL if omni else UNICYCLE_ACCEL) if args.accel is None else args.accel
    alpha = (OMNI_TARGET_ALPHA if omni else UNICYCLE_ALPHA) if args.alpha is None else args.alpha
    for kind in ("herder", "target"):
        out[f"{kind}_v_max"] = to_lab_speed(params.herder_speed if omni and kind == "herder" else v, k) * s
        out[f"{kind}_omega_max"] = params.omega_max
        out[f"{kind}_accel_max"] = accel
        out[f"{kind}_alpha_max"] = alpha
        out[f"{kind}_radius_m"] = (params.herder_radius if kind == "herder" else params.target_radius) * s
    out.update(
        command_timeout_s=args.command_timeout_s,
        rate_hz=args.mocap_hz,
        noise_m=args.noise_mm * 1e-3,
        latency_s=args.latency_ms * 1e-3,
        drop_rate=args.drop_rate,
        noise_seed=seed + 1,
        require_commands="herders" if args.static_targets else "all",
        summary_path=summary,
    )
    return out


class StateWatch:
    """The bridge's /swarm/state in this process (own rclpy context): t (lab s), step and chi."""

    def __init__(self, domain: int) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions
        from shepherd_msgs.msg import SwarmState

        from shepherd_sim.conversions import swarm_arrays_cdr

        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node("twin_watch", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.t = self.chi = -1.0
        self.states = 0

        def on_state(data: bytes) -> None:
            s = swarm_arrays_cdr(data)
            self.t, self.chi = s.t, s.chi
            self.states += 1

        self.node.create_subscription(SwarmState, topics.STATE, on_state, topics.fresh_qos(), raw=True)

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=max(0.0, min(0.05, end - time.monotonic())))

    def close(self) -> None:
        self.node.destroy_node()
        self.context.try_shutdown()


def wait_ready(procs: list[Proc], timeout: float) -> str | None:
    """Wait until every process logged its first node line; None, or why not (one phrase)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        dead = [p.name for p in procs if p.poll() is not None]
        if dead:
            return f"{', '.join(dead)} exited before it started"
        if all(READY_TEXT in p.log_path.read_text(errors="replace") for p in procs):
            return None
        time.sleep(0.2)
    return f"herders not up within {timeout:g} s"


def run_episode(args: argparse.Namespace, params: Params, e: int, out: Path, env: dict, domain: int) -> dict:
    """One twin episode; its record (module doc)."""
    seed = args.seed + e
    ep = out / f"ep{e}"
    logs = ep / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    params_file = write_params(params, ep / "params.yaml")
    herding_file = write_herding(args, ep / "herding.yaml")
    layout = ep / "lab.yaml"
    lab = episode_layout_dict(seed, args.herders, args.targets, args.obstacles, params, args.scale, GOAL_M)
    layout.write_text(yaml.safe_dump(lab, sort_keys=False))
    common = {"params_file": params_file}
    procs: list[Proc] = []
    record: dict = {"seed": seed, "gathered": False, "t_g_lab_s": None, "t_g_steps": None, "faults": []}
    watch = StateWatch(domain)
    drill = Drill(args.drill, args.drill_at_s, args.drill_hold_s, args.herders)

    def run(name: str, package: str, exe: str, args_: list[str], stdin_pipe: bool = False) -> Proc:
        try:
            proc = Proc(name, ["ros2", "run", package, exe, *args_], env, logs, stdin_pipe)
        except OSError as exc:  # e.g. the environment's ros2 went missing
            raise StartError(f"could not start {name}: {exc}") from None
        procs.append(proc)
        return proc

    try:
        run("estop", "shepherd_sim", "estop", drill.serve_args(), stdin_pipe=args.drill == "estop")
        sim_params = robot_sim_params(args, params, seed, layout, ep / "robot_sim.json")
        trace = {"trace_path": ep / "trace.csv"} if args.drill != "none" else {}
        run("robot_sim", "shepherd_sim", "robot_sim", ["--ros-args", *ros_params(**common, **sim_params, **trace)])

        def start_herder(i: int) -> Proc:
            herder_args = ["--id", str(i), "--controller", args.controller, "--ros-args"]
            knobs = ros_params(**common, herding_file=herding_file, realtime=True, metres_per_au=args.scale)
            return run(f"herder_{i}", "shepherd_herder", "herder", herder_args + knobs)

        herders = [start_herder(i) for i in range(args.herders) if i != drill.late]
        if not args.static_targets:
            driver_knobs = ros_params(**common, metres_per_au=args.scale, seed=seed)
            run("target_driver", "shepherd_sim", "target_driver", ["--ros-args", *driver_knobs])
        why = wait_ready(herders, args.startup_timeout_s)
        if why is not None:
            record["faults"].append(why)
            return record
        bridge_knobs = ros_params(**common, layout_file=layout, summary_path=ep / "bridge.json", log_every_s=1e6)
        run("pose_bridge", "shepherd_sim", "pose_bridge", ["--ros-args", *bridge_knobs])
        record.update(_watch(args, params, watch, procs, drill, lambda: start_herder(drill.late)))
    except StartError as exc:
        record["faults"].append(str(exc))
    finally:
        watch.close()
        drill.release()
        left = stop(procs[::-1], args.grace)
        record["faults"] += [f"{name}: a process of its group outlived it (killed)" for name in left]
        record["exit_codes"] = {p.name: p.poll() for p in procs}
        record.update(_reports(ep, record))
        record.update(drill.measure(ep / "trace.csv"))
        if args.drill != "none" and not record["drill_done"]:
            record["faults"].append(f"the {args.drill} drill did not complete")
    return record


def _watch(
    args: argparse.Namespace, params: Params, watch: StateWatch, procs: list[Proc], drill: Drill, start_late
) -> dict:
    """Follow chi until chi >= chi*, the timeout, or a process that exits, acting the drill on the
    way (``start_late()`` starts its held-back herder); the record's fields."""
    wall0 = last = time.monotonic()
    first_state_by = wall0 + 60.0  # the bridge publishes once every target was seen
    while True:
        watch.spin(0.1)
        dead = [p.name for p in procs if p.poll() is not None]
        if dead:
            return {"faults": [f"{', '.join(dead)} exited during the episode"]}
        why = drill.tick(watch.t, {p.name: p for p in procs}, start_late)
        if why is not None:
            return {"faults": [why]}
        now = time.monotonic()
        if watch.states == 0 and now > first_state_by:
            return {"faults": ["no state from pose_bridge within 60 s"]}
        if watch.chi >= params.chi_star:
            steps = round(watch.t / lab_time(params.dt, params.time_scale))
            return {"gathered": True, "t_g_lab_s": watch.t, "t_g_steps": steps}
        if watch.t >= args.timeout_s:
            return {"faults": [], "t_lab_s": watch.t}
        if now - last >= args.log_every_s:
            last = now
            print(f"{PROG}:   t {max(watch.t, 0):.1f} lab s, chi {max(watch.chi, 0):.2f}", flush=True)


def _reports(ep: Path, record: dict) -> dict:
    """robot_sim's contacts and faults, and the processes that exited non-zero when stopped."""
    faults = list(record.get("faults", []))
    out: dict = {"contacts": None}
    path = ep / "robot_sim.json"
    if path.exists():
        sim = json.loads(path.read_text())
        out.update(
            contacts=sim["contacts"],
            contact_steps=sim["contact_steps"],
            min_gap_m=sim["min_gap_m"],
            timeouts=sum(sim["timeouts"].values()),
        )
        faults += [f"robot_sim: {f}" for f in sim["faults"]]
    else:
        faults.append("robot_sim wrote no summary")
    bad = {n: rc for n, rc in record.get("exit_codes", {}).items() if rc not in (0, None)}
    faults += [f"{n} exited {rc}" for n, rc in bad.items() if not any(n in f for f in faults)]
    out["faults"] = faults
    return out


def format_record(r: dict, k: float) -> str:
    """One line per episode."""
    tg = f"t_g {r['t_g_lab_s']:.2f} lab s = {r['t_g_steps']} steps" if r["gathered"] else "not gathered"
    faults = f"; faults: {'; '.join(r['faults'])}" if r["faults"] else ""
    return f"seed {r['seed']}: {tg} (k {k:g}), contacts {r['contacts']}{faults}"


def launch(args: argparse.Namespace, domain: int) -> int:
    params = twin_params(args)
    check_scenario_args(args.herders, args.targets, args.obstacles, params)
    stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    name = f"{stamp}_{args.herders}h{args.targets}t_c{args.obstacles}_s{args.seed}"
    out = Path(args.out) if args.out else repo_root() / "runs" / "twin" / name
    out.mkdir(parents=True, exist_ok=True)
    env = {**os.environ, **dds_env(repo_root()), "ROS_DOMAIN_ID": str(domain)}
    env.pop("ROS_LOCALHOST_ONLY", None)
    k = params.time_scale
    print(
        f"{PROG}: {args.episodes} episode(s) of {args.herders}H-{args.targets}T C={args.obstacles} from seed "
        f"{args.seed}, {args.kinematics} robots, {args.scale:g} m/a.u., k {k:g}, r {params.herder_radius:g} a.u., "
        f"latency "
        f"{args.latency_ms:g} ms, drops {args.drop_rate:g}; domain {domain}; out {out}",
        flush=True,
    )
    records = []
    with open(out / "episodes.jsonl", "w") as f:
        for e in range(args.episodes):
            print(f"{PROG}: episode {e} (seed {args.seed + e}) starting", flush=True)
            r = run_episode(args, params, e, out, env, domain)
            records.append(r)
            f.write(json.dumps(r) + "\n")
            f.flush()
            print(f"{PROG}: {format_record(r, k)}", flush=True)
    ok = [r["gathered"] and r["contacts"] == 0 and not r["faults"] for r in records]
    gathered = [r for r in records if r["gathered"]]
    mean = sum(r["t_g_lab_s"] for r in gathered) / len(gathered) if gathered else float("nan")
    print(
        f"{PROG}: {len(gathered)}/{len(records)} gathered (mean t_g {mean:.2f} lab s), "
        f"{sum(1 for r in records if r['contacts'])} with contacts, "
        f"{sum(1 for r in records if r['faults'])} with faults",
        flush=True,
    )
    return 0 if all(ok) else 1


def _interrupt(signum, frame) -> None:
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    # SIGINT and SIGTERM stop every process of the episode (also where a shell started this in the
    # background with SIGINT ignored; the children then get the default disposition back).
    signal.signal(signal.SIGINT, _interrupt)
    signal.signal(signal.SIGTERM, _interrupt)
    if shutil.which("ros2") is None:
        print(f"{PROG}: error: no 'ros2' on PATH: source scripts/env.sh", file=sys.stderr)
        return 2
    try:
        if args.domain_id is not None:
            return launch(args, args.domain_id)
        with reserve_domain_id() as domain:
            return launch(args, domain)
    except (TwinError, ParamsError, ScenarioError) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr, flush=True)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
