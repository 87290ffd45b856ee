"""The README's headline table: one row per result, each rendered from its record."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import records as r
from shepherd_core.studies.sensing_memory_report import pieces_of
import tables_paper as paper
import tables_study as study
from tables_bench import fleet_runs


def cell(summary: dict[str, Any], seconds: bool = False) -> str:
    """'100.0% (200/200), t_g 3811 ± 969' from an evaluator summary."""
    text = r.rate(summary["successes"], summary["episodes"])
    if summary["successes"]:
        text += f", t_g {r.stat(summary['t_g_s'], 2)} s" if seconds else f", t_g {r.stat(summary['t_g_steps'])}"
    return text


def robust_row(label: str, part: str, match: Callable[[dict[str, Any]], bool], base: str) -> list[str]:
    out = [label]
    for name in ("policy", "vortex"):
        c = next(c for c in study.robust_cells(name)[part] if match(c["setup"]))
        out.append(cell(c["controllers"][name]))
    return out + [
        r.link(study.ROBUST["policy"], "policy", base) + ", " + r.link(study.ROBUST["vortex"], "vortex", base)
    ]


def default_rule_row(base: str) -> list[str]:
    reports = {name: r.report(rel) for name, rel in study.DEFAULT_RULE.items()}
    rule = reports["policy"]["setup"]["herding"]["idle_behavior"]
    cells = [cell(reports[name]["controllers"][name]["summary"]) for name in reports]
    links = ", ".join(r.link(rel, name, base) for name, rel in study.DEFAULT_RULE.items())
    return [f"10H-100T C=3, seeds 0..999, the default idle rule `{rule}` (the main job's)", *cells, links]


def validation_rows(base: str) -> list[list[str]]:
    rows = []
    for label, rel in (
        ("1H-1T, seeds 0..999, 2000-step limit (paper: 99.3% / 96.5%)", paper.VALIDATION),
        ("1H-1T, held-out seeds 2000000..2002999", paper.HELDOUT),
    ):
        ctrl = r.report(rel)["controllers"]
        rows.append(
            [
                label,
                cell(ctrl["policy"]["summary"], True),
                cell(ctrl["vortex"]["summary"], True),
                r.link(rel, None, base),
            ]
        )
    return rows


def multi_row(base: str) -> list[str]:
    cells = [cell(r.report(rel)["controllers"][name]["summary"]) for name, rel in paper.MULTI.items()]
    links = ", ".join(r.link(rel, name, base) for name, rel in paper.MULTI.items())
    return ["10H-100T C=3, seeds 0..999, the paper's idle rule `goal_rim`", *cells, links]


def sensing_memory_row(base: str) -> list[str]:
    root = r.path("results/sensing_memory")
    policy, vortex = pieces_of(root, "search_xi2.5"), pieces_of(root, "vortex_search_xi2.5", "vortex")

    def show(rows: list[dict[str, Any]]) -> str:
        return f"{r.rate(r.successes(rows), len(rows))}, t_g {r.mean_std(r.tg(rows))}"

    label = f"10H-100T C=3, xi = 2.5, idle rule `search` (seeds {r.seeds(policy)})"
    return [label, show(policy), show(vortex), r.link("results/sensing_memory/summary.md", None, base)]


def open_field_row(base: str) -> list[str]:
    out = ["open field C = 0, seeds 0..199: " + ", ".join(study.OPEN_FIELD)]
    for name in ("policy", "vortex"):
        parts = []
        for size, rel in study.OPEN_FIELD.items():
            eps = r.pooled(rel, name)
            parts.append(f"{size} {r.rate(r.successes(eps), len(eps), 0)}, {r.mean_std(r.tg(eps))}")
        out.append("; ".join(parts))
    return out + [r.link("results/open_field/summary.md", None, base)]


def herdability_row(base: str) -> list[str]:
    ours = dict(study.herdability_plot.boundary(r.json_file("results/open_field/sincro_walls/herdability_policy.json")))
    theirs = {k: study.herdability_plot.sincro_smallest("SINCRO PPO", k) for k in ours}
    resolved = [
        k for k in ours if theirs[k] is not None and theirs[k] > 2 and ours[k] is not None
    ]  # their grid starts at N = 2
    fewer = sum(ours[k] < theirs[k] for k in resolved)
    at_most = sum(ours[k] <= theirs[k] for k in resolved)
    text = (
        f"smallest N at most their PPO's at {at_most} of {len(resolved)} sqrt(M) where their grid resolves it, "
        f"one or more fewer at {fewer}; "
        f"N = {ours[10]} for 100 targets, {ours[25]} for 625"
    )
    return [
        "herdability, the SINCRO group's setting (C = 0, D = 1, walls, their cap and criterion), E = 20 per cell",
        text,
        "",
        r.link("results/open_field/herdability_sincro_walls.md", None, base),
    ]


def ros_rows(base: str) -> list[list[str]]:
    eps = r.json_file(study.AGREEMENT[0])
    gathered = sum(e["batch_success"] for e in eps)
    agree = [
        f"ROS lockstep = batch evaluator, 10H-100T C=3, seeds {r.seeds(eps)}",
        f"{sum(e['agree'] for e in eps)}/{len(eps)} agree (success, t_g step, final chi, path); "
        f"{gathered} of them gathered",
        "",
        r.link(study.AGREEMENT[0].replace(".json", ".md"), None, base),
    ]
    _, new = fleet_runs()
    speed = [
        "ROS speed, lockstep (one parse and one batched decision per herder process)",
        f"10H-100T {new['10h_lockstep']['steps_per_s']:.0f} steps/s, "
        f"100H-1000T {new['100h_lockstep']['steps_per_s']:.0f} steps/s",
        "",
        r.link("results/fleet_speed.md", None, base),
    ]
    return [agree, speed]


def headline(base: str) -> str:
    rows = [*validation_rows(base), default_rule_row(base), multi_row(base)]
    rows.append(
        robust_row(
            "10H-100T C=3, seeds 0..999, idle rule `follow`",
            "ablation",
            lambda s: s["herding"]["idle_behavior"] == "follow",
            base,
        )
    )
    rows.append(
        robust_row("5 of 10 herders lost at 10 s (10H-100T C=3, `follow`)", "loss", lambda s: s["kill"] == 5, base)
    )
    rows.append(robust_row("100H-1000T C=3 (`follow`)", "scale", lambda s: s["herders"] == 100, base))
    rows.append(
        robust_row(
            "sensing radius xi = 5 (10H-100T C=3, `follow`)", "sensing", lambda s: s["sensing_radius"] == 5, base
        )
    )
    rows.append(
        robust_row(
            "sensing radius xi = 2.5 (10H-100T C=3, `follow`)", "sensing", lambda s: s["sensing_radius"] == 2.5, base
        )
    )
    rows += [sensing_memory_row(base), open_field_row(base), herdability_row(base), *ros_rows(base)]
    return r.table(["result", "learned policy", "vortex heuristic", "record"], rows)


TABLES: dict[str, Callable[[str], str]] = {"headline": headline}


ANIMATION = "results/animation/10h100t_c3_seed0.json"


def animation_caption(base: str) -> str:
    """The front page's caption: what the animation shows, from the figure's own record."""
    rec = r.json_file(ANIMATION)
    ep = rec["episode"]
    return (
        f"*{rec['herders']}H-{rec['targets']}T, C = {rec['obstacles']}, seed {rec['seed']}, "
        "the committed learned policy "
        f"and the idle rule `{rec['idle_behavior']}` (t_g = {ep['gathering_time']:.2f} s; "
        f"{ep['gathering_step']} steps shown "
        "as 100 frames at 10 fps). Lines join each herder to the target it chose (the paper's selection rule); trails: "
        f"the last 3 s. {r.link(ANIMATION.replace('.json', '.mp4'), 'MP4', base)}, "
        f"{r.link(ANIMATION, 'record', base)}. Made by:*\n\n"
        f"```bash\n{rec['command']}\n```"
    )


def main_job(base: str) -> str:
    """What the main job's seed 0 gives, from the evaluator's seed-0 records."""
    default = r.report(study.DEFAULT_RULE["policy"])
    paper_rule = r.report(paper.MULTI["policy"])
    d, p = (rep["controllers"]["policy"]["episodes"][0] for rep in (default, paper_rule))
    rule = default["setup"]["herding"]["idle_behavior"]
    return (
        f"Seed 0 gathers at t_g = {d['gathering_time']:.2f} s = {d['gathering_step']} steps with the default idle rule "
        f"`{rule}`; with `--idle-behavior goal_rim`, the paper's rule, at {p['gathering_time']:.2f} s = "
        f"{p['gathering_step']} steps: the evaluator's seed-0 records "
        f"({r.link(study.DEFAULT_RULE['policy'], rule, base)}, {r.link(paper.MULTI['policy'], 'goal_rim', base)})."
    )


TABLES["animation_caption"] = animation_caption
TABLES["main_job"] = main_job
