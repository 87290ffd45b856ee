"""The episodes of a recorded bag: the SwarmState stream grouped by episode and step, with each
episode's obstacles and final status, and the run's parameters from the bag's ``shepherd_run`` record."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from shepherd_sim import conversions, topics
from shepherd_bag.bag import RUN_METADATA, iter_decoded, read_metadata
from shepherd_core.params import Params, load_params


@dataclass
class EpisodeRecording:
    """One episode as recorded. Arrays over the K+1 recorded steps: herders (K+1, N, 2), targets (K+1, M, 2)."""

    episode: int
    steps: np.ndarray  # (K+1,) step indices as recorded, sorted
    t: np.ndarray  # (K+1,) s
    herders: np.ndarray
    targets: np.ndarray
    chi: np.ndarray  # (K+1,) as the world published it
    obstacles: Any = None  # decoded ObstacleSet of this episode, or None
    status: Any = None  # decoded done=true EpisodeStatus, or None
    duplicates: int = 0
    missing: list[int] = field(default_factory=list)
    active: np.ndarray | None = None  # (K+1, N) herder_active as recorded


def load_params_from_bag(bag: str | Path) -> tuple[Params, dict]:
    """The run's Params (``params`` of the shepherd_run record; packaged defaults if absent) and run info."""
    meta = read_metadata(bag, RUN_METADATA)
    info = json.loads(meta.get("run_info_json", "{}"))
    raw = info.get("params") or json.loads(meta.get("params_json", "{}"))
    return (load_params(**raw) if raw else load_params()), info


def load_episodes(bag: str | Path) -> list[EpisodeRecording]:
    """Group the recorded SwarmStates by episode (sorted by step) with their obstacles and final status."""
    states: dict[int, dict[int, Any]] = {}
    duplicates: dict[int, int] = {}
    obstacles: list[Any] = []
    done: dict[int, Any] = {}
    for topic, _, msg in iter_decoded(bag, [topics.STATE, topics.OBSTACLES, topics.STATUS]):
        if topic == topics.STATE:
            state = conversions.swarm_arrays(msg)
            per = states.setdefault(state.episode, {})
            if state.step in per:
                duplicates[state.episode] = duplicates.get(state.episode, 0) + 1
            per[state.step] = state
        elif topic == topics.OBSTACLES:
            obstacles.append(msg)
        elif msg.done:
            done[int(msg.episode)] = msg
    episodes = []
    for e in sorted(states):
        by_step = states[e]
        steps = np.array(sorted(by_step))
        recorded = [by_step[k] for k in steps]
        # The ObstacleSet of an episode is published at its start, stamped like its step-0 state.
        obs = next((o for o in obstacles if conversions.stamp_to_ns(o.header.stamp) == recorded[0].stamp_ns), None)
        if obs is None and len(obstacles) == len(states):
            obs = obstacles[sorted(states).index(e)]
        episodes.append(
            EpisodeRecording(
                episode=e,
                steps=steps,
                t=np.array([m.t for m in recorded]),
                herders=np.stack([m.herders for m in recorded]),
                targets=np.stack([m.targets for m in recorded]),
                chi=np.array([m.chi for m in recorded]),
                obstacles=obs,
                status=done.get(e),
                duplicates=duplicates.get(e, 0),
                missing=sorted(set(range(int(steps[-1]) + 1)) - set(steps.tolist())),
                active=np.stack([m.herder_active for m in recorded]),
            )
        )
    return episodes
