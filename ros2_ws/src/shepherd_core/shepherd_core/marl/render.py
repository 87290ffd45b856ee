"""One episode's current state as an image, through the animation's frame renderer."""

from __future__ import annotations

import numpy as np

from shepherd_core.animation import AnimationOptions, EpisodeFrames, FrameRenderer
from shepherd_core.marl.batch import HerdingBatch
from shepherd_core.selection import select_targets

RENDER_SIZE = 480  # px, the frame's width = height


def render_state(batch: HerdingBatch, b: int, seed: int | None = None) -> np.ndarray:
    """Pixels (RENDER_SIZE, RENDER_SIZE, 3) uint8 of episode ``b`` of ``batch``: obstacles, goal, agents,
    each live herder's chosen target and, in the corner, the time and chi."""
    sim, p = batch.sim, batch.params
    alive = batch.alive[b : b + 1]
    chosen = select_targets(sim.herders[b : b + 1], sim.targets[b : b + 1], p, batch.sensing_radius, alive)[0]
    frames = EpisodeFrames(
        t=np.array([sim.metrics.steps[b] * p.dt]),
        herders=sim.herders[b : b + 1].copy(),
        targets=sim.targets[b : b + 1].copy(),
        chi=np.array([sim.chi[b]]),
        centers=sim.obstacles.centers[b],
        yaw=sim.obstacles.yaw[b],
        active=alive.copy(),
        chosen=chosen,
        title="herding_v0" + ("" if seed is None else f", seed {seed}"),
    )
    renderer = FrameRenderer(frames, p, AnimationOptions(size=RENDER_SIZE))
    try:
        return renderer.render(0)
    finally:
        renderer.close()
