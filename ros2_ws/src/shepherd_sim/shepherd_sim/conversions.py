"""Messages <-> numpy arrays: the one place where the shepherd messages' fields are read and written.

Readers take any object with the message's fields: an rclpy message or a message decoded from a
bag by ``mcap_ros2`` (lists instead of ``array.array``), so the offline analysis uses them with no
ROS graph. Builders return rclpy messages; their message classes are imported inside the
functions, so importing this module needs neither rclpy nor the generated message packages.

Units: positions in a.u., velocities in a.u./s, times as integer nanoseconds of simulation time
(``header.stamp``; lab time under a time scale k, :mod:`shepherd_core.time_scale`). Shapes: N
herders, M targets, C obstacles.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from typing import Any

import numpy as np

from shepherd_core.time_scale import lab_time

NS_PER_S = 1_000_000_000
FRAME = "world"  # frame_id of every message the world publishes


# --- time -----------------------------------------------------------------------------------


def stamp_to_ns(stamp: Any) -> int:
    """builtin_interfaces/Time (or anything with ``sec``/``nanosec``) -> integer nanoseconds."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def ns_to_stamp(ns: int):
    """Integer nanoseconds -> builtin_interfaces/Time."""
    from builtin_interfaces.msg import Time

    return Time(sec=ns // NS_PER_S, nanosec=ns % NS_PER_S)


def clock_msg(ns: int):
    """rosgraph_msgs/Clock at ``ns``."""
    from rosgraph_msgs.msg import Clock

    return Clock(clock=ns_to_stamp(ns))


# --- points ---------------------------------------------------------------------------------


def xy_to_points(x: Any, y: Any) -> np.ndarray:
    """Two coordinate sequences of length K -> float (K, 2) array."""
    return np.stack((np.asarray(x, dtype=float), np.asarray(y, dtype=float)), axis=-1).reshape(-1, 2)


def points_to_xy(points: np.ndarray) -> tuple[list[float], list[float]]:
    """(K, 2) array -> (x list, y list), the form of the messages' float64[] fields."""
    return points[:, 0].tolist(), points[:, 1].tolist()


# --- SwarmState -----------------------------------------------------------------------------


@dataclass(frozen=True)
class SwarmArrays:
    """One SwarmState as arrays: herders (N, 2), targets (M, 2), herder_ids (N,) int, herder_active (N,) bool,
    herder_yaw (N,) rad (None when built: zeros, the holonomic herders' heading), target_yaw (M,) rad
    (robot targets; None: point targets, an empty field, or a message from before the field),
    target_ids (M,) int and target_active (M,) bool (None: an empty field or a message from before
    it; :meth:`ids_of_targets` and :meth:`targets_active` give the defaults)."""

    stamp_ns: int
    episode: int
    step: int
    t: float  # s since the episode's start
    herder_ids: np.ndarray
    herder_active: np.ndarray
    herders: np.ndarray
    targets: np.ndarray
    chi: float
    herder_yaw: np.ndarray | None = None
    target_yaw: np.ndarray | None = None
    target_ids: np.ndarray | None = None
    target_active: np.ndarray | None = None

    def yaw(self) -> np.ndarray:
        """herder_yaw (N,) rad, zeros where it was not set."""
        return np.zeros(len(self.herders)) if self.herder_yaw is None else np.asarray(self.herder_yaw, dtype=float)

    def ids_of_targets(self) -> np.ndarray:
        """target_ids (M,) int64, 0 .. M - 1 where they were not set."""
        m = len(self.targets)
        return np.arange(m, dtype=np.int64) if self.target_ids is None else np.asarray(self.target_ids, dtype=np.int64)

    def targets_active(self) -> np.ndarray:
        """target_active (M,) bool, all True where it was not set."""
        m = len(self.targets)
        return np.ones(m, dtype=bool) if self.target_active is None else np.asarray(self.target_active, dtype=bool)


def swarm_arrays(msg: Any) -> SwarmArrays:
    """A SwarmState (rclpy or decoded from a bag) as :class:`SwarmArrays`."""
    return SwarmArrays(
        stamp_ns=stamp_to_ns(msg.header.stamp),
        episode=int(msg.episode),
        step=int(msg.step),
        t=float(msg.t),
        herder_ids=np.asarray(msg.herder_ids, dtype=np.int64),
        herder_active=np.asarray(msg.herder_active, dtype=bool),
        herders=herder_points(msg),
        targets=target_points(msg),
        chi=float(msg.chi),
        herder_yaw=_optional_array(msg, "herder_yaw"),
        target_yaw=_optional_array(msg, "target_yaw"),
        target_ids=_optional_array(msg, "target_ids", np.int64),
        target_active=_optional_array(msg, "target_active", bool),
    )


def _optional_array(msg: Any, name: str, dtype: Any = float) -> np.ndarray | None:
    """Field ``name`` of ``msg`` as an array of ``dtype``, None where it is absent or empty (bags
    recorded before the field existed decode without it)."""
    values = getattr(msg, name, None)
    return np.asarray(values, dtype=dtype).reshape(-1) if values is not None and len(values) else None


def herder_points(msg: Any) -> np.ndarray:
    """Herder positions (N, 2) of a SwarmState."""
    return xy_to_points(msg.herder_x, msg.herder_y)


def target_points(msg: Any) -> np.ndarray:
    """Target positions (M, 2) of a SwarmState."""
    return xy_to_points(msg.target_x, msg.target_y)


def swarm_state_msg(state: SwarmArrays, frame_id: str = FRAME):
    """shepherd_msgs/SwarmState from :class:`SwarmArrays`."""
    from shepherd_msgs.msg import SwarmState

    msg = SwarmState()
    msg.header.stamp, msg.header.frame_id = ns_to_stamp(state.stamp_ns), frame_id
    msg.episode, msg.step, msg.t = state.episode, state.step, state.t
    msg.herder_ids = np.asarray(state.herder_ids).tolist()
    msg.herder_active = np.asarray(state.herder_active, dtype=bool).tolist()
    msg.herder_x, msg.herder_y = points_to_xy(state.herders)
    msg.herder_yaw = state.yaw().tolist()
    msg.target_x, msg.target_y = points_to_xy(state.targets)
    msg.chi = float(state.chi)
    msg.target_yaw = [] if state.target_yaw is None else np.asarray(state.target_yaw, dtype=float).tolist()
    msg.target_ids = [] if state.target_ids is None else np.asarray(state.target_ids, dtype=np.int64).tolist()
    msg.target_active = [] if state.target_active is None else np.asarray(state.target_active, dtype=bool).tolist()
    return msg


# --- ObstacleSet ----------------------------------------------------------------------------


def obstacle_arrays(msg: Any) -> tuple[np.ndarray, np.ndarray]:
    """An ObstacleSet's centres (C, 2) a.u. and yaws (C,) rad."""
    return xy_to_points(msg.center_x, msg.center_y), np.asarray(msg.yaw, dtype=float).reshape(-1)


def obstacle_mismatch(msg: Any, params: Any, who: str = "this herder") -> str | None:
    """One line naming the obstacle sizes (L, S, corner radius) where the world's ObstacleSet and the
    params of ``who`` (a herder, the target driver) differ, or None when they agree."""
    pairs = (("obstacle_length", msg.length), ("obstacle_width", msg.width), ("corner_radius", msg.corner_radius))
    diff = [
        f"{name} {getattr(params, name):g} (world {value:g})"
        for name, value in pairs
        if not math.isclose(getattr(params, name), value, rel_tol=1e-12, abs_tol=0.0)
    ]
    if not diff:
        return None
    return f"{who}'s parameters disagree with the world's obstacles: {', '.join(diff)}: use the world's params_file"


def obstacle_set_msg(stamp_ns: int, centers: np.ndarray, yaw: np.ndarray, params, frame_id: str = FRAME):
    """shepherd_msgs/ObstacleSet of centres (C, 2), yaws (C,) and the sizes in ``params``."""
    from shepherd_msgs.msg import ObstacleSet

    msg = ObstacleSet()
    msg.header.stamp, msg.header.frame_id = ns_to_stamp(stamp_ns), frame_id
    msg.center_x, msg.center_y = points_to_xy(np.asarray(centers, dtype=float).reshape(-1, 2))
    msg.yaw = np.asarray(yaw, dtype=float).reshape(-1).tolist()
    msg.length, msg.width, msg.corner_radius = params.obstacle_length, params.obstacle_width, params.corner_radius
    return msg


# --- TwistStamped commands ------------------------------------------------------------------


def command_of(msg: Any) -> tuple[int, np.ndarray]:
    """A herder's TwistStamped as (stamp ns of the state it answers, velocity (2,) a.u./s)."""
    return stamp_to_ns(msg.header.stamp), np.array([msg.twist.linear.x, msg.twist.linear.y], dtype=float)


def command_msg(stamp: Any, velocity: np.ndarray, frame_id: str = FRAME):
    """geometry_msgs/TwistStamped with linear.x/y = ``velocity`` (2,) a.u./s, stamped ``stamp``
    (a builtin_interfaces/Time: the answered state's stamp, copied)."""
    from geometry_msgs.msg import TwistStamped

    msg = TwistStamped()
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    msg.twist.linear.x, msg.twist.linear.y = float(velocity[0]), float(velocity[1])
    return msg


# --- EpisodeStatus --------------------------------------------------------------------------


def episode_status_msg(
    stamp_ns: int,
    episode: int,
    seed: int,
    step: int,
    dt: float,
    metrics,
    b: int,
    done: bool,
    frame_id: str = FRAME,
    time_scale: float = 1.0,
):
    """shepherd_msgs/EpisodeStatus of episode ``b`` of a MetricsTracker at ``step``: t = step * dt s of the
    policy's time (``dt``) in lab seconds, times ``time_scale`` k (:func:`shepherd_core.time_scale.lab_time`),
    and so is gathering_time."""
    from shepherd_msgs.msg import EpisodeStatus

    msg = EpisodeStatus()
    msg.header.stamp, msg.header.frame_id = ns_to_stamp(stamp_ns), frame_id
    msg.episode, msg.seed, msg.step, msg.t = episode, seed, step, lab_time(step * dt, time_scale)
    msg.chi = float(metrics.chi[b])
    msg.done = done
    msg.success = bool(metrics.gathered[b])
    gathered = metrics.gathered[b]
    msg.gathering_time = float(lab_time(metrics.gathering_step[b] * dt, time_scale)) if gathered else float("nan")
    msg.mean_path_length = float(metrics.path[b].mean())
    return msg


# --- serialized (CDR) forms of the per-step messages --------------------------------------------
# The lockstep loop's hot path reads and writes the two per-step messages as bytes (rclpy
# subscriptions with raw=True, publish(bytes)) instead of building Python message objects, an
# order of magnitude cheaper per message (results/reliability.md, "lockstep rate"). The layout is
# ROS 2's XCDR1 little endian: a 4-byte encapsulation header, then fields aligned to their size
# relative to the byte after it. tests/test_conversions_cdr.py holds both directions equal to
# rclpy's serialization.

_CDR_LE = b"\x00\x01\x00\x00"


class _CdrReader:
    """Sequential reader of a little-endian CDR buffer (offsets relative to the encapsulation)."""

    def __init__(self, data: bytes) -> None:
        if len(data) < 4 or data[1] != 1:
            raise ValueError("not a little-endian CDR message")
        self.data, self.pos = data, 4

    def _align(self, size: int) -> None:
        self.pos += -(self.pos - 4) % size

    def scalar(self, fmt: str) -> Any:
        size = struct.calcsize(fmt)
        self._align(size)
        (value,) = struct.unpack_from("<" + fmt, self.data, self.pos)
        self.pos += size
        return value

    def string(self) -> str:
        n = self.scalar("I")
        text = self.data[self.pos : self.pos + n - 1].decode()
        self.pos += n
        return text

    def array(self, dtype: str, itemsize: int) -> np.ndarray:
        self._align(4)
        (n,) = _U32.unpack_from(self.data, self.pos)
        self.pos += 4
        if n:  # an empty sequence is its length only (no alignment for its elements)
            self._align(itemsize)
        out = np.frombuffer(self.data, dtype=dtype, count=n, offset=self.pos)
        self.pos += n * itemsize
        return out


def swarm_arrays_cdr(data: bytes) -> SwarmArrays:
    """A serialized SwarmState (CDR bytes, e.g. from a raw subscription) as :class:`SwarmArrays`.

    The herder processes' per-state parse: offsets computed in place, one ``np.frombuffer`` per
    sequence (the generic :class:`_CdrReader` costs several times more at 100 herders)."""
    r = _CdrReader(data)
    sec, nanosec, nframe = _HEADER.unpack_from(data, 4)
    pos = 16 + nframe
    pos += -(pos - 4) % 4
    (episode,) = _U32.unpack_from(data, pos)
    pos += 4
    pos += -(pos - 4) % 8
    step, t = _U64_F64.unpack_from(data, pos)
    r.pos = pos + 16
    ids = r.array("<u4", 4).astype(np.int64)
    active = r.array("u1", 1).astype(bool)
    hx, hy, yaw, tx, ty = (r.array("<f8", 8) for _ in range(5))
    r._align(8)
    (chi,) = _F64.unpack_from(data, r.pos)
    r.pos += 8
    # the fields after chi: absent in a state serialized before they existed
    target_yaw, target_ids, target_active = (_trailing(r, dtype, size) for dtype, size in _TRAILING)
    return SwarmArrays(
        stamp_ns=sec * NS_PER_S + nanosec,
        episode=episode,
        step=step,
        t=t,
        herder_ids=ids,
        herder_active=active,
        herders=_points(hx, hy),
        targets=_points(tx, ty),
        chi=chi,
        herder_yaw=yaw.copy(),
        target_yaw=target_yaw,
        target_ids=None if target_ids is None else target_ids.astype(np.int64),
        target_active=None if target_active is None else target_active.astype(bool),
    )


_TRAILING = (("<f8", 8), ("<u4", 4), ("u1", 1))  # target_yaw, target_ids, target_active


def _trailing(r: _CdrReader, dtype: str, itemsize: int) -> np.ndarray | None:
    """The next sequence of ``r``, or None where it is empty or the buffer ends before it."""
    if r.pos + 4 > len(r.data):
        return None
    try:
        values = r.array(dtype, itemsize)
    except ValueError:
        r.pos = len(r.data)
        return None
    return values.copy() if values.size else None


_HEADER = struct.Struct("<iII")
_U32 = struct.Struct("<I")
_F64 = struct.Struct("<d")
_U64_F64 = struct.Struct("<Qd")


def _points(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """(K, 2) float array of two (K,) coordinate arrays (a copy: the message buffer is not kept)."""
    out = np.empty((len(x), 2))
    out[:, 0] = x
    out[:, 1] = y
    return out


def _cdr_array(out: bytearray, values: np.ndarray, dtype: str) -> None:
    """Append a CDR sequence (uint32 length, aligned elements) of ``values`` as ``dtype`` to ``out``."""
    arr = np.ascontiguousarray(values, dtype=dtype).reshape(-1)
    _cdr_align(out, 4)
    out += struct.pack("<I", arr.size)
    if arr.size:
        _cdr_align(out, arr.itemsize)
        out += arr.tobytes()


def _cdr_align(out: bytearray, size: int) -> None:
    out += b"\x00" * (-(len(out) - 4) % size)


def _cdr_header(stamp_ns: int, frame_id: str) -> bytearray:
    """The encapsulation and a std_msgs/Header (stamp, frame_id)."""
    text = frame_id.encode() + b"\x00"
    return bytearray(_CDR_LE + struct.pack("<iII", stamp_ns // NS_PER_S, stamp_ns % NS_PER_S, len(text)) + text)


def swarm_state_cdr(state: SwarmArrays, frame_id: str = FRAME) -> bytes:
    """:func:`swarm_state_msg` serialized (CDR bytes), built from the arrays without a message object."""
    out = _cdr_header(state.stamp_ns, frame_id)
    _cdr_align(out, 4)
    out += struct.pack("<I", state.episode)
    _cdr_align(out, 8)
    out += struct.pack("<Qd", state.step, state.t)
    _cdr_array(out, state.herder_ids, "<u4")
    _cdr_array(out, state.herder_active, "u1")
    for values in (state.herders[:, 0], state.herders[:, 1], state.yaw(), state.targets[:, 0], state.targets[:, 1]):
        _cdr_array(out, values, "<f8")
    _cdr_align(out, 8)
    out += struct.pack("<d", state.chi)
    _cdr_array(out, np.zeros(0) if state.target_yaw is None else state.target_yaw, "<f8")
    _cdr_array(out, np.zeros(0) if state.target_ids is None else state.target_ids, "<u4")
    _cdr_array(out, np.zeros(0) if state.target_active is None else state.target_active, "u1")
    return bytes(out)


def pose_array_cdr(stamp_ns: int, points: np.ndarray, frame_id: str = FRAME) -> bytes:
    """geometry_msgs/PoseArray of (K, 2) positions (z = 0, identity orientation) serialized: the
    world's views at 1000 agents without 1000 Pose objects (:func:`shepherd_sim.views.pose_array`)."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    poses = np.zeros((len(points), 7))
    poses[:, :2] = points
    poses[:, 6] = 1.0  # quaternion w
    out = _cdr_header(stamp_ns, frame_id)
    _cdr_align(out, 4)
    out += struct.pack("<I", len(points))
    if len(points):
        _cdr_align(out, 8)
        out += poses.tobytes()
    return bytes(out)


def clock_cdr(ns: int) -> bytes:
    """:func:`clock_msg` serialized (CDR bytes)."""
    return _CDR_LE + struct.pack("<iI", ns // NS_PER_S, ns % NS_PER_S)


def herder_commands_cdr(
    stamp_ns: int, herder_ids: np.ndarray, linear: np.ndarray, angular: np.ndarray | None = None, frame_id: str = FRAME
) -> bytes:
    """shepherd_msgs/HerderCommands serialized: ``herder_ids`` (K,), ``linear`` (K, 2) (linear_x, linear_y),
    ``angular`` (K,) angular_z (None: zeros), answering the state stamped ``stamp_ns``."""
    linear = np.asarray(linear, dtype=float).reshape(-1, 2)
    out = _cdr_header(stamp_ns, frame_id)
    _cdr_array(out, herder_ids, "<u4")
    _cdr_array(out, linear[:, 0], "<f8")
    _cdr_array(out, linear[:, 1], "<f8")
    _cdr_array(out, np.zeros(len(linear)) if angular is None else angular, "<f8")
    return bytes(out)


def herder_commands_of_cdr(data: bytes) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    """A serialized HerderCommands as (stamp ns, herder_ids (K,) int64, linear (K, 2), angular_z (K,)).
    ValueError if the arrays' lengths differ."""
    r = _CdrReader(data)
    sec, nanosec = r.scalar("i"), r.scalar("I")
    r.string()
    ids = r.array("<u4", 4).astype(np.int64)
    lx, ly, az = (r.array("<f8", 8) for _ in range(3))
    if not (len(ids) == len(lx) == len(ly) == len(az)):
        raise ValueError(f"HerderCommands arrays of lengths {len(ids)}, {len(lx)}, {len(ly)}, {len(az)}")
    return sec * NS_PER_S + nanosec, ids, np.stack((lx, ly), axis=-1), az.copy()


def command_of_cdr(data: bytes) -> tuple[int, np.ndarray]:
    """:func:`command_of` of a serialized TwistStamped (CDR bytes)."""
    ns, linear, _ = twist_stamped_of_cdr(data)
    return ns, linear


def twist_stamped_of_cdr(data: bytes) -> tuple[int, np.ndarray, float]:
    """A serialized TwistStamped as (stamp ns, linear x/y (2,), angular z)."""
    r = _CdrReader(data)
    sec, nanosec = r.scalar("i"), r.scalar("I")
    r.string()
    r._align(8)
    lx, ly, _, _, _, az = _TWIST.unpack_from(data, r.pos)
    return sec * NS_PER_S + nanosec, np.array([lx, ly], dtype=float), az


_TWIST = struct.Struct("<6d")


def command_cdr(stamp_ns: int, velocity: np.ndarray, frame_id: str = FRAME, angular_z: float = 0.0) -> bytes:
    """:func:`command_msg` serialized: a TwistStamped's CDR bytes (linear.x/y = ``velocity`` (2,),
    angular.z = ``angular_z``), for ``publisher.publish(bytes)``."""
    text = frame_id.encode() + b"\x00"
    head = struct.pack("<iII", stamp_ns // NS_PER_S, stamp_ns % NS_PER_S, len(text)) + text
    pad = b"\x00" * (-len(head) % 8)
    return _CDR_LE + head + pad + _TWIST.pack(float(velocity[0]), float(velocity[1]), 0.0, 0.0, 0.0, float(angular_z))


def twist_cdr(velocity: np.ndarray, angular_z: float = 0.0) -> bytes:
    """A plain geometry_msgs/Twist serialized (linear.x/y = ``velocity`` (2,), angular.z), for bases
    that take Twist on cmd_vel (nav2's ``enable_stamped_cmd_vel: false``)."""
    return _CDR_LE + _TWIST.pack(float(velocity[0]), float(velocity[1]), 0.0, 0.0, 0.0, float(angular_z))
