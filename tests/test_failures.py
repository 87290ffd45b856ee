"""The 1H-1T failure classifier: a herder held still next to the obstacle is 'pinned'."""

import json

import numpy as np
import pytest

from shepherd_core.studies import failures
from shepherd_core.params import load_params


@pytest.fixture(scope="module")
def params():
    return load_params()


def path_to(end, steps=300):
    """A herder path (steps+1, 2) that travels, then rests at ``end`` for its last 250 steps."""
    start = np.asarray(end) + np.array([10.0, -10.0])
    walk = np.linspace(start, end, steps - 249)
    return np.vstack((walk, np.repeat(np.asarray(end, dtype=float)[None], 250, axis=0)))


def test_still_next_to_the_obstacle_is_pinned_on_the_goal_side(params):
    center = np.array([12.0, 0.0])  # facing the goal: long side across the x axis
    end = np.array([12.0 - params.obstacle_width / 2 - 0.6, 0.0])  # 0.6 a.u. off the goal-side face
    out = failures.classify(path_to(end), center, params, window=200, still=0.5, touch=1.0)
    assert out["kind"] == "pinned" and out["goal_side"] and out["surface_distance"] == pytest.approx(0.6, abs=1e-6)


def test_still_far_from_the_obstacle_is_stalled_and_a_moving_herder_is_moving(params):
    center = np.array([12.0, 0.0])
    far = failures.classify(path_to(np.array([20.0, 5.0])), center, params, window=200, still=0.5, touch=1.0)
    assert far["kind"] == "stalled" and not far["goal_side"]
    moving = failures.classify(
        np.linspace([0.0, 0.0], [30.0, 0.0], 301), center, params, window=200, still=0.5, touch=1.0
    )
    assert moving["kind"] == "moving"


def test_cli_bad_model_is_one_line(tmp_path, capsys):
    assert failures.main(["--model", str(tmp_path / "missing.pt"), "--seeds", "1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("failures: error:")


def test_failed_seeds_read_from_a_validation_report(tmp_path):
    report = {
        "controllers": {
            "ppo": {"episodes": [{"seed": 3, "success": True}, {"seed": 4, "success": False}]},
            "vortex": {"episodes": [{"seed": 3, "success": False}]},
        }
    }
    path = tmp_path / "episodes.json"
    path.write_text(json.dumps(report))
    assert failures.failed_seeds(path, "policy") == [4]
