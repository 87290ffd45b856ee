"""The committed driving policy: it loads, matches its sidecar, and replays the committed results.

The regression guards rerun episodes of the committed evaluations (``results/1h1t/episodes.json``
from ``scripts/validate_1h1t validate``, ``results/multi/paper_10h100t_ppo/results.json`` from
``scripts/evaluate``: runs made separately, with their own batching) and ask for the same
per-episode records, bit for bit: success, t_g, path lengths, steps, final chi. A missing model
or results file is a failure, not a skip.
"""
import json

import pytest
import torch

from shepherd_core.controllers.policy import load_policy, sha256_of
from shepherd_core.evaluation import validation
from shepherd_core.evaluation.evaluate import EvalConfig, episode_record, read_results, run_evaluation
from shepherd_core.params import load_params, load_training
from shepherd_core.paths import default_model_path, repo_root

MODEL = default_model_path()
VALIDATION = repo_root() / "results" / "1h1t" / "episodes.json"
MULTI = repo_root() / "results" / "multi" / "paper_10h100t_ppo" / "results.json"


def committed(path):
    assert path.is_file(), f"{path} is missing: it is committed with the repository"
    return path


@pytest.fixture(scope="module")
def policy():
    torch.set_num_threads(1)
    return load_policy(committed(MODEL))


@pytest.fixture(scope="module")
def sidecar():
    return json.loads(committed(MODEL.with_suffix(".json")).read_text())


def test_model_loads_and_its_sha256_matches_the_sidecar(policy, sidecar):
    assert sha256_of(MODEL) == sidecar["sha256"] == policy.sha256
    assert sidecar["input_shape"] == [-1, 6] and sidecar["output_shape"] == [-1, 2]


def test_sidecar_records_training_and_validation(sidecar):
    for key in ("training_command", "seed", "env_steps", "train_wall_s", "validation", "regression_50"):
        assert key in sidecar, key


def test_1h1t_episodes_equal_the_committed_validation_records(policy):
    report = read_results(committed(VALIDATION))
    assert report["model"]["sha256"] == policy.sha256  # the records are this model's
    setup, records = report["setup"], {r["seed"]: r for r in report["controllers"]["policy"]["episodes"]}
    seeds = list(range(50)) + report["controllers"]["policy"]["summary"]["failed_seeds"][:2]  # two full-length failures
    got = validation.run_episodes(policy, load_params(), load_training(), seeds, p_obs=setup["p_obs"], max_steps=setup["max_steps"], progress=False)
    assert [episode_record(s) for s in got] == [records[s] for s in seeds]


def test_sidecar_regression_record_agrees_with_the_validation_records(sidecar):
    reg = sidecar["regression_50"]
    records = {r["seed"]: r for r in read_results(committed(VALIDATION))["controllers"]["policy"]["episodes"]}
    assert reg["max_steps"] == read_results(VALIDATION)["setup"]["max_steps"]
    assert reg["successes"] == sum(records[s]["success"] for s in reg["seeds"])


def test_main_job_episode_equals_the_committed_evaluation(policy):
    """10H-100T C=3 seed 0 (the main job's episode): t_g = 2943 steps in the committed evaluation."""
    committed_report = read_results(committed(MULTI))
    assert committed_report["controllers"]["policy"]["model"]["sha256"] == policy.sha256
    record = committed_report["controllers"]["policy"]["episodes"][0]
    assert record["seed"] == 0 and record["t_g_steps"] == 2943
    cfg = EvalConfig(herders=10, targets=100, obstacles=3, episodes=1, seed=0, controllers=("policy",), model=str(MODEL), max_steps=committed_report["setup"]["max_steps"], idle_behavior="goal_rim")
    assert run_evaluation(cfg, load_params(), progress=False)["controllers"]["policy"]["episodes"] == [record]
