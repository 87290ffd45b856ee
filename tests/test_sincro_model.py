"""The driving policy trained in the SINCRO group's setting (models/driving_policy_sincro.pt): it
loads, matches its sidecar, records the physics it was trained in, and herds in that setting."""

from __future__ import annotations

import json

import pytest

from shepherd_core.controllers.policy import load_policy, sha256_of
from shepherd_core.params import load_herding, load_params
from shepherd_core.paths import repo_root
from shepherd_core.rollout import run_batch
from shepherd_core.sim import BatchSim

MODEL = repo_root() / "models" / "driving_policy_sincro.pt"


@pytest.fixture(scope="module")
def sidecar():
    assert MODEL.is_file(), f"{MODEL} is missing: it is committed with the repository"
    return json.loads(MODEL.with_suffix(".json").read_text())


def test_it_loads_matches_its_sidecar_and_names_its_physics(sidecar):
    policy = load_policy(MODEL)
    assert sha256_of(MODEL) == sidecar["sha256"] == policy.sha256
    assert "config/sincro_open_field.yaml" in sidecar["training_command"]
    assert sidecar["validation"]["policy"]["success_rate"] >= 0.99  # 1H-1T in that physics


def test_one_herder_gathers_four_targets_in_the_sincro_setting():
    params = load_params("config/sincro_open_field.yaml")
    policy = load_policy(MODEL)
    sim = BatchSim.sample(params, 1, 4, 0, [0, 1], 20000)
    records = run_batch(sim, policy, None, None, None, load_herding("config/sincro_herding.yaml"))
    assert all(r.success for r in records), [r.final_chi for r in records]
