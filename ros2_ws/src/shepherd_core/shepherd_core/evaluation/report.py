"""The evaluator's report: per-controller summaries of the episode records (success rate, t_g in
steps and s, path lengths in a.u., final chi, hold metrics, contacts) and ``summary.md`` beside ``results.json``."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

import numpy as np

from shepherd_core.hold import hold_summary
from shepherd_core.params import Params
from shepherd_core.provenance import describe
from shepherd_core.time_scale import to_policy_speed
from shepherd_core.evaluation import record_files


def _mean_std(values: list[float]) -> dict[str, float | None]:
    """Mean, population std and count of ``values`` (None, None, 0 when empty)."""
    if not values:
        return {"mean": None, "std": None, "n": 0}
    a = np.asarray(values, dtype=float)
    return {"mean": float(a.mean()), "std": float(a.std()), "n": int(a.size)}


KINDS = ("hh", "ht", "tt")


def contact_summary(records: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The bodies' contacts over the episodes: per pair kind (and ``any``) the fraction of all steps
    in contact (sum of contact steps / sum of steps) and the episodes with a contact; per kind the
    minimum (over episodes) and mean of the episodes' min_distance (centre distance - r_i - r_j,
    a.u.; null where the kind has no pairs). None where a record lacks them (made before them)."""
    if not records or any("contact_steps" not in r for r in records):
        return None
    steps = sum(r["steps"] for r in records)
    out: dict[str, Any] = {}
    for kind, key in (("any", "contact_steps"), *((k, f"contact_steps_{k}") for k in KINDS)):
        n = sum(r[key] for r in records)
        out[f"steps_fraction_{kind}"] = n / steps if steps else None
        out[f"episodes_{kind}"] = sum(1 for r in records if r[key] > 0)
    for kind in KINDS:
        d = [r[f"min_distance_{kind}"] for r in records if r[f"min_distance_{kind}"] is not None]
        d = [v for v in d if v == v]  # NaN (an unconverted record) as null
        out[f"min_distance_{kind}"] = {"min": min(d) if d else None, **_mean_std(d)}
    return out


def summarize(records: list[dict[str, Any]], infeasible: int, params: Params) -> dict[str, Any]:
    """Success rate; t_g (steps, the policy's s and lab s) and path length per herder, mean/std (population)
    over successes."""
    wins = [r for r in records if r["success"]]
    hold = hold_summary(records)
    contacts = contact_summary(records)
    return {
        "episodes": len(records),
        "infeasible": infeasible,
        "successes": len(wins),
        "success_rate": len(wins) / len(records) if records else None,
        "t_g_steps": _mean_std([r["gathering_step"] for r in wins]),
        "t_g_s": _mean_std([r["gathering_time"] for r in wins]),
        "t_g_lab_s": _mean_std([r["t_g_lab_s"] for r in wins if r.get("t_g_lab_s") is not None]),
        "path_length_at_t_g": _mean_std([r["path_length_at_gathering"] for r in wins]),
        "path_length_all": _mean_std([r["mean_path_length"] for r in records]),
        "final_chi": _mean_std([r["final_chi"] for r in records]),
        "failed_seeds": [r["seed"] for r in records if not r["success"]],
        **({"hold": hold} if hold is not None else {}),
        **({"contacts": contacts} if contacts is not None else {}),
    }


def format_stat(stat: dict[str, Any], scale: float = 1.0, digits: int = 1) -> str:
    """``stat`` ({mean, std}, as :func:`summarize` writes it) times ``scale`` as "mean ± std" with
    ``digits`` decimals; n/a without a mean."""
    if stat["mean"] is None:
        return "n/a"
    return f"{stat['mean'] * scale:.{digits}f} ± {stat['std'] * scale:.{digits}f}"


def summary_markdown(report: dict[str, Any]) -> str:
    """Markdown summary: setup, one column per controller."""
    s = report["setup"]
    ctrl = report["controllers"]
    names = list(ctrl)
    xi = "unlimited" if s["sensing_radius"] is None else f"{s['sensing_radius']:g}"
    lines = [
        f"# {s['herders']}H-{s['targets']}T, C={s['obstacles']}: {s['episodes']} episodes",
        "",
        f"- command: `{report['command']}`",
        f"- seeds {s['seeds'][0]}..{s['seeds'][1]} (identical episodes for every controller); "
        f"episode limit {s['max_steps']} steps "
        f"({s['max_steps'] * report['params']['dt']:g} s at dt = "
        f"{report['params']['dt']:g} s); sensing radius xi: {xi}",
        time_scale_line(report["params"].get("time_scale", 1.0)),
        f"- machine: {report['machine']['cpu']} ({report['machine']['cpu_count']} cores, load at start "
        f"{report['machine']['load_avg_at_start'][0]:.2f}); "
        f"chunk {s['chunk']} episodes, {s['workers']} worker(s); {describe(report['machine']['provenance'])}",
    ]
    if "herding" in s:
        lines.append(
            f"- idle rule: {s['herding']['idle_behavior']}"
            + (
                f"; {s['kill']} herders lost at {s['kill_at']:g} s"
                + (f", back at {s['revive_at']:g} s" if s.get("revive_at") else "")
                if s.get("kill")
                else ""
            )
        )
    if s.get("collision_guard", "none") != "none":
        herd, prm = s.get("herding", {}), report["params"]
        lines.append(
            f"- collision guard: {s['collision_guard']} ("
            + ", ".join(f"{k} {v:g}" for k, v in herd.items() if k.startswith("guard_"))
            + f"); radii r_H {prm.get('herder_radius', 0):g}, r_T {prm.get('target_radius', 0):g} a.u."
        )
    if s.get("tracking"):
        prm = report["params"]
        lines.append(
            f"- herders: unicycle, omega_max {prm['omega_max']:g} rad/s (lab; "
            f"{to_policy_speed(prm['omega_max'], prm.get('time_scale', 1.0)):g} in the policy's time), v_max "
            f"{prm['unicycle_speed'] or prm['herder_speed']:g} a.u./s; tracking: "
            + ", ".join(f"{k} {v}" for k, v in s["tracking"].items())
        )
    prm = report["params"]
    if prm.get("herder_radius") or prm.get("target_radius"):
        lines.append(
            f"- bodies: r_H {prm['herder_radius']:g}, r_T {prm['target_radius']:g} a.u.; targets' contact "
            f"repulsion {prm['contact_gain']:g} 1/s within r_i + r_j + {prm['contact_margin']:g} a.u."
        )
    for n in names:
        if ctrl[n]["model"]:
            lines.append(f"- {n} model: `{ctrl[n]['model']['path']}` sha256 {ctrl[n]['model']['sha256'][:16]}")
    rows = [
        ("episodes (feasible)", lambda c: str(c["summary"]["episodes"])),
        ("infeasible layouts", lambda c: str(c["summary"]["infeasible"])),
        (
            "success rate",
            lambda c: (
                "n/a"
                if c["summary"]["success_rate"] is None
                else f"{100 * c['summary']['success_rate']:.1f}% ({c['summary']['successes']})"
            ),
        ),
        ("t_g [steps], successes", lambda c: format_stat(c["summary"]["t_g_steps"], 1, 0)),
        ("t_g [s], successes", lambda c: format_stat(c["summary"]["t_g_s"], 1, 2)),
        *lab_rows(report["params"].get("time_scale", 1.0)),
        ("path length per herder at t_g [a.u.]", lambda c: format_stat(c["summary"]["path_length_at_t_g"])),
        ("path length per herder, all episodes [a.u.]", lambda c: format_stat(c["summary"]["path_length_all"])),
        ("final chi, all episodes", lambda c: format_stat(c["summary"]["final_chi"], 1, 3)),
        ("wall time [s]", lambda c: f"{c['wall_s']:.1f}"),
    ]
    if all("hold" in ctrl[n]["summary"] for n in names):
        lines.append(
            f"- hold phase: {s['hold_s']:g} s past t_g; held = chi >= 0.99 on >= 99% of the hold's steps "
            "(shepherd_core/hold.py)"
        )
        rows[-1:-1] = hold_rows()
    if all("contacts" in ctrl[n]["summary"] for n in names):
        rows[-1:-1] = contact_rows()
    lines += ["", "| metric | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    lines += [f"| {label} | " + " | ".join(f(ctrl[n]) for n in names) + " |" for label, f in rows]
    lines += [
        "",
        "Mean ± std (population std) over successful episodes unless stated; t_g = first step with chi >= chi*.",
    ]
    for n in names:
        failed = ctrl[n]["summary"]["failed_seeds"]
        if failed:
            shown = ", ".join(map(str, failed[:20])) + (" ..." if len(failed) > 20 else "")
            lines.append(f"- {n} failed seeds ({len(failed)}): {shown}")
    return "\n".join(lines) + "\n"


def time_scale_line(k: float) -> str:
    """summary.md's line on the time scale k (:mod:`shepherd_core.time_scale`)."""
    return (
        f"- time scale k = {k:g}: lab time = k x the policy's; t_g [s] and every other time here are the "
        "policy's seconds, t_g [lab s] = k t_g (omega_max is rad per lab second)"
    )


def lab_rows(k: float) -> list[tuple[str, Callable[[dict[str, Any]], str]]]:
    """summary.md's row of t_g in lab seconds, where the time scale k is not 1."""
    if k == 1:
        return []
    return [("t_g [lab s], successes", lambda c: format_stat(c["summary"]["t_g_lab_s"], 1, 2))]


def contact_rows() -> list[tuple[str, Callable[[dict[str, Any]], str]]]:
    """summary.md rows of the contacts: % of steps with a pair in contact (and the episodes with
    one), the same per pair kind (herder-herder / herder-target / target-target), and the closest
    approach per kind."""

    def pct(f: float | None) -> str:
        return "n/a" if f is None else f"{100 * f:.2f}%"

    def any_pair(c: dict[str, Any]) -> str:
        x = c["summary"]["contacts"]
        return f"{pct(x['steps_fraction_any'])} ({x['episodes_any']} ep.)"

    def per_kind(c: dict[str, Any]) -> str:
        x = c["summary"]["contacts"]
        return " / ".join(pct(x[f"steps_fraction_{k}"]) for k in KINDS)

    def closest(c: dict[str, Any]) -> str:
        x = c["summary"]["contacts"]
        return " / ".join("n/a" if v is None else f"{v:.3f}" for v in (x[f"min_distance_{k}"]["min"] for k in KINDS))

    return [
        ("steps in contact, any pair (episodes with a contact)", any_pair),
        ("steps in contact, hh / ht / tt pairs", per_kind),
        ("closest approach hh / ht / tt, min over episodes [a.u. beyond r_i + r_j]", closest),
    ]


def hold_rows() -> list[tuple[str, Callable[[dict[str, Any]], str]]]:
    """summary.md rows of the hold metrics (over the gathered episodes; held: of all episodes)."""

    def held(c: dict[str, Any]) -> str:
        h, n = c["summary"]["hold"], c["summary"]["episodes"]
        return f"{100 * h['held_rate']:.1f}% ({h['episodes_held']}/{n})"

    def stat(key: str, digits: int) -> Callable[[dict[str, Any]], str]:
        def fmt(c: dict[str, Any]) -> str:
            v = c["summary"]["hold"][key]
            return "n/a" if v["mean"] is None else f"{format_stat(v, 1, digits)} (min {v['min']:.{digits}f})"

        return fmt

    return [
        ("held: chi >= 0.99 on >= 99% of the hold", held),
        ("hold min chi", stat("hold_min_chi", 3)),
        ("hold mean chi", stat("hold_mean_chi", 4)),
        ("hold fraction of steps with chi >= 0.99", stat("hold_fraction_ge_0_99", 4)),
        ("escaped targets at the hold's end", stat("escaped", 2)),
    ]


def write_report(report: dict[str, Any], out: Path) -> None:
    """Write ``out/results.json`` and ``out/summary.md``."""
    out.mkdir(parents=True, exist_ok=True)
    record_files.write_json(out / "results.json", report)
    (out / "summary.md").write_text(summary_markdown(report))
