"""`ros2 run shepherd_sim pose_bridge`: the SwarmState that herders read, built from a real lab's poses.

In a lab the world node is replaced by the robots and a motion-capture system (or odometry). This
node subscribes to one pose topic per agent of the lab layout (``layout_file``, see
:mod:`shepherd_sim.lab_layout`), converts metres to a.u. at the boundary and publishes, at a fixed
rate, what the world publishes: ``/swarm/state`` (shepherd_msgs/SwarmState, stream QoS) and the
latched ``/swarm/obstacles`` (shepherd_msgs/ObstacleSet, stamped like the first state, as herders
expect at step 0). Herders run unchanged against it (``realtime:=true``).

Inputs: ``geometry_msgs/PoseStamped`` (``pose_type: pose``) or ``nav_msgs/Odometry`` (``odometry``)
on ``herder_topic`` / ``target_topic`` with ``{id}`` replaced by each id (default ``/herder_{id}/pose``,
``/target_{id}/pose``), read best effort, keep last 5 (ROS's sensor-data profile, the way mocap
drivers publish; a best-effort reader also matches reliable writers). Poses must carry the layout's
``frame``; others are rejected (counted, logged once per agent). herder_yaw and target_yaw are the
poses' yaws; target_ids are the layout's target ids (the target driver's ``/target_<id>/cmd_vel``).

Staleness and startup (rules in :mod:`shepherd_sim.pose_tracking`): a pose older than
``stale_after_s`` makes its agent stale: a stale herder is ``herder_active`` false, a stale target
keeps its last position (counted in chi) and is ``target_active`` false. Nothing is published until
every target was seen once; after ``startup_timeout_s`` without that: one line naming the missing
targets, exit 2.

Time: with ``stamp_source: header`` (the default) a pose's age is this node's ROS clock minus its
header stamp. That assumes the stamp is the capture time and the mocap host's clock agrees with
this one to well under ``stale_after_s`` (chrony, PTP). A clock skew shows as the median of
arrival - stamp over the newest poses: below ``-max_clock_skew_s`` (stamps in the future; such a
stamp counts as the arrival time) or above ``stale_after_s`` (every pose arrives stale) it gives
one warning naming the offset. ``stamp_source: arrival`` judges every pose by its arrival time
instead (unsynced clocks; the pipeline's latency is then not seen).

Each state: stamp = the ROS clock (made strictly increasing), step = 0, 1, 2, ... (episode 0),
t = seconds since the first state, chi from the core (:func:`shepherd_core.metrics.chi`). Parameters
(all read-only): layout_file, params_file, pose_type, herder_topic, target_topic, stale_after_s,
startup_timeout_s, rate_hz (default 1 / (k dt): the world's lab step at the time scale k =
``time_scale`` of params_file; t is lab seconds, the herders divide by k), log_every_s,
summary_path (JSON of the counts written at exit, ``faults`` included), executor, stamp_source
(header | arrival), max_clock_skew_s. Bad parameter or layout: one line, exit 2. Stopped by
SIGINT/SIGTERM: exit 0, or 1 with one line when the run had a fault (herders never seen, a clock
skew).
"""

from __future__ import annotations

import dataclasses
import json
import math
import struct
import sys
import time

import numpy as np
import rclpy
from geometry_msgs.msg import PoseStamped
from rclpy.executors import ExternalShutdownException
from rclpy.qos import qos_profile_sensor_data
from shepherd_msgs.msg import ObstacleSet, SwarmState

from shepherd_core.metrics import chi as chi_of
from shepherd_core.params import Params, ParamsError, load_params
from shepherd_core.time_scale import lab_time
from shepherd_sim import conversions, topics
from shepherd_sim.lab_layout import LabLayout, LabLayoutError, load_lab_layout
from shepherd_sim.pose_messages import POSE_TYPES, pose_reader
from shepherd_sim.pose_tracking import PoseTracker, PublishPacer
from shepherd_sim.ros_common import (
    NodeConfigError,
    declare,
    fail,
    first_line,
    make_executor,
    shutdown,
    spin_while,
    steady_clock,
)

PROG = "pose_bridge"
STAMP_SOURCES = ("header", "arrival")


def pose_qos():
    """Best effort, volatile, keep last 5: ROS's sensor-data profile, the mocap drivers' (per-agent poses)."""
    return qos_profile_sensor_data


@dataclasses.dataclass
class BridgeConfig:
    """The bridge's parameters (times in s)."""

    layout_file: str = ""
    params_file: str = ""
    pose_type: str = "pose"
    herder_topic: str = "/herder_{id}/pose"
    target_topic: str = "/target_{id}/pose"
    stale_after_s: float = 0.3
    startup_timeout_s: float = 30.0
    rate_hz: float = 0.0  # declared with default 1 / (time_scale * dt): one lab step
    log_every_s: float = 5.0
    summary_path: str = ""
    executor: str = "events"
    stamp_source: str = "header"  # header | arrival: what a pose's age is measured from
    max_clock_skew_s: float = 0.05  # stamps further in the future than this: the clock-skew warning


def validate_bridge(cfg: BridgeConfig) -> None:
    """NodeConfigError (one line) on a bad parameter."""
    if not cfg.layout_file:
        raise NodeConfigError("parameter 'layout_file' is required: the lab layout YAML (see config/lab_example.yaml)")
    if cfg.pose_type not in POSE_TYPES:
        raise NodeConfigError(f"parameter 'pose_type' must be one of {', '.join(POSE_TYPES)}, got {cfg.pose_type!r}")
    for name in ("herder_topic", "target_topic"):
        pattern = getattr(cfg, name)
        try:
            ok = "{id}" in pattern and pattern.format(id=0) != pattern.format(id=1)
        except (KeyError, IndexError, ValueError):
            ok = False
        if not ok:
            raise NodeConfigError(f"parameter '{name}' must be a topic with '{{id}}' in it, got {pattern!r}")
    if cfg.stamp_source not in STAMP_SOURCES:
        raise NodeConfigError(
            f"parameter 'stamp_source' must be one of {', '.join(STAMP_SOURCES)}, got {cfg.stamp_source!r}"
        )
    for name in ("stale_after_s", "startup_timeout_s", "rate_hz", "log_every_s", "max_clock_skew_s"):
        v = getattr(cfg, name)
        if not (math.isfinite(v) and v > 0):
            raise NodeConfigError(f"parameter '{name}' must be a positive number, got {v}")


def declare_bridge_params(node) -> tuple[Params, LabLayout, BridgeConfig]:
    """Declare every parameter on ``node`` (read-only) and return the physics, the layout and the knobs."""
    params_file = declare(node, "params_file", "", "physics (empty: packaged shepherd.yaml)", read_only=True)
    params = load_params(params_file or None)
    values = {"params_file": params_file}
    for f in dataclasses.fields(BridgeConfig):
        if f.name != "params_file":
            default = 1.0 / lab_time(params.dt, params.time_scale) if f.name == "rate_hz" else f.default
            values[f.name] = declare(node, f.name, default, f"pose bridge: {f.name}", read_only=True)
    cfg = BridgeConfig(**values)
    validate_bridge(cfg)
    return params, load_lab_layout(cfg.layout_file, params), cfg


def message_type(pose_type: str):
    """The ROS message class of ``pose_type``; NodeConfigError if its package is not installed."""
    if pose_type == "pose":
        return PoseStamped
    try:
        from nav_msgs.msg import Odometry
    except ImportError:
        raise NodeConfigError(
            "pose_type 'odometry' needs nav_msgs (ros-jazzy-nav-msgs), which is not installed"
        ) from None
    return Odometry


class PoseBridge:
    """Poses in, SwarmState and ObstacleSet out, at ``rate_hz``."""

    def __init__(self, node, params: Params, layout: LabLayout, cfg: BridgeConfig) -> None:
        self.node, self.params, self.layout, self.cfg = node, params, layout, cfg
        self.log = node.get_logger()
        self.tracker = PoseTracker(layout, cfg.stale_after_s, cfg.stamp_source, cfg.max_clock_skew_s)
        self.unreadable = {kind: np.zeros(len(a.ids), dtype=np.int64) for kind, a in self.tracker.agents.items()}
        self.read = pose_reader(cfg.pose_type)
        self.error: str | None = None  # fatal (exit 2), e.g. the startup timeout
        self.step = -1  # index of the last published state (-1: none yet)
        self.first_ns = self.last_ns = 0
        self.chi = float("nan")
        self.inactive_steps = 0  # herder-states with herder_active false
        self.pub_state = node.create_publisher(SwarmState, topics.STATE, topics.stream_qos())
        self.pub_obstacles = node.create_publisher(ObstacleSet, topics.OBSTACLES, topics.latched_qos())
        msg_type = message_type(cfg.pose_type)
        self.subs = [
            node.create_subscription(
                msg_type, pattern.format(id=int(i)), self._pose_callback(kind, k), pose_qos(), raw=True
            )
            for kind, pattern, ids in (
                ("herder", cfg.herder_topic, layout.herder_ids),
                ("target", cfg.target_topic, layout.target_ids),
            )
            for k, i in enumerate(ids)
        ]
        self.clock = steady_clock()
        self.ros_clock = node.get_clock()
        self.sim_time = self.ros_clock.ros_time_is_active
        self.started_wall = time.monotonic()
        self.last_log = self.started_wall
        self.pacer = PublishPacer(1.0 / cfg.rate_hz)
        node.create_timer(1.0 / cfg.rate_hz, self._maybe_tick, clock=self.clock)
        self.log.info(layout.describe(params))
        self.log.info(
            f"reading {cfg.pose_type} on {cfg.herder_topic} / {cfg.target_topic}; publishing {topics.STATE} at "
            f"{cfg.rate_hz:g} Hz once all {len(layout.target_ids)} targets are seen (waiting up to "
            f"{cfg.startup_timeout_s:g} s); stale after {cfg.stale_after_s:g} s of "
            + ("header stamp age" if cfg.stamp_source == "header" else "arrival age")
        )

    def _pose_callback(self, kind: str, index: int):
        def callback(data: bytes) -> None:
            try:
                pose = self.read(data)
            except (ValueError, IndexError, struct.error) as exc:  # a truncated or foreign buffer: never fatal
                warning = self._unreadable(kind, index, exc)
            else:
                warning = self.tracker.on_pose(kind, index, pose, self._now_ns())
            if warning is not None:
                self.log.warning(warning)
            self._maybe_tick()

        return callback

    def _unreadable(self, kind: str, index: int, exc: Exception) -> str | None:
        """Count an unreadable pose message; the warning for the first one of each agent."""
        counts = self.unreadable[kind]
        counts[index] += 1
        if counts[index] > 1:
            return None
        agent = self.tracker.agents[kind].ids[index]
        return f"{kind} {agent}: unreadable pose message dropped ({first_line(exc)}; counted, logged once per agent)"

    def _now_ns(self) -> int:
        """The node's ROS clock, ns: the system clock unless sim time is active (time.time_ns() is the
        same reading as rcl's system time, at a tenth of the cost of clock.now() in the per-pose path;
        whether sim time is active is looked up once per state)."""
        return self.ros_clock.now().nanoseconds if self.sim_time else time.time_ns()

    def _maybe_tick(self) -> None:
        """Publish if a state is due (asked by the timer and by every pose: see PublishPacer)."""
        if self.pacer.due(time.monotonic()):
            self._tick()

    def _tick(self) -> None:
        if self.error is not None:
            return
        self.sim_time = self.ros_clock.ros_time_is_active
        now_ns = self._now_ns()
        if self.step < 0 and not self._ready(now_ns):
            return
        stamp = max(now_ns, self.last_ns + 1)  # strictly increasing even if the ROS clock is not
        snap = self.tracker.snapshot(stamp)
        for kind, i in snap.became_stale:
            what = "herder_active false" if kind == "herder" else "kept at its last position, target_active false"
            self.log.warning(f"{kind} {i}: no pose for {self.cfg.stale_after_s:g} s: stale, {what}")
        for kind, i in snap.became_fresh:
            if self.step >= 0:
                self.log.info(f"{kind} {i}: poses fresh again" + (": active" if kind == "herder" else ""))
        self.step += 1
        if self.step == 0:
            self.first_ns = stamp
            centers, yaw = self.layout.obstacle_centers, self.layout.obstacle_yaw
            self.pub_obstacles.publish(conversions.obstacle_set_msg(stamp, centers, yaw, self.params))
        self.last_ns = stamp
        self.chi = float(chi_of(snap.targets[None], self.params.goal_radius)[0])
        self.inactive_steps += int((~snap.herder_active).sum())
        state = conversions.SwarmArrays(
            stamp_ns=stamp,
            episode=0,
            step=self.step,
            t=(stamp - self.first_ns) * 1e-9,
            herder_ids=self.layout.herder_ids,
            herder_active=snap.herder_active,
            herders=snap.herders,
            targets=snap.targets,
            chi=self.chi,
            herder_yaw=snap.herder_yaw,
            target_yaw=snap.target_yaw,
            target_ids=self.layout.target_ids,
            target_active=snap.target_active,
        )
        self.pub_state.publish(conversions.swarm_state_cdr(state))
        wall = time.monotonic()
        if wall - self.last_log >= self.cfg.log_every_s:
            self.last_log = wall
            active = int(snap.herder_active.sum())
            stale_targets = int(self.tracker.agents["target"].stale.sum())
            self.log.info(
                f"step {self.step}: chi={self.chi:.3f}, {active}/{len(snap.herder_active)} herders active, "
                f"{stale_targets} stale targets, pose age p50 {self.tracker.age_ms()['p50']:.1f} ms"
            )

    def _ready(self, now_ns: int) -> bool:
        """Before the first state: True once every target was seen; logs who is missing, fails at the timeout."""
        missing = self.tracker.missing_targets()
        if not missing.size:
            h = self.tracker.agents["herder"]
            unseen = f"; herders without a pose yet (inactive): {_ids_text(h.ids[~h.seen])}" if not h.seen.all() else ""
            self.log.info(f"every target seen: publishing {topics.STATE}{unseen}")
            return True
        wall = time.monotonic()
        waited = wall - self.started_wall
        if waited >= self.cfg.startup_timeout_s:
            self.error = (
                f"no pose within {self.cfg.startup_timeout_s:g} s from {missing.size} of "
                f"{len(self.layout.target_ids)} targets {_ids_text(missing)} on {self.cfg.target_topic} "
                f"({self.cfg.pose_type}, frame '{self.layout.frame}')"
            )
        elif wall - self.last_log >= min(2.0, self.cfg.log_every_s):
            self.last_log = wall
            self.log.info(f"waiting for the first pose of targets {_ids_text(missing)} ({waited:.0f} s)")
        return False

    def summary(self) -> dict:
        """The run's counts (JSON-ready): states, chi, per-agent pose counts, pose ages."""
        h, t = self.tracker.agents["herder"], self.tracker.agents["target"]
        return {
            "states": self.step + 1,
            "first_stamp_ns": self.first_ns,
            "last_stamp_ns": self.last_ns,
            "chi": self.chi,
            "inactive_herder_states": self.inactive_steps,
            "missed_periods": self.pacer.missed,
            "herders": h.counts(),
            "targets": t.counts(),
            "unreadable": {kind: int(c.sum()) for kind, c in self.unreadable.items()},
            "never_seen": {"herders": h.ids[~h.seen].tolist(), "targets": t.ids[~t.seen].tolist()},
            "pose_age_ms": self.tracker.age_ms(),
            "clock_offset_ms": None if (m := self.tracker.skew.median_ns()) is None else m * 1e-6,
            "faults": self.faults(),
        }

    def faults(self) -> list[str]:
        """What went wrong in the run (one line each): herders never seen, a clock skew."""
        h = self.tracker.agents["herder"]
        out = [f"herders never seen (inactive all along): {_ids_text(h.ids[~h.seen])}"] if not h.seen.all() else []
        if self.tracker.skew.warned:
            out.append(f"clock skew: arrival - stamp median {self.tracker.skew.median_ns() * 1e-9:+.3f} s")
        return out

    def write_summary(self) -> None:
        if self.cfg.summary_path:
            with open(self.cfg.summary_path, "w") as f:
                json.dump(self.summary(), f, indent=1)


def _ids_text(ids: np.ndarray, most: int = 20) -> str:
    shown = ids[:most].tolist()
    return str(shown) if ids.size <= most else f"{str(shown)[:-1]}, ... ({ids.size} in all)]"


def stopped_code(bridge: PoseBridge | None) -> int:
    """The exit code of a bridge stopped by a signal: 0, or 1 after one line naming the run's faults."""
    faults = bridge.faults() if bridge is not None and bridge.step >= 0 else []
    return fail(PROG, "; ".join(faults), 1) if faults else 0


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv if argv is None else argv
    try:
        rclpy.init(args=argv)
    except Exception as exc:  # malformed --ros-args / --params-file
        return fail(PROG, f"invalid ROS arguments: {first_line(exc)}")
    node = bridge = None
    try:
        node = rclpy.create_node(PROG)
        try:
            params, layout, cfg = declare_bridge_params(node)
            executor = make_executor(cfg.executor)
            bridge = PoseBridge(node, params, layout, cfg)
        except (ParamsError, LabLayoutError, NodeConfigError) as exc:
            return fail(PROG, str(exc))
        except Exception as exc:  # rclpy parameter exceptions (a read-only or badly typed override)
            return fail(PROG, first_line(exc))
        executor.add_node(node)
        spin_while(executor, lambda: bridge.error is None)
        if bridge.error is not None:
            return fail(PROG, bridge.error)
        return stopped_code(bridge)
    except (KeyboardInterrupt, ExternalShutdownException):
        return stopped_code(bridge)
    finally:
        if bridge is not None:
            bridge.write_summary()
            line = f"stopped after {bridge.step + 1} states, chi={bridge.chi:.3f}"
            if rclpy.ok():
                node.get_logger().info(line)
            else:  # a signal already shut the context down (rosout is gone)
                print(f"{PROG}: {line}", flush=True)
        shutdown(node)


if __name__ == "__main__":
    sys.exit(main())
