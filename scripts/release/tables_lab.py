"""The lab's tables (docs/real-robots.md): its arithmetic (arena -> scale, top speed -> time scale k,
body radius in a.u., episode duration, for a few robots) and the lab study (results/lab, made by
scripts/studies/lab: the time scale, bodies and the collision guard, robot targets; each row states
its criterion and whether the record meets it).

The robots' figures are constants below with their sources; the only record read is the 10H-100T
headline evaluation (its mean t_g). The conversions are shepherd_core.time_scale's.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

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


LAB = "results/lab"
HOLONOMIC_10H100T = "results/multi/10h100t_search_ppo/results.json"  # seeds 0..999; the rows use 0..199
KINDS = ("hh", "ht", "tt")
LAMBDA = 2.5  # the interaction radius of shepherd.yaml (Table I)
RADII = ((0.6, "5h10t_r06"), (0.75, "5h10t_r075"), (0.9, "5h10t_r09"))  # the body-radius sweep, 5H-10T C=1


def rows_of(rel: str, seeds: range | None = None) -> list[dict[str, Any]]:
    rows = r.episodes(rel)
    return [x for x in rows if seeds is None or x["seed"] in seeds]


def contact_fraction(rows: Sequence[dict[str, Any]], kind: str) -> float:
    """Steps with a contact of ``kind`` (hh, ht, tt) over all steps of ``rows``."""
    steps = sum(x["steps"] for x in rows)
    return sum(x.get(f"contact_steps_{kind}", 0) for x in rows) / steps if steps else math.nan


def min_distance(rows: Sequence[dict[str, Any]], kind: str) -> float:
    """The smallest centre distance minus the radii of ``kind`` over every episode (nan: no such pairs)."""
    values = [x.get(f"min_distance_{kind}") for x in rows]
    values = [v for v in values if v is not None and math.isfinite(v)]
    return min(values) if values else math.nan


def contacts(rows: Sequence[dict[str, Any]]) -> str:
    """'0 / 0 / 0.02%' of the steps with herder-herder, herder-target, target-target contact."""
    return " / ".join(
        "0" if contact_fraction(rows, k) == 0 else f"{100 * contact_fraction(rows, k):.2g}%" for k in KINDS
    )


def gaps(rows: Sequence[dict[str, Any]]) -> str:
    """'0.12 / 0.05 / -0.01': the smallest gap (a.u.) between bodies, per pair kind."""
    return " / ".join("-" if math.isnan(min_distance(rows, k)) else f"{min_distance(rows, k):.2f}" for k in KINDS)


def tg_ratio(rows: Sequence[dict[str, Any]], ref: Sequence[dict[str, Any]]) -> float:
    """Mean t_g of ``rows`` over the mean t_g of ``ref``, over the seeds both gathered."""
    ok = {x["seed"]: x for x in ref if x["success"]}
    pairs = [(x, ok[x["seed"]]) for x in rows if x["success"] and x["seed"] in ok]
    if not pairs:
        return math.nan
    return float(np.mean([a["gathering_step"] for a, _ in pairs]) / np.mean([b["gathering_step"] for _, b in pairs]))


def success(rows: Sequence[dict[str, Any]]) -> float:
    return r.successes(rows) / len(rows) if rows else math.nan


def verdict(ok: bool) -> str:
    return "yes" if ok else "**no**"


def evaluated_row(
    case: str, target: str, rel: str, ref: Sequence[dict[str, Any]], check: Callable[..., bool], base: str
) -> list[str]:
    rows = rows_of(f"{LAB}/{rel}/results.json")
    prm = r.report(f"{LAB}/{rel}/results.json")["params"]
    bodies = prm.get("herder_radius", 0.0) > 0 or prm.get("target_radius", 0.0) > 0
    ratio = tg_ratio(rows, ref)
    return [
        f"{case} ({r.link(f'{LAB}/{rel}/summary.md', rel, base)})",
        target,
        r.rate(r.successes(rows), len(rows)),
        r.mean_std(r.tg(rows)),
        f"{ratio:.2f}x",
        contacts(rows) if bodies else "- (points)",
        gaps(rows) if bodies else "-",
        verdict(check(rows, ratio)),
    ]


def no_contact(rows: Sequence[dict[str, Any]], kinds: Sequence[str]) -> bool:
    return all(contact_fraction(rows, k) == 0 for k in kinds)


def time_scale_row(base: str) -> list[str]:
    rec = r.json_file(f"{LAB}/time_scale_k3.json")
    c = rec["comparison"]
    k1, k = rec["k1"]["episodes"], rec["k"]["episodes"]
    lab_ok = all(b["t_g_lab_s"] == rec["k"]["time_scale"] * a["t_g_s"] for a, b in zip(k1, k) if a["t_g_s"] is not None)
    return [
        f"time scale k = 3, holonomic, 10H-100T C=3 ({r.link(f'{LAB}/time_scale_k3.json', None, base)})",
        "bit-identical to k = 1 step for step",
        f"{c['identical_episodes']} of {c['episodes']} episodes identical over {c['steps_compared']} steps",
        "-",
        "t_g in lab s = 3x" if lab_ok else "lab times differ",
        "-",
        "-",
        verdict(c["identical"] and lab_ok),
    ]


def diffusion_row(base: str) -> list[str]:
    parts, ok = [], True
    for k in (1, 11):
        rec = r.json_file(f"{LAB}/diffusion_k{k}.json")
        err = rec["d_measured"] / rec["d_target"] - 1
        ok &= abs(err) <= 0.10
        parts.append(f"k = {k}: {rec['d_measured']:.4f} ({100 * err:+.1f}%)")
    links = ", ".join(r.link(f"{LAB}/diffusion_k{k}.json", None, base) for k in (1, 11))
    return (
        [f"effective D of free robot targets ({links})", "within 10% of D = 0.1", "; ".join(parts)]
        + ["-"] * 4
        + [verdict(ok)]
    )


def lab(base: str) -> str:
    """The lab study's table (docs/real-robots.md, docs/results.md)."""
    holo = rows_of(HOLONOMIC_10H100T, range(200))
    p5 = rows_of(f"{LAB}/5h10t_points/results.json")
    p5_held = rows_of(f"{LAB}/5h10t_points_heldout/results.json")
    rows = [time_scale_row(base)]
    for k in (1, 2, 4):
        target = ">= 99%" + ("; <= 1.3x holonomic" if k == 4 else "")
        rows.append(
            evaluated_row(
                f"unicycle herders, 2.84 rad/s, k = {k}, 10H-100T C=3",
                target,
                f"unicycle_k{k}",
                holo,
                lambda x, q, k=k: success(x) >= 0.99 and (k != 4 or q <= 1.3),
                base,
            )
        )

    rows.append(
        evaluated_row(
            "the same at k = 4, point offset 0.25",
            "<= 1.3x holonomic",
            "unicycle_k4_l025",
            holo,
            lambda x, q: success(x) >= 0.99 and q <= 1.3,
            base,
        )
    )

    def lab_size(x: Sequence[dict[str, Any]], q: float) -> bool:
        return success(x) >= 0.99 and no_contact(x, ("hh", "ht")) and contact_fraction(x, "tt") <= 0.001 and q <= 1.3

    lab_target = ">= 99%; no hh, ht contact; tt <= 0.1%; <= 1.3x points"
    rows.append(evaluated_row("5H-10T C=1, r = 0.3, point targets", lab_target, "5h10t_r03", p5, lab_size, base))
    rows.append(
        evaluated_row("the same, held-out seeds 1000..1199", lab_target, "5h10t_r03_heldout", p5_held, lab_size, base)
    )
    rows.append(
        evaluated_row(
            "robot targets, unicycle herders, r = 0.3, k = 11, 5H-10T C=1",
            ">= 95%; no contact of any kind",
            "5h10t_robots_r03_k11",
            p5,
            lambda x, q: success(x) >= 0.95 and no_contact(x, KINDS),
            base,
        )
    )
    rows.append(
        evaluated_row(
            "10H-100T C=3, r = 0.3",
            ">= 99%; no herder contact; tt <= 1%; <= 1.5x points",
            "10h100t_r03",
            holo,
            lambda x, q: (
                success(x) >= 0.99 and no_contact(x, ("hh", "ht")) and contact_fraction(x, "tt") <= 0.01 and q <= 1.5
            ),
            base,
        )
    )
    for r_body, name in RADII:
        rows.append(
            evaluated_row(
                f"5H-10T C=1, r = {r_body:g} ({r_body * 2 / LAMBDA:.2f} lambda apart)",
                "measured",
                name,
                p5,
                lambda x, q: True,
                base,
            )
        )
    rows.append(diffusion_row(base))
    header = [
        "case",
        "criterion",
        "success",
        "t_g [steps]",
        "t_g / reference",
        "contact hh / ht / tt [% of steps]",
        "closest gap hh / ht / tt [a.u.]",
        "met",
    ]
    return r.table(header, rows) + (
        "\n\nSeeds 0..199 unless stated; t_g in steps of dt = 0.01 s of the policy's time (lab time: k x). "
        "References: the same seeds at r = 0 (point targets, 5H-10T: "
        f"{r.link(f'{LAB}/5h10t_points/summary.md', '5h10t_points', base)}; 10H-100T and the unicycles: "
        f"{r.link(HOLONOMIC_10H100T, '10h100t_search_ppo', base)}), over the seeds both gathered. "
        "A gap is the centre distance minus the two radii; a contact is a gap below 0."
    )


def lab_radius(base: str) -> str:
    """The largest body radius of the sweep at which 5H-10T C=1 still gathers >= 99% of its episodes,
    and at what t_g, from the records."""
    p5 = rows_of(f"{LAB}/5h10t_points/results.json")
    sweep = [(0.3, "5h10t_r03"), *RADII]
    herds = [(r_body, rows_of(f"{LAB}/{name}/results.json")) for r_body, name in sweep]
    ok = [(r_body, rows) for r_body, rows in herds if success(rows) >= 0.99]
    if not ok:
        return "No radius of the sweep gathers 99% of 5H-10T C=1."
    r_body, rows = ok[-1]
    worst = [(x, rows) for x, rows in herds if x > r_body]
    tail = (
        f" At r = {worst[0][0]:g} it gathers {100 * success(worst[0][1]):.1f}% at {tg_ratio(worst[0][1], p5):.2f}x."
        if worst
        else ""
    )
    return (
        f"The stack still herds 5H-10T C=1 (>= 99% of 200 episodes) with bodies up to r_H = r_T = {r_body:g} a.u., "
        f"r_H + r_T = {2 * r_body / LAMBDA:.2f} lambda, at {tg_ratio(rows, p5):.2f}x the t_g of points.{tail}"
    )


TABLES: dict[str, Callable[[str], str]] = {"lab_scales": lab_scales, "lab": lab, "lab_radius": lab_radius}
