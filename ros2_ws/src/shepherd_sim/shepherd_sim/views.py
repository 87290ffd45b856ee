"""Standard-type views of the swarm for off-the-shelf tools (RViz, Foxglove): PoseArray and MarkerArray.

Frame "world" (z = 0 plane); lengths in a.u. Points are (K, 2) arrays.
"""
from __future__ import annotations

import numpy as np

from shepherd_core.params import Params

FRAME = "world"
ARC_POINTS = 6  # points per rounded corner of an obstacle outline


def rounded_rect_outline(center: np.ndarray, yaw: float, params: Params) -> np.ndarray:
    """Closed outline (K, 2) of one obstacle: a rectangle L x S with corners of radius corner_radius."""
    a, b = params.obstacle_length / 2, params.obstacle_width / 2
    r = min(params.corner_radius, a, b)
    pts = []
    for cx, cy, start in ((a - r, b - r, 0.0), (-(a - r), b - r, 0.5 * np.pi), (-(a - r), -(b - r), np.pi), (a - r, -(b - r), 1.5 * np.pi)):
        ang = start + np.linspace(0.0, 0.5 * np.pi, ARC_POINTS)
        pts.append(np.stack((cx + r * np.cos(ang), cy + r * np.sin(ang)), axis=1))
    local = np.concatenate(pts + [pts[0][:1]])
    rot = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
    return local @ rot.T + center


def pose_array(points: np.ndarray, stamp):
    """geometry_msgs/PoseArray of (K, 2) positions (identity orientation)."""
    from geometry_msgs.msg import Pose, PoseArray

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


def _marker(ns: str, mid: int, kind: int, stamp, rgba: tuple[float, float, float, float]):
    from visualization_msgs.msg import Marker

    m = Marker()
    m.header.stamp = stamp
    m.header.frame_id = FRAME
    m.ns, m.id, m.type, m.action = ns, mid, kind, Marker.ADD
    m.pose.orientation.w = 1.0
    m.color.r, m.color.g, m.color.b, m.color.a = rgba
    return m


def _points(xy: np.ndarray):
    from geometry_msgs.msg import Point

    return [Point(x=x, y=y, z=0.0) for x, y in xy.tolist()]


def static_markers(centers: np.ndarray, yaw: np.ndarray, params: Params, stamp) -> list:
    """Goal disc and obstacle outlines of one episode (centers (C, 2), yaw (C,))."""
    from visualization_msgs.msg import Marker

    goal = _marker("goal", 0, Marker.CYLINDER, stamp, (0.2, 0.8, 0.2, 0.3))
    goal.scale.x = goal.scale.y = 2 * params.goal_radius
    goal.scale.z = 0.01
    out = [goal]
    for k, (c, a) in enumerate(zip(centers, yaw)):
        m = _marker("obstacles", k, Marker.LINE_STRIP, stamp, (0.3, 0.3, 0.3, 1.0))
        m.scale.x = 0.15
        m.points = _points(rounded_rect_outline(c, float(a), params))
        out.append(m)
    return out


def agent_markers(herders: np.ndarray, targets: np.ndarray, stamp) -> list:
    """Herders (blue) and targets (red) as two SPHERE_LIST markers."""
    from visualization_msgs.msg import Marker

    h = _marker("herders", 0, Marker.SPHERE_LIST, stamp, (0.1, 0.3, 0.9, 1.0))
    h.scale.x = h.scale.y = h.scale.z = 0.8
    h.points = _points(herders)
    t = _marker("targets", 0, Marker.SPHERE_LIST, stamp, (0.9, 0.2, 0.1, 1.0))
    t.scale.x = t.scale.y = t.scale.z = 0.4
    t.points = _points(targets)
    return [h, t]


def marker_array(markers: list):
    from visualization_msgs.msg import MarkerArray

    return MarkerArray(markers=markers)
