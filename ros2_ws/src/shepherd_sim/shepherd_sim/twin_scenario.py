"""The twin's episode: the core's scenario of a seed, in a lab layout's metres. ROS-free.

The same seed gives the evaluator's episode (:func:`shepherd_core.scenario.sample_scenario` on
``numpy.random.default_rng(seed)``, headings from the core's own streams
:func:`shepherd_core.sim.initial_headings` and
:func:`shepherd_core.target_robots.initial_target_headings`), placed with ``p_m = goal + scale p_au``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shepherd_core.geometry import facing_yaw
from shepherd_core.params import Params
from shepherd_core.scenario import sample_scenario
from shepherd_core.sim import initial_headings
from shepherd_core.target_robots import initial_target_headings
from shepherd_sim.lab_layout import LabLayout, lab_layout_dict

OBSTACLE_TOL_AU = 1e-6  # a layout's obstacle centre may differ from the seed's by this much (YAML round trip)


@dataclass(frozen=True)
class TwinEpisode:
    """Initial poses of one episode in the lab frame: herders (N, 2) m and (N,) rad, targets (M, 2) m
    and (M,) rad; obstacles in the core's a.u. (C, 2) and (C,) rad."""

    herders_m: np.ndarray
    herder_yaw: np.ndarray
    targets_m: np.ndarray
    target_yaw: np.ndarray
    obstacle_centers: np.ndarray
    obstacle_yaw: np.ndarray


def sample_episode(seed: int, num_herders: int, num_targets: int, num_obstacles: int, params: Params) -> tuple:
    """(scenario, herder headings (N,), target headings (M,)) of the evaluator's episode ``seed``."""
    scenario = sample_scenario(np.random.default_rng(seed), num_herders, num_targets, num_obstacles, params)
    return scenario, initial_headings([seed], num_herders)[0], initial_target_headings([seed], num_targets)[0]


def twin_episode(seed: int, layout: LabLayout, params: Params) -> TwinEpisode:
    """The episode ``seed`` with the layout's N, M and C, placed in its metres; ValueError (one line)
    when the layout's obstacles are not the seed's (the twin and the bridge would disagree)."""
    n, m, c = len(layout.herder_ids), len(layout.target_ids), len(layout.obstacle_centers)
    scenario, hy, ty = sample_episode(seed, n, m, c, params)
    yaw = facing_yaw(scenario.obstacle_centers[None])[0]
    off = np.abs(scenario.obstacle_centers - layout.obstacle_centers).max(initial=0.0)
    if off > OBSTACLE_TOL_AU:
        raise ValueError(
            f"{layout.source}: its {c} obstacle(s) are not those of seed {seed} (off by {off * layout.scale:g} m): "
            "write the layout for this seed (scripts/twin does)"
        )
    return TwinEpisode(
        layout.to_m(scenario.herders), hy, layout.to_m(scenario.targets), ty, scenario.obstacle_centers, yaw
    )


def episode_layout_dict(
    seed: int,
    num_herders: int,
    num_targets: int,
    num_obstacles: int,
    params: Params,
    scale: float,
    goal_m: tuple[float, float] = (0.0, 0.0),
    frame: str = "mocap",
) -> dict:
    """The lab layout mapping (for YAML) of episode ``seed``: its obstacles in metres, herders 0..N-1,
    targets 0..M-1, ``scale`` m per a.u."""
    scenario, _, _ = sample_episode(seed, num_herders, num_targets, num_obstacles, params)
    centers = scenario.obstacle_centers
    return lab_layout_dict(
        frame,
        scale,
        goal_m,
        centers,
        facing_yaw(centers[None])[0],
        list(range(num_herders)),
        list(range(num_targets)),
        params,
    )
