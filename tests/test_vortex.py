"""The vortex baseline drives a target into the goal, with and without an obstacle in the way."""
import numpy as np
import pytest

from shepherd_core.controllers.vortex import VortexController
from shepherd_core.geometry import signed_distance
from shepherd_core.params import load_params
from shepherd_core.rollout import run_batch
from shepherd_core.scenario import Scenario, in_cone
from shepherd_core.sim import BatchSim

NOISE_SEEDS = (0, 1, 2)

CASES = {
    # obstacle far off the straight line from the target to the goal
    "unobstructed": Scenario(np.array([[0.0, -18.0]]), np.array([[22.0, -6.0]]), np.array([[16.0, 4.0]])),
    # target right behind the middle of the obstacle's long side, as seen from the goal
    "obstructed": Scenario(np.array([[12.0, 0.0]]), np.array([[22.0, 3.0]]), np.array([[16.0, 0.0]])),
}


@pytest.fixture(scope="module")
def params():
    return load_params()


def test_cases_are_what_they_claim(params):
    for name, s in CASES.items():
        behind = in_cone(s.targets, s.obstacle_centers[0], params)[0]
        assert behind == (name == "obstructed")
        sd, _ = signed_distance(np.concatenate((s.herders, s.targets))[None], s.obstacles, params)
        assert (sd > 0).all()  # nobody starts inside the obstacle


@pytest.mark.parametrize("case", sorted(CASES))
def test_vortex_gathers_within_the_limit(params, case):
    s = CASES[case]
    sim = BatchSim(params, [s] * len(NOISE_SEEDS), [np.random.default_rng(k) for k in NOISE_SEEDS], NOISE_SEEDS, params.episode_steps_1h1t)
    summaries = run_batch(sim, VortexController(params))
    assert all(e.success for e in summaries), [(e.seed, e.final_chi, e.steps) for e in summaries]
    assert all(e.gathering_step <= params.episode_steps_1h1t for e in summaries)
