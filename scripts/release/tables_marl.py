"""Tables of the multi-agent env (docs/marl.md): its throughput against the targets, the rule against
the evaluator, and the example learner's curve against the rule."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import records as r
from tables_bench import cpu
from tables_paper import sources

RECORD = "results/marl.json"  # sections "throughput" (bench/marl_throughput.py) and "ippo" (marl.ippo)


def _met(value: float, target: float) -> str:
    return "yes" if value >= target else f"no ({value / target:.0%} of it)"


def marl_throughput(base: str) -> str:
    """Env steps/s of one ParallelEnv and of the batched interface (bench/marl_throughput.py)."""
    rec = r.json_file(RECORD)["throughput"]
    sc = rec["scenario"]
    scenario = f"{sc['herders']}H-{sc['targets']}T C={sc['obstacles']}"
    single, batched = rec["single"], rec["batched"]
    rows = [
        [
            f"one ParallelEnv, {scenario}, random actions",
            "VMAS 1 env: 564; MPE ~2.9k",
            f"{single['steps_per_s_median']:,.0f}",
            f">= {single['target']:,}",
            _met(single["steps_per_s_median"], single["target"]),
        ],
        [
            f"batched, B = {batched['batch']}, {scenario}, random actions",
            "VMAS CPU best ~91k (3 agents, 24 cores)",
            f"{batched['steps_per_s_median']:,.0f}",
            f">= {batched['target']:,}",
            _met(batched["steps_per_s_median"], batched["target"]),
        ],
    ]
    head = ["what", "anchor", "env steps/s (median)", "target", "met"]
    note = (
        f"\nMachine: {cpu(rec)}; medians of {rec['repeats']} runs of {rec['seconds']:g} s. "
        f"Command: `{rec['command']}`. {sources(base, RECORD)}"
    )
    return r.table(head, rows, ["---", "---", "---:", "---:", "---"]) + "\n" + note


def marl_rule(base: str) -> str:
    """The committed rule as a PettingZoo policy against the evaluator on the same seeds."""
    rec = r.json_file(RECORD)["throughput"]["rule_vs_evaluator"]
    eps = rec["episodes"]
    ok = sum(e["eval_success"] for e in eps)
    tg_eval = [e["eval_t_g"] for e in eps if e["eval_success"]]
    rows = [
        [
            "the rule in herding_v0 (`env.rule_actions()`)",
            r.rate(sum(e["env_success"] for e in eps), len(eps)),
            f"{rec['t_g_mean_s']:.2f}",
        ],
        ["the evaluator (`evaluate.run_chunk`)", r.rate(ok, len(eps)), f"{sum(tg_eval) / len(tg_eval):.2f}"],
    ]
    same = "identical, seed by seed" if rec["identical"] else "NOT identical"
    note = f"\nSeeds {rec['seeds'][0]}..{rec['seeds'][1]}: success and t_g {same}. {sources(base, RECORD)}"
    return r.table(["policy", "success", "mean t_g (s)"], rows, ["---", "---:", "---:"]) + "\n" + note


def _cell(value: Any, fmt: str) -> str:
    return "-" if value is None else format(value, fmt)


def marl_ippo(base: str) -> str:
    """The example learner's evaluations against the rule's, on the same seeds and step cap."""
    rec = r.json_file(RECORD)["ippo"]
    cfg, rule = rec["config"], rec["rule"]
    rows = [
        [
            f"{p['env_steps']:,}",
            f"{p['wall_s']:.0f}",
            _cell(p["eval_success"], ".2f"),
            _cell(p["eval_t_g_mean_s"], ".1f"),
            _cell(p["eval_chi_mean"], ".2f"),
            _cell(p["eval_return_mean"], ".1f"),
        ]
        for p in rec["curve"]
    ]
    rows.append(
        [
            "the rule",
            "-",
            _cell(rule["success"], ".2f"),
            _cell(rule["t_g_mean_s"], ".1f"),
            _cell(rule["chi_mean"], ".2f"),
            _cell(rule["return_mean"], ".1f"),
        ]
    )
    head = ["env steps", "wall (s)", "success", "mean t_g (s)", "final chi", "return per herder"]
    note = (
        f"\n{cfg['herders']}H-{cfg['targets']}T C={cfg['obstacles']}, {cfg['eval_episodes']} evaluation episodes "
        f"of at most {cfg['max_steps']} steps; machine: {cpu(rec)}. Command: `{rec['command']}`. "
        f"{sources(base, RECORD)}"
    )
    return r.table(head, rows, ["---:"] * 6) + "\n" + note


TABLES: dict[str, Callable[[str], str]] = {
    "marl_throughput": marl_throughput,
    "marl_rule": marl_rule,
    "marl_ippo": marl_ippo,
}
