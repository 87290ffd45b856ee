"""`ros2 run shepherd_sim robot_sim`: a twin of the lab, robots and motion capture, that only sees cmd_vel.

It knows nothing of the stack's state. It integrates every robot of the lab layout (``layout_file``,
:mod:`shepherd_sim.lab_layout`), herders and targets, from the commands on ``herder_cmd_topic`` /
``target_cmd_topic`` (default ``/herder_{id}/cmd_vel``, ``/target_{id}/cmd_vel``;
geometry_msgs/TwistStamped, m/s and rad/s of lab time, read best effort keep last 5) with the
physics of :mod:`shepherd_sim.twin_physics`: ``<kind>_kinematics`` ``omni`` (linear.x, linear.y per
axis) or ``unicycle`` (linear.x = v, angular.z = omega), per-kind limits ``<kind>_v_max`` (m/s),
``<kind>_omega_max`` (rad/s), ``<kind>_accel_max`` (m/s^2), ``<kind>_alpha_max`` (rad/s^2) and body
radius ``<kind>_radius_m`` (m), with kind herder or target. Commands beyond the limits are clamped
(counted). A base keeps its last command until ``command_timeout_s`` s pass without one (the way a
robot base times out), then stops at its acceleration limits (counted, logged once per timeout).

Initial poses: the core's episode ``seed`` with the layout's N, M and C (the evaluator's, see
:mod:`shepherd_sim.twin_scenario`), in metres; the layout's obstacles must be that seed's. The core
samples centres: a body that overlaps another or an obstacle there is placed just clear of it, as a
lab would place the robot (logged, ``start_moved_m`` in the summary).

Motion capture: every robot's pose as geometry_msgs/PoseStamped on ``herder_topic`` / ``target_topic``
(default ``/herder_{id}/pose``, ``/target_{id}/pose``; best effort, keep last 5, the layout's frame) at
``rate_hz``, with Gaussian noise ``noise_m`` (m per axis) and ``noise_yaw`` (rad), ``header.stamp`` the
capture time (ROS clock), published ``latency_s`` after capture (to within one physics period), each
pose dropped with probability ``drop_rate``; all noise from ``noise_seed``. Physics at ``physics_hz``
(substeps of at most 1 / physics_hz s of the steady clock, so a late tick is integrated, not lost).

``require_commands`` (all | herders | none): the robots that must command at least once. Faults:
a robot of that set never commanded, a NaN or infinite command (that robot is stopped). At exit
(SIGINT/SIGTERM) it writes ``summary_path`` (JSON: contacts per pair kind, minimum gaps, per robot path
m, commands, clamped commands, timeouts, poses published and dropped, the faults) and exits 0, or 1 with
one line naming the fault. Bad parameter or layout: one line, exit 2.

``trace_path`` (empty: none): at exit, a CSV with one row per pose capture: ``t_s`` (the steady
clock, s; the same clock as ``time.monotonic()`` in every process of the host), then per robot
``<name>_speed`` (its linear speed, m/s) and ``<name>_cmd`` (the largest magnitude of its newest
received command's two components, m/s or rad/s; 0 is a zero command). scripts/twin's drills read it.
"""

from __future__ import annotations

import collections
import dataclasses
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
import rclpy
from geometry_msgs.msg import PoseStamped, TwistStamped
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import qos_profile_sensor_data

from shepherd_core.params import ParamsError, load_params
from shepherd_sim.lab_layout import LabLayoutError, load_lab_layout
from shepherd_sim.pose_messages import pose_stamped_cdr
from shepherd_sim.ros_common import NodeConfigError, declare, fail, first_line, shutdown, spin_while, steady_clock
from shepherd_sim.twin_physics import HERDER, KINEMATICS, Limits, TwinPhysics
from shepherd_sim.twin_scenario import twin_episode

PROG = "robot_sim"
REQUIRE = ("all", "herders", "none")
KINDS = ("herder", "target")


@dataclasses.dataclass
class TwinConfig:
    """robot_sim's parameters (module doc; m, s, rad)."""

    layout_file: str = ""
    params_file: str = ""
    seed: int = 0
    herder_kinematics: str = "unicycle"
    target_kinematics: str = "unicycle"
    herder_v_max: float = 0.22
    herder_omega_max: float = 2.84
    herder_accel_max: float = 1.0
    herder_alpha_max: float = 10.0
    herder_radius_m: float = 0.09
    target_v_max: float = 0.22
    target_omega_max: float = 2.84
    target_accel_max: float = 1.0
    target_alpha_max: float = 10.0
    target_radius_m: float = 0.09
    command_timeout_s: float = 0.5
    herder_cmd_topic: str = "/herder_{id}/cmd_vel"
    target_cmd_topic: str = "/target_{id}/cmd_vel"
    herder_topic: str = "/herder_{id}/pose"
    target_topic: str = "/target_{id}/pose"
    rate_hz: float = 100.0
    physics_hz: float = 200.0
    noise_m: float = 0.0
    noise_yaw: float = 0.0
    latency_s: float = 0.0
    drop_rate: float = 0.0
    noise_seed: int = 1
    require_commands: str = "all"
    summary_path: str = ""
    trace_path: str = ""
    log_every_s: float = 5.0

    def limits(self, kind: str) -> Limits:
        """The base of ``kind`` (herder | target)."""
        g = lambda f: getattr(self, f"{kind}_{f}")  # noqa: E731
        return Limits(g("v_max"), g("omega_max"), g("accel_max"), g("alpha_max"), g("radius_m"))

    def check(self) -> None:
        """NodeConfigError (one line) on a bad value."""
        if not self.layout_file:
            raise NodeConfigError("parameter 'layout_file' is required: the lab layout YAML (scripts/twin writes one)")
        for kind in KINDS:
            k = getattr(self, f"{kind}_kinematics")
            if k not in KINEMATICS:
                raise NodeConfigError(
                    f"parameter '{kind}_kinematics' must be one of {', '.join(KINEMATICS)}, got {k!r}"
                )
        if self.require_commands not in REQUIRE:
            raise NodeConfigError(f"parameter 'require_commands' must be one of {', '.join(REQUIRE)}")
        for kind in KINDS:
            try:
                self.limits(kind).check(kind)
            except ValueError as exc:
                raise NodeConfigError(f"parameter {exc}") from None
        for name in ("command_timeout_s", "rate_hz", "physics_hz", "log_every_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise NodeConfigError(f"parameter '{name}' must be a positive number, got {v}")
        for name in ("noise_m", "noise_yaw", "latency_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise NodeConfigError(f"parameter '{name}' must be a number >= 0, got {v}")
        if not 0.0 <= self.drop_rate < 1.0:
            raise NodeConfigError(f"parameter 'drop_rate' must be in [0, 1), got {self.drop_rate}")
        for name in ("herder_cmd_topic", "target_cmd_topic", "herder_topic", "target_topic"):
            if "{id}" not in getattr(self, name):
                raise NodeConfigError(f"parameter '{name}' must be a topic with '{{id}}' in it")


def declare_twin_params(node) -> TwinConfig:
    """Declare every parameter on ``node`` (read-only) and return the checked config."""
    values = {
        f.name: declare(node, f.name, f.default, f"robot_sim: {f.name}", read_only=True)
        for f in dataclasses.fields(TwinConfig)
    }
    cfg = TwinConfig(**values)
    cfg.check()
    return cfg


class RobotSim:
    """The twin on ``node``: command subscriptions, one physics timer, the capture queue."""

    def __init__(self, node, cfg: TwinConfig) -> None:
        self.node, self.cfg, self.log = node, cfg, node.get_logger()
        params = load_params(cfg.params_file or None)
        self.layout = layout = load_lab_layout(cfg.layout_file, params)
        ep = twin_episode(cfg.seed, layout, params)
        self.ids = {"herder": [int(i) for i in layout.herder_ids], "target": [int(j) for j in layout.target_ids]}
        n = len(self.ids["herder"])
        self.physics = TwinPhysics(
            (cfg.herder_kinematics, cfg.target_kinematics),
            (cfg.limits("herder"), cfg.limits("target")),
            np.concatenate((ep.herders_m, ep.targets_m)),
            np.concatenate((ep.herder_yaw, ep.target_yaw)),
            n,
            params,
            layout.goal_m,
            layout.scale,
            ep.obstacle_centers,
            ep.obstacle_yaw,
        )
        self.names = [f"herder {i}" for i in self.ids["herder"]] + [f"target {j}" for j in self.ids["target"]]
        count = len(self.names)
        self.commands = np.zeros(count, dtype=np.int64)
        self.clamped = np.zeros(count, dtype=np.int64)
        self.timeouts = np.zeros(count, dtype=np.int64)
        self.bad = np.zeros(count, dtype=np.int64)  # NaN / infinite commands
        self.published = np.zeros(count, dtype=np.int64)
        self.dropped = np.zeros(count, dtype=np.int64)
        self.last_cmd = np.full(count, -math.inf)  # monotonic s of each robot's newest command
        self.timed_out = np.zeros(count, dtype=bool)
        self.received = np.zeros(count)  # largest magnitude of each robot's newest command
        self.trace: list[np.ndarray] = []  # rows of trace_path (module doc)
        self.rng = np.random.default_rng(cfg.noise_seed)
        self.queue: collections.deque = collections.deque()  # (due monotonic s, robot index, CDR bytes)
        qos = qos_profile_sensor_data
        rows = [(kind, k, i) for kind in KINDS for k, i in enumerate(self.ids[kind])]
        self.pose_pubs = [
            node.create_publisher(PoseStamped, getattr(cfg, f"{kind}_topic").format(id=i), qos) for kind, _, i in rows
        ]
        for r, (kind, _, i) in enumerate(rows):
            topic = getattr(cfg, f"{kind}_cmd_topic").format(id=i)
            node.create_subscription(TwistStamped, topic, self._command_callback(r), qos)
        self.period = 1.0 / cfg.physics_hz
        self.capture_period = 1.0 / cfg.rate_hz
        self.last = self.next_capture = self.last_log = time.monotonic()
        self.max_gap_s = 0.0
        node.create_timer(self.period, self._tick, clock=steady_clock())
        lim = cfg.limits("herder"), cfg.limits("target")
        self.log.info(
            f"twin of {layout.source}, seed {cfg.seed}: {n} herders ({cfg.herder_kinematics}) and {count - n} "
            f"targets ({cfg.target_kinematics}) (herders v_max {lim[0].v_max:g} m/s, r {lim[0].radius:g} m; "
            f"targets v_max {lim[1].v_max:g} m/s, r {lim[1].radius:g} m), command timeout "
            f"{cfg.command_timeout_s:g} s; poses at {cfg.rate_hz:g} Hz, noise "
            f"{cfg.noise_m:g} m / {cfg.noise_yaw:g} rad, latency {cfg.latency_s:g} s, drops {cfg.drop_rate:g}"
        )
        for r in np.flatnonzero(self.physics.start_moved > 0):
            self.log.warning(
                f"{self.names[r]}: its body overlapped another or an obstacle at the start: placed "
                f"{self.physics.start_moved[r] * 1e3:.1f} mm away"
            )

    def _command_callback(self, r: int):
        unicycle = not self.physics.omni[r]

        def callback(msg: TwistStamped) -> None:
            a = msg.twist.linear.x
            b = msg.twist.angular.z if unicycle else msg.twist.linear.y
            now = time.monotonic()
            if not (math.isfinite(a) and math.isfinite(b)):
                self.bad[r] += 1
                self.physics.stop(r)
                if self.bad[r] == 1:
                    self.log.error(f"{self.names[r]}: a non-finite command ({a}, {b}): stopped, a fault")
                return
            self.commands[r] += 1
            self.last_cmd[r] = now
            self.received[r] = max(abs(a), abs(b))
            if self.timed_out[r]:
                self.timed_out[r] = False
                self.log.info(f"{self.names[r]}: commands again")
            self.clamped[r] += self.physics.command(r, a, b)

        return callback

    def _tick(self) -> None:
        now = time.monotonic()
        gap = now - self.last
        self.max_gap_s = max(self.max_gap_s, gap)
        steps = max(1, math.ceil(gap / self.period - 1e-9))
        for _ in range(steps):
            self.physics.step(gap / steps)
        self.last = now
        late = (now - self.last_cmd > self.cfg.command_timeout_s) & np.isfinite(self.last_cmd) & ~self.timed_out
        for r in np.flatnonzero(late):
            self.timed_out[r] = True
            self.timeouts[r] += 1
            self.physics.stop(r)
            self.log.warning(
                f"{self.names[r]}: no command for {self.cfg.command_timeout_s:g} s: base timeout, stopping"
            )
        if now >= self.next_capture:
            self.next_capture = max(self.next_capture + self.capture_period, now)
            self._capture(now)
            if self.cfg.trace_path:
                self.trace.append(np.concatenate(([now], self.physics.speed(), self.received)))
        while self.queue and self.queue[0][0] <= now:
            _, r, data = self.queue.popleft()
            self.pose_pubs[r].publish(data)
            self.published[r] += 1
        if now - self.last_log >= self.cfg.log_every_s:
            self.last_log = now
            self.log.info(
                f"contacts {self.physics.contacts()}, commands {int(self.commands.sum())}, timeouts "
                f"{int(self.timeouts.sum())}, poses {int(self.published.sum())} ({int(self.dropped.sum())} dropped)"
            )

    def _capture(self, now: float) -> None:
        stamp = self.node.get_clock().now().nanoseconds
        p = self.physics
        count = len(p.pos)
        xy = p.pos + self.rng.normal(0.0, 1.0, (count, 2)) * self.cfg.noise_m
        yaw = p.yaw + self.rng.normal(0.0, 1.0, count) * self.cfg.noise_yaw
        drop = self.rng.random(count) < self.cfg.drop_rate
        for r in range(count):
            if drop[r]:
                self.dropped[r] += 1
                continue
            data = pose_stamped_cdr(stamp, self.layout.frame, xy[r, 0], xy[r, 1], yaw[r])
            if self.cfg.latency_s > 0:
                self.queue.append((now + self.cfg.latency_s, r, data))
            else:
                self.pose_pubs[r].publish(data)
                self.published[r] += 1

    def faults(self) -> list[str]:
        """One phrase per fault: robots that must command and never did, non-finite commands."""
        out = []
        must = {"all": np.ones(len(self.names), bool), "herders": self.physics.kind == HERDER}
        need = must.get(self.cfg.require_commands, np.zeros(len(self.names), bool))
        silent = [self.names[r] for r in np.flatnonzero(need & (self.commands == 0))]
        if silent:
            out.append(f"no command ever from {', '.join(silent)}")
        bad = [self.names[r] for r in np.flatnonzero(self.bad)]
        if bad:
            out.append(f"non-finite commands from {', '.join(bad)}")
        return out

    def summary(self) -> dict:
        """The run's counts, JSON-ready (module doc)."""
        per = lambda a: dict(zip(self.names, np.asarray(a).tolist()))  # noqa: E731
        return {
            **self.physics.report(),
            "kinematics": {"herder": self.cfg.herder_kinematics, "target": self.cfg.target_kinematics},
            "seed": self.cfg.seed,
            "path_m": per(self.physics.path),
            "commands": per(self.commands),
            "clamped_commands": per(self.clamped),
            "timeouts": per(self.timeouts),
            "nonfinite_commands": per(self.bad),
            "poses_published": per(self.published),
            "poses_dropped": per(self.dropped),
            "max_tick_gap_s": self.max_gap_s,
            "final_pose_m": per(np.column_stack((self.physics.pos, self.physics.yaw))),
            "faults": self.faults(),
        }

    def write_summary(self) -> None:
        if self.cfg.summary_path:
            Path(self.cfg.summary_path).write_text(json.dumps(self.summary(), indent=1))
        if self.cfg.trace_path:
            names = [n.replace(" ", "_") for n in self.names]
            header = ",".join(["t_s"] + [f"{n}_speed" for n in names] + [f"{n}_cmd" for n in names])
            rows = np.array(self.trace) if self.trace else np.zeros((0, 1 + 2 * len(names)))
            np.savetxt(
                self.cfg.trace_path,
                rows,
                delimiter=",",
                header=header,
                comments="",
                fmt=["%.4f"] + ["%.5g"] * (2 * len(names)),
            )


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv if argv is None else argv
    try:
        rclpy.init(args=argv)
    except Exception as exc:  # malformed --ros-args
        return fail(PROG, f"invalid ROS arguments: {first_line(exc)}")
    node = sim = None
    try:
        node = rclpy.create_node(PROG)
        try:
            sim = RobotSim(node, declare_twin_params(node))
        except (ParamsError, LabLayoutError, NodeConfigError, ValueError) as exc:
            return fail(PROG, str(exc))
        except Exception as exc:  # rclpy parameter exceptions (a read-only or badly typed override)
            return fail(PROG, first_line(exc))
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        try:
            spin_while(executor, period_s=0.01)
        except Exception:
            if rclpy.ok():
                raise  # a signal's shutdown makes a publish in flight fail: that is the stop, not a fault
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if sim is not None:
            sim.write_summary()
            print(
                f"{PROG}: stopped, contacts {sim.physics.contacts()}, path {sim.physics.path.sum():.2f} m", flush=True
            )
        shutdown(node)
    faults = sim.faults() if sim is not None else []
    return fail(PROG, "; ".join(faults), 1) if faults else 0


if __name__ == "__main__":
    sys.exit(main())
