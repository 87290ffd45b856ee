"""A real lab's layout (``lab.yaml``): frame, scale, goal, obstacles and agent ids; metres <-> a.u.

ROS-free (YAML, numpy and the core), read by the pose bridge (:mod:`shepherd_sim.pose_bridge`)
and the tests' simulated motion capture. Every length in the file is in metres in the motion-capture
frame ``frame``; the core works in a.u. with the goal at the origin. The one transform between them:

    p_au = (p_m - goal_m) / scale        p_m = goal_m + scale * p_au        (scale: m per a.u.)

No rotation: the a.u. axes are the lab frame's axes, so headings (yaw, rad) are the same in both.

Keys (unknown keys are refused; every error is one line naming the file and the key):

- ``frame`` (str): the frame_id every pose must carry.
- ``scale`` (m per a.u.) or ``robot_max_speed`` (m/s; scale = k robot_max_speed / v_H, the natural
  default that maps the robot's top speed to v_H at the time scale k = ``Params.time_scale``: v_H
  a.u. per policy second is v_H scale / k m per lab second, :mod:`shepherd_core.time_scale`); at
  most one of them; neither: robot_max_speed = 0.22 m/s (a TurtleBot3 Burger), scale = 0.0275 k
  m/a.u.
- ``goal``: ``{x, y}``, the goal disc's centre, m.
- ``obstacles``: a list (``[]``: an open field, see shepherd_core.open_field) of
  ``{x, y, yaw}`` (centre in m, long side's angle in rad) with optional ``length`` and ``width`` (m),
  which must equal shepherd.yaml's L and S times the scale (within 1%: the herders plan with L and S).
  No obstacle may overlap the goal disc (rho_G + goal_clearance, scaled).
- ``herders``, ``targets``: the agent ids (unique, >= 0), e.g. ``[0, 1, 2]``: herder i's poses come
  from ``/herder_<i>/pose``, and ``herder_ids`` of the SwarmState are these, in this order.
- ``herder_radius``, ``target_radius`` (optional, m): the robots' body radii, which must equal
  shepherd.yaml's ``herder_radius`` / ``target_radius`` (a.u.) times the scale (within 1%: the herders'
  collision guard and the target law use shepherd.yaml's).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from shepherd_core.geometry import Obstacles, surface_distance
from shepherd_core.params import Params, read_yaml
from shepherd_core.time_scale import to_lab_speed, to_policy_speed

TURTLEBOT3_BURGER_MAX_SPEED = 0.22  # m/s: the default robot_max_speed
SIZE_RTOL = 0.01  # obstacle length/width in the file may differ from L, S (scaled) by this fraction

KEYS = (
    "frame",
    "scale",
    "robot_max_speed",
    "goal",
    "obstacles",
    "herders",
    "targets",
    "herder_radius",
    "target_radius",
)
REQUIRED = ("frame", "goal", "obstacles", "herders", "targets")
GOAL_KEYS = ("x", "y")
OBSTACLE_KEYS = ("x", "y", "yaw", "length", "width")
OBSTACLE_REQUIRED = ("x", "y", "yaw")


class LabLayoutError(ValueError):
    """A lab layout file is invalid; the message is one line naming the file and the key."""


def natural_scale(robot_max_speed: float, params: Params) -> float:
    """Metres per a.u. that map ``robot_max_speed`` (m per lab second) to v_H (a.u. per policy second) at
    the time scale k: k robot_max_speed / v_H (robot_max_speed / v_H at k = 1)."""
    return to_policy_speed(robot_max_speed, params.time_scale) / params.herder_speed


@dataclass(frozen=True)
class LabLayout:
    """A validated lab layout. Lengths in a.u. (goal at the origin) unless named ``_m``.

    frame: the poses' frame_id; scale: m per a.u.; goal_m: (2,) goal centre in the lab frame, m;
    obstacle_centers: (C, 2) a.u.; obstacle_yaw: (C,) rad; herder_ids: (N,) int; target_ids: (M,) int;
    source: where it was read from (for messages).
    """

    frame: str
    scale: float
    goal_m: np.ndarray
    obstacle_centers: np.ndarray
    obstacle_yaw: np.ndarray
    herder_ids: np.ndarray
    target_ids: np.ndarray
    source: str = "<layout>"

    def to_au(self, points_m: np.ndarray) -> np.ndarray:
        """Lab-frame points (..., 2) m -> a.u. with the goal at the origin."""
        return (np.asarray(points_m, dtype=float) - self.goal_m) / self.scale

    def to_au_xy(self, x_m: float, y_m: float) -> tuple[float, float]:
        """:meth:`to_au` of one point as Python floats (the bridge's per-pose path: no array built)."""
        return (x_m - self.goal_m[0].item()) / self.scale, (y_m - self.goal_m[1].item()) / self.scale

    def to_m(self, points_au: np.ndarray) -> np.ndarray:
        """a.u. points (..., 2) -> lab-frame metres."""
        return self.goal_m + self.scale * np.asarray(points_au, dtype=float)

    def obstacles(self) -> Obstacles:
        """The obstacles as a batch of one episode (what the core's kernels take)."""
        return Obstacles(self.obstacle_centers[None], self.obstacle_yaw[None])

    def describe(self, params: Params) -> str:
        """One line for the log: scale, time scale, goal and what the arena measures in metres."""
        s, k = self.scale, params.time_scale
        return (
            f"lab layout {self.source}: frame '{self.frame}', scale {s:g} m/a.u. (v_H {params.herder_speed:g} a.u./s"
            f" = {to_lab_speed(params.herder_speed * s, k):g} m/s at time scale {k:g}), goal at"
            f" ({self.goal_m[0]:g}, {self.goal_m[1]:g}) m, radius"
            f" {params.goal_radius * s:g} m; arena radius R {params.domain_radius * s:g} m;"
            f" {len(self.obstacle_centers)} obstacle(s) of {params.obstacle_length * s:g} x"
            f" {params.obstacle_width * s:g} m; {len(self.herder_ids)} herders, {len(self.target_ids)} targets"
        )


def load_lab_layout(path: str | Path, params: Params) -> LabLayout:
    """Read and validate the lab layout YAML at ``path`` against ``params`` (LabLayoutError, one line)."""
    path = Path(path)
    return parse_lab_layout(read_yaml(path, LabLayoutError, "lab layout"), params, str(path))


def parse_lab_layout(raw: Any, params: Params, source: str = "<layout>") -> LabLayout:
    """Validate a parsed lab layout mapping (see the module docstring) and build the :class:`LabLayout`."""

    def error(message: str) -> LabLayoutError:
        return LabLayoutError(f"{source}: {message}")

    if not isinstance(raw, Mapping):
        raise error(f"a lab layout must be a mapping of key: value, got {type(raw).__name__}")
    _check_keys(raw, KEYS, REQUIRED, "", error)
    frame = raw["frame"]
    if not isinstance(frame, str) or not frame:
        raise error(f"'frame' must be a non-empty string, got {frame!r}")
    if "scale" in raw and "robot_max_speed" in raw:
        raise error("give 'scale' (m per a.u.) or 'robot_max_speed' (m/s), not both")
    if "scale" in raw:
        scale = _positive(raw["scale"], "scale", error)
    else:
        speed = _positive(raw.get("robot_max_speed", TURTLEBOT3_BURGER_MAX_SPEED), "robot_max_speed", error)
        scale = natural_scale(speed, params)
    goal = raw["goal"]
    if not isinstance(goal, Mapping):
        raise error(f"'goal' must be a mapping {{x, y}} in m, got {goal!r}")
    _check_keys(goal, GOAL_KEYS, GOAL_KEYS, "goal.", error)
    goal_m = np.array([_number(goal[k], f"goal.{k}", error) for k in GOAL_KEYS])
    centers, yaw = _obstacles(raw["obstacles"], scale, goal_m, params, error)
    herders = _ids(raw["herders"], "herders", error)
    targets = _ids(raw["targets"], "targets", error)
    for key in ("herder_radius", "target_radius"):
        if key in raw:
            _check_radius(_number(raw[key], key, error), getattr(params, key), key, scale, error)
    return LabLayout(frame, scale, goal_m, centers, yaw, herders, targets, source)


def _obstacles(items: Any, scale: float, goal_m: np.ndarray, params: Params, error) -> tuple[np.ndarray, np.ndarray]:
    """Obstacle centres (C, 2) a.u. and yaws (C,) rad of the file's list, checked against ``params``."""
    if not isinstance(items, list):
        raise error("'obstacles' must be a list of {x, y, yaw} (m, m, rad); [] for an open field")
    sizes = (("length", params.obstacle_length, "L"), ("width", params.obstacle_width, "S"))
    centers, yaws = [], []
    for i, item in enumerate(items):
        where = f"obstacles[{i}]"
        if not isinstance(item, Mapping):
            raise error(f"'{where}' must be a mapping {{x, y, yaw}}, got {item!r}")
        _check_keys(item, OBSTACLE_KEYS, OBSTACLE_REQUIRED, f"{where}.", error)
        xy = np.array([_number(item[k], f"{where}.{k}", error) for k in ("x", "y")])
        yaws.append(_number(item["yaw"], f"{where}.yaw", error))
        centers.append((xy - goal_m) / scale)
        for key, au, symbol in sizes:
            if key in item:
                given, expected = _positive(item[key], f"{where}.{key}", error), au * scale
                if abs(given - expected) > SIZE_RTOL * expected:
                    raise error(
                        f"'{where}.{key}' = {given:g} m disagrees with shepherd.yaml's {symbol} = {au:g} a.u. x "
                        f"scale {scale:g} m/a.u. = {expected:g} m (herders plan with {symbol}; tolerance 1%)"
                    )
    c, yaw = np.array(centers, dtype=float).reshape(-1, 2), np.array(yaws, dtype=float)
    if not len(c):
        return c, yaw
    clearance = surface_distance(np.zeros((1, 1, 2)), Obstacles(c[None], yaw[None]), params)[0, 0]
    limit = params.goal_radius + params.goal_clearance
    for i in np.flatnonzero(clearance <= limit):
        x, y = goal_m + scale * c[i]
        raise error(
            f"obstacle {i} at ({x:g}, {y:g}) m overlaps the goal disc (radius {limit * scale:g} m about "
            f"({goal_m[0]:g}, {goal_m[1]:g}) m): its surface is {clearance[i] * scale:g} m from the goal centre"
        )
    return c, yaw


def _check_radius(given_m: float, au: float, key: str, scale: float, error) -> None:
    """A body radius of the file (m) against shepherd.yaml's (a.u.) times the scale, within SIZE_RTOL."""
    expected = au * scale
    if given_m < 0 or abs(given_m - expected) > SIZE_RTOL * max(expected, 1e-12):
        raise error(
            f"'{key}' = {given_m:g} m disagrees with shepherd.yaml's {key} = {au:g} a.u. x scale {scale:g} m/a.u. "
            f"= {expected:g} m (set shepherd.yaml's {key} to {max(given_m, 0.0) / scale:.4g} a.u.; tolerance 1%)"
        )


def _check_keys(raw: Mapping, allowed: tuple[str, ...], required: tuple[str, ...], prefix: str, error) -> None:
    for key in raw:
        if key not in allowed:
            raise error(f"unknown key '{prefix}{key}' (allowed: {', '.join(allowed)})")
    for key in required:
        if key not in raw:
            raise error(f"missing key '{prefix}{key}'")


def _number(value: Any, name: str, error) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise error(f"'{name}' must be a finite number, got {value!r}")
    return float(value)


def _positive(value: Any, name: str, error) -> float:
    v = _number(value, name, error)
    if v <= 0:
        raise error(f"'{name}' must be > 0, got {value!r}")
    return v


def _ids(values: Any, name: str, error) -> np.ndarray:
    if not isinstance(values, list) or not values:
        raise error(f"'{name}' must be a non-empty list of ids, got {values!r}")
    for v in values:
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise error(f"'{name}' must hold integer ids >= 0, got {v!r}")
    if len(set(values)) != len(values):
        dup = sorted({v for v in values if values.count(v) > 1})
        raise error(f"'{name}' repeats ids {dup}")
    return np.array(values, dtype=np.int64)


def lab_layout_dict(
    frame: str,
    scale: float,
    goal_m: tuple[float, float],
    centers_au: np.ndarray,
    yaw: np.ndarray,
    herder_ids: list[int],
    target_ids: list[int],
    params: Params,
) -> dict:
    """The YAML mapping of a layout whose obstacles (C, 2) a.u. / (C,) rad are given in the core's frame
    (e.g. a simulated episode's): centres written in metres, sizes L, S scaled."""
    goal = np.asarray(goal_m, dtype=float)
    obstacles = [
        {
            "x": float(goal[0] + scale * c[0]),
            "y": float(goal[1] + scale * c[1]),
            "yaw": float(a),
            "length": float(params.obstacle_length * scale),
            "width": float(params.obstacle_width * scale),
        }
        for c, a in zip(np.asarray(centers_au, dtype=float).reshape(-1, 2), np.asarray(yaw, dtype=float).reshape(-1))
    ]
    return {
        "frame": frame,
        "scale": float(scale),
        "goal": {"x": float(goal[0]), "y": float(goal[1])},
        "obstacles": obstacles,
        "herders": [int(i) for i in herder_ids],
        "targets": [int(j) for j in target_ids],
        "herder_radius": float(params.herder_radius * scale),
        "target_radius": float(params.target_radius * scale),
    }
