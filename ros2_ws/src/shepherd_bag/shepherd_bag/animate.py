"""Animations of recorded episodes (``scripts/analyze BAG --animate``): one GIF (+ MP4) per episode.

Positions, chi(t) and herder_active come from the recorded SwarmStates, the obstacles from the
episode's ObstacleSet. The bag does not carry the herders' chosen targets: they are recomputed
from each recorded state with the herders' own rule (``shepherd_core.selection.select_targets``
as the herder node calls it: every herder of the state a competitor, the run's sensing radius
from the run info's ``sensing_radius`` when it is > 0, else unlimited, as the main job runs).
Drawing and writing: :mod:`shepherd_core.animation`.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from shepherd_core.animation import AnimationOptions, EpisodeFrames, chosen_targets, write_animation
from shepherd_core.params import Params
from shepherd_sim import conversions

if TYPE_CHECKING:
    from shepherd_bag.episodes import EpisodeRecording


def run_sensing_radius(info: dict) -> float | None:
    """The herders' sensing radius xi (a.u.) of a run from its run info; None (unlimited) if absent or <= 0."""
    xi = info.get("sensing_radius")
    return float(xi) if xi is not None and float(xi) > 0 else None


def recording_frames(
    rec: "EpisodeRecording", params: Params, sensing_radius: float | None, title: str
) -> EpisodeFrames:
    """One recorded episode as :class:`EpisodeFrames` (active flags as recorded where every state has them)."""
    centers, yaw = (
        conversions.obstacle_arrays(rec.obstacles) if rec.obstacles is not None else (np.zeros((0, 2)), np.zeros(0))
    )
    active = rec.active if rec.active is not None and rec.active.shape == rec.herders.shape[:2] else None
    chosen = chosen_targets(rec.herders, rec.targets, params, sensing_radius)
    t_g = hold_start(rec)
    return EpisodeFrames(rec.t, rec.herders, rec.targets, rec.chi, centers, yaw, active, chosen, title, t_g)


def hold_start(rec: "EpisodeRecording") -> float | None:
    """t_g in s of an episode recorded past its gathering (a hold phase), else None."""
    s = rec.status
    if s is None or not s.success or not len(rec.t) or rec.t[-1] <= rec.t[0] + s.gathering_time:
        return None
    return float(rec.t[0] + s.gathering_time)


def animate_episodes(
    report: dict, params: Params, out: Path, options: AnimationOptions, prog: str = "analyze"
) -> list[Path]:
    """Write ``<out>/episode_<e>.gif`` (and ``.mp4``) for every episode of an analysis report; print each path."""
    info = report.get("run_info", {})
    xi = run_sensing_radius(info)
    written: list[Path] = []
    for ep, rec, _ in report["episodes"]:
        n, m = rec.herders.shape[1], rec.targets.shape[1]
        title = f"episode {rec.episode} (seed {ep['seed']}) {n}H-{m}T, recorded"
        paths, notes = write_animation(
            recording_frames(rec, params, xi, title), params, Path(out) / f"episode_{rec.episode}", options
        )
        for path in paths:
            print(f"{prog}: wrote {path} ({path.stat().st_size / 1e6:.2f} MB)")
        for note in notes:
            print(f"{prog}: {note}")
        written += paths
    return written
