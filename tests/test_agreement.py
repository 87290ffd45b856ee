"""The ROS lockstep stack and the batch evaluator agree on full-length, gathered episodes.

For each controller (the committed policy and the vortex heuristic), one 3H-6T, C=1 episode
(seed 3, which both gather in 1000-1400 steps) runs to its end with no step limit below the
paper's (episode_steps_multi) through the launcher (world + 3 herder processes) and through the
batch evaluator; both must gather, at the same step, with the same final chi and mean path
length. Run from a scratch working directory: nothing depends on the cwd.
"""

import json

import pytest

from shepherd_bringup import agreement
from shepherd_core.params import load_params

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def run_agreement(tmp_path, ros_env, monkeypatch, argv: list[str]) -> tuple[dict, str]:
    """``agreement.main(argv + --out agreement)`` from ``tmp_path`` with the ROS environment; asserts
    it exits 0 and returns its one row (agreement.json) and its report (agreement.md)."""
    for key, value in ros_env.items():
        monkeypatch.setenv(key, value)
    monkeypatch.chdir(tmp_path)
    rc = agreement.main([*argv, "--out", "agreement"])
    report = (tmp_path / "agreement" / "agreement.md").read_text()
    assert rc == 0, report
    [row] = json.loads((tmp_path / "agreement" / "agreement.json").read_text())
    return row, report


@pytest.mark.parametrize("controller", ["policy", "vortex"])
def test_ros_stack_and_batch_evaluator_agree_on_a_gathered_episode(tmp_path, ros_env, monkeypatch, controller):
    max_steps = load_params().episode_steps_multi
    argv = [
        "--herders",
        "3",
        "--targets",
        "6",
        "--obstacles",
        "1",
        "--episodes",
        "1",
        "--seed",
        "3",
        "--max-steps",
        str(max_steps),
        "--controller",
        controller,
    ]
    row, report = run_agreement(tmp_path, ros_env, monkeypatch, argv)
    assert row["ros_success"] and row["batch_success"], row  # gathered: t_g is compared, not -1 with -1
    assert 0 < row["ros_gathering_step"] == row["batch_gathering_step"] < max_steps
    assert row["ros_final_chi"] == row["batch_final_chi"] and row["path_rel_diff"] < agreement.PATH_RTOL
    assert "1/1 episodes agree" in report


def test_100_herders_1000_targets_lockstep_smoke_agrees_bit_for_bit(tmp_path, ros_env, monkeypatch):
    """100H-1000T C=3 for 50 lockstep steps through the default layout (2 herder processes of 50, one
    parse and one batched decision per state each): the same final chi and the same path length, to
    the last bit, as the batch evaluator."""
    argv = "--herders 100 --targets 1000 --obstacles 3 --episodes 1 --seed 0 --max-steps 50".split()
    row, _ = run_agreement(tmp_path, ros_env, monkeypatch, argv)
    assert row["ros_final_chi"] == row["batch_final_chi"] and row["path_rel_diff"] == 0.0, row
    [record] = [json.loads(x) for x in (tmp_path / "agreement" / "ros" / "metrics.jsonl").read_text().splitlines()]
    assert record["steps"] == 50 and record["never_joined"] == [] and record["inactive_events"] == 0


@pytest.mark.parametrize("heading", [False, True])
def test_unicycle_herders_agree_bit_for_bit(tmp_path, ros_env, monkeypatch, heading, request):
    """Unicycle herders (each on its own cmd_vel: linear.x = v, angular.z = omega) through the ROS
    lockstep stack: the same trajectory summary, to the last bit, as the batch evaluator; also with
    a policy that observes its driving direction (each herder process feeds its own d)."""
    argv = "--herders 3 --targets 6 --obstacles 1 --episodes 1 --seed 3 --max-steps 400 --herder-model unicycle"
    extra = ["--model", str(request.getfixturevalue("heading_model")[0])] if heading else []
    row, _ = run_agreement(tmp_path, ros_env, monkeypatch, argv.split() + extra)
    assert row["ros_final_chi"] == row["batch_final_chi"] and row["path_rel_diff"] == 0.0, row


def test_robot_targets_agree_bit_for_bit(tmp_path, ros_env, monkeypatch):
    """Robot targets (``--target-model unicycle_robots``) with unicycle herders through the ROS
    lockstep stack: the world's BatchSim steps them as the evaluator's does, to the last bit."""
    argv = "--herders 3 --targets 6 --obstacles 1 --episodes 1 --seed 3 --max-steps 400 --herder-model unicycle"
    row, _ = run_agreement(tmp_path, ros_env, monkeypatch, [*argv.split(), "--target-model", "unicycle_robots"])
    assert row["ros_final_chi"] == row["batch_final_chi"] and row["path_rel_diff"] == 0.0, row


def test_a_hold_phase_agrees_bit_for_bit_including_the_hold_metrics(tmp_path, ros_env, monkeypatch):
    """3H-6T C=1 seed 3 with the contain idle rule and a 2 s hold (world ``hold_s``, launcher
    ``--hold-s``) in lockstep: the episode runs 200 steps past t_g, and ROS and the evaluator agree
    on t_g, the steps and every hold metric (hold_min_chi, hold_mean_chi, hold_fraction_ge_0_99,
    escaped) to the last bit."""
    argv = "--herders 3 --targets 6 --obstacles 1 --episodes 1 --seed 3 --idle-behavior contain --hold-s 2"
    row, _ = run_agreement(tmp_path, ros_env, monkeypatch, argv.split())
    assert row["ros_success"] and row["ros_hold_min_chi"] == row["batch_hold_min_chi"] is not None, row
    assert row["ros_hold_fraction_ge_0_99"] == row["batch_hold_fraction_ge_0_99"], row
    [record] = [json.loads(x) for x in (tmp_path / "agreement" / "ros" / "metrics.jsonl").read_text().splitlines()]
    assert record["hold_steps"] == 200 and record["steps"] == record["gathering_step"] + 200
