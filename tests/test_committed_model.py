"""The committed driving policy: it loads, matches its sidecar, and has not regressed.

The regression guard replays the fixed 1H-1T episodes recorded in the sidecar's
``regression_50`` (written by ``scripts/validate_1h1t validate --update-sidecar``) and asks
for at least as many successes as recorded.
"""
import json
from pathlib import Path

import pytest

from shepherd_core.controllers.policy import load_policy, sha256_of
from shepherd_core.evaluation.validation import success_count
from shepherd_core.params import load_params, load_training

REPO_ROOT = Path(__file__).resolve().parent.parent
MODEL = REPO_ROOT / "models" / "driving_policy.pt"

pytestmark = pytest.mark.skipif(not MODEL.is_file(), reason=f"{MODEL.relative_to(REPO_ROOT)} not committed yet (export it with scripts/export_policy)")


@pytest.fixture(scope="module")
def sidecar():
    return json.loads(MODEL.with_suffix(".json").read_text())


def test_model_loads_and_its_sha256_matches_the_sidecar(sidecar):
    policy = load_policy(MODEL)
    assert sha256_of(MODEL) == sidecar["sha256"] == policy.sha256
    assert sidecar["input_shape"] == [-1, 6] and sidecar["output_shape"] == [-1, 2]


def test_sidecar_records_training_and_validation(sidecar):
    for key in ("training_command", "seed", "env_steps", "train_wall_s"):
        assert key in sidecar, key
    assert "validation" in sidecar and "regression_50" in sidecar, "run scripts/validate_1h1t validate --update-sidecar on the committed model"


def test_no_regression_on_the_recorded_50_episodes(sidecar):
    record = sidecar.get("regression_50")
    assert record is not None, "sidecar has no regression_50: run scripts/validate_1h1t validate --update-sidecar"
    assert len(record["seeds"]) == 50
    training = load_training(episode_steps_1h1t=record["max_steps"])
    wins = success_count(load_policy(MODEL), load_params(), training, record["seeds"], p_obs=record["p_obs"])
    assert wins >= record["successes"], f"{wins}/50 successes, the sidecar records {record['successes']}/50"
