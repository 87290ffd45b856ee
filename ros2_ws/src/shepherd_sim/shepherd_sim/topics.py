"""Topic names and QoS profiles of the shepherd stack: the one place every node reads them from.

Names are absolute for the world's topics and relative for a herder's own (``cmd_vel``
resolves to ``/herder_<id>/cmd_vel`` in the herder's namespace). The QoS profiles import
rclpy lazily so this module stays importable without ROS.
"""

from __future__ import annotations

STATE = "/swarm/state"  # shepherd_msgs/SwarmState, every step
OBSTACLES = "/swarm/obstacles"  # shepherd_msgs/ObstacleSet, latched (transient local), per episode
STATUS = "/swarm/status"  # shepherd_msgs/EpisodeStatus, every status_every steps and at episode end
HERDER_POSES = "/swarm/herders"  # geometry_msgs/PoseArray, every view_every steps
TARGET_POSES = "/swarm/targets"  # geometry_msgs/PoseArray, every view_every steps
MARKERS = "/swarm/markers"  # visualization_msgs/MarkerArray, every view_every steps
CLOCK = "/clock"  # rosgraph_msgs/Clock, every step
CMD_VEL = "cmd_vel"  # geometry_msgs/TwistStamped, relative to the herder's namespace
COMMANDS = "/swarm/commands"  # shepherd_msgs/HerderCommands: a herder process's answers to one state, in one message
HERDER_GROUPS = "/swarm/herder_groups"  # shepherd_msgs/HerderGroup, latched: which herders a process runs
ESTOP = "/swarm/estop"  # std_msgs/Bool, latched: true zeroes every herder's command until false
ESTOP_REQUEST = "/swarm/estop_request"  # std_msgs/Bool, reliable: on/off requests to the latch owner (estop serve)


def herder_namespace(herder_id: int) -> str:
    """Default namespace of herder ``herder_id``."""
    return f"/herder_{herder_id}"


def herder_cmd_topic(herder_id: int) -> str:
    """Absolute command topic of a herder in its default namespace."""
    return f"{herder_namespace(herder_id)}/{CMD_VEL}"


def stream_qos(depth: int = 1000):
    """Reliable, volatile, deep history: per-step data that no subscriber may miss (recording, lockstep)."""
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE)


def fresh_qos():
    """Best effort, volatile, keep last 1: realtime data where the freshest sample matters more than
    every sample (the herders' state readers and the world's command readers in realtime mode).

    A late sample is dropped instead of queued, so a reader that fell behind answers the newest
    state, not a backlog. Writers stay reliable (:func:`stream_qos`): a best-effort reader matches a
    reliable writer (that link is then best effort) while a recorder may still read every message.
    """
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)


def reader_qos(mode: str):
    """QoS of the per-step readers in ``mode``: lockstep needs every message, realtime the freshest."""
    return fresh_qos() if mode == "realtime" else stream_qos()


def roster_qos():
    """Reliable, transient local, deep: every herder process's one announcement, for late joiners too."""
    return latched_qos(depth=1000)


def group_reader_qos(mode: str):
    """QoS of the world's /swarm/commands reader: every message in lockstep; in realtime the freshest
    ones, best effort, but a history deep enough for one message of each herder process (the topic
    has one writer per process and a keep-last-1 reader would drop one process's answer for another's)."""
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    if mode != "realtime":
        return stream_qos()
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=64, reliability=ReliabilityPolicy.BEST_EFFORT)


def latched_qos(depth: int = 1):
    """Reliable, transient local, depth 1: static data that late joiners must still get (obstacles)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )
