"""A lab's arithmetic (docs/real-robots.md): arena -> scale, top speed -> time scale k, body radius
in a.u., episode duration, for a few robots.

The robots' figures are constants below with their sources; the only record read is the 10H-100T
headline evaluation (its mean t_g). The conversions are shepherd_core.time_scale's.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import records as r
import tables_paper as paper
from shepherd_core.params import load_params
from shepherd_core.time_scale import lab_time, to_lab_speed


@dataclass(frozen=True)
class Robot:
    """A robot and its lab: top speed m/s, body radius m, arena width x height m, where the figures come from."""

    name: str
    top_speed: float
    radius: float
    arena: tuple[float, float]
    source: str


ROBOTS = (
    Robot(
        "TurtleBot3 Burger",
        0.22,
        0.105,
        (5.0, 5.0),
        "ROBOTIS e-Manual, TurtleBot3 specifications (max translational velocity 0.22 m/s, 138 x 178 mm); "
        "radius: turtlebot3_navigation2's burger.yaml robot_radius 0.105 m; arena: an example 5 x 5 m floor",
    ),
    Robot(
        "TurtleBot4",
        0.31,
        0.17,
        (5.0, 5.0),
        "Clearpath TurtleBot 4 user manual (max linear velocity 0.31 m/s in safe mode; iRobot Create 3 base, "
        "342 mm across); arena: an example 5 x 5 m floor",
    ),
    Robot(
        "Robotarium GRITSbot",
        0.2,
        0.055,
        (3.2, 2.0),
        "the Robotarium's simulator rps (max_linear_velocity 0.2 m/s, robot_diameter 0.11 m, boundaries 3.2 x 2 m)",
    ),
)

# Half side A (a.u.) of the goal-centred square the episodes need: agents start in the disc of radius
# R = 25 a.u., targets get pushed beyond it and herders go round them. Over 40 episodes of 10H-100T C=3
# (python experiments/time_scale/extent.py --episodes 40 [--herder-model unicycle]) the farthest herder
# reached max(|x|, |y|) = 29.0 a.u. (unicycles: 29.0), the farthest target 28.0 (28.2): A = R + 5 a.u.
HALF_SIDE_AU = 30.0
BODY_AU = 0.3  # the body radius the last column sizes the arena for (a Burger at 0.35 m per a.u.)


@dataclass(frozen=True)
class LabPlan:
    """What a robot's lab gives: scale m/a.u., arena w x h a.u., time scales k (the smallest integers for
    |v| <= v_H and for the diagonal 8 sqrt(2)), body radius a.u.; and for bodies of BODY_AU: the arena's
    shorter side m and its k."""

    scale: float
    arena_au: tuple[float, float]
    k: int
    k_diagonal: int
    radius_au: float
    side_for_body_m: float
    k_for_body: int


def lab_plan(robot: Robot, herder_speed: float, half_side_au: float = HALF_SIDE_AU) -> LabPlan:
    """The arithmetic of docs/real-robots.md for ``robot``: scale = min(w, h) / (2 A); k the smallest
    integer with v_H scale / k <= top speed (and 8 sqrt(2) scale / k for k_diagonal); r / scale a.u."""
    scale = min(robot.arena) / (2.0 * half_side_au)
    body_scale = robot.radius / BODY_AU

    def smallest_k(speed_au: float, s: float) -> int:
        k = max(1, math.ceil(speed_au * s / robot.top_speed - 1e-9))
        assert to_lab_speed(speed_au * s, k) <= robot.top_speed * (1 + 1e-9)
        return k

    return LabPlan(
        scale=scale,
        arena_au=(robot.arena[0] / scale, robot.arena[1] / scale),
        k=smallest_k(herder_speed, scale),
        k_diagonal=smallest_k(herder_speed * math.sqrt(2.0), scale),
        radius_au=robot.radius / scale,
        side_for_body_m=2.0 * half_side_au * body_scale,
        k_for_body=smallest_k(herder_speed, body_scale),
    )


def lab_scales(base: str) -> str:
    params = load_params()
    summary = r.report(paper.MULTI["policy"])["controllers"]["policy"]["summary"]
    t_g = summary["t_g_s"]["mean"]
    rows = []
    for robot in ROBOTS:
        p = lab_plan(robot, params.herder_speed)
        rows.append(
            [
                robot.name,
                f"{robot.top_speed:g}",
                f"{robot.radius:g}",
                f"{robot.arena[0]:g} x {robot.arena[1]:g}",
                f"{p.scale:.4f}",
                f"{p.arena_au[0]:.0f} x {p.arena_au[1]:.0f}",
                f"{p.k} ({p.k_diagonal})",
                f"{p.radius_au:.2f} ({p.radius_au / params.interaction_radius:.2f})",
                f"{lab_time(t_g, p.k) / 60:.1f} min",
                f"{p.side_for_body_m:.0f} m, k {p.k_for_body}, {lab_time(t_g, p.k_for_body) / 60:.1f} min",
            ]
        )
    header = [
        "robot",
        "top speed [m/s]",
        "radius [m]",
        "arena [m]",
        "scale [m/a.u.]",
        "arena [a.u.]",
        "k (diagonal)",
        "radius [a.u.] (r / lambda)",
        "episode: k mean t_g",
        f"for r = {BODY_AU:g} a.u.: arena side, k, episode",
    ]
    sources = "; ".join(f"{robot.name}: {robot.source}" for robot in ROBOTS)
    return (
        r.table(header, rows)
        + f"\n\nArena half side A = {HALF_SIDE_AU:g} a.u. on the shorter side; k: the smallest integer with"
        " |v| <= v_H (the unicycles' disc limit) within the top speed, in parentheses with the holonomic box's"
        f" diagonal 8 sqrt(2); mean t_g = {t_g:.2f} s of the policy's time, holonomic herders, from"
        f" {r.link(paper.MULTI['policy'], None, base)} (10H-100T C=3, seeds 0..999). Sources: {sources}."
    )


TABLES: dict[str, Callable[[str], str]] = {"lab_scales": lab_scales}
