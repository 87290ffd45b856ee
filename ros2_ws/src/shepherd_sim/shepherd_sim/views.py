"""Standard-type views of the swarm for off-the-shelf tools (RViz, Foxglove): PoseArray and MarkerArray.

Frame "world" (z = 0 plane); lengths in a.u. Points are (K, 2) arrays.
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import Point, Pose, PoseArray
from visualization_msgs.msg import Marker, MarkerArray

from shepherd_core.geometry import obstacle_outline
from shepherd_core.params import Params
from shepherd_sim.conversions import FRAME

ARC_POINTS = 6  # points per rounded corner of an obstacle's outline marker


def pose_array(points: np.ndarray, stamp) -> PoseArray:
    """geometry_msgs/PoseArray of (K, 2) positions (identity orientation)."""
    msg = PoseArray()
    msg.header.stamp = stamp
    msg.header.frame_id = FRAME
    poses = []
    for x, y in points.tolist():
        p = Pose()
        p.position.x, p.position.y = x, y
        poses.append(p)
    msg.poses = poses
    return msg


def _marker(ns: str, mid: int, kind: int, stamp, rgba: tuple[float, float, float, float]) -> Marker:
    m = Marker()
    m.header.stamp = stamp
    m.header.frame_id = FRAME
    m.ns, m.id, m.type, m.action = ns, mid, kind, Marker.ADD
    m.pose.orientation.w = 1.0
    m.color.r, m.color.g, m.color.b, m.color.a = rgba
    return m


def _points(xy: np.ndarray) -> list[Point]:
    return [Point(x=x, y=y, z=0.0) for x, y in xy.tolist()]


def static_markers(centers: np.ndarray, yaw: np.ndarray, params: Params, stamp) -> list:
    """Goal disc and obstacle outlines of one episode (centers (C, 2), yaw (C,))."""
    goal = _marker("goal", 0, Marker.CYLINDER, stamp, (0.2, 0.8, 0.2, 0.3))
    goal.scale.x = goal.scale.y = 2 * params.goal_radius
    goal.scale.z = 0.01
    out = [goal]
    for k, outline in enumerate(obstacle_outline(centers, yaw, params, ARC_POINTS)):
        m = _marker("obstacles", k, Marker.LINE_STRIP, stamp, (0.3, 0.3, 0.3, 1.0))
        m.scale.x = 0.15
        m.points = _points(outline)
        out.append(m)
    return out


def agent_markers(herders: np.ndarray, targets: np.ndarray, stamp) -> list:
    """Herders (blue) and targets (red) as two SPHERE_LIST markers."""
    h = _marker("herders", 0, Marker.SPHERE_LIST, stamp, (0.1, 0.3, 0.9, 1.0))
    h.scale.x = h.scale.y = h.scale.z = 0.8
    h.points = _points(herders)
    t = _marker("targets", 0, Marker.SPHERE_LIST, stamp, (0.9, 0.2, 0.1, 1.0))
    t.scale.x = t.scale.y = t.scale.z = 0.4
    t.points = _points(targets)
    return [h, t]


def marker_array(markers: list) -> MarkerArray:
    return MarkerArray(markers=markers)
