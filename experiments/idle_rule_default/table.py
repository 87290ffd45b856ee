"""The README's table, from the evaluator's own records (records/<name>/results.json.gz, run.sh).

Each run is one ``scripts/evaluate`` command; runs of the same setting (``records/<setting>_<rule>``,
setting ``ppo``, ``vortex``, ``hold``, ``xi5``, ...) used the same seeds. For every run: the
success rate, t_g over the successful episodes (mean, population std, median, p90, in steps of
0.01 s), where the run had a hold phase the episodes held, the hold's mean chi and the targets
outside the goal at its end (means over the gathered episodes), and the paired difference to ``follow``
on the seeds both ran and both gathered (mean of candidate - follow per seed, its standard error,
and how many of those seeds the candidate gathered sooner); then, where ``search`` and ``contain``
ran the same setting with unlimited sensing, on how many seeds their records are equal. Usage:
python experiments/idle_rule_default/table.py [--readme] [RECORDS_DIR]   (prints the markdown, or with
--readme writes it into README.md between its table.py markers; last, the main job's
setting on seeds 0..999: the new default's records under results/multi/ against follow's committed
ones, results/robust/ablation and results/vortex/robust/ablation)
"""

from __future__ import annotations

import gzip
import json
import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
SETTINGS = {
    "ppo": "10H-100T C=3, policy",
    "vortex": "10H-100T C=3, vortex",
    "hold": "10H-100T C=3, policy, 60 s hold",
    "xi5": "10H-100T C=3, policy, xi = 5",
    "xi2.5": "10H-100T C=3, policy, xi = 2.5",
    "holdxi5": "10H-100T C=3, policy, xi = 5, 60 s hold",
    "vortexxi5": "10H-100T C=3, vortex, xi = 5",
    "kill3": "10H-100T C=3, policy, 3 herders lost at 10 s",
    "c0": "10H-100T C=0, policy",
    "20h": "20H-200T C=3, policy",
    "50h": "50H-500T C=3, policy",
}
RULES = ("follow", "contain", "search", "goal_rim")


REPO = HERE.parent.parent
HEADLINE = (  # the main job's record with the new default, and the committed follow records of the same seeds
    ("policy", "results/multi/10h100t_search_ppo", "results/robust/ablation/10h100t_c3_follow"),
    ("vortex", "results/multi/10h100t_search_vortex", "results/vortex/robust/ablation/10h100t_c3_follow"),
)


def load(path: Path) -> dict:
    if path.suffix != ".gz":
        return json.loads(path.read_text())
    with gzip.open(path, "rt") as f:
        return json.load(f)


def episodes(report: dict) -> dict[int, dict]:
    (result,) = report["controllers"].values()
    return {e["seed"]: e for e in result["episodes"]}


def tg(eps: dict[int, dict]) -> np.ndarray:
    return np.array([e["t_g_steps"] for e in eps.values() if e["success"]], dtype=float)


def paired(eps: dict[int, dict], base: dict[int, dict]) -> str:
    seeds = [s for s in eps if s in base and eps[s]["success"] and base[s]["success"]]
    if not seeds:
        return ""
    d = np.array([eps[s]["t_g_steps"] - base[s]["t_g_steps"] for s in seeds], dtype=float)
    se = d.std(ddof=1) / math.sqrt(len(d)) if len(d) > 1 else float("nan")
    pct = 100.0 * d.mean() / np.mean([base[s]["t_g_steps"] for s in seeds])
    sooner = int((d < 0).sum())
    return f"{d.mean():+.0f} ± {se:.0f} ({pct:+.1f}%), sooner on {sooner}/{len(d)}"


def rows(runs: Path) -> list[str]:
    reports = {p.parent.name: load(p) for p in sorted(runs.glob("*/results.json.gz"))}
    out = [
        "| setting | rule | seeds | success | t_g mean ± std | median | p90 | held 60 s | vs follow, paired (steps) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for prefix, label in SETTINGS.items():
        group = {rule: reports[f"{prefix}_{rule}"] for rule in RULES if f"{prefix}_{rule}" in reports}
        base = episodes(group["follow"]) if "follow" in group else None
        for rule in RULES:
            if rule not in group:
                continue
            report = group[rule]
            assert report["setup"]["idle_behavior"] == rule, (prefix, rule)
            eps = episodes(report)
            first, last = report["setup"]["seeds"]
            t = tg(eps)
            ok = len(t)
            stats = "- | - | -"
            if ok:
                stats = f"{t.mean():.0f} ± {t.std():.0f} | {np.median(t):.0f} | {np.percentile(t, 90):.0f}"
            (result,) = report["controllers"].values()
            hold = result["summary"].get("hold")
            held = ""
            if hold:
                chi, out_ = hold["hold_mean_chi"]["mean"], hold["escaped"]["mean"]
                held = f"{hold['episodes_held']}/{len(eps)}; mean chi {chi:.3f}, {out_:.2f} escaped"
            vs = paired(eps, base) if base is not None and rule != "follow" else ""
            out.append(
                f"| {label} | {rule} | {first}..{last} | {100 * ok / len(eps):.1f}% ({ok}/{len(eps)}) | {stats} "
                f"| {held} | {vs} |"
            )
    return out


def stat_cells(eps: dict[int, dict]) -> str:
    t, ok = tg(eps), sum(e["success"] for e in eps.values())
    if not ok:
        return f"0.0% (0/{len(eps)}) | - | - | -"
    return (
        f"{100 * ok / len(eps):.1f}% ({ok}/{len(eps)}) | {t.mean():.0f} ± {t.std():.0f} | {np.median(t):.0f} "
        f"| {np.percentile(t, 90):.0f}"
    )


def headline() -> list[str]:
    """The main job's setting on seeds 0..999: the new default's records against follow's committed ones."""
    out = [
        "| controller | rule (record) | seeds | success | t_g mean ± std | median | p90 | vs follow, paired (steps) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for controller, new, old in HEADLINE:
        paths = [REPO / new / "results.json", REPO / old / "results.json"]
        if not all(p.is_file() for p in paths):
            continue
        (a, b) = (load(p) for p in paths)
        ea, eb = episodes(a), episodes(b)
        first, last = a["setup"]["seeds"]
        seed0 = ea[0]["t_g_steps"] if ea.get(0, {}).get("success") else "-"
        out.append(
            f"| {controller} | {a['setup']['herding']['idle_behavior']} (`{new}`) | {first}..{last} | {stat_cells(ea)} "
            f"| {paired(ea, eb)}; seed 0: {seed0} |"
        )
        seed0 = eb[0]["t_g_steps"] if eb.get(0, {}).get("success") else "-"
        out.append(
            f"| {controller} | {b['setup']['herding']['idle_behavior']} (`{old}`) | {first}..{last} | {stat_cells(eb)} "
            f"| seed 0: {seed0} |"
        )
    return out


def identical(runs: Path) -> list[str]:
    """Where search and contain ran the same setting with unlimited sensing: whether search's records
    equal contain's, seed by seed (with a sensing radius search keeps a memory and differs)."""
    reports = {p.parent.name: load(p) for p in sorted(runs.glob("*/results.json.gz"))}
    out = []
    for prefix, label in SETTINGS.items():
        if f"{prefix}_search" not in reports or f"{prefix}_contain" not in reports:
            continue
        if reports[f"{prefix}_search"]["setup"]["sensing_radius"] is not None:
            continue
        search, contain = episodes(reports[f"{prefix}_search"]), episodes(reports[f"{prefix}_contain"])
        seeds = sorted(set(search) & set(contain))
        same = sum(search[s] == contain[s] for s in seeds)
        out.append(f"- {label}: search's record equals contain's on {same} of {len(seeds)} common seeds")
    return out


BEGIN, END = "<!-- table.py: begin -->", "<!-- table.py: end -->"


def main(argv: list[str]) -> int:
    write = "--readme" in argv
    args = [a for a in argv if a != "--readme"]
    runs = Path(args[0]) if args else HERE / "records"
    text = "\n".join([*rows(runs), "", *identical(runs), "", *headline()])
    if not write:
        print(text)
        return 0
    readme = HERE / "README.md"
    old = readme.read_text()
    head, _, rest = old.partition(BEGIN)
    _, _, tail = rest.partition(END)
    readme.write_text(f"{head}{BEGIN}\n{text}\n{END}{tail}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
