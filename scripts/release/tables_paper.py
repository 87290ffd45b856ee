"""Tables of what the paper shows: 1H-1T validation, 10H-100T with C = 3, scaling, stall, sensing.

Each function takes the link prefix of its page (``''`` for the README, ``'../'`` for docs/) and
returns Markdown rendered from the records under results/.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

import records as r

VALIDATION = "results/1h1t/episodes.json"
VALIDATION_3000 = "results/1h1t_3000/episodes.json"
HELDOUT = "results/1h1t_heldout/episodes.json"
MULTI = {
    "policy": "results/multi/paper_10h100t_ppo/results.json",
    "vortex": "results/multi/paper_10h100t_vortex/results.json",
}
NAMES = {"policy": "learned policy", "vortex": "vortex heuristic"}
# The paper's figures (Punzo et al.): 1H-1T success, Sec. VI.A; 10H-100T t_g, Sec. VI.B.
PAPER_1H1T = {"policy": "99.3%", "vortex": "96.5%"}
PAPER_10H100T_TG = "9.49e3 ± 3.38e3"


def within(rows: list[dict], steps: int) -> int:
    """Episodes gathered within ``steps`` steps."""
    return sum(1 for e in rows if e["success"] and e["gathering_step"] <= steps)


def validation_1h1t(base: str) -> str:
    rep, rep3000 = r.report(VALIDATION), r.report(VALIDATION_3000)
    rows = []
    for name in ("policy", "vortex"):
        eps, summ = rep["controllers"][name]["episodes"], rep["controllers"][name]["summary"]
        ok, n = summ["successes"], summ["episodes"]
        e3000 = rep3000["controllers"][name]["episodes"]
        at = " / ".join(f"{100 * k / n:.1f}%" for k in (within(eps, 1200), within(eps, 1500), r.successes(e3000)))
        rows.append(
            [
                NAMES[name],
                f"**{r.rate(ok, n)}**" if name == "policy" else r.rate(ok, n),
                r.wilson(ok, n),
                r.stat(summ["t_g_s"], 2),
                r.stat(summ["path_length_at_t_g"], 1),
                at,
                PAPER_1H1T[name],
            ]
        )
    header = [
        "controller",
        "success (2000 steps)",
        "95% CI",
        "t_g [s]",
        "path [a.u.]",
        "success at 1200 / 1500 / 3000 steps",
        "paper",
    ]
    return r.table(header, rows) + "\n\n" + sources(base, VALIDATION, VALIDATION_3000)


def heldout_1h1t(base: str) -> str:
    rep = r.report(HELDOUT)
    rows = []
    for name in ("policy", "vortex"):
        eps, summ = rep["controllers"][name]["episodes"], rep["controllers"][name]["summary"]
        ok, n = summ["successes"], summ["episodes"]
        rows.append(
            [
                NAMES[name],
                f"{n} ({r.seeds(eps)})",
                r.rate(ok, n),
                r.wilson(ok, n),
                r.stat(summ["t_g_s"], 2),
                r.rate(within(eps, 1200), n),
            ]
        )
    header = ["controller", "episodes (seeds)", "success (2000 steps)", "95% CI", "t_g [s]", "within 1200 steps"]
    return r.table(header, rows) + "\n\n" + sources(base, HELDOUT)


def multi_10h100t(base: str) -> str:
    rows = []
    for name, rel in MULTI.items():
        ctrl = r.report(rel)["controllers"][name]
        eps, summ = ctrl["episodes"], ctrl["summary"]
        t = r.tg(eps)
        rows.append(
            [
                NAMES[name],
                f"{summ['episodes']} ({r.seeds(eps)})",
                r.rate(summ["successes"], summ["episodes"]),
                f"{r.stat(summ['t_g_steps'])} (median {np.median(t):.0f}, p90 {r.percentile(t, 90):.0f})",
                r.stat(summ["path_length_at_t_g"], 1),
                f"{ctrl['wall_s']:.1f} s",
            ]
        )
    header = [
        "controller",
        "episodes (seeds)",
        "success",
        "t_g [steps]",
        "path per herder at t_g [a.u.]",
        "wall (2 workers)",
    ]
    note = f"The paper reports t_g = {PAPER_10H100T_TG} steps for its policy."
    return r.table(header, rows) + "\n\n" + sources(base, *MULTI.values()) + " " + note


def scaling(base: str) -> str:
    cells = r.json_file("results/multi/scaling.json")["cells"]
    sizes = sorted({(c["setup"]["herders"], c["setup"]["targets"]) for c in cells})
    counts = sorted({c["setup"]["obstacles"] for c in cells})
    by = {(c["setup"]["herders"], c["setup"]["targets"], c["setup"]["obstacles"]): c for c in cells}
    rows = []
    for n, m in sizes:
        row = [f"{n}-{m} (E = {by[(n, m, counts[0])]['setup']['episodes']})"]
        for c in counts:
            s = by[(n, m, c)]["controllers"]["policy"]
            row.append(f"{100 * s['success_rate']:g}%" + (f", {r.stat(s['t_g_steps'])}" if s["successes"] else ""))
        rows.append(row)
    return r.table(["N-M", *(f"C = {c}" for c in counts)], rows) + "\n\n" + sources(base, "results/multi/scaling.json")


STALL = (
    ("10H-100T C=3 seed 0", "results/multi/stall_10h100t_c3_seed0.json"),
    ("20H-200T C=1 seed 0", "results/multi/stall_20h200t_c1_seed0.json"),
    ("50H-500T C=1 seed 0", "results/multi/stall_50h500t_c1_seed0.json"),
)


def stall(base: str) -> str:
    rows = []
    for label, rel in STALL:
        s = r.json_file(rel)
        gathers = "yes" if s["success"] else f"no (final chi {s['final_chi']:.3f})"
        rows.append(
            [
                r.link(rel, label, base),
                f"{s['setup']['steps']}, {s['setup']['last']}",
                gathers,
                s["steps_with_few_outside"],
                f"{s['herders_within_lambda']:.2f}",
                f"{s['idle_herders_within_lambda']:.2f}",
                f"{s['idle_herder_radius']:.2f}",
            ]
        )
    header = [
        "episode",
        "limit, `--last`",
        "gathers",
        "steps with <= `--last` outside",
        "herders within lambda of each",
        "of them idle",
        "idle herders' radius",
    ]
    return r.table(header, rows, ["---", "---", "---", "---:", "---:", "---:", "---:"])


def sensing(base: str) -> str:
    cells = sorted(
        r.json_file("results/multi/sensing.json")["cells"], key=lambda c: c["setup"]["sensing_radius"] or float("inf")
    )
    xi = [f"{c['setup']['sensing_radius']:g}" if c["setup"]["sensing_radius"] else "unlimited" for c in cells]
    rows = []
    for name in ("policy", "vortex"):
        rows.append(
            [
                f"{name} success",
                *(f"{c['controllers'][name]['successes']}/{c['controllers'][name]['episodes']}" for c in cells),
            ]
        )
    for name in ("policy", "vortex"):
        vals = []
        for c in cells:
            s = c["controllers"][name]
            vals.append(
                "-"
                if not s["successes"]
                else (f"{s['t_g_steps']['mean']:.0f} (one episode)" if s["successes"] == 1 else r.stat(s["t_g_steps"]))
            )
        rows.append([f"{name} t_g [steps]", *vals])
    return r.table(["xi [a.u.]", *xi], rows) + "\n\n" + sources(base, "results/multi/sensing.json")


def sources(base: str, *rels: str) -> str:
    """'Records: [a](...), [b](...).'"""
    return "Records: " + ", ".join(r.link(rel, None, base) for rel in rels) + "."


TABLES: dict[str, Callable[[str], str]] = {
    "validation_1h1t": validation_1h1t,
    "heldout_1h1t": heldout_1h1t,
    "multi_10h100t": multi_10h100t,
    "scaling": scaling,
    "stall": stall,
    "sensing": sensing,
}
