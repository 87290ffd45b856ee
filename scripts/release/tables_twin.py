"""The lab twin's tables (docs/lab.md): results/twin, made by scripts/studies/twin.

Each twin cell is one `scripts/twin` run, its records in ``episodes.jsonl`` (one per episode, tagged
with the cell: gathered, t_g in lab s and policy steps, robot_sim's contacts per pair kind and
closest gaps in m, faults, the drill's measures); ``eval_<cell>`` is the evaluator on the same seeds
with the cell's physics and herding files. Each row
states its criterion and whether the records meet it.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

import records as r

TWIN = "results/twin"
KINDS = ("herder_herder", "herder_target", "target_target", "herder_obstacle", "target_obstacle")
SHORT = {
    "herder_herder": "hh",
    "herder_target": "ht",
    "target_target": "tt",
    "herder_obstacle": "ho",
    "target_obstacle": "to",
}
STATE_TIMEOUT_S = 0.5  # the herders' and the target driver's default state_timeout_s (safety.py)
# What the trace adds to a reaction: one staleness check (safety.CHECK_RATE_HZ, 0.02 s), one pose
# capture of the trace (0.01 s) and the DDS hops of the command.
REACTION_S = 0.05
BASE_TIMEOUT_S = 0.5  # robot_sim's command_timeout_s in the study
BRAKE_S = 1.2 / 10.0  # the omni bases' braking from 1.2 m/s at 10 m/s^2


RECORDS = f"{TWIN}/episodes.jsonl"


def twin_rows(cell: str) -> list[dict[str, Any]]:
    """The episode records of twin cell ``cell``."""
    text = r.path(RECORDS).read_text()
    rows = [json.loads(line) for line in text.splitlines() if line.strip()]
    return [x for x in rows if x["cell"] == cell]


def gathered(rows: Sequence[dict[str, Any]]) -> int:
    return sum(1 for x in rows if x["gathered"])


def faults(rows: Sequence[dict[str, Any]]) -> str:
    """The episodes' faults (a process that died or exited non-zero, robot_sim's), 'none'."""
    found = [f"seed {x['seed']}: {'; '.join(x['faults'])}" for x in rows if x["faults"]]
    return "; ".join(found) or "none"


def with_contacts(rows: Sequence[dict[str, Any]]) -> int:
    return sum(1 for x in rows if x["contacts"])


def contact_kinds(rows: Sequence[dict[str, Any]]) -> str:
    """Episodes with a contact of each kind that had any, e.g. 'ht 2' ('none')."""
    parts = [f"{SHORT[k]} {sum(1 for x in rows if x['contact_steps'][k])}" for k in KINDS]
    parts = [p for p in parts if not p.endswith(" 0")]
    return ", ".join(parts) or "none"


def closest(rows: Sequence[dict[str, Any]]) -> str:
    """The closest gap (mm) of the body pairs hh / ht / tt and to obstacles ho / to over the cell."""
    gap = lambda k: min(x["min_gap_m"][k] for x in rows) * 1e3  # noqa: E731
    return " / ".join(f"{gap(k):.1f}" for k in KINDS)


def tg_lab(rows: Sequence[dict[str, Any]]) -> str:
    values = [x["t_g_lab_s"] for x in rows if x["gathered"]]
    return r.mean_std(values, 1) if values else "-"


def eval_ratio(cell: str, rows: Sequence[dict[str, Any]]) -> str:
    """Twin t_g over the evaluator's on the seeds both gathered (policy steps), and the evaluator's success."""
    ev = {x["seed"]: x for x in r.episodes(f"{TWIN}/eval_{cell}/results.json")}
    pairs = [
        (x["t_g_steps"], (ev[x["seed"]]["t_g_steps"] if ev[x["seed"]]["success"] else None))
        for x in rows
        if x["gathered"] and x["seed"] in ev
    ]
    pairs = [(a, b) for a, b in pairs if b is not None]
    ok = r.successes(list(ev.values()))
    ratio = np.mean([a for a, _ in pairs]) / np.mean([b for _, b in pairs]) if pairs else math.nan
    return f"{ratio:.2f}x (evaluator {ok}/{len(ev)})"


def episode_row(case: str, cell: str, target: str, need: Callable[[int], int], base: str) -> list[str]:
    rows = twin_rows(cell)
    n, ok = len(rows), gathered(rows)
    met = ok >= need(n) and with_contacts(rows) == 0
    return [
        f"{case} ({r.link(RECORDS, cell, base)})",
        target,
        f"{ok}/{n}",
        tg_lab(rows),
        eval_ratio(cell, rows),
        f"{with_contacts(rows)} ({contact_kinds(rows)})",
        closest(rows),
        faults(rows),
        "yes" if met else "**no**",
    ]


def twin(base: str) -> str:
    """The twin's episodes: omni robots at three latencies, Burger-like unicycles."""
    rows = [
        episode_row(
            f"omni robots, k = 2, {ms} ms latency, 1% drops",
            f"omni_{ms}ms",
            f">= {'10/10' if ms < 50 else '9/10'}; 0 contacts",
            (lambda n: n) if ms < 50 else (lambda n: math.ceil(0.9 * n)),
            base,
        )
        for ms in (0, 20, 50)
    ]
    rows.append(
        episode_row(
            "Burger-like unicycles, k = 11, 20 ms latency, 1% drops",
            "burger_20ms",
            ">= 9/10; 0 contacts",
            lambda n: math.ceil(0.9 * n),
            base,
        )
    )
    header = [
        "case",
        "criterion",
        "gathered",
        "t_g [lab s]",
        "t_g / evaluator",
        "episodes with contacts",
        "closest gap hh / ht / tt / ho / to [mm]",
        "faults",
        "met",
    ]
    return r.table(header, rows) + (
        "\n\n3H-6T C=1, 0.3 m/a.u., bodies 0.3 a.u. (0.09 m), seeds 0..E-1, robot targets, the policy controller, "
        "scripts/twin in real time on the 2-core AMD EPYC VM. t_g / evaluator: the twin's t_g in policy steps over "
        "the evaluator's on the same seeds with the same physics file, over the seeds both gathered. A gap is the "
        "centre distance minus the radii (to an obstacle: minus the radius); a contact is a gap below 0. "
        "A fault is a process of the episode that died or exited non-zero (the criterion counts gathering and "
        "contacts; faults are listed)."
    )


def drills(base: str) -> str:
    """The fault drills (scripts/twin --drill)."""
    estop, bridge, herder = (twin_rows(f"drill_{d}") for d in ("estop", "bridge_stop", "herder_stop"))
    worst = lambda rows, key: max((x.get(key) if x.get(key) is not None else math.inf) for x in rows)  # noqa: E731
    stop_s, late = worst(estop, "stop_s"), max(x.get("late_max_speed", math.inf) for x in estop)
    resumed = all(x.get("moved_after_off") for x in estop)
    zero_s = worst(bridge, "zero_s")
    base_s = worst(herder, "base_stop_s")
    link = lambda d: r.link(RECORDS, f"drill_{d}", base)  # noqa: E731
    rows = [
        [
            f"e-stop on at 8 lab s, a herder started during the stop, off ({link('estop')})",
            "every robot < 1 cm/s within 0.5 s; the late herder never moves; off resumes and it gathers",
            f"all still after {stop_s:.2f} s; late herder max {late * 1e3:.1f} mm/s; "
            f"resumed: {'yes' if resumed else 'no'}",
            f"{gathered(estop)}/{len(estop)}",
            faults(estop),
            "yes" if stop_s <= 0.5 and late < 0.01 and resumed and gathered(estop) == len(estop) else "**no**",
        ],
        [
            f"pose bridge SIGSTOPped 3 s at 8 lab s ({link('bridge_stop')})",
            f"every herder and the target driver publish zero within state_timeout_s ({STATE_TIMEOUT_S:g} s) "
            f"+ {REACTION_S:g} s; after SIGCONT it gathers",
            f"all zero after {zero_s:.2f} s",
            f"{gathered(bridge)}/{len(bridge)}",
            faults(bridge),
            "yes" if zero_s <= STATE_TIMEOUT_S + REACTION_S and gathered(bridge) == len(bridge) else "**no**",
        ],
        [
            f"herder 0 SIGSTOPped at 8 lab s, for good ({link('herder_stop')})",
            f"its robot stops at the base timeout ({BASE_TIMEOUT_S:g} s) + braking ({BRAKE_S:g} s) + {REACTION_S:g} s; "
            "the others gather",
            f"its robot still after {base_s:.2f} s",
            f"{gathered(herder)}/{len(herder)}",
            faults(herder),
            "yes" if base_s <= BASE_TIMEOUT_S + BRAKE_S + REACTION_S and gathered(herder) == len(herder) else "**no**",
        ],
    ]
    header = ["drill", "criterion", "measured (worst episode)", "gathered", "faults", "met"]
    return r.table(header, rows) + (
        "\n\nOmni robots, k = 2, 20 ms latency, 1% drops, 3H-6T C=1, seeds 0..E-1; times from robot_sim's trace "
        "(every pose capture, 100 Hz) on the host's steady clock, from the drill's action. The tolerance "
        f"{REACTION_S:g} s is one staleness check (0.02 s), one capture of the trace (0.01 s) and the "
        "command's DDS hops."
    )


TABLES: dict[str, Callable[[str], str]] = {"twin": twin, "twin_drills": drills}
