"""The lab study's table: the time scale, bodies and the collision guard, robot targets (results/lab,
made by scripts/studies/lab). Each row states the issue's criterion and whether the record meets it."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

import records as r

LAB = "results/lab"
HOLONOMIC_10H100T = "results/multi/10h100t_search_ppo/results.json"  # seeds 0..999; the rows use 0..199
KINDS = ("hh", "ht", "tt")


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
    ratio = tg_ratio(rows, ref)
    return [
        f"{case} ({r.link(f'{LAB}/{rel}/summary.md', rel, base)})",
        target,
        r.rate(r.successes(rows), len(rows)),
        r.mean_std(r.tg(rows)),
        f"{ratio:.2f}x",
        contacts(rows),
        gaps(rows),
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
    rows.append(evaluated_row("5H-10T C=1, r = 0.9", "measured", "5h10t_r09", p5, lambda x, q: True, base))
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


TABLES: dict[str, Callable[[str], str]] = {"lab": lab}
