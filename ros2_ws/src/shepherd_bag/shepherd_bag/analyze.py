"""Offline analysis of a recorded bag: ``scripts/analyze <bag_dir | file.mcap> [--out DIR] [--metrics FILE]``.

From the recording alone (the SwarmState stream and the bag's ``shepherd_run`` parameters) it
recomputes, per episode, chi(t), the gathering time t_g and the herders' path lengths with the
core's MetricsTracker (the world's own code: same formulas, same float64 inputs, so the same
numbers), checks that no step is missing (steps 0..K each exactly once), compares the results
with the recorded done=true EpisodeStatus and, with ``--metrics``, with the world's metrics
JSONL, and says whether they match. Plots (PNG, matplotlib Agg) into --out (default: the bag's
directory): ``episode_<e>_radial.png`` (mean +- std radial distance of targets and herders over
time with the goal radius: the paper's Fig. 4) and ``episode_<e>_trajectories.png`` (paths with
the obstacles and the goal). ``--animate`` also writes ``episode_<e>.gif`` (and ``.mp4``) per episode
(:mod:`shepherd_bag.animate`; chosen targets recomputed with the herders' rule, the bag does not carry
them). Writes ``analysis.json``. Exit 0 when everything matches, 1 on a
mismatch or a missing step, 2 on unreadable input.

A recording cut short is said so first: an MCAP file the recorder never closed (SIGKILL) is read
sequentially up to its last complete chunk (how many states were recovered and where the recording
stops; ``scripts/recover BAG`` rewrites it as a well-formed bag), and a recorder stopped by a signal
left its ``shepherd_recording`` record with the signal and the episodes it saw finish.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from shepherd_sim import conversions
from shepherd_bag.bag import (
    RECORDING_METADATA,
    RECOVERY_METADATA,
    RUN_METADATA,
    BagError,
    mcap_path,
    read_metadata,
    truncation,
)
from shepherd_bag.animate import animate_episodes, hold_start
from shepherd_bag.episodes import EpisodeRecording, load_episodes, load_params_from_bag
from shepherd_core.animation import add_animation_arguments, animation_options
from shepherd_core.hold import HOLD_KEYS, HoldTracker, hold_steps_of
from shepherd_core.metrics import CONTACT_KEYS, EpisodeSummary, MetricsTracker, chi
from shepherd_core.params import Params, ParamsError
from shepherd_core.time_scale import lab_record
from shepherd_core.plotting import (
    draw_domain,
    draw_goal,
    draw_obstacles,
    draw_radial,
    pyplot,
    radial_profile,
    save_figure,
)

PROG = "analyze"
COMPARED = (
    "gathering_time",
    "gathering_step",
    "mean_path_length",
    "path_length_at_gathering",
    "steps",
    "final_chi",
    "success",
    *CONTACT_KEYS,  # compared where the other side has them (records made before them lack them)
    *HOLD_KEYS,  # compared where the other side has them (the world's metrics of a run with hold_s > 0)
)
REL_TOL = 1e-12  # "equal": identical up to float printing; in practice the values are bit-identical


def recompute(
    rec: EpisodeRecording, params: Params, seed: int, hold_s: float = 0.0
) -> tuple[EpisodeSummary, np.ndarray]:
    """MetricsTracker (and, for a run with ``hold_s`` > 0, the HoldTracker: the hold metrics) fed
    by the recorded states: the episode summary and chi(t) (K+1,)."""
    tracker = MetricsTracker(1, rec.herders.shape[1], params)
    hold = HoldTracker(1, rec.targets.shape[1], hold_steps_of(hold_s, params.dt), params.goal_radius)
    tracker.start(rec.targets[:1])
    hold.start(rec.targets[:1], tracker)
    one = np.ones(1, dtype=bool)
    for k in range(1, len(rec.steps)):
        tracker.update(rec.herders[k - 1 : k], rec.herders[k : k + 1], rec.targets[k : k + 1])
        hold.update(rec.targets[k : k + 1], tracker, one)
    summary = tracker.summary(0, seed)
    if hold.hold_steps:
        summary.hold = hold.record(0, rec.targets[-1], params.dt, summary.success)
    return summary, chi(rec.targets, params.goal_radius)


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, bool) or isinstance(b, bool):
        return bool(a) == bool(b)
    a, b = (math.nan if v is None else float(v) for v in (a, b))  # JSON null = NaN (world's metrics file)
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return math.isclose(a, b, rel_tol=REL_TOL, abs_tol=REL_TOL)


def compare(ours: dict, theirs: dict, keys: tuple[str, ...]) -> dict[str, dict]:
    """Per key present in ``theirs``: both values and whether they match."""
    return {
        k: {"analyze": ours[k], "recorded": theirs[k], "match": _same(ours[k], theirs[k])} for k in keys if k in theirs
    }


def status_values(status) -> dict:
    """The comparable fields of a done=true EpisodeStatus, named like EpisodeSummary."""
    return {
        "gathering_time": status.gathering_time,
        "mean_path_length": status.mean_path_length,
        "steps": int(status.step),
        "final_chi": status.chi,
        "success": bool(status.success),
    }


def read_metrics(path: str | Path) -> dict[int, dict]:
    """The world's metrics JSONL (one record per episode) keyed by episode."""
    out = {}
    for line in Path(path).read_text().splitlines():
        if line.strip():
            rec = json.loads(line)
            out[int(rec["episode"])] = rec
    return out


def recording_state(bag: str | Path, episodes: list[EpisodeRecording]) -> dict:
    """Whether and where the recording was cut short: ``cut_short`` (bool), ``why`` (one line or ""),
    ``truncation`` (file read up to its last complete chunk, or None), ``interrupted`` (signal name or ""),
    ``requested_episodes`` (0: until a signal), ``stops_at`` (last recorded episode and step)."""
    trunc = truncation(bag)
    run = read_metadata(bag, RUN_METADATA)
    rec = read_metadata(bag, RECORDING_METADATA)
    recovered = read_metadata(bag, RECOVERY_METADATA)
    requested = int(run.get("recorder_episodes", "0") or 0)
    finished = sum(e.status is not None for e in episodes)
    last = episodes[-1] if episodes else None
    stops_at = (
        {"episode": last.episode, "step": int(last.steps[-1]), "t": float(last.t[-1])} if last is not None else None
    )
    where = (
        f"; the recording stops at episode {last.episode} step {int(last.steps[-1])} (t = {last.t[-1]:.2f} s)"
        if last
        else ""
    )
    why = ""
    if trunc is not None:
        states = sum(len(e.steps) for e in episodes)
        why = f"recording cut short (file never closed): {states} states recovered, {trunc.describe()}{where}"
    elif recovered:
        why = (
            f"recording cut short: rewritten by scripts/recover from {recovered.get('source')}, which was never closed "
            f"({recovered.get('messages')} messages recovered; the read stopped at {recovered.get('reason')}){where}"
        )
    elif rec.get("ended_by") == "new world":
        why = (
            f"recording cut short: world {run.get('world', '1')} was replaced by a new world (recorded into the next "
            f"<bag>_world<n> bag): {finished} episode(s) finished{where}"
        )
    elif rec.get("interrupted"):
        why = (
            f"recording cut short by {rec['interrupted']}: {finished} episode(s) finished"
            + (f" of the {requested} requested" if requested else "")
            + where
        )
    elif requested and finished < requested:
        why = f"recording incomplete: {finished} of {requested} requested episodes finished{where}"
    return {
        "cut_short": bool(why),
        "why": why,
        "interrupted": rec.get("interrupted", ""),
        "requested_episodes": requested,
        "finished_episodes": finished,
        "stops_at": stops_at,
        "truncation": None
        if trunc is None
        else {k: str(v) if isinstance(v, Path) else v for k, v in vars(trunc).items()},
    }


def analyze(bag: str | Path, metrics: dict[int, dict] | None = None) -> dict:
    """Everything analyze reports, as a JSON-able dict (see the module docstring)."""
    params, info = load_params_from_bag(bag)
    report: dict[str, Any] = {"bag": str(bag), "run_info": info, "episodes": []}
    recordings = load_episodes(bag)
    report["recording"] = recording_state(bag, recordings)
    for rec in recordings:
        seed = int(rec.status.seed) if rec.status is not None else int(info.get("seed", 0)) + rec.episode
        summary, chi_t = recompute(rec, params, seed, float(info.get("hold_s") or 0.0))
        ours = lab_record(summary.as_dict(), params.time_scale)  # the run's times: lab seconds, as recorded
        ep = {
            "episode": rec.episode,
            "seed": seed,
            "recorded_states": len(rec.steps),
            "missing_steps": rec.missing,
            "duplicate_states": rec.duplicates,
            "summary": ours,
            "chi_matches_recorded": bool(np.array_equal(chi_t, rec.chi)),
            "status": compare(ours, status_values(rec.status), COMPARED) if rec.status is not None else None,
        }
        if metrics is not None:
            ep["world_metrics"] = (
                compare(ours, metrics.get(rec.episode, {}), COMPARED) if rec.episode in metrics else None
            )
        checks = [not rec.missing, rec.duplicates == 0, ep["chi_matches_recorded"], rec.status is not None]
        checks += [v["match"] for v in (ep["status"] or {}).values()]
        if metrics is not None:
            checks += [ep["world_metrics"] is not None] + [v["match"] for v in (ep["world_metrics"] or {}).values()]
        ep["match"] = all(checks)
        report["episodes"].append((ep, rec, chi_t))
    report["match"] = bool(report["episodes"]) and all(ep["match"] for ep, _, _ in report["episodes"])
    return report


def plot_radial(rec: EpisodeRecording, params: Params, path: Path) -> None:
    """Fig. 4: mean +- std of |T_i| and |H_j| over time, with the goal radius."""
    fig, ax = pyplot().subplots(figsize=(7.0, 3.6))
    t_g = hold_start(rec)  # in the run's global time, as rec.t; None without a hold phase
    if t_g is None:
        t_g = rec.status.gathering_time if rec.status is not None and rec.status.success else None
        chi_t = None
    else:
        chi_t = rec.chi
    draw_radial(ax, rec.t, radial_profile(rec.targets), radial_profile(rec.herders), params, t_g, chi_t)
    ax.set_title(f"episode {rec.episode}: radial distance (recorded)")
    save_figure(fig, path)


def plot_trajectories(rec: EpisodeRecording, params: Params, path: Path) -> None:
    """Target and herder paths with the episode's obstacles and the goal."""
    fig, ax = pyplot().subplots(figsize=(5.5, 5.5))
    draw_domain(ax, params)
    draw_goal(ax, params)
    if rec.obstacles is not None:
        draw_obstacles(ax, *conversions.obstacle_arrays(rec.obstacles), params)
    for pts, color, lw in ((rec.targets, "m", 0.5), (rec.herders, "tab:blue", 0.9)):
        for i in range(pts.shape[1]):
            ax.plot(pts[:, i, 0], pts[:, i, 1], color=color, lw=lw, alpha=0.6)
        ax.scatter(pts[0, :, 0], pts[0, :, 1], s=8, color=color, marker="o", zorder=3)
        ax.scatter(pts[-1, :, 0], pts[-1, :, 1], s=14, color=color, marker="x", zorder=3)
    lim = params.domain_radius * 1.15
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.set_xlabel("x [a.u.]")
    ax.set_ylabel("y [a.u.]")
    ax.set_title(f"episode {rec.episode}: trajectories (o start, x end; magenta targets, blue herders)", fontsize=8)
    save_figure(fig, path)


def _fmt(v: Any) -> str:
    return f"{v:.6g}" if isinstance(v, float) else str(v)


def print_report(report: dict) -> None:
    cut = report["recording"]["why"]
    if cut:
        print(f"WARNING: {cut}")
    for ep, rec, chi_t in report["episodes"]:
        s = ep["summary"]
        tg = f"{s['gathering_time']:.2f} s (step {s['gathering_step']})" if s["success"] else "not gathered"
        print(
            f"episode {ep['episode']} (seed {ep['seed']}): {ep['recorded_states']} states, "
            f"steps 0..{int(rec.steps[-1])}, "
            f"missing {len(ep['missing_steps'])}, duplicates {ep['duplicate_states']}"
        )
        marks = np.linspace(0, len(chi_t) - 1, min(len(chi_t), 6)).round().astype(int)
        print("  chi(t): " + ", ".join(f"{rec.t[i]:.2f}s:{chi_t[i]:.3f}" for i in marks))
        print(
            f"  t_g = {tg}; mean path length = {s['mean_path_length']:.6g} a.u.; path length at t_g = "
            f"{_fmt(s['path_length_at_gathering'])}; final chi = {s['final_chi']:.4f}"
        )
        for label, key in (("recorded EpisodeStatus (done)", "status"), ("world metrics", "world_metrics")):
            if key not in ep:
                continue
            cmp = ep[key]
            if cmp is None:
                print(
                    f"  {label}: MISSING"
                    + (
                        " (the recording stops before the episode's end)"
                        if cut and ep is report["episodes"][-1][0]
                        else ""
                    )
                )
                continue
            bad = [
                f"{k}: analyze {_fmt(v['analyze'])} vs {_fmt(v['recorded'])}" for k, v in cmp.items() if not v["match"]
            ]
            print(f"  {label}: " + ("match (" + ", ".join(cmp) + ")" if not bad else "MISMATCH " + "; ".join(bad)))
        print(f"  chi recomputed == chi recorded at every step: {ep['chi_matches_recorded']}")
    print(
        "analysis: "
        + ("all numbers match the recording" if report["match"] else "MISMATCH (see above)")
        + ("; the recording was cut short (first line)" if cut else "")
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog=PROG,
        description=(
            "Recompute chi(t), t_g and path lengths from a recorded shepherd bag; plot Fig. 4 and trajectories."
        ),
    )
    ap.add_argument("bag", help="bag directory (with metadata.yaml) or .mcap file")
    ap.add_argument("--out", help="directory for the PNGs and analysis.json (default: the bag's directory)")
    ap.add_argument("--metrics", help="the world's metrics JSONL (metrics_path) to compare with")
    ap.add_argument("--no-plots", action="store_true", help="skip the figures")
    ap.add_argument(
        "--animate", action="store_true", help="also write episode_<e>.gif (and .mp4) per episode (options below)"
    )
    add_animation_arguments(ap)
    args = ap.parse_args(argv)
    try:
        anim = animation_options(args) if args.animate else None
        mcap = mcap_path(args.bag)
        metrics = read_metrics(args.metrics) if args.metrics else None
        report = analyze(args.bag, metrics)
    except (BagError, ParamsError, OSError, ValueError, KeyError) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    if not report["episodes"]:
        print(f"{PROG}: error: {args.bag}: no /swarm/state messages recorded", file=sys.stderr)
        return 2
    out = Path(args.out) if args.out else mcap.parent
    out.mkdir(parents=True, exist_ok=True)
    print_report(report)
    params, _ = load_params_from_bag(args.bag)
    if not args.no_plots:
        for _, rec, _ in report["episodes"]:
            plot_radial(rec, params, out / f"episode_{rec.episode}_radial.png")
            plot_trajectories(rec, params, out / f"episode_{rec.episode}_trajectories.png")
    if anim is not None:
        animate_episodes(report, params, out, anim, PROG)
    episodes = [{**ep, "chi_t": chi_t.tolist(), "t": rec.t.tolist()} for ep, rec, chi_t in report["episodes"]]
    (out / "analysis.json").write_text(
        json.dumps({**report, "episodes": episodes}, indent=1, default=_json_default) + "\n"
    )
    print(
        f"{PROG}: wrote {out}/analysis.json"
        + ("" if args.no_plots else " and episode_<e>_radial.png / _trajectories.png")
    )
    return 0 if report["match"] else 1


def _json_default(v: Any) -> Any:
    if isinstance(v, (np.integer, np.floating, np.bool_)):
        return v.item()
    raise TypeError(type(v).__name__)


if __name__ == "__main__":
    sys.exit(main())
