"""Drawing helpers shared by every figure: the rounded-rectangle obstacle and the goal disc.

The outline is ``geometry.obstacle_outline`` (the zero set of ``geometry.signed_distance``);
matplotlib is imported only inside the functions, so importing this module costs nothing on a
headless robot.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from shepherd_core.geometry import obstacle_outline
from shepherd_core.params import Params


def obstacle_patch(center: np.ndarray, yaw: float, params: Params, **style: Any):
    """A matplotlib Polygon of the obstacle; ``style`` goes to the patch (default grey fill)."""
    from matplotlib.patches import Polygon

    kw = {"facecolor": "0.55", "edgecolor": "0.2", "linewidth": 1.0, "zorder": 2}
    kw.update(style)
    return Polygon(obstacle_outline(center, yaw, params), closed=True, **kw)


def goal_patch(params: Params, **style: Any):
    """A matplotlib Circle of the goal disc (radius rho_G at the origin)."""
    from matplotlib.patches import Circle

    kw = {"facecolor": (0.2, 0.7, 0.3, 0.25), "edgecolor": "tab:green", "linewidth": 1.2, "zorder": 1}
    kw.update(style)
    return Circle((0.0, 0.0), params.goal_radius, **kw)


def draw_environment(ax, centers: np.ndarray, yaws: np.ndarray, params: Params, domain: bool = True) -> None:
    """Goal disc, obstacles (centres (C, 2), yaws (C,)) and, optionally, the initial disc of radius R on ``ax``."""
    draw_goal(ax, params)
    draw_obstacles(ax, centers, yaws, params)
    if domain:
        draw_domain(ax, params)
    ax.set_aspect("equal")


def draw_domain(ax, params: Params) -> None:
    """The initial disc Omega_0 (radius R) as a dotted circle on ``ax``."""
    from matplotlib.patches import Circle

    ax.add_patch(Circle((0.0, 0.0), params.domain_radius, fill=False, linestyle=":", edgecolor="0.6", zorder=0))


def draw_goal(ax, params: Params) -> None:
    """The goal disc on ``ax``."""
    ax.add_patch(goal_patch(params))


def draw_obstacles(ax, centers: np.ndarray, yaws: np.ndarray, params: Params, **style: Any) -> None:
    """Every obstacle (centres (C, 2), yaws (C,)) on ``ax``."""
    for center, yaw in zip(np.asarray(centers, dtype=float).reshape(-1, 2), np.asarray(yaws, dtype=float).reshape(-1)):
        ax.add_patch(obstacle_patch(center, float(yaw), params, **style))
