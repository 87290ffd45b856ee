"""Tables of the studies beyond the paper: idle rules, holding, robust herding, sensing with memory,
open fields and herdability, and the ROS stack's agreement with the evaluator."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

import records as r
from shepherd_core.studies import herdability_plot
from tables_paper import sources

ROBUST = {"policy": "results/robust.json", "vortex": "results/vortex/robust.json"}
HOLD = "results/hold/hold.json"


def robust_cells(controller: str) -> dict[str, list[dict[str, Any]]]:
    """{part: [cell, ...]} of a robust study record."""
    return r.json_file(ROBUST[controller])["parts"]


def scenario(setup: dict[str, Any]) -> str:
    """'10H-100T C=3, 2 of 10 lost at 10 s' from a cell's setup."""
    label = f"{setup['herders']}H-{setup['targets']}T C={setup['obstacles']}"
    if setup.get("kill"):
        label += f", {setup['kill']} of {setup['herders']} lost at {setup['kill_at']:g} s"
    if setup.get("sensing_radius"):
        label += f", xi = {setup['sensing_radius']:g}"
    return label


def cell_columns(s: dict[str, Any]) -> list[str]:
    """success, t_g [steps], path per herder of one controller's cell summary."""
    return [r.rate(s["successes"], s["episodes"]), r.stat(s["t_g_steps"]), r.stat(s["path_length_at_t_g"])]


def robust(base: str) -> str:
    policy, vortex = robust_cells("policy"), robust_cells("vortex")
    rows = []
    for part in ("loss", "scale", "sensing"):
        for p, v in zip(policy[part], vortex[part]):
            rows.append(
                [
                    scenario(p["setup"]),
                    *cell_columns(p["controllers"]["policy"]),
                    *cell_columns(v["controllers"]["vortex"]),
                ]
            )
    header = [
        "scenario",
        "policy success",
        "policy t_g [steps]",
        "policy path/herder [a.u.]",
        "vortex success",
        "vortex t_g [steps]",
        "vortex path/herder",
    ]
    return r.table(header, rows) + "\n\n" + sources(base, *ROBUST.values())


DEFAULT_RULE = {
    "policy": "results/multi/10h100t_search_ppo/results.json",
    "vortex": "results/multi/10h100t_search_vortex/results.json",
}


def idle_rule(base: str) -> str:
    """The same 1000 seeds under each idle rule, both controllers: the robust study's ablation part
    and the default rule's evaluation."""
    policy, vortex = robust_cells("policy")["ablation"], robust_cells("vortex")["ablation"]
    rows = []
    for p, v in zip(policy, vortex):
        rule = p["setup"]["herding"]["idle_behavior"]
        rows.append([f"`{rule}`", *cell_columns(p["controllers"]["policy"]), *cell_columns(v["controllers"]["vortex"])])
    default = {name: r.report(rel) for name, rel in DEFAULT_RULE.items()}
    rule = default["policy"]["setup"]["herding"]["idle_behavior"]
    columns = [c for n in ("policy", "vortex") for c in cell_columns(default[n]["controllers"][n]["summary"])]
    rows.append([f"`{rule}` (the default)", *columns])
    header = [
        "idle rule",
        "policy success",
        "policy t_g [steps]",
        "policy path/herder",
        "vortex success",
        "vortex t_g [steps]",
        "vortex path/herder",
    ]
    return r.table(header, rows) + "\n\n" + sources(base, *ROBUST.values(), *DEFAULT_RULE.values())


def hold(base: str) -> str:
    rows = []
    for c in r.json_file(HOLD)["cells"]:
        ratio = c["t_g_vs_follow"]
        vs = f"{100 * (ratio['ratio_of_means'] - 1):+.1f}% ({ratio['episodes']} seeds)" if ratio else "-"
        rows.append(
            [
                f"{c['herders']}H-{c['targets']}T",
                f"`{c['idle_rule']}`",
                f"{c['episodes']} ({c['seeds'][0]}..{c['seeds'][1]})",
                f"**{r.rate(c['held'], c['episodes'])}**"
                if c["idle_rule"] != "follow"
                else r.rate(c["held"], c["episodes"]),
                f"{c['hold_min_chi_mean']:.3f} ({c['hold_min_chi_min']:.2f})",
                f"{c['hold_mean_chi_mean']:.4f}",
                f"{c['escaped_mean']:.2f}, {c['escaped_max']}",
                c["t_g_steps"],
                vs,
            ]
        )
    header = [
        "cell",
        "idle rule",
        "episodes (seeds)",
        "held",
        "mean hold_min_chi (worst)",
        "mean hold_mean_chi",
        "escaped at the end (mean, max)",
        "t_g [steps]",
        "t_g against follow",
    ]
    return r.table(header, rows) + "\n\n" + sources(base, HOLD)


SENSING_MEMORY = "results/sensing_memory/summary.md"


def sensing_memory(base: str) -> str:
    """The limited-sensing study's table, as its report writes it from the records."""
    text = r.path(SENSING_MEMORY).read_text()
    first = text.split("\n\n| ", 1)[1].split("\n\n", 1)[0]
    return "| " + first + "\n\n" + sources(base, SENSING_MEMORY)


OPEN_FIELD = {
    "2H-5T": "results/open_field/2h5t_c0",
    "5H-50T": "results/open_field/5h50t_c0",
    "10H-100T": "results/open_field/10h100t_c0",
}


def open_field(base: str) -> str:
    rows = []
    for cell, rel in OPEN_FIELD.items():
        for name in ("policy", "vortex"):
            eps = r.pooled(rel, name)
            ok, n, t = r.successes(eps), len(eps), r.tg(eps)
            rows.append(
                [
                    f"{cell} C=0",
                    name,
                    f"{n} ({r.seeds(eps)})",
                    f"{r.rate(ok, n)}; {r.wilson(ok, n)}",
                    r.mean_std(t),
                    f"{np.median(t):.0f}",
                ]
            )
    header = ["cell", "controller", "episodes (seeds)", "success; 95% CI", "t_g [steps]", "median"]
    cells = ", ".join(r.link(rel + "/", Path(rel).name, base) for rel in OPEN_FIELD.values())
    return r.table(header, rows) + "\n\n" + sources(base, "results/open_field/summary.md") + f" Cells: {cells}."


def smallest_n(rel: str) -> dict[int, str]:
    """{sqrt(M): smallest N} of a herdability record ('> N_max' where none gathers)."""
    rep = r.json_file(rel)
    return {
        root: str(n) if n is not None else f"> {rep['setup']['herders_max']}"
        for root, n in herdability_plot.boundary(rep)
    }


def herdability_row(label: str, values: dict[int, str], roots: list[int]) -> list[str]:
    return [label, *(values.get(k, "") for k in roots)]


def theirs(label: str, roots: list[int]) -> dict[int, str]:
    """Their digitized smallest N per sqrt(M) ('<= 2': their grid starts at N = 2)."""
    values = {k: herdability_plot.sincro_smallest(label, k) for k in roots}
    return {k: ("<= 2" if v == 2 else str(v)) for k, v in values.items() if v is not None}


def herdability_sincro(base: str) -> str:
    roots = list(range(2, 26))
    rows = [
        herdability_row(
            "**policy (trained in their setting)**",
            {k: f"**{v}**" for k, v in smallest_n("results/open_field/sincro_walls/herdability_policy.json").items()},
            roots,
        ),
        herdability_row("SINCRO PPO (digitized)", theirs("SINCRO PPO", roots), roots),
        herdability_row("SINCRO rule (digitized)", theirs("SINCRO rule", roots), roots),
        herdability_row("vortex", smallest_n("results/open_field/sincro_walls/herdability_vortex.json"), roots),
        herdability_row(
            "paper model", smallest_n("results/open_field/sincro_walls_paper_model/herdability_policy.json"), roots
        ),
    ]
    return (
        r.table(["sqrt(M)", *map(str, roots)], rows)
        + "\n\n"
        + sources(
            base,
            "results/open_field/sincro_walls/herdability_policy.json",
            "results/open_field/sincro_walls/herdability_vortex.json",
            "results/open_field/sincro_walls_paper_model/herdability_policy.json",
        )
    )


def herdability_ours(base: str) -> str:
    policy = smallest_n("results/open_field/ours/herdability_policy.json")
    vortex = smallest_n("results/open_field/ours/herdability_vortex.json")
    roots = sorted(policy)
    rows = [herdability_row("N policy", policy, roots), herdability_row("N vortex", vortex, roots)]
    return (
        r.table(["sqrt(M)", *map(str, roots)], rows)
        + "\n\n"
        + sources(
            base, "results/open_field/ours/herdability_policy.json", "results/open_field/ours/herdability_vortex.json"
        )
    )


AGREEMENT = (
    "results/agreement/agreement.json",
    "results/agreement_unicycle/agreement.json",
    "results/agreement_100h/agreement.json",
)


def agreement(base: str) -> str:
    rows = []
    for rel in AGREEMENT:
        eps = r.json_file(rel)
        md = r.path(rel).with_suffix(".md").read_text().splitlines()
        command = next(line for line in md if line.startswith("- command:")).split("`")[1]
        gathered = sum(1 for e in eps if e["batch_success"])
        batch = r.report(rel.replace("agreement.json", "batch/results.json"))
        rule = batch["setup"]["herding"]["idle_behavior"]
        steps = [e["batch_gathering_step"] for e in eps if e["batch_success"]]
        rows.append(
            [
                f"`{command}`",
                f"`{rule}`",
                f"{sum(e['agree'] for e in eps)}/{len(eps)}",
                f"{gathered}/{len(eps)}",
                f"{max(steps)}" if steps else "-",
                f"{max(abs(e['path_rel_diff']) for e in eps):.1e}" if any(e["path_rel_diff"] for e in eps) else "0",
            ]
        )
    header = [
        "command",
        "idle rule",
        "episodes that agree",
        "gathered",
        "longest gathered episode [steps]",
        "largest path difference (relative)",
    ]
    return r.table(header, rows) + "\n\n" + sources(base, *AGREEMENT)


TABLES: dict[str, Callable[[str], str]] = {
    "robust": robust,
    "idle_rule": idle_rule,
    "hold": hold,
    "sensing_memory": sensing_memory,
    "open_field": open_field,
    "herdability_sincro": herdability_sincro,
    "herdability_ours": herdability_ours,
    "agreement": agreement,
}


UNICYCLE = "experiments/unicycle/records"
UNICYCLE_ROWS = (  # (herders, tracking, record, held-out record)
    ("holonomic (the paper's)", "-", "holonomic_10h100t", "holonomic_10h100t_heldout"),
    ("unicycle, omega_max 2.84", "point offset l = 0.5, observe axle (plain)", "plain_w284_10h100t", None),
    ("unicycle, omega_max 2.84", "plain + reverse", "reverse_w284_10h100t", None),
    ("unicycle, omega_max 2.84", "plain + slow_on_turn", "slow_w284_10h100t", None),
    (
        "unicycle, omega_max 2.84",
        "point offset l = 0.5, observe offset (box limit, no reverse)",
        "best_w284_10h100t",
        "best_w284_10h100t_heldout",
    ),
    (
        "unicycle, omega_max 2.84",
        "**+ reverse, hysteresis 0.5, disc limit** (default)",
        "revdisc_w284_10h100t",
        "revdisc_w284_10h100t_heldout",
    ),
    ("unicycle, omega_max 2.84", "observe offset + disc limit (no reverse)", "disc_w284_10h100t", None),
    ("unicycle, omega_max 2.84", "observe offset + reverse, hysteresis 0.5 (box limit)", "revbox_w284_10h100t", None),
    ("unicycle, omega_max 2.84", "point offset l = 0.35, observe offset", "offset035_w284_10h100t", None),
    ("unicycle, omega_max 2.84", "heading law (gain 10/s), observe offset", "heading_w284_10h100t", None),
    (
        "unicycle, omega_max 2.84, v_max 11.31",
        "point offset l = 0.5, observe offset (box limit, no reverse)",
        "speed113_w284_10h100t",
        None,
    ),
    ("unicycle, omega_max 1.0", "point offset l = 0.5, observe offset", "best_w1_10h100t", None),
    ("unicycle, omega_max 1.0", "the default (reverse, hysteresis, disc)", "revdisc_w1_10h100t", None),
    ("unicycle, omega_max 1.0", "plain", "plain_w1_10h100t", None),
)


def summary_row(name: str) -> dict[str, str]:
    """{metric: value} of the policy column of an evaluator summary.md."""
    return {row[0]: row[1] for row in r.md_rows(f"{UNICYCLE}/{name}/summary.md")}


def mean_of(stat: str) -> float | None:
    return float(stat.split(" ± ")[0]) if " ± " in stat else None


def unicycle_laws(base: str) -> str:
    ref, ref_heldout = (
        mean_of(summary_row(n)["t_g [s], successes"]) for n in ("holonomic_10h100t", "holonomic_10h100t_heldout")
    )
    rows = []
    for herders, tracking, name, heldout in UNICYCLE_ROWS:
        s = summary_row(name)
        t = mean_of(s["t_g [s], successes"])
        ratio = f"{t / ref:.2f}x" if t else "-"
        if heldout:
            held = mean_of(summary_row(heldout)["t_g [s], successes"]) / ref_heldout
            ratio += f" (held-out seeds 1000..1199: {held:.2f}x)"
        rows.append([herders, tracking, s["success rate"].split(" ")[0], s["t_g [s], successes"] if t else "-", ratio])
    header = ["herders", "tracking", "success", "t_g [s]", "t_g / holonomic"]
    return (
        r.table(header, rows)
        + f"\n\nRecords: the `summary.md` of each folder under {r.link(UNICYCLE + '/', UNICYCLE, base)}."
    )


TABLES["unicycle_laws"] = unicycle_laws
