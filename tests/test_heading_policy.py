"""A unicycle policy that observes its driving direction (``frame_heading``, issue 22).

Its observation is [H, T, P, d] (K, 8), d the unit vector of the herder's driving direction:
the trainer's env builds it (``DrivingBatch(heading_obs=True)``), the kernel computes the 11
obstacle-frame features, the export records ``input_shape [-1, 8]``, and the selection appends
d for such a controller only. A holonomic setup refuses the policy in one line.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from shepherd_core import registry
from shepherd_core.controllers.policy import PROBE_TOLERANCE, export_policy, load_policy, probe_observations
from shepherd_core.driving_env import DrivingBatch
from shepherd_core.learn.ppo import PPOConfig, train
from shepherd_core.learn.ppo import main as ppo_main
from shepherd_core.params import DEFAULT_TRACKING_FILE, load_params, load_tracking, load_training
from shepherd_core.rollout import run_batch
from shepherd_core.selection import group_commands, herder_commands, with_heading
from shepherd_core.sim import BatchSim
from shepherd_core.unicycle import driving_headings, observed_positions, reversing_points

UNICYCLE = load_params(herder_model="unicycle")


def rotate(v: np.ndarray, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.stack((c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]), -1)


def test_export_records_eight_inputs_and_the_kernel_matches_torch(heading_model):
    path, sidecar = heading_model
    assert sidecar["input_shape"] == [-1, 8]
    policy = load_policy(path)
    assert policy.inputs == 8 and policy.net.architecture == "frame_heading 11-64-64-64-64-64-2"
    obs = probe_observations(2000, seed=4, width=8)
    assert np.abs(policy(obs)).max() > 1.0
    assert np.abs(policy(obs) - policy.torch_actions(obs)).max() <= PROBE_TOLERANCE * 30


def test_the_driving_direction_changes_the_action_and_rotates_with_the_scene(heading_model):
    policy = load_policy(heading_model[0]).with_command_limit("disc")  # the disc keeps rotations exact
    obs = probe_observations(500, seed=5, width=8)
    flipped = obs.copy()
    flipped[:, 6:8] *= -1.0
    assert np.abs(policy(obs) - policy(flipped)).max() > 1.0
    # S and d rotated about the goal together: the action rotates with them (the obstacle frame)
    angle = 0.7
    turned = np.concatenate([rotate(obs[:, 2 * i : 2 * i + 2], angle) for i in range(4)], axis=1)
    np.testing.assert_allclose(policy(turned), rotate(policy(obs), angle), atol=1e-3)


def test_a_holonomic_setup_refuses_the_policy_in_one_line(heading_model):
    with pytest.raises(ValueError, match="unicycle herders only") as exc:
        registry.make_controller("policy", load_params(), heading_model[0])
    assert "\n" not in str(exc.value)
    policy, _ = registry.make_controller("policy", UNICYCLE, heading_model[0], "disc")
    with pytest.raises(ValueError, match="unicycle herders only"):
        with_heading(policy, np.zeros((1, 2, 6)), None)


def test_training_env_observes_the_driving_direction():
    training = load_training()
    with pytest.raises(ValueError, match="unicycle"):
        DrivingBatch(2, load_params(), training, np.random.default_rng(0), heading_obs=True)
    batch = DrivingBatch(8, UNICYCLE, training, np.random.default_rng(1), heading_obs=True)
    batch.reset()
    batch.direction[:4] = -1.0
    obs = batch.observations()
    assert obs.shape == (8, 8)
    ahead = np.stack((np.cos(batch.yaw), np.sin(batch.yaw)), -1)
    np.testing.assert_allclose(obs[:, 6:8], batch.direction[:, None] * ahead)
    plain = DrivingBatch(8, UNICYCLE, training, np.random.default_rng(1))
    plain.reset()
    plain.direction[:4] = -1.0
    np.testing.assert_array_equal(plain.observations(), obs[:, :6])


def test_a_short_heading_training_resumes_exactly_and_exports_a_loadable_model(tmp_path):
    tiny = dict(num_envs=4, num_steps=32, num_minibatches=2, update_epochs=2, seed=3, checkpoint_every=1)
    config = dict(tiny, polish_steps=0, obs_features="frame_heading")
    training = load_training(episode_steps_1h1t=60)
    straight = train(PPOConfig(total_steps=3 * 128, **config), tmp_path / "a", UNICYCLE, training, progress=False)
    train(PPOConfig(total_steps=2 * 128, **config), tmp_path / "b", UNICYCLE, training, progress=False)
    resumed = train(
        PPOConfig(total_steps=3 * 128, **config), tmp_path / "b", UNICYCLE, training, resume=True, progress=False
    )
    for (name, a), (_, b) in zip(straight.state_dict().items(), resumed.state_dict().items()):
        assert torch.equal(a, b), name  # the unicycles' yaw and direction are in the checkpoint
    export_policy(straight.actor, straight.action_scale, tmp_path / "m.pt", {"herder_model": "unicycle"})
    assert load_policy(tmp_path / "m.pt").inputs == 8


def test_the_trainer_drives_with_the_tracking_law_it_is_given_and_records_it(tmp_path, capsys):
    config = PPOConfig(total_steps=128, num_envs=4, num_steps=32, num_minibatches=2, update_epochs=1, polish_steps=0)
    short = load_tracking(offset=0.1)
    train(config, tmp_path / "run", UNICYCLE, load_training(episode_steps_1h1t=60), progress=False, tracking=short)
    assert json.loads((tmp_path / "run" / "config.json").read_text())["tracking"]["offset"] == 0.1
    for argv, message in (
        (["--obs-features", "frame_heading"], "needs unicycle herders"),
        (["--tracking", str(DEFAULT_TRACKING_FILE)], "the herders are holonomic"),
    ):
        assert ppo_main(argv + ["--run-dir", str(tmp_path / "x")]) == 2
        err = capsys.readouterr().err.strip()
        assert message in err and "\n" not in err


def test_the_evaluator_and_a_herder_group_give_each_herder_its_own_heading(heading_model):
    policy, _ = registry.make_controller("policy", UNICYCLE, heading_model[0], "disc")
    tracking = load_tracking()
    sim = BatchSim.sample(UNICYCLE, 6, 30, 3, [4], max_steps=40)
    direction = np.array([[1.0, -1.0, 1.0, 1.0, -1.0, 1.0]])
    seen = observed_positions(sim.herders, sim.yaw, tracking)
    own = reversing_points(sim.herders, sim.yaw, tracking, direction)
    heading = driving_headings(sim.yaw, direction)
    args = (seen, sim.targets, sim.obstacles, UNICYCLE)
    full = herder_commands(policy, *args, own=own, heading=heading)
    for rows in (np.arange(6), np.array([1]), np.array([4, 0])):
        got = group_commands(rows, policy, *args, own=own, heading=heading)
        assert np.array_equal(got, full[0, rows])
    turned = herder_commands(policy, *args, own=own, heading=-heading)
    assert not np.array_equal(turned, full)  # the policy reads the direction it is given
    summary = run_batch(sim, policy, tracking=tracking)[0]
    assert summary.steps == 40 or summary.success


def test_the_evaluator_warns_where_a_model_was_trained_with_another_law(capsys):
    from shepherd_core.evaluation.evaluate import warn_tracking_mismatch

    tracking = load_tracking()
    info = {"path": "m.pt", "sidecar": {"tracking": tracking.as_dict()}}
    warn_tracking_mismatch(info, tracking)
    warn_tracking_mismatch({"path": "holonomic.pt", "sidecar": {}}, tracking)
    assert capsys.readouterr().err == ""
    warn_tracking_mismatch(info, tracking.replace(offset=0.1))
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "trained with tracking offset 0.5; this run drives with offset 0.1" in err
