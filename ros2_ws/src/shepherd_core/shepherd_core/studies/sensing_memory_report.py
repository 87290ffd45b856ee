"""The limited-sensing study's report: success and t_g against the sensing radius xi, follow against search.

``python -m shepherd_core.studies.sensing_memory_report [--results results]`` reads the
evaluator's records (10H-100T C=3, the policy, seeds 0..199): follow at xi = 2.5 and 5 from
``results/robust/sensing``, follow at full sensing from the first 200 episodes of
``results/robust/ablation/10h100t_c3_follow``, search at full sensing (where it is contain bit for
bit) from contain's records in ``results/hold`` (t_g is the gathering's; the hold after it changes
nothing before), search from the pieces in ``results/sensing_memory`` (``scripts/studies/sensing_memory``);
the held-out seeds 1000..1099 where present. Writes ``summary.md`` and ``sensing_memory.png`` there.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from shepherd_core.evaluation.evaluate import read_results
from shepherd_core.evaluation.pack import iter_reports
from shepherd_core.plotting import pyplot, save_figure

XI = (2.5, 5.0, math.inf)


def episodes(path: Path, controller: str = "policy", first: int | None = None) -> list[dict] | None:
    """The per-episode records of one results file (plain or ``.gz``), the first ``first`` of them."""
    rows = read_results(path)["controllers"][controller]["episodes"]
    return rows[:first] if first else rows


def pieces_of(root: Path, name: str, controller: str = "policy") -> list[dict] | None:
    """The records of the pieces ``name``, ``name_p0``, ``name_p1``, ... under ``root`` (plain or
    bundled), joined in seed order (None: none ran)."""
    rows = [
        r
        for path, report in iter_reports(root)
        if path == name or (path.startswith(name + "_p") and path[len(name) + 2 :].isdigit())
        for r in report["controllers"][controller]["episodes"]
    ]
    return sorted(rows, key=lambda r: r["seed"]) or None


def stats(rows: list[dict] | None) -> dict | None:
    if rows is None:
        return None
    t = np.array([r["t_g_steps"] for r in rows if r["success"]], dtype=float)
    return {
        "n": len(rows),
        "ok": int(len(t)),
        "success": 100.0 * len(t) / len(rows),
        "tg": float(t.mean()) if len(t) else math.nan,
        "tg_std": float(t.std()) if len(t) else math.nan,
        "seeds": seed_ranges([r["seed"] for r in rows]),
    }


def seed_ranges(seeds: list[int]) -> str:
    """ "0..49, 100..149": the runs of consecutive seeds."""
    out, start = [], seeds[0]
    for a, b in zip(seeds, seeds[1:] + [None]):
        if b != a + 1:
            out.append(f"{start}..{a}")
            start = b
    return ", ".join(out)


def contain_full_sensing(results: Path) -> list[dict] | None:
    """contain's 10H-100T C=3 records at full sensing, seeds 0..199 (the hold study's cell)."""
    rows = [
        r
        for _, report in iter_reports(results / "hold/10h100t_contain")
        for r in report["controllers"]["policy"]["episodes"]
    ]
    return sorted(rows, key=lambda r: r["seed"]) or None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m shepherd_core.studies.sensing_memory_report", description=__doc__.splitlines()[0]
    )
    ap.add_argument("--results", type=Path, default=Path("results"), help="the results folder (default: results)")
    args = ap.parse_args(argv)
    RESULTS = args.results
    HERE = RESULTS / "sensing_memory"
    full = episodes(RESULTS / "robust/ablation/10h100t_c3_follow/results.json", first=200)
    follow = {
        2.5: episodes(RESULTS / "robust/sensing/10h100t_c3_xi2.5/results.json"),
        5.0: episodes(RESULTS / "robust/sensing/10h100t_c3_xi5/results.json"),
        math.inf: full,
    }
    search = {
        2.5: pieces_of(HERE, "search_xi2.5"),
        5.0: pieces_of(HERE, "search_xi5"),
        math.inf: contain_full_sensing(RESULTS),  # no sensing radius: search is contain bit for bit (tests)
    }
    rows = [("follow", xi, stats(follow[xi])) for xi in XI] + [("search", xi, stats(search[xi])) for xi in XI]
    held = [
        ("follow", 2.5, stats(pieces_of(HERE, "follow_xi2.5_s1000"))),
        ("search", 2.5, stats(pieces_of(HERE, "search_xi2.5_s1000"))),
    ]
    vortex = [
        ("follow", 2.5, stats(episodes(RESULTS / "vortex/robust/sensing/10h100t_c3_xi2.5/results.json", "vortex"))),
        ("search", 2.5, stats(pieces_of(HERE, "vortex_search_xi2.5", "vortex"))),
    ]
    lines = [
        "# Limited sensing: search with memory (`search`) against the memoryless sweep (`follow`)",
        "",
        "10H-100T, C = 3, limit 30000 steps. t_g: mean ± std over successful episodes, steps of 0.01 s.",
        "Commands: scripts/studies/sensing_memory (search, in parts of 50 seeds; follow on the held-out seeds);",
        "follow at xi = 2.5 and 5: results/robust/sensing;",
        "full sensing: results/robust/ablation/10h100t_c3_follow, its first 200 episodes (follow), and",
        "results/hold/10h100t_contain (search = contain there). t_g / full sensing: over follow's full-sensing t_g.",
        "",
        "| controller | idle rule | xi | seeds | success | t_g [steps] | t_g / full sensing |",
        "|---|---|---|---|---|---|---|",
    ]
    base = stats(full)["tg"]
    for controller, group in (("policy", rows + held), ("vortex", vortex)):
        for rule, xi, s in group:
            if s is None:
                lines.append(f"| {controller} | {rule} | {xi:g} | - | not run | | |")
                continue
            ratio = f"{s['tg'] / base:.2f}x" if controller == "policy" else ""
            lines.append(
                f"| {controller} | {rule} | {xi:g} | {s['seeds']} | {s['success']:.1f}% ({s['ok']}/{s['n']}) | "
                f"{s['tg']:.0f} ± {s['tg_std']:.0f} | {ratio} |"
            )
    lines += [
        "",
        "On the same seeds (where search ran on fewer than follow):",
        "",
        "| xi | seeds | follow success | follow t_g | search success | search t_g |",
        "|---|---|---|---|---|---|",
    ]
    for xi in (2.5, 5.0):
        if search[xi] is None or follow[xi] is None:
            continue
        seeds = {r["seed"] for r in search[xi]}
        f, g = stats([r for r in follow[xi] if r["seed"] in seeds]), stats(search[xi])
        lines.append(
            f"| {xi:g} | {g['seeds']} | {f['success']:.1f}% ({f['ok']}/{f['n']}) | {f['tg']:.0f} ± {f['tg_std']:.0f} | "
            f"{g['success']:.1f}% ({g['ok']}/{g['n']}) | {g['tg']:.0f} ± {g['tg_std']:.0f} |"
        )
    (HERE / "summary.md").write_text("\n".join(lines) + "\n")

    fig, (ax1, ax2) = pyplot().subplots(1, 2, figsize=(9, 3.6))
    pos = np.arange(len(XI))
    for k, (rule, data) in enumerate((("follow (no memory)", follow), ("search (own coverage map)", search))):
        ss = [stats(data[xi]) for xi in XI]
        x = pos + (k - 0.5) * 0.3
        ax1.bar(x, [s["success"] if s else 0 for s in ss], width=0.3, label=rule)
        ax2.bar(
            x,
            [s["tg"] if s else 0 for s in ss],
            yerr=[s["tg_std"] if s else 0 for s in ss],
            width=0.3,
            capsize=3,
            label=rule,
        )
    for ax in (ax1, ax2):
        ax.set_xticks(pos, ["2.5", "5", "inf"])
        ax.set_xlabel("sensing radius xi [a.u.]")
    ax1.set_ylabel("success [%]")
    ax1.set_ylim(0, 105)
    ax2.axhline(2 * base, color="k", ls=":", lw=1, label="2x full sensing")
    ax2.set_ylabel("t_g [steps], successes")
    ax1.legend(loc="lower right", fontsize=8)
    ax2.legend(loc="upper right", fontsize=8)
    fig.suptitle("10H-100T, C = 3, learned policy (seeds: summary.md)")
    fig.tight_layout()
    save_figure(fig, HERE / "sensing_memory.png")
    print(f"wrote {HERE / 'summary.md'} and {HERE / 'sensing_memory.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
