"""Closed-loop rollout of a BatchSim under a driving controller (ROS-free).

The same selection and observation code as the herder node (``selection.herder_commands``)
turns states into commands: one controller call per step for every herder of every
unfinished episode.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from shepherd_core.metrics import EpisodeSummary
from shepherd_core.selection import Controller, herder_commands
from shepherd_core.sim import BatchSim


def run_batch(
    sim: BatchSim,
    controller: Controller,
    rng: np.random.Generator | None = None,
    sensing_radius: float | None = None,
    on_step: Callable[[BatchSim], None] | None = None,
) -> list[EpisodeSummary]:
    """Step ``sim`` until every episode is done; returns one summary per episode.

    ``rng`` breaks exact closest-obstacle ties; ``on_step`` is called after every step
    (progress bars, trajectory recording).
    """
    while True:
        idx = sim.active_indices()
        if idx.size == 0:
            break
        obstacles = type(sim.obstacles)(sim.obstacles.centers[idx], sim.obstacles.yaw[idx])
        commands = herder_commands(controller, sim.herders[idx], sim.targets[idx], obstacles, sim.params, rng, sensing_radius)
        sim.step(commands, idx)
        if on_step is not None:
            on_step(sim)
    return sim.summaries()
