"""The vortex baseline: it routes a target around an obstacle in its way, and replays the committed validation
records."""

import json

import numpy as np
import pytest
from conftest import committed_fields

from shepherd_core.controllers.vortex import VortexController
from shepherd_core.evaluation import validation
from shepherd_core.evaluation.evaluate import episode_record
from shepherd_core.geometry import signed_distance
from shepherd_core.paths import repo_root
from shepherd_core.rollout import run_batch, trajectory
from shepherd_core.scenario import Scenario, in_cone
from shepherd_core.sim import BatchSim

NOISE_SEEDS = (0, 1, 2)

CASES = {
    # obstacle far off the straight line from the target to the goal
    "unobstructed": Scenario(np.array([[0.0, -18.0]]), np.array([[22.0, -6.0]]), np.array([[16.0, 4.0]])),
    # target right behind the middle of the obstacle's long side, as seen from the goal
    "obstructed": Scenario(np.array([[12.0, 0.0]]), np.array([[22.0, 3.0]]), np.array([[16.0, 0.0]])),
}


def test_cases_are_what_they_claim(params, training):
    for name, s in CASES.items():
        behind = in_cone(s.targets, s.obstacle_centers[0], params, training.cone_scale)[0]
        assert behind == (name == "obstructed")
        sd, _ = signed_distance(np.concatenate((s.herders, s.targets))[None], s.obstacles, params)
        assert (sd > 0).all()  # nobody starts inside the obstacle


def run_case(params, training, case: str, noise_seed: int):
    """One episode of ``case`` with noise seed ``noise_seed``: its summary and the target's path (K+1, 2)."""
    sim = BatchSim(
        params, [CASES[case]], [np.random.default_rng(noise_seed)], [noise_seed], training.episode_steps_1h1t
    )
    path = trajectory()
    summary = run_batch(sim, VortexController(params), on_step=path)[0]
    return summary, np.array([targets[0] for _, targets in path.values])


@pytest.mark.parametrize("noise_seed", NOISE_SEEDS)
def test_vortex_routes_the_target_around_the_obstacle(params, training, noise_seed):
    free, _ = run_case(params, training, "unobstructed", noise_seed)
    blocked, target = run_case(params, training, "obstructed", noise_seed)
    assert free.success and blocked.success
    # The obstacle (centre (12, 0), long side along y, ends at y = +-L/2) stands between the
    # target and the goal: the target is pushed past an end, never through the obstacle.
    assert np.abs(target[:, 1]).max() > 0.5 * params.obstacle_length
    sd, _ = signed_distance(target[None], CASES["obstructed"].obstacles, params)
    assert (sd > 0).all()
    # The detour costs time and herder path with the same noise.
    assert blocked.gathering_step > free.gathering_step
    assert blocked.path_length_at_gathering > free.path_length_at_gathering


def test_vortex_reproduces_the_committed_validation_records(params, training):
    """Seeds 0..19 and two failures of the committed 1H-1T validation (its own run; fixture made by
    tests/make_fixtures.py), record for record."""
    committed = json.loads((repo_root() / "tests" / "data" / "committed_records.json").read_text())["validation_1h1t"]
    records = committed["vortex"]
    seeds = [r["seed"] for r in records]
    got = validation.run_episodes(
        VortexController(params),
        params,
        training,
        seeds,
        p_obs=committed["p_obs"],
        max_steps=committed["max_steps"],
        progress=False,
    )
    assert committed_fields([episode_record(s) for s in got], records) == records
    assert [s.success for s in got].count(False) == 2
