"""The PPO rollout through the inference kernel: the kernel's raw actor mean and critic value agree with the torch
modules', its mean under the deployed clip and scale is the deployed kernel's action bit for bit, and the
rollout's sampling arithmetic is ActorCritic.sample's."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import torch

from shepherd_core.controllers import policy_kernel
from shepherd_core.controllers.policy import DeterministicActor, kernel_policy, probe_observations
from shepherd_core.learn.networks import ActorCritic
from shepherd_core.learn.rollout_kernel import KernelNetworks, noise_generator
from shepherd_core.params import load_params

RTOL = 1e-5  # float32 sums in another order than torch's GEMM: the last bits only


def random_agent(features: str) -> tuple[ActorCritic, torch.Tensor]:
    """An agent with outputs of order 1-10 (not the init's 0.01 actor head) and a random batch of its inputs."""
    params = load_params(herder_model="unicycle") if features == "frame_heading" else load_params()
    torch.manual_seed(4)
    agent = ActorCritic(params, features=features)
    with torch.no_grad():
        for p in agent.actor.parameters():
            p.mul_(3.0)
        for p in agent.critic.parameters():
            p.mul_(1.5)
    width = 8 if features == "frame_heading" else 6
    return agent, torch.as_tensor(probe_observations(1001, seed=11, width=width), dtype=torch.float32)


@pytest.mark.parametrize("features", ["frame", "frame_heading", "relative", "scaled"])
def test_kernel_mean_and_value_agree_with_torch(features):
    agent, obs = random_agent(features)
    nets = KernelNetworks(agent)
    with torch.no_grad():
        mean, value = agent.actor(obs), agent.value(obs)
    got_mean, got_value = nets.mean(obs), nets.value(obs)
    assert got_mean.dtype == got_value.dtype == torch.float32
    assert got_mean.shape == (len(obs), 2) and got_value.shape == (len(obs),)
    assert mean.abs().max() > 1.0 and value.abs().max() > 1.0  # not clipped: the actor's mean passes 1 v_H
    for got, want in ((got_mean, mean), (got_value, value)):
        scale = float(want.abs().max())
        np.testing.assert_allclose(got.numpy(), want.numpy(), rtol=RTOL, atol=RTOL * scale)
    # the rollout's bootstrap passes a row subset: a row's result does not depend on the batch
    rows = torch.as_tensor([3, 500, 1000])
    assert torch.equal(nets.value(obs[rows]), got_value[rows]) and torch.equal(nets.mean(obs[rows]), got_mean[rows])


def test_kernel_mean_under_the_deployed_clip_is_the_deployed_kernels_action():
    agent, obs = random_agent("frame")
    raw = KernelNetworks(agent).mean(obs).numpy()
    deployed = kernel_policy(
        DeterministicActor(agent.actor, agent.action_scale).eval(), {"sha256": None}, Path("in-memory")
    )
    scale = np.float32(agent.action_scale)
    assert np.array_equal(np.clip(raw, np.float32(-1), np.float32(1)) * scale, deployed(obs.numpy()).astype(np.float32))


def test_packed_weights_are_a_copy_taken_when_made():
    agent, obs = random_agent("frame")
    nets = KernelNetworks(agent)
    before = nets.value(obs)
    with torch.no_grad():
        agent.critic[1][0].bias.add_(1.0)
    assert torch.equal(nets.value(obs), before) and not torch.equal(KernelNetworks(agent).value(obs), before)


def test_perturb_is_samples_arithmetic():
    agent, obs = random_agent("frame")
    with torch.no_grad():
        agent.log_std.copy_(torch.tensor([-0.3, 0.2]))
        torch.manual_seed(9)
        action, logp = agent.sample(obs)
        torch.manual_seed(9)
        mean = agent.actor(obs)
        noise = torch.randn_like(mean)
        again, logp_again = agent.perturb(mean, noise)
        density = agent.dist(obs).log_prob(action).sum(-1)
    assert torch.equal(action, again) and torch.equal(logp, logp_again)
    torch.testing.assert_close(logp, density, rtol=1e-5, atol=1e-5)
    want = (-0.5 * noise.double() ** 2 - agent.log_std.double() - 0.5 * math.log(2 * math.pi)).sum(-1)
    torch.testing.assert_close(logp.double(), want, rtol=1e-6, atol=1e-6)


def test_noise_stream_is_seeded_and_not_the_envs():
    a, b = noise_generator(3).standard_normal(8), noise_generator(3).standard_normal(8)
    assert np.array_equal(a, b) and not np.array_equal(a, noise_generator(4).standard_normal(8))
    assert not np.array_equal(a, np.random.default_rng(3).standard_normal(8))


def test_network_outputs_without_rotate_are_the_mlps():
    layers = [(np.asarray([[1.0, 0, 0, 0, 0, 0], [0, 2.0, 0, 0, 0, 0]], np.float32), np.zeros(2, np.float32))]
    net = policy_kernel.NetworkWeights.pack(layers, policy_kernel.LINEAR, None, (1.0, 1.0, 1.0, 8.0))
    obs = np.asarray([[3.0, -4.0, 0, 0, 0, 0]])
    for rotate in (False, True):  # a linear stage is not rotated either way; no clip, no scale
        assert policy_kernel.run_outputs(net, obs, rotate).tolist() == [[3.0, -8.0]]


def test_values_behind_the_rollout_are_the_bits_of_one_call_per_step():
    from concurrent.futures import ThreadPoolExecutor

    from shepherd_core.learn.rollout_kernel import ValuesBehind

    agent, obs = random_agent("frame")
    nets = KernelNetworks(agent)
    steps, envs = 13, 77  # 13 steps in chunks of 5: two chunks in the worker, the last 3 steps at finish
    rollout = obs[: steps * envs].reshape(steps, envs, -1).clone()
    values = torch.full((steps, envs), float("nan"))
    with ThreadPoolExecutor(max_workers=1) as pool:
        behind = ValuesBehind(nets, rollout, values, pool, chunk=5)
        for t in range(steps):
            behind.stepped(t)
        behind.finish()
    want = torch.stack([nets.value(rollout[t]) for t in range(steps)])
    assert torch.equal(values, want)
