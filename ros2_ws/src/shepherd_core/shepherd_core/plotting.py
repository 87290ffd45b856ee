"""Drawing helpers shared by every figure: the matplotlib set-up, the obstacle, the goal disc, Fig. 4.

The outline is ``geometry.obstacle_outline`` (the zero set of ``geometry.signed_distance``);
matplotlib is imported only inside the functions, so importing this module costs nothing on a
headless robot.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from shepherd_core.geometry import obstacle_outline
from shepherd_core.params import Params


DPI = 150  # every PNG the tools write
COLORS = {"targets": "m", "herders": "tab:blue", "goal": "tab:green"}


def pyplot():
    """``matplotlib.pyplot`` on the headless Agg backend: the one matplotlib set-up of the tools."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: Path) -> Path:
    """Lay out ``fig``, write it to ``path`` (PNG, DPI dots per inch; parents created), close it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    pyplot().close(fig)
    return path


def radial_profile(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean and (population) std of the agents' distance from the goal centre.

    points: (..., P, 2) a.u. -> mean (...,), std (...,) a.u., over the P agents.
    """
    r = np.hypot(points[..., 0], points[..., 1])
    return r.mean(axis=-1), r.std(axis=-1)


def draw_radial(
    ax,
    t: np.ndarray,
    targets: tuple[np.ndarray, np.ndarray],
    herders: tuple[np.ndarray, np.ndarray],
    params: Params,
    t_g: float | None = None,
    chi: np.ndarray | None = None,
) -> None:
    """The paper's Fig. 4 on ``ax``: mean ± std radius of targets and herders over time, goal radius.

    t: (K,) s; ``targets`` and ``herders``: (mean (K,), std (K,)) in a.u., e.g. from
    :func:`radial_profile`; ``t_g``: gathering time in s (a dotted line), None if not gathered;
    ``chi`` (K,): with an episode that ran past t_g (a hold phase, :mod:`shepherd_core.hold`),
    chi(t) on a right-hand axis and the hold shaded.
    """
    for (mean, std), key in ((targets, "targets"), (herders, "herders")):
        ax.plot(t, mean, color=COLORS[key], lw=1.2, label=f"{key}: mean radius")
        ax.fill_between(t, mean - std, mean + std, color=COLORS[key], alpha=0.2, lw=0, label=f"{key}: ± std")
    ax.axhline(params.goal_radius, color=COLORS["goal"], ls="--", lw=1.2, label=r"goal radius $\rho_G$")
    if t_g is not None:
        ax.axvline(t_g, color="0.4", ls=":", lw=1.0, label=f"$t_g$ = {t_g:.2f} s")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("distance from goal centre [a.u.]")
    if len(t) > 1:
        ax.set_xlim(t[0], t[-1])
    ax.set_ylim(bottom=0)
    ax.legend(loc="upper right", fontsize=7, framealpha=0.9)
    if chi is not None:
        draw_hold_chi(ax, t, chi, t_g)


def draw_hold_chi(ax, t: np.ndarray, chi: np.ndarray, t_g: float | None) -> None:
    """chi(t) (K,) on a right-hand axis of ``ax`` over t (K,) s, the hold (t > t_g) shaded, chi = 0.99 dotted."""
    right = ax.twinx()
    right.plot(t, chi, color="k", lw=0.9, label=r"$\chi(t)$")
    right.axhline(0.99, color="k", ls=":", lw=0.7)
    if t_g is not None and len(t) and t[-1] > t_g:
        ax.axvspan(t_g, t[-1], color="0.85", alpha=0.5, lw=0, zorder=0)
        right.text(t_g, 0.02, " hold", fontsize=7, va="bottom")
    right.set_ylim(0.0, 1.02)
    right.set_ylabel(r"$\chi$ (fraction in the goal)")
    right.legend(loc="lower right", fontsize=7, framealpha=0.9)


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
