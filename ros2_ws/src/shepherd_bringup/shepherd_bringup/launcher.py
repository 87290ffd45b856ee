"""The main job (`scripts/run_main`, `ros2 run shepherd_bringup run_episode`): a whole shepherding run.

Starts, on its own ROS_DOMAIN_ID (reserved with domain_coordinator unless --domain-id is given;
discovery on localhost, Fast DDS over UDPv4), each as `ros2 run ...` in its own process group:
the recorder (unless --no-record), N herder processes and the world; prints chi over time from
/swarm/status; when the world is done, waits for the recorder to close the bag, stops the
herders, prints the final metrics (the world's metrics JSONL) and runs the offline analysis
(plots next to the bag). Output directory (--out, default recordings/<UTC time>_<N>h<M>t_c<C>_s<seed>):
bag/ (MCAP + metadata.yaml), metrics.jsonl, logs/<process>.log, the analysis PNGs and analysis.json,
and an animation of each episode (episode_<e>.gif, .mp4 where ffmpeg is installed; --no-animate skips it).

Ctrl-C / SIGTERM: the world and herders get SIGINT, then SIGTERM and SIGKILL after --grace
seconds; the recorder is stopped last with SIGINT, so the bag is closed and readable.
Herders: ``--herders-per-process K`` herders per process (``python -m shepherd_herder.herders``:
one node, one state subscription, one batched decision, one /swarm/commands message per state),
1 for one ``ros2 run shepherd_herder herder`` per herder; default one process per CPU core.
DDS: the fleet profile ``ros2_ws/src/shepherd_sim/dds/localhost_fleet.xml`` (localhost, up to 120
participants per domain; ``SHEPHERD_DDS_PROFILE`` names another).
Exit: 0 when every episode ran and the recording and analysis succeeded, 1 when a process
failed, a herder process exited early, a herder never joined or two herders shared an id
(lockstep), 2 on bad arguments, 130/143 when interrupted.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

import rclpy
from domain_coordinator import domain_id as reserve_domain_id
from rclpy.signals import SignalHandlerOptions
from shepherd_msgs.msg import EpisodeStatus

from shepherd_bag.recorder_node import run_info_arg
from shepherd_core import registry
from shepherd_core.evaluation.eval_args import add_guard_args, add_lab_args, lab_overrides
from shepherd_core.params import ParamsError, load_params, write_params
from shepherd_core.paths import default_model_path, repo_root
from shepherd_core.scenario import ScenarioError, check_scenario_args
from shepherd_sim import topics

PROG = "run_main"
DDS_PROFILE = Path("ros2_ws/src/shepherd_sim/dds/localhost_fleet.xml")  # relative to the repository root
MAX_DOMAIN_ID = 101  # the profile's 120 participant indices stay below the ephemeral ports up to here


def dds_env(root: Path) -> dict[str, str]:
    """Environment of every process: discovery on this host with the fleet profile (up to 120
    participants per domain; LOCALHOST would stop at 32, see the profile's comment), UDPv4 only.
    ``SHEPHERD_DDS_PROFILE`` in the environment names another Fast DDS profile file to use instead."""
    return {
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "SYSTEM_DEFAULT",
        "FASTRTPS_DEFAULT_PROFILES_FILE": os.environ.get("SHEPHERD_DDS_PROFILE") or str(root / DDS_PROFILE),
        "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4",
        "PYTHONUNBUFFERED": "1",
    }


def herder_groups(num_herders: int, per_process: int) -> list[range]:
    """Herder ids 0..N-1 split into consecutive groups of ``per_process`` (0: one group per CPU core)."""
    if per_process <= 0:
        per_process = math.ceil(num_herders / (os.cpu_count() or 1))
    return [range(i, min(i + per_process, num_herders)) for i in range(0, num_herders, per_process)]


def parse_args(argv: list[str]) -> argparse.Namespace:
    ap = argparse.ArgumentParser(
        prog=PROG, description="Run a shepherding episode over ROS 2: world, N herders, recording, analysis."
    )
    ap.add_argument("--herders", type=int, default=10, help="number of herders N (default 10)")
    ap.add_argument("--targets", type=int, default=100, help="number of targets M (default 100)")
    ap.add_argument("--obstacles", type=int, default=3, help="number of obstacles C (default 3)")
    ap.add_argument("--seed", type=int, default=0, help="seed of episode 0; episode e uses seed+e (default 0)")
    ap.add_argument("--episodes", type=int, default=1, help="number of episodes (default 1)")
    ap.add_argument("--mode", choices=("lockstep", "realtime"), default="lockstep")
    ap.add_argument(
        "--controller",
        choices=registry.controller_names(),
        default="policy",
        help="herder controller (default: the trained policy)",
    )
    ap.add_argument("--model", default=None, help="TorchScript policy (default <repo>/models/driving_policy.pt)")
    ap.add_argument(
        "--max-steps",
        type=int,
        default=None,
        help="episode step limit (default: episode_steps_multi of the params file)",
    )
    ap.add_argument(
        "--hold-s",
        type=float,
        default=0.0,
        help="s of simulated time each episode runs past t_g, with the hold metrics (default 0: ends at t_g)",
    )
    ap.add_argument("--params-file", default=None, help="shepherd.yaml to use (default: the packaged one)")
    ap.add_argument(
        "--herder-model",
        choices=("holonomic", "unicycle"),
        default=None,
        help="herder kinematics (default: the params file's, holonomic); unicycle: (v, omega) herders, "
        "cmd_vel with linear.x and angular.z",
    )
    ap.add_argument("--omega-max", type=float, default=None, help="unicycle turn-rate limit, rad/s (default 2.84)")
    add_lab_args(ap)
    add_guard_args(ap)
    ap.add_argument("--out", default=None, help="output directory (default recordings/<time>_...)")
    ap.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID (default: reserve a free one)")
    ap.add_argument(
        "--idle-behavior",
        choices=registry.idle_rule_names(),
        default=None,
        help="idle rule of the herders (default: config/herding.yaml's, search; goal_rim: the paper's)",
    )
    ap.add_argument(
        "--sensing-radius",
        type=float,
        default=None,
        help="the herders' target sensing radius xi, a.u. (default: unlimited); the herder parameter sensing_radius",
    )
    ap.add_argument("--herding-file", default=None, help="the herders' idle-rule settings (default: herding.yaml)")
    ap.add_argument("--no-record", action="store_true", help="do not record a bag (and skip the analysis)")
    ap.add_argument("--no-analyze", action="store_true", help="skip the offline analysis and plots")
    ap.add_argument(
        "--no-animate", action="store_true", help="skip the episode animations (episode_<e>.gif/.mp4) of the analysis"
    )
    ap.add_argument(
        "--executor",
        choices=("events", "single"),
        default="events",
        help="rclpy executor of the world and herders (default events)",
    )
    ap.add_argument(
        "--startup-timeout", type=float, default=120.0, help="s to wait for the herders to come up (default 120)"
    )
    ap.add_argument(
        "--grace", type=float, default=5.0, help="s between SIGINT, SIGTERM and SIGKILL when stopping (default 5)"
    )
    ap.add_argument(
        "--progress-every", type=float, default=2.0, help="s of wall time between progress lines (default 2)"
    )
    ap.add_argument(
        "--herders-per-process",
        type=int,
        default=0,
        metavar="K",
        help="herders per process: 1 = one `ros2 run shepherd_herder herder` per herder (deployment form, "
        "each answering on its cmd_vel), K > 1 = `python -m shepherd_herder.herders` processes of K herders "
        "each (one parse and one batched decision per state, all answers in one /swarm/commands message); "
        "0 (default) = N / CPU cores, one process per core",
    )
    args = ap.parse_args(argv)
    if args.max_steps is not None and args.max_steps < 1:
        ap.error("--max-steps must be >= 1")
    if not (math.isfinite(args.hold_s) and args.hold_s >= 0):
        ap.error("--hold-s must be a finite number of seconds >= 0")
    if args.herders_per_process < 0:
        ap.error("--herders-per-process must be >= 0")
    if args.domain_id is not None and not 0 <= args.domain_id <= MAX_DOMAIN_ID:
        ap.error(
            f"--domain-id must be in 0..{MAX_DOMAIN_ID} (the discovery ports of higher ids "
            "reach the ephemeral port range)"
        )
    return args


def model_sha256(model: Path) -> str:
    """The sha256 from the policy's sidecar (the herders verify it against the file)."""
    try:
        return json.loads(model.with_suffix(".json").read_text())["sha256"]
    except (OSError, ValueError, KeyError):
        raise LaunchError(
            f"policy sidecar {model.with_suffix('.json')} missing or unreadable (export writes it next to {model.name})"
        ) from None


class LaunchError(RuntimeError):
    """A launch precondition failed (one-line message)."""


class Proc:
    """One child `ros2 run` process, its log file and its stopping."""

    def __init__(self, name: str, cmd: list[str], env: dict, log_dir: Path, stdin_pipe: bool = False) -> None:
        self.name = name
        self.log_path = log_dir / f"{name}.log"
        self.log = open(self.log_path, "wb")
        # Own session: a terminal Ctrl-C reaches only the launcher, which stops children in order.
        stdin = subprocess.PIPE if stdin_pipe else subprocess.DEVNULL
        self.popen = subprocess.Popen(
            cmd, env=env, stdout=self.log, stderr=subprocess.STDOUT, stdin=stdin, start_new_session=True
        )

    def poll(self) -> int | None:
        return self.popen.poll()

    def tail(self, lines: int = 5) -> str:
        self.log.flush()
        text = self.log_path.read_text(errors="replace").strip().splitlines()
        return "\n".join(f"    {line}" for line in text[-lines:] if "RTPS_TRANSPORT_SHM" not in line)

    def signal(self, sig: int) -> None:
        if self.popen.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                self.popen.send_signal(sig)


def stop(procs: list[Proc], grace: float) -> list[str]:
    """SIGINT every process, then SIGTERM after ``grace`` s, then SIGKILL (to the process group).

    Each process runs in a session (and process group) of its own, so whatever is still in that
    group once its leader exited (a node whose ``ros2 run`` died before it) is killed too: nothing
    of a run outlives it. Returns the names of the processes that left such a member behind."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        for p in procs:
            p.signal(sig)
        end = time.monotonic() + grace
        while time.monotonic() < end and any(p.poll() is None for p in procs):
            time.sleep(0.05)
    left = []
    for p in procs:
        if p.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(p.popen.pid, signal.SIGKILL)
            p.popen.wait()
            continue
        try:
            os.killpg(p.popen.pid, signal.SIGKILL)
        except ProcessLookupError:
            continue  # the group is empty: the usual case
        left.append(p.name)
    return left


def ros_params(**kv) -> list[str]:
    out = []
    for k, v in kv.items():
        if v is None:
            continue
        out += ["-p", f"{k}:={str(v).lower() if isinstance(v, bool) else v}"]
    return out


def format_metrics(record: dict) -> str:
    if record.get("aborted"):
        return (
            f"episode {record['episode']} seed {record['seed']}: aborted at step {record['steps']}: {record['aborted']}"
        )
    tg = record.get("gathering_time")
    tg_text = (
        f"t_g = {tg:.2f} s ({record['gathering_step']} steps)"
        if tg is not None and math.isfinite(tg)
        else "not gathered"
    )
    return (
        f"episode {record['episode']} seed {record['seed']}: success={record['success']} {tg_text}, final "
        f"chi={record['final_chi']:.3f}, "
        f"mean path length={record['mean_path_length']:.1f} a.u., steps={record['steps']}, "
        f"{record.get('steps_per_s') or 0:.0f} steps/s ({record.get('realtime_factor') or 0:.2f}x real time)"
        + (
            f"; hold {record['hold_s']:g} s: min chi {record['hold_min_chi']:.3f}, mean chi "
            f"{record['hold_mean_chi']:.4f}, chi >= 0.99 on {100 * record['hold_fraction_ge_0_99']:.1f}% of its "
            f"steps, {record['escaped']} escaped"
            if record.get("hold_steps")
            else ""
        )
    )


class Progress:
    """Prints chi over time from /swarm/status, at most every ``every`` s, and every done status."""

    def __init__(self, node, every: float) -> None:
        self.every = every
        self.last = -math.inf
        self.done = 0
        node.create_subscription(EpisodeStatus, topics.STATUS, self.on_status, topics.stream_qos())

    def on_status(self, msg) -> None:
        now = time.monotonic()
        if msg.done:
            self.done += 1
            tg = f"gathered at t_g = {msg.gathering_time:.2f} s" if msg.success else "time limit reached"
            print(
                f"[episode {msg.episode} seed {msg.seed}] done at step {msg.step}: chi = {msg.chi:.3f}, {tg}, mean "
                f"path length {msg.mean_path_length:.1f} a.u.",
                flush=True,
            )
        elif now - self.last >= self.every:
            print(f"[episode {msg.episode}] step {msg.step:6d}  t = {msg.t:7.2f} s  chi = {msg.chi:.3f}", flush=True)
        else:
            return
        self.last = now


def physics_overrides(args: argparse.Namespace) -> dict:
    """The shepherd.yaml values the command line sets (--herder-model, --omega-max, the lab flags)."""
    keys = {"herder_model": args.herder_model, "omega_max": args.omega_max}
    return {**{k: v for k, v in keys.items() if v is not None}, **lab_overrides(args)}


def launch(args: argparse.Namespace, domain: int) -> int:
    root = repo_root()
    params = load_params(args.params_file, **physics_overrides(args))  # ParamsError -> caller
    check_scenario_args(
        args.herders, args.targets, args.obstacles, params, args.seed, args.episodes
    )  # ScenarioError -> caller
    max_steps = args.max_steps or params.episode_steps_multi
    model = Path(args.model) if args.model else None
    if args.controller == "policy":
        if model is None:
            model = default_model_path()
        if not model.is_file():
            raise LaunchError(
                f"policy file not found: {model} (export one with scripts/export_policy, pass "
                "--model, or use --controller vortex)"
            )
    stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    out = (
        Path(args.out)
        if args.out
        else root / "recordings" / f"{stamp}_{args.herders}h{args.targets}t_c{args.obstacles}_s{args.seed}"
    )
    bag_dir, metrics_path, log_dir = out / "bag", out / "metrics.jsonl", out / "logs"
    if bag_dir.exists() and any(bag_dir.iterdir()):
        raise LaunchError(f"output {bag_dir} already holds a recording: pass another --out")
    log_dir.mkdir(parents=True, exist_ok=True)
    if physics_overrides(args):  # every process reads one file: the overrides go into a copy of it
        args.params_file = str(out / "params.yaml")
        write_params(params, args.params_file)
    metrics_path.unlink(missing_ok=True)

    dds = dds_env(root)
    env = {**os.environ, **dds, "ROS_DOMAIN_ID": str(domain)}
    env.pop("ROS_LOCALHOST_ONLY", None)
    os.environ.update({k: env[k] for k in ("ROS_DOMAIN_ID", *dds)})
    record = not args.no_record
    sha = model_sha256(model) if model else None
    run_info = {
        "seed": args.seed,
        "episodes": args.episodes,
        "num_herders": args.herders,
        "num_targets": args.targets,
        "num_obstacles": args.obstacles,
        "mode": args.mode,
        "max_steps": max_steps,
        "hold_s": args.hold_s,
        "controller": args.controller,
        "model_path": str(model) if model else None,
        "model_sha256": sha,
        "params": params.as_dict(),
        "started_utc": stamp,
    }
    (out / "run.json").write_text(json.dumps(run_info, indent=2) + "\n")
    print(
        f"{PROG}: {args.herders} herders ({args.controller}{', sha256 ' + sha[:12] if sha else ''}), {args.targets} "
        f"targets, {args.obstacles} obstacles, "
        f"{args.mode}, {args.episodes} episode(s) from seed {args.seed}, max {max_steps} steps; "
        f"ROS_DOMAIN_ID={domain}; output {out}",
        flush=True,
    )

    stop_signal: list[int] = []
    rclpy.init(args=["launcher"], signal_handler_options=SignalHandlerOptions.NO)
    previous = {
        s: signal.signal(s, lambda signum, _f: stop_signal.append(signum)) for s in (signal.SIGINT, signal.SIGTERM)
    }
    node = None
    recorder = world = None
    herders: list[Proc] = []
    failed: list[str] = []
    try:
        node = rclpy.create_node("run_main")
        _ = Progress(node, args.progress_every)
        pfile = ros_params(params_file=args.params_file)

        def spin_for(seconds: float, until=lambda: False) -> None:
            end = time.monotonic() + seconds
            while not stop_signal and time.monotonic() < end and not until():
                rclpy.spin_once(node, timeout_sec=0.05)

        if record:
            recorder = Proc(
                "recorder",
                [
                    "ros2",
                    "run",
                    "shepherd_bag",
                    "recorder",
                    "--ros-args",
                    *ros_params(output_dir=bag_dir, num_herders=args.herders, episodes=args.episodes),
                    "-p",
                    run_info_arg(run_info),
                    *pfile,
                ],
                env,
                log_dir,
            )
            spin_for(
                args.startup_timeout, lambda: node.count_subscribers(topics.STATE) > 0 or recorder.poll() is not None
            )
            if recorder.poll() is not None or node.count_subscribers(topics.STATE) == 0:
                raise LaunchError(f"the recorder did not start (log {recorder.log_path}):\n{recorder.tail()}")
        herder_params = ros_params(
            model_path=model,
            executor=args.executor,
            realtime=args.mode == "realtime",
            **({} if args.params_file is None else {"params_file": args.params_file}),
            **({} if args.idle_behavior is None else {"idle_behavior": args.idle_behavior}),
            **({} if args.collision_guard is None else {"collision_guard": args.collision_guard}),
            **({} if args.sensing_radius is None else {"sensing_radius": float(args.sensing_radius)}),
            **({} if args.herding_file is None else {"herding_file": str(Path(args.herding_file).resolve())}),
        )
        # unicycle herders stand for robots: each answers on its own cmd_vel (linear.x, angular.z), the form a
        # diff-drive base takes, instead of one /swarm/commands message per process
        group = ["-p", f"group_commands:={'false' if params.unicycle else 'true'}"]
        for ids in herder_groups(args.herders, args.herders_per_process):
            if len(ids) == 1:
                name, cmd = f"herder_{ids[0]}", ["ros2", "run", "shepherd_herder", "herder", "--id", str(ids[0])]
            else:
                name, cmd = (
                    f"herders_{ids[0]}-{ids[-1]}",
                    [sys.executable, "-m", "shepherd_herder.herders", "--ids", f"{ids[0]}-{ids[-1]}"],
                )
            extra = group if len(ids) > 1 else []
            herders.append(
                Proc(name, [*cmd, "--controller", args.controller, "--ros-args", *herder_params, *extra], env, log_dir)
            )
        world = Proc(
            "world",
            [
                "ros2",
                "run",
                "shepherd_sim",
                "world",
                "--ros-args",
                *ros_params(
                    num_herders=args.herders,
                    num_targets=args.targets,
                    num_obstacles=args.obstacles,
                    seed=args.seed,
                    episodes=args.episodes,
                    mode=args.mode,
                    max_steps=max_steps,
                    hold_s=float(args.hold_s),
                    startup_timeout_s=args.startup_timeout,
                    extra_state_subscribers=int(record),
                    metrics_path=metrics_path,
                    executor=args.executor,
                ),
                *pfile,
            ],
            env,
            log_dir,
        )
        reported_dead: set[str] = set()
        while not stop_signal and world.poll() is None:
            spin_for(0.5)
            for h in herders:
                if h.poll() is not None and h.name not in reported_dead:
                    reported_dead.add(h.name)
                    print(
                        f"{PROG}: warning: {h.name} exited with code {h.poll()} (the world "
                        f"marks it inactive):\n{h.tail(3)}",
                        file=sys.stderr,
                        flush=True,
                    )
            if len(reported_dead) == len(herders) and herders:
                break
        if reported_dead and not stop_signal:
            failed.append(
                "herder processes exited before the world was done: "
                f"{', '.join(sorted(reported_dead))} (logs in {log_dir})"
            )
        if stop_signal:
            print(f"{PROG}: {signal.Signals(stop_signal[0]).name}: stopping the world and the herders", flush=True)
        elif world.poll() not in (0, None):
            failed.append(f"world exited with code {world.poll()}:\n{world.tail()}")
        stop([world, *herders] if (stop_signal or failed) else [world], args.grace)
        if stop_signal:
            codes = " ".join(str(h.poll()) for h in herders)
            print(
                f"{PROG}: world and herders stopped (exit codes: world {world.poll()}, herders "
                f"{codes}); stopping the recorder last",
                flush=True,
            )
        if recorder is not None:
            if not stop_signal and not failed:
                spin_for(30.0, lambda: recorder.poll() is not None)  # it exits after the last done status
            stop([recorder], 3 * args.grace)
            if stop_signal:
                print(f"{PROG}: recorder stopped (exit code {recorder.poll()}): bag closed", flush=True)
            if not stop_signal and not failed and recorder.poll() != 0:
                failed.append(f"recorder exited with code {recorder.poll()}:\n{recorder.tail()}")
        stop(herders, args.grace)
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        procs = [p for p in (recorder, world, *herders) if p is not None]
        stop(procs, args.grace)
        for p in procs:
            p.log.close()
        for s, handler in previous.items():
            signal.signal(s, handler)

    records = [json.loads(line) for line in metrics_path.read_text().splitlines()] if metrics_path.is_file() else []
    if records:
        print(f"{PROG}: final metrics ({metrics_path}):", flush=True)
        for r in records:
            print("  " + format_metrics(r), flush=True)
    if record and bag_dir.exists():
        print(f"{PROG}: recording: {bag_dir}", flush=True)
    if stop_signal:
        print(f"{PROG}: interrupted after {len(records)} of {args.episodes} episode(s); logs in {log_dir}", flush=True)
        return 128 + stop_signal[0]
    failed += fleet_failures(records, args.mode)
    if failed:
        for f in failed:
            print(f"{PROG}: error: {f}", file=sys.stderr, flush=True)
        return 1
    if len(records) != args.episodes:
        print(
            f"{PROG}: error: the world logged {len(records)} of {args.episodes} episodes (log {world.log_path})",
            file=sys.stderr,
            flush=True,
        )
        return 1
    if record and not args.no_analyze:
        return analyze(bag_dir, out, metrics_path, not args.no_animate)
    return 0


def fleet_failures(records: list[dict], mode: str) -> list[str]:
    """Failures the world recorded in metrics.jsonl: herders that never joined, duplicate herder
    ids (a failure in lockstep, a warning in realtime), an aborted episode."""
    out = []
    never = sorted({i for r in records for i in r.get("never_joined", [])})
    if never:
        out.append(f"herders never joined the world: {never}")
    dup = sorted({int(i) for r in records for i in r.get("duplicate_ids", {})})
    if dup and mode == "lockstep":
        out.append(f"duplicate herder ids (two publishers on one cmd_vel topic): {dup}")
    elif dup:
        print(
            f"{PROG}: warning: duplicate herder ids (two publishers on one cmd_vel topic): {dup}",
            file=sys.stderr,
            flush=True,
        )
    out += [f"episode {r['episode']} aborted: {r['aborted']}" for r in records if r.get("aborted")]
    return out


def analyze(bag_dir: Path, out: Path, metrics_path: Path, animate: bool = True) -> int:
    """Run the offline analysis (plots, analysis.json, with ``animate`` the episode animations) on the bag; its exit
    code."""
    cmd = [str(bag_dir), "--out", str(out), "--metrics", str(metrics_path)] + (["--animate"] if animate else [])
    print(f"{PROG}: analysis: python -m shepherd_bag.analyze {' '.join(cmd)}", flush=True)
    rc = subprocess.call([sys.executable, "-m", "shepherd_bag.analyze", *cmd])
    pngs = sorted(p.name for p in out.glob("*.png"))
    if pngs:
        print(f"{PROG}: plots in {out}: {', '.join(pngs)}", flush=True)
    for movie in sorted([*out.glob("episode_*.gif"), *out.glob("episode_*.mp4")]):
        print(f"{PROG}: animation: {movie}", flush=True)
    if rc != 0:
        print(f"{PROG}: error: the analysis exited with code {rc}", file=sys.stderr, flush=True)
    return 0 if rc == 0 else 1


def main(argv: list[str] | None = None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    if shutil.which("ros2") is None:
        print(f"{PROG}: error: no 'ros2' on PATH: source scripts/env.sh (or run scripts/run_main)", file=sys.stderr)
        return 2
    try:
        if args.domain_id is not None:
            return launch(args, args.domain_id)
        with reserve_domain_id() as domain:
            return launch(args, domain)
    except (LaunchError, ParamsError, ScenarioError) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr, flush=True)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
