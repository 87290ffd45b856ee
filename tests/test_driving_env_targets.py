"""The 1H-kT driving task (training.yaml ``targets`` > 1): one herder, several targets, the farthest driven."""

import json

import numpy as np
import pytest
import torch

from shepherd_core.driving_env import DrivingBatch, driving_reward
from shepherd_core.geometry import signed_distance
from shepherd_core.learn.ppo import PPOConfig, train
from shepherd_core.params import ParamsError, TrainingConfig, load_training


def test_a_training_file_without_the_new_keys_means_one_target(training):
    old = {k: v for k, v in training.as_dict().items() if k not in ("targets", "cluster_radius")}
    assert TrainingConfig.from_mapping(old) == training
    assert (training.targets, training.cluster_radius) == (1, 8.0)
    for bad in ({"targets": 0}, {"cluster_radius": 0.0}, {"targets": 2.5}):
        with pytest.raises(ParamsError, match=next(iter(bad))):
            load_training(**bad)


def test_one_target_has_no_extra_targets_and_draws_as_before(params, training):
    one = DrivingBatch(4, params, training, np.random.default_rng(3))
    one.reset()
    assert one.extra.shape == (4, 0, 2)
    assert np.array_equal(one.targets[:, 0], one.target) and one.selected() is one.target


def test_extra_targets_lie_in_the_cluster_and_in_omega_0(params, training):
    k, radius = 5, 6.0
    batch = DrivingBatch(300, params, training.replace(targets=k, cluster_radius=radius), np.random.default_rng(4))
    batch.reset()
    assert batch.targets.shape == (300, k, 2)
    offset = np.hypot(*(batch.extra - batch.target[:, None]).transpose(2, 0, 1))
    assert (offset <= radius).all() and offset.max() > 0.9 * radius  # uniform in the disc, not a point
    assert (np.hypot(batch.extra[..., 0], batch.extra[..., 1]) <= params.domain_radius).all()
    sd, _ = signed_distance(batch.extra, batch.obstacles, params)
    assert (sd > 0).all()


def test_the_herder_observes_and_is_rewarded_on_the_farthest_target(params, training):
    batch = DrivingBatch(2, params, training.replace(targets=3), np.random.default_rng(5))
    batch.reset()
    batch.herder[:] = [[0.0, 15.0], [12.0, -12.0]]
    batch.target[:] = [[10.0, 0.0], [3.0, 0.0]]
    batch.extra[:] = [[[0.0, 12.0], [-1.0, 1.0]], [[0.0, -2.0], [-20.0, 1.0]]]
    np.testing.assert_array_equal(batch.observations()[:, 2:4], [[0.0, 12.0], [-20.0, 1.0]])
    actions = np.array([[1.0, -2.0], [0.5, 0.5]])
    noise = np.zeros((2, 3, 2))
    reward, terminated, _ = batch.step(actions, noise)
    assert reward == pytest.approx(driving_reward(batch.herder, batch.selected(), actions, params, batch.training))
    assert not terminated.any()


def test_an_episode_ends_only_when_every_target_is_in_the_goal(params, training):
    batch = DrivingBatch(2, params, training.replace(targets=2, episode_steps_1h1t=5), np.random.default_rng(6))
    batch.reset()
    batch.herder[:] = [[20.0, 20.0], [-20.0, -20.0]]
    batch.target[:] = [[1.0, 0.0], [1.0, 0.0]]
    batch.extra[:] = [[[0.0, 1.0]], [[0.0, 12.0]]]  # the second episode still has one out
    _, terminated, _ = batch.step(np.zeros((2, 2)), np.zeros((2, 2, 2)))
    assert terminated.tolist() == [True, False]


def test_a_short_several_target_training_resumes_exactly(tmp_path):
    config = dict(
        num_envs=4, num_steps=32, num_minibatches=2, update_epochs=2, seed=3, checkpoint_every=1, polish_steps=0
    )
    training = load_training(episode_steps_1h1t=60, targets=3)
    straight = train(PPOConfig(total_steps=3 * 128, **config), tmp_path / "a", None, training, progress=False)
    train(PPOConfig(total_steps=2 * 128, **config), tmp_path / "b", None, training, progress=False)
    resumed = train(
        PPOConfig(total_steps=3 * 128, **config), tmp_path / "b", None, training, resume=True, progress=False
    )
    for (name, a), (_, b) in zip(straight.state_dict().items(), resumed.state_dict().items()):
        assert torch.equal(a, b), name  # the extra targets are in the checkpoint
    assert json.loads((tmp_path / "a" / "config.json").read_text())["training"]["targets"] == 3
