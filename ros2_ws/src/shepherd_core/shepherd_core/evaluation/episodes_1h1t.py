"""1H-1T episodes of the validation (Sec. VI.A): the training curriculum's initial conditions
(:meth:`~shepherd_core.sim.BatchSim.sample_1h1t`), batched runs, one episode's paths and success
counts. Each episode owns its generator and the herder never draws from it, so every controller
sees identical initial conditions and noise for a seed. Positions in a.u.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from shepherd_core.metrics import EpisodeSummary
from shepherd_core.params import Params, TrackingConfig, TrainingConfig
from shepherd_core.rollout import run_batch, trajectory
from shepherd_core.scenario import in_cone
from shepherd_core.selection import Controller
from shepherd_core.sim import BatchSim

COMPARED = ("policy", "vortex")  # the paper's comparison (Sec. VI.A): the learned policy against the vortex baseline
P_OBS = 0.5


def run_episodes(
    controller: Controller,
    params: Params,
    training: TrainingConfig,
    seeds: Sequence[int],
    p_obs: float = P_OBS,
    max_steps: int | None = None,
    chunk: int = 250,
    desc: str | None = None,
    progress: bool = True,
    tracking: TrackingConfig | None = None,
) -> list[EpisodeSummary]:
    """1H-1T episodes with ``seeds`` under ``controller``, ``chunk`` per BatchSim; one summary per seed, in order.
    ``tracking``: the unicycles' law (None: the packaged unicycle.yaml; unused for holonomic herders)."""
    from tqdm import tqdm

    seeds = list(seeds)
    out: list[EpisodeSummary] = []
    with tqdm(total=len(seeds), desc=desc, unit="ep", disable=not progress, dynamic_ncols=True, leave=False) as bar:
        for i in range(0, len(seeds), chunk):
            sim = BatchSim.sample_1h1t(params, training, seeds[i : i + chunk], p_obs, max_steps)
            out += run_batch(sim, controller, tracking=tracking)
            bar.update(sim.size)
    return out


def initial_conditions(
    params: Params, training: TrainingConfig, seeds: Sequence[int], p_obs: float = P_OBS
) -> list[dict[str, Any]]:
    """Per seed: herder, target and obstacle centre at t = 0 (a.u.) and whether the target starts in the cone."""
    sim = BatchSim.sample_1h1t(params, training, list(seeds), p_obs)
    records = []
    for b, seed in enumerate(sim.seeds):
        center = sim.obstacles.centers[b, 0]
        target = sim.targets[b, 0]
        records.append(
            {
                "seed": int(seed),
                "herder": sim.herders[b, 0].tolist(),
                "target": target.tolist(),
                "obstacle": center.tolist(),
                "in_cone": bool(in_cone(target[None], center, params, training.cone_scale)[0]),
            }
        )
    return records


def record_trajectory(
    controller: Controller,
    params: Params,
    training: TrainingConfig,
    seed: int,
    p_obs: float = P_OBS,
    max_steps: int | None = None,
    tracking: TrackingConfig | None = None,
) -> dict[str, Any]:
    """Herder and target paths (K+1, 2) of one episode (the same episode as in a batch, bit for bit)."""
    sim = BatchSim.sample_1h1t(params, training, [seed], p_obs, max_steps)
    path = trajectory()
    summary = run_batch(sim, controller, on_step=path, tracking=tracking)[0]
    herders, targets = (np.array(v) for v in zip(*path.values))  # (K+1, 1, 2) each
    return {
        "herder": herders[:, 0],
        "target": targets[:, 0],
        "center": sim.obstacles.centers[0, 0],
        "yaw": float(sim.obstacles.yaw[0, 0]),
        "summary": summary,
    }


def success_count(
    controller: Controller,
    params: Params,
    training: TrainingConfig,
    seeds: Sequence[int],
    p_obs: float = P_OBS,
    max_steps: int | None = None,
    progress: bool = False,
) -> int:
    """Number of successful episodes among ``seeds``."""
    return sum(
        s.success for s in run_episodes(controller, params, training, seeds, p_obs, max_steps, progress=progress)
    )
