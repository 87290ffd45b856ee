"""`ros2 run shepherd_bag recorder`: record every topic of the shepherd stack into a rosbag2 MCAP bag.

Topics (shepherd_sim.topics): /swarm/state, /swarm/obstacles (latched), /swarm/status,
/swarm/herders, /swarm/targets, /swarm/markers, /clock and /herder_<i>/cmd_vel for
i < num_herders. Every subscription is raw (``raw=True``): the CDR bytes go to the bag as
received, with no decode/re-encode; only the small EpisodeStatus messages are also decoded, to
know when the run is over. Subscriptions use the contract's QoS (reliable, depth 1000; latched
for obstacles), created before the world starts so no step is missed. A topic's channel is
registered at its first message with the QoS its publishers offer (graph introspection), as
``ros2 bag record`` stores them.

Parameters:
  output_dir       bag directory to create (must not exist or be empty); default
                   ``shepherd_<UTC time>`` in the working directory
  num_herders      herders whose cmd_vel topics are recorded (ids 0..num_herders-1), default 10
  episodes         stop after the done=true status of this many episodes (0: only on a signal)
  run_info_json    JSON object stored verbatim in the bag's ``shepherd_run`` MCAP metadata record
                   (seed, model sha256, N/M/C, mode, ...); a ``params`` member (shepherd.yaml keys)
                   is what analyze uses; without it the recorder stores the ``params_file`` values
                   (on the command line: recorder_node.run_info_arg(info) quotes it for -p)
  params_file      shepherd.yaml to record when run_info_json has no ``params`` (empty: packaged)
  compression      MCAP chunk compression: zstd (default), lz4 or none
  drain_timeout_s  after the last done status, wait at most this long for the states still in
                   flight (the count of recorded states must reach sum over episodes of steps+1)
  linger_s         then keep recording this long for trailing messages (commands, views)
  executor         events (rclpy.experimental.EventsExecutor, default) or single

Exit: 0 once the requested episodes are recorded with every state (count = sum over episodes
of final step + 1, from the done statuses), 1 if states are missing (the reader fell more than
the QoS depth behind), 128+signal on SIGINT/SIGTERM; the bag is closed properly in every case
(MCAP summary, metadata.yaml). 2 on bad parameters.
"""
from __future__ import annotations

import dataclasses
import importlib
import json
import signal
import sys
import time
from datetime import datetime, timezone

import rclpy
from rclpy.serialization import deserialize_message
from rclpy.signals import SignalHandlerOptions
from shepherd_msgs.msg import EpisodeStatus

from shepherd_bag.bag import RUN_METADATA, BagError, BagWriter, qos_profile
from shepherd_core.params import ParamsError, load_params
from shepherd_sim import topics
from shepherd_sim.ros_common import NodeConfigError, declare, fail, make_executor, shutdown

PROG = "recorder"
RECORDING_METADATA = "shepherd_recording"  # counts written at close (states, episodes, interrupted)


@dataclasses.dataclass
class RecorderConfig:
    """The recorder's parameters (times in s of wall time)."""

    output_dir: str = ""
    num_herders: int = 10
    episodes: int = 1
    run_info_json: str = "{}"
    params_file: str = ""
    compression: str = "zstd"
    drain_timeout_s: float = 2.0
    linger_s: float = 0.3
    executor: str = "events"


def contract_topics(num_herders: int) -> list[tuple[str, str, bool]]:
    """(topic, type 'pkg/msg/Type', latched) for every topic the recorder subscribes to."""
    out = [
        (topics.STATE, "shepherd_msgs/msg/SwarmState", False),
        (topics.OBSTACLES, "shepherd_msgs/msg/ObstacleSet", True),
        (topics.STATUS, "shepherd_msgs/msg/EpisodeStatus", False),
        (topics.HERDER_POSES, "geometry_msgs/msg/PoseArray", False),
        (topics.TARGET_POSES, "geometry_msgs/msg/PoseArray", False),
        (topics.MARKERS, "visualization_msgs/msg/MarkerArray", False),
        (topics.CLOCK, "rosgraph_msgs/msg/Clock", False),
    ]
    out += [(topics.herder_cmd_topic(i), "geometry_msgs/msg/TwistStamped", False) for i in range(num_herders)]
    return out


def message_class(type_name: str):
    """The rclpy message class of ``pkg/msg/Type``."""
    pkg, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


def offered_profile(qos) -> dict:
    """An rclpy QoSProfile (as the graph reports a publisher's) in the bag's v9 form."""
    return qos_profile(
        history=qos.history.name.lower(), depth=qos.depth, reliability=qos.reliability.name.lower(),
        durability=qos.durability.name.lower(), liveliness=qos.liveliness.name.lower(),
        deadline_ns=qos.deadline.nanoseconds, lifespan_ns=qos.lifespan.nanoseconds,
        lease_ns=qos.liveliness_lease_duration.nanoseconds,
    ) | {"avoid_ros_namespace_conventions": bool(qos.avoid_ros_namespace_conventions)}


def run_info_arg(info: dict) -> str:
    """``run_info_json:=...`` for ``--ros-args -p``: the JSON as a YAML single-quoted string (a bare
    JSON object would be parsed by rcl as a YAML mapping, not a string)."""
    return "run_info_json:='" + json.dumps(info, sort_keys=True).replace("'", "''") + "'"


def parse_run_info(text: str) -> dict:
    """The run_info_json parameter as a dict, or NodeConfigError."""
    try:
        info = json.loads(text or "{}")
    except json.JSONDecodeError as exc:
        raise NodeConfigError(f"parameter 'run_info_json' is not valid JSON ({exc})") from None
    if not isinstance(info, dict):
        raise NodeConfigError("parameter 'run_info_json' must be a JSON object")
    return info


def run_metadata(cfg: RecorderConfig, info: dict) -> dict[str, str]:
    """The ``shepherd_run`` record: run_info verbatim, its scalar members, params, recorder knobs."""
    if "params" not in info:
        info = {**info, "params": load_params(cfg.params_file or None).as_dict()}
    record = {k: str(v) for k, v in info.items() if isinstance(v, (str, int, float, bool))}
    record.update({
        "run_info_json": json.dumps(info, sort_keys=True),
        "params_json": json.dumps(info["params"], sort_keys=True),
        "recorder_num_herders": str(cfg.num_herders),
        "recorder_episodes": str(cfg.episodes),
        "recorded_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
    })
    return record


class Recorder:
    """Raw subscriptions -> BagWriter; knows when the last episode has been recorded."""

    def __init__(self, node, writer: BagWriter, cfg: RecorderConfig) -> None:
        self.node, self.writer, self.cfg = node, writer, cfg
        self._decode_status = lambda data: deserialize_message(data, EpisodeStatus)
        self.channels: dict[str, int] = {}
        self.states = 0
        self.episodes_done = 0
        self.expected_states = 0  # sum over finished episodes of (final step + 1)
        self.all_done_at: float | None = None
        self.subs = []
        for topic, type_name, latched in contract_topics(cfg.num_herders):
            qos = topics.latched_qos() if latched else topics.stream_qos()
            self.subs.append(node.create_subscription(message_class(type_name), topic, self._callback(topic, type_name, qos), qos, raw=True))

    def _register(self, topic: str, type_name: str, qos) -> int:
        infos = self.node.get_publishers_info_by_topic(topic)
        profiles = [offered_profile(i.qos_profile) for i in infos] or [offered_profile(qos)]
        hashes = {str(i.topic_type_hash) for i in infos if i.topic_type_hash.version > 0}
        cid = self.writer.add_topic(topic, type_name, profiles, type_hash=hashes.pop() if len(hashes) == 1 else "")
        self.channels[topic] = cid
        return cid

    def _callback(self, topic: str, type_name: str, qos):
        is_state, is_status = topic == topics.STATE, topic == topics.STATUS

        def callback(data: bytes) -> None:
            # Log time = receive time (as ros2 bag record). No MessageInfo argument: the
            # EventsExecutor of rclpy 7.1.6 fails on such callbacks, and it receives ~8x more
            # messages/s than the default executor here (bench/recorder_executor.py).
            now = time.time_ns()
            cid = self.channels.get(topic)
            if cid is None:
                cid = self._register(topic, type_name, qos)
            self.writer.write(cid, now, data)
            if is_state:
                self.states += 1
            elif is_status:
                self._on_status(self._decode_status(data))

        return callback

    def _on_status(self, msg) -> None:
        if not msg.done:
            return
        self.episodes_done += 1
        self.expected_states += int(msg.step) + 1
        self.node.get_logger().info(f"episode {msg.episode} done at step {msg.step} (chi={msg.chi:.3f}); recorded {self.states} states")
        if self.cfg.episodes and self.episodes_done >= self.cfg.episodes and self.all_done_at is None:
            self.all_done_at = time.monotonic()

    def finished(self) -> bool:
        """True once the last episode's states have arrived (or the drain timeout passed) and linger_s is over."""
        if self.all_done_at is None:
            return False
        now = time.monotonic()
        if self.states < self.expected_states and now - self.all_done_at < self.cfg.drain_timeout_s:
            return False
        if not hasattr(self, "_drained_at"):
            self._drained_at = now
        return now - self._drained_at >= self.cfg.linger_s

    def summary(self, interrupted: str) -> dict[str, str]:
        return {"states": str(self.states), "expected_states": str(self.expected_states),
                "episodes_done": str(self.episodes_done), "interrupted": interrupted,
                "messages": str(self.writer.message_count())}


def declare_config(node) -> RecorderConfig:
    values = {f.name: declare(node, f.name, f.default, f"recorder: {f.name}") for f in dataclasses.fields(RecorderConfig)}
    cfg = RecorderConfig(**values)
    if cfg.num_herders < 0 or cfg.episodes < 0:
        raise NodeConfigError("parameters 'num_herders' and 'episodes' must be >= 0")
    if cfg.drain_timeout_s < 0 or cfg.linger_s < 0:
        raise NodeConfigError("parameters 'drain_timeout_s' and 'linger_s' must be >= 0")
    if not cfg.output_dir:
        cfg.output_dir = "shepherd_" + datetime.now(timezone.utc).strftime("%Y%m%d_%H%M%S")
    return cfg


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv if argv is None else argv
    # Own signal handling: a flag checked between callbacks, so a Ctrl-C never interrupts a write
    # halfway and the bag is always closed (summary + metadata.yaml).
    received: list[int] = []
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, _frame: received.append(signum))
    node = writer = recorder = None
    try:
        node = rclpy.create_node(PROG)
        cfg = declare_config(node)
        info = parse_run_info(cfg.run_info_json)
        meta = run_metadata(cfg, info)
        writer = BagWriter(cfg.output_dir, compression=cfg.compression)
        writer.add_metadata(RUN_METADATA, meta)
        recorder = Recorder(node, writer, cfg)
        executor = make_executor(cfg.executor)
        executor.add_node(node)
        node.get_logger().info(f"recording {len(recorder.subs)} topics to {writer.bag_dir} (episodes={cfg.episodes or 'until signal'})")
        while not received and not recorder.finished():
            executor.spin_once(timeout_sec=0.05)
        code = 128 + received[0] if received else 0
        if not received and recorder.states != recorder.expected_states:
            node.get_logger().error(f"recorded {recorder.states} SwarmStates, the world published {recorder.expected_states}: steps are missing")
            code = 1
    except (NodeConfigError, ParamsError, BagError) as exc:
        return fail(PROG, str(exc))
    finally:
        if writer is not None:
            if recorder is not None:
                writer.add_metadata(RECORDING_METADATA, recorder.summary(signal.Signals(received[0]).name if received else ""))
            writer.close()
            print(f"{PROG}: wrote {writer.bag_dir} ({writer.message_count()} messages, "
                  f"{writer.message_count(topics.STATE)} states)", flush=True)
        shutdown(node)
    return code


if __name__ == "__main__":
    sys.exit(main())
