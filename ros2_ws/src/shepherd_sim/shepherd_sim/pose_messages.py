"""Per-agent pose messages as CDR bytes: geometry_msgs/PoseStamped and nav_msgs/Odometry, read and
written without message objects, and quaternion <-> yaw.

The pose bridge reads every agent's pose with a raw subscription (one message per agent per
mocap frame: 100 agents at 100 Hz is 10^4 messages a second) and keeps only the stamp, the frame
and the planar pose. The layout is ROS 2's XCDR1 little endian, written with the helpers of
:mod:`shepherd_sim.conversions` and read with precompiled structs (about 5 us a pose). No rclpy
import: tested against rclpy's serialization in tests/test_pose_bridge.py. Units: positions in m
(the lab frame), yaw in rad, stamps in ns.
"""

from __future__ import annotations

import math
import struct
from typing import NamedTuple

from shepherd_sim.conversions import _cdr_align, _cdr_header

POSE_TYPES = ("pose", "odometry")  # geometry_msgs/PoseStamped, nav_msgs/Odometry


class PlanarPose(NamedTuple):
    """One agent's pose: header stamp (ns) and frame_id, position x, y (m), heading yaw (rad, CCW from x)."""

    stamp_ns: int
    frame_id: str
    x: float
    y: float
    yaw: float


def yaw_of_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Heading (rad, about +z, in (-pi, pi]) of a unit quaternion: the yaw of its ZYX Euler angles."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def quaternion_of_yaw(yaw: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation by ``yaw`` rad about +z."""
    return 0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)


_HEADER = struct.Struct("<iII")  # stamp sec, nanosec, frame_id length (with its NUL)
_UINT = struct.Struct("<I")
_POSE = struct.Struct("<7d")  # position x, y, z; orientation x, y, z, w


def _after_string(data: bytes, pos: int) -> tuple[str, int]:
    """The CDR string whose length field is at ``pos`` (4-aligned), and the offset after it."""
    (n,) = _UINT.unpack_from(data, pos)
    return data[pos + 4 : pos + 3 + n].decode(), pos + 4 + n


def _planar(data: bytes, pos: int, stamp_ns: int, frame_id: str) -> PlanarPose:
    pos += -(pos - 4) % 8  # doubles are 8-aligned relative to the byte after the encapsulation
    x, y, _z, qx, qy, qz, qw = _POSE.unpack_from(data, pos)
    return PlanarPose(stamp_ns, frame_id, x, y, yaw_of_quaternion(qx, qy, qz, qw))


def _header(data: bytes) -> tuple[int, str, int]:
    """(stamp ns, frame_id, offset after the header) of a little-endian CDR message."""
    if len(data) < 16 or data[1] != 1:
        raise ValueError("not a little-endian CDR message")
    sec, nanosec, n = _HEADER.unpack_from(data, 4)
    return sec * 1_000_000_000 + nanosec, data[16 : 15 + n].decode(), 16 + n


def pose_stamped_of_cdr(data: bytes) -> PlanarPose:
    """A serialized geometry_msgs/PoseStamped (header, pose) as a :class:`PlanarPose` (struct.error or
    ValueError on a truncated or foreign buffer)."""
    stamp_ns, frame, pos = _header(data)
    return _planar(data, pos, stamp_ns, frame)


def odometry_of_cdr(data: bytes) -> PlanarPose:
    """A serialized nav_msgs/Odometry (header, child_frame_id, pose.pose, ...) as a :class:`PlanarPose`
    (the header's frame: the frame the pose is given in)."""
    stamp_ns, frame, pos = _header(data)
    _, pos = _after_string(data, pos + (-(pos - 4) % 4))  # child_frame_id
    return _planar(data, pos, stamp_ns, frame)


def pose_reader(pose_type: str):
    """The CDR reader of ``pose_type`` (one of :data:`POSE_TYPES`)."""
    return {"pose": pose_stamped_of_cdr, "odometry": odometry_of_cdr}[pose_type]


def _pose_fields(x: float, y: float, yaw: float) -> bytes:
    return struct.pack("<7d", float(x), float(y), 0.0, *quaternion_of_yaw(float(yaw)))


def pose_stamped_cdr(stamp_ns: int, frame_id: str, x: float, y: float, yaw: float) -> bytes:
    """A geometry_msgs/PoseStamped's CDR bytes (z = 0, orientation about +z), for ``publisher.publish(bytes)``."""
    out = _cdr_header(stamp_ns, frame_id)
    _cdr_align(out, 8)
    return bytes(out + _pose_fields(x, y, yaw))


def odometry_cdr(stamp_ns: int, frame_id: str, child_frame_id: str, x: float, y: float, yaw: float) -> bytes:
    """A nav_msgs/Odometry's CDR bytes with this pose, zero twist and zero covariances."""
    out = _cdr_header(stamp_ns, frame_id)
    _cdr_align(out, 4)
    text = child_frame_id.encode() + b"\x00"
    out += struct.pack("<I", len(text)) + text
    _cdr_align(out, 8)
    out += _pose_fields(x, y, yaw) + b"\x00" * (36 * 8) + b"\x00" * (6 * 8 + 36 * 8)
    return bytes(out)
