"""`ros2 run shepherd_bag recorder`: record every topic of the shepherd stack into a rosbag2 MCAP bag.

Topics (shepherd_sim.topics): /swarm/state, /swarm/obstacles (latched), /swarm/status,
/swarm/herders, /swarm/targets, /swarm/markers, /clock, /swarm/commands (the herder processes'
answers, one message per process and state), /swarm/herder_groups (latched) and /herder_<i>/cmd_vel
for i < num_herders. Every subscription is raw (``raw=True``): the CDR bytes go to the bag as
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
  flush_interval_s end the MCAP chunk and flush the file at least this often (default 1 s; 0: only
                   per 1 MiB chunk): after a SIGKILL every flushed chunk is readable (scripts/recover)
  drain_timeout_s  after the last done status, wait at most this long for the states still in
                   flight (the count of recorded states must reach sum over episodes of steps+1)
  linger_s         then keep recording this long for trailing messages (commands, views)
  executor         events (rclpy.experimental.EventsExecutor, default) or single

One bag per world: a world restarted while the recorder runs starts its stamps at 0 again; the
recorder then closes the old world's bag (its ``shepherd_recording`` record says ``ended_by: new
world``) and records the new world into ``<output_dir>_world2`` (then ``_world3``, ...) in the
same run folder, so two worlds are never merged and the counts below are per world.

Exit: 0 once the requested episodes are recorded with every state (count = sum over episodes
of final step + 1, from the done statuses), 1 if states are missing (the reader fell more than
the QoS depth behind) or an earlier world was replaced mid-run, 128+signal on SIGINT/SIGTERM; the
bag is closed properly in every case (MCAP summary, metadata.yaml). 2 on bad parameters.
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import signal
import struct
import sys
import time
from datetime import datetime, timezone

import rclpy
from rclpy.serialization import deserialize_message
from rclpy.signals import SignalHandlerOptions
from shepherd_msgs.msg import EpisodeStatus

from shepherd_bag.bag import RECORDING_METADATA, RUN_METADATA, BagError, BagWriter
from shepherd_bag.schemas import qos_profile
from shepherd_core.params import ParamsError, load_params
from shepherd_sim import topics
from shepherd_sim.ros_common import NodeConfigError, declare, fail, make_executor, shutdown

PROG = "recorder"


@dataclasses.dataclass
class RecorderConfig:
    """The recorder's parameters (times in s of wall time)."""

    output_dir: str = ""
    num_herders: int = 10
    episodes: int = 1
    run_info_json: str = "{}"
    params_file: str = ""
    compression: str = "zstd"
    flush_interval_s: float = 1.0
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
        (topics.COMMANDS, "shepherd_msgs/msg/HerderCommands", False),
        (topics.HERDER_GROUPS, "shepherd_msgs/msg/HerderGroup", True),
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
        history=qos.history.name.lower(),
        depth=qos.depth,
        reliability=qos.reliability.name.lower(),
        durability=qos.durability.name.lower(),
        liveliness=qos.liveliness.name.lower(),
        deadline_ns=qos.deadline.nanoseconds,
        lifespan_ns=qos.lifespan.nanoseconds,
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
    record.update(
        {
            "run_info_json": json.dumps(info, sort_keys=True),
            "params_json": json.dumps(info["params"], sort_keys=True),
            "recorder_num_herders": str(cfg.num_herders),
            "recorder_episodes": str(cfg.episodes),
            "recorded_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        }
    )
    return record


def stamp_of(data: bytes) -> int | None:
    """header.stamp (or Clock.clock) in ns of a raw CDR message whose first field is a Time, or None.

    CDR: 4-byte encapsulation header (byte 1: 0 big endian, 1 little endian), then int32 sec, uint32 nanosec.
    """
    if len(data) < 12 or data[1] not in (0, 1):
        return None
    sec, nsec = struct.unpack_from("<iI" if data[1] == 1 else ">iI", data, 4)
    return sec * 1_000_000_000 + nsec


@dataclasses.dataclass
class WorldBag:
    """One bag: the messages of one world (a world's stamps only grow; a new world starts again at 0)."""

    writer: BagWriter
    index: int  # 1 for the first world seen, 2 for the next, ...
    channels: dict[str, int] = dataclasses.field(default_factory=dict)
    states: int = 0
    episodes_done: int = 0
    expected_states: int = 0  # sum over finished episodes of (final step + 1)
    last_stamp: dict[str, int] = dataclasses.field(default_factory=dict)  # per world topic
    last_state: tuple[int, int] | None = None  # (episode, step) of the newest state, from its status

    def summary(self, interrupted: str, ended_by: str) -> dict[str, str]:
        return {
            "states": str(self.states),
            "expected_states": str(self.expected_states),
            "episodes_done": str(self.episodes_done),
            "interrupted": interrupted,
            "ended_by": ended_by,
            "world": str(self.index),
            "messages": str(self.writer.message_count()),
        }


def world_bag_dir(output_dir: str, index: int) -> str:
    """Bag directory of the ``index``-th world of a run: ``output_dir``, then ``<output_dir>_world<index>``
    next to it (same run folder)."""
    return output_dir if index == 1 else f"{output_dir.rstrip('/')}_world{index}"


class Recorder:
    """Raw subscriptions -> BagWriter, one bag per world; knows when the last episode has been recorded.

    A new world is a stamp that does not grow on one of the world's own topics (state, /clock,
    status, obstacles: each strictly increasing within a world, starting at 0): the bag of the
    old world is closed (``ended_by: new world``) and a new one opened by ``open_bag(index)``.
    """

    WORLD_TOPICS = (topics.STATE, topics.CLOCK, topics.STATUS, topics.OBSTACLES)

    def __init__(self, node, open_bag, cfg: RecorderConfig) -> None:
        self.node, self.open_bag, self.cfg = node, open_bag, cfg
        self._decode_status = lambda data: deserialize_message(data, EpisodeStatus)
        self.bag = WorldBag(open_bag(1), 1)
        self.closed: list[WorldBag] = []  # bags of earlier worlds
        self.all_done_at: float | None = None
        self._drained_at: float | None = None
        self.subs = []
        for topic, type_name, latched in contract_topics(cfg.num_herders):
            qos = (
                (topics.roster_qos() if topic == topics.HERDER_GROUPS else topics.latched_qos())
                if latched
                else topics.stream_qos()
            )
            self.subs.append(
                node.create_subscription(
                    message_class(type_name), topic, self._callback(topic, type_name, qos), qos, raw=True
                )
            )

    @property
    def writer(self) -> BagWriter:
        return self.bag.writer

    @property
    def states(self) -> int:
        return self.bag.states

    @property
    def expected_states(self) -> int:
        return self.bag.expected_states

    def _register(self, topic: str, type_name: str, qos) -> int:
        infos = self.node.get_publishers_info_by_topic(topic)
        profiles = [offered_profile(i.qos_profile) for i in infos] or [offered_profile(qos)]
        hashes = {str(i.topic_type_hash) for i in infos if i.topic_type_hash.version > 0}
        cid = self.writer.add_topic(topic, type_name, profiles, type_hash=hashes.pop() if len(hashes) == 1 else "")
        self.bag.channels[topic] = cid
        return cid

    def _is_new_world(self, topic: str, data: bytes) -> bool:
        stamp = stamp_of(data)
        if stamp is None:
            return False
        last = self.bag.last_stamp.get(topic)
        self.bag.last_stamp[topic] = stamp
        return last is not None and stamp <= last

    def _new_world(self, topic: str, data: bytes) -> None:
        """Close the old world's bag and open the next one (the message that showed the new world goes there)."""
        old = self.bag
        where = f", last status at episode {old.last_state[0]} step {old.last_state[1]}" if old.last_state else ""
        self.node.get_logger().warning(
            f"a new world started ({topic} stamp went back to {stamp_of(data) / 1e9:.2f} "
            f"s): closing {old.writer.bag_dir} "
            f"({old.states} states, {old.episodes_done} episodes done{where}) and recording the new world into "
            f"{world_bag_dir(self.cfg.output_dir, old.index + 1)}"
        )
        old.writer.add_metadata(RECORDING_METADATA, old.summary("", "new world"))
        old.writer.close()
        self.closed.append(old)
        self.bag = WorldBag(self.open_bag(old.index + 1), old.index + 1)
        self.bag.last_stamp[topic] = stamp_of(data)
        self.all_done_at = self._drained_at = None

    def _callback(self, topic: str, type_name: str, qos):
        is_state, is_status, is_world = topic == topics.STATE, topic == topics.STATUS, topic in self.WORLD_TOPICS

        def callback(data: bytes) -> None:
            # Log time = receive time (as ros2 bag record). No MessageInfo argument: the
            # EventsExecutor of rclpy 7.1.6 fails on such callbacks, and it receives ~8x more
            # messages/s than the default executor here (bench/recorder_executor.py).
            now = time.time_ns()
            if is_world and self._is_new_world(topic, data):
                self._new_world(topic, data)
            cid = self.bag.channels.get(topic)
            if cid is None:
                cid = self._register(topic, type_name, qos)
            self.writer.write(cid, now, data)
            if is_state:
                self.bag.states += 1
            elif is_status:
                self._on_status(self._decode_status(data))

        return callback

    def _on_status(self, msg) -> None:
        self.bag.last_state = (int(msg.episode), int(msg.step))
        if not msg.done:
            return
        self.bag.episodes_done += 1
        self.bag.expected_states += int(msg.step) + 1
        self.node.get_logger().info(
            f"episode {msg.episode} done at step {msg.step} (chi={msg.chi:.3f}); recorded {self.states} states"
        )
        if self.cfg.episodes and self.bag.episodes_done >= self.cfg.episodes and self.all_done_at is None:
            self.all_done_at = time.monotonic()

    def finished(self) -> bool:
        """True once the last episode's states have arrived (or the drain timeout passed) and linger_s is over."""
        if self.all_done_at is None:
            return False
        now = time.monotonic()
        if self.states < self.expected_states and now - self.all_done_at < self.cfg.drain_timeout_s:
            return False
        if self._drained_at is None:
            self._drained_at = now
        return now - self._drained_at >= self.cfg.linger_s

    def problems(self) -> list[str]:
        """What makes the recording incomplete (one line each): states missing in the current world's
        finished episodes, and every earlier world that was replaced before all its episodes ended."""
        out = [
            f"world {b.index} ({b.writer.bag_dir}) was replaced by a new world after {b.states} states and "
            f"{b.episodes_done} finished episode(s): its last episode is incomplete"
            for b in self.closed
        ]
        if self.states != self.expected_states:
            out.append(
                f"recorded {self.states} SwarmStates, the world published "
                f"{self.expected_states} in its finished episodes: "
                + (
                    "steps are missing"
                    if self.states < self.expected_states
                    else "states of an unfinished episode are extra"
                )
            )
        return out


def declare_config(node) -> RecorderConfig:
    values = {
        f.name: declare(node, f.name, f.default, f"recorder: {f.name}") for f in dataclasses.fields(RecorderConfig)
    }
    cfg = RecorderConfig(**values)
    if cfg.num_herders < 0 or cfg.episodes < 0:
        raise NodeConfigError("parameters 'num_herders' and 'episodes' must be >= 0")
    if cfg.drain_timeout_s < 0 or cfg.linger_s < 0 or cfg.flush_interval_s < 0:
        raise NodeConfigError("parameters 'drain_timeout_s', 'linger_s' and 'flush_interval_s' must be >= 0")
    if not cfg.output_dir:
        cfg.output_dir = "shepherd_" + datetime.now(timezone.utc).strftime("%Y%m%d_%H%M%S")
    return cfg


def bag_opener(cfg: RecorderConfig, meta: dict[str, str]):
    """``open_bag(index)`` for :class:`Recorder`: a new BagWriter for the index-th world with the run record."""

    def open_bag(index: int) -> BagWriter:
        writer = BagWriter(
            world_bag_dir(cfg.output_dir, index), compression=cfg.compression, flush_interval_s=cfg.flush_interval_s
        )
        writer.add_metadata(RUN_METADATA, {**meta, "world": str(index)})
        return writer

    return open_bag


def close_bag(bag: WorldBag, interrupted: str) -> None:
    """Write the recording record and close the bag (if not already closed); one line on stdout."""
    if not bag.writer.closed:
        bag.writer.add_metadata(RECORDING_METADATA, bag.summary(interrupted, interrupted))
        bag.writer.close()
    print(
        f"{PROG}: wrote {bag.writer.bag_dir} ({bag.writer.message_count()} messages, "
        f"{bag.writer.message_count(topics.STATE)} states)",
        flush=True,
    )


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv if argv is None else argv
    # Own signal handling: a flag checked between callbacks, so a Ctrl-C never interrupts a write
    # halfway and the bag is always closed (summary + metadata.yaml).
    received: list[int] = []
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, _frame: received.append(signum))
    node = recorder = None
    try:
        node = rclpy.create_node(PROG)
        cfg = declare_config(node)
        info = parse_run_info(cfg.run_info_json)
        recorder = Recorder(node, bag_opener(cfg, run_metadata(cfg, info)), cfg)
        executor = make_executor(cfg.executor)
        executor.add_node(node)
        node.get_logger().info(
            f"recording {len(recorder.subs)} topics to {recorder.writer.bag_dir} "
            f"(episodes={cfg.episodes or 'until signal'})"
        )
        while not received and not recorder.finished():
            executor.spin_once(timeout_sec=0.05)
        code = 128 + received[0] if received else 0
        problems = recorder.problems()
        for line in problems:
            node.get_logger().error(line)
        if not received and problems:
            code = 1
    except (NodeConfigError, ParamsError, BagError) as exc:
        return fail(PROG, str(exc))
    finally:
        if recorder is not None:
            close_bag(recorder.bag, signal.Signals(received[0]).name if received else "")
        shutdown(node)
    return code


if __name__ == "__main__":
    sys.exit(main())
