"""The committed driving policy: it loads, matches its sidecar, and replays the committed results.

The regression guards rerun episodes of the committed evaluations and ask for the same
per-episode records, bit for bit: success, t_g, path lengths, steps, final chi. The records are
a fixture copied from ``results/1h1t/episodes.json`` (``scripts/validate_1h1t validate``) and
``results/multi/paper_10h100t_ppo/results.json`` (``scripts/evaluate``), runs made separately
with their own batching, by ``python tests/make_fixtures.py``. A missing model or fixture is a
failure, not a skip.
"""

import json

import pytest
from conftest import committed_fields

from shepherd_core.controllers.policy import load_policy, sha256_of
from shepherd_core.evaluation import validation
from shepherd_core.evaluation.evaluate import EvalConfig, episode_record, run_evaluation
from shepherd_core.params import load_params, load_training
from shepherd_core.paths import default_model_path, repo_root

MODEL = default_model_path()
RECORDS = repo_root() / "tests" / "data" / "committed_records.json"


def committed(path):
    assert path.is_file(), f"{path} is missing: it is committed with the repository"
    return path


@pytest.fixture(scope="module")
def policy():
    return load_policy(committed(MODEL))


@pytest.fixture(scope="module")
def sidecar():
    return json.loads(committed(MODEL.with_suffix(".json")).read_text())


@pytest.fixture(scope="module")
def records():
    return json.loads(committed(RECORDS).read_text())


def test_model_loads_and_its_sha256_matches_the_sidecar(policy, sidecar):
    assert sha256_of(MODEL) == sidecar["sha256"] == policy.sha256
    assert sidecar["input_shape"] == [-1, 6] and sidecar["output_shape"] == [-1, 2]


def test_sidecar_records_training_and_validation(sidecar):
    for key in ("training_command", "seed", "env_steps", "train_wall_s", "validation", "regression_50"):
        assert key in sidecar, key


def test_1h1t_episodes_equal_the_committed_validation_records(policy, records):
    committed_1h1t = records["validation_1h1t"]
    assert committed_1h1t["model_sha256"] == policy.sha256  # the records are this model's
    expected = committed_1h1t["policy"]  # seeds 0..49 and two full-length failures
    seeds = [r["seed"] for r in expected]
    got = validation.run_episodes(
        policy,
        load_params(),
        load_training(),
        seeds,
        p_obs=committed_1h1t["p_obs"],
        max_steps=committed_1h1t["max_steps"],
        progress=False,
    )
    assert committed_fields([episode_record(s) for s in got], expected) == expected


def test_sidecar_regression_record_agrees_with_the_validation_records(sidecar, records):
    reg = sidecar["regression_50"]
    committed_1h1t = records["validation_1h1t"]
    by_seed = {r["seed"]: r for r in committed_1h1t["policy"]}
    assert reg["max_steps"] == committed_1h1t["max_steps"]
    assert reg["successes"] == sum(by_seed[s]["success"] for s in reg["seeds"])


def test_main_job_episode_equals_the_committed_evaluation(policy, records):
    """10H-100T C=3 seed 0 with the paper's idle rule: the committed evaluation's record (t_g 2943 steps)."""
    seed0 = records["paper_10h100t_seed0"]
    assert seed0["model_sha256"] == policy.sha256
    record = seed0["record"]
    assert record["seed"] == 0 and record["t_g_steps"] == 2943
    cfg = EvalConfig(
        herders=10,
        targets=100,
        obstacles=3,
        episodes=1,
        seed=0,
        controllers=("policy",),
        model=str(MODEL),
        max_steps=seed0["max_steps"],
        idle_behavior=seed0["idle_behavior"],
    )
    episodes = run_evaluation(cfg, load_params(), progress=False)["controllers"]["policy"]["episodes"]
    assert committed_fields(episodes, [record]) == [record]
