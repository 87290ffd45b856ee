"""A short training through the kernel rollout (``--rollout kernel``, the critic in its own thread): the critic
learns, the checkpoint keeps the
noise generator, and the exported file loads with the deployed loader and acts as the rollout's mean does."""

import csv

import numpy as np
import torch

from shepherd_core.controllers.policy import load_policy, probe_observations
from shepherd_core.learn.export import export_run
from shepherd_core.learn.ppo import train
from shepherd_core.learn.ppo_config import PPOConfig
from shepherd_core.learn.rollout_kernel import KernelNetworks
from shepherd_core.params import load_params, load_training

UPDATES = 8


def test_a_short_kernel_rollout_training_learns_and_exports_a_loadable_policy(tmp_path):
    # 8 updates of 8 envs x 64 steps (4096 env steps), about 2 s: the value loss falls 15-50x on seeds 0-2
    # (the critic starts at 0 against returns of -5 to -800) and explains most of the returns' variance.
    config = PPOConfig(
        num_envs=8,
        num_steps=64,
        num_minibatches=4,
        update_epochs=4,
        total_steps=UPDATES * 512,
        learning_rate=1e-3,
        gamma=0.98,
        seed=0,
        checkpoint_every=1000,
        polish_steps=0,
        rollout="kernel",
        critic_thread=True,  # as the quick preset trains (the same bits: tests/test_critic_thread.py)
    )
    run = tmp_path / "run"
    agent = train(config, run, load_params(), load_training(episode_steps_1h1t=300), progress=False)
    with open(run / "progress.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == UPDATES
    value_loss = [float(r["value_loss"]) for r in rows]
    assert value_loss[-1] < value_loss[0] / 5, value_loss
    assert float(rows[-1]["explained_variance"]) > 0.5
    checkpoint = torch.load(run / "checkpoint.pt", weights_only=False)
    assert checkpoint["update"] == UPDATES and "noise_rng" in checkpoint

    sidecar = export_run(run, None, tmp_path / "m.pt")
    assert sidecar["ppo"]["rollout"] == "kernel" and sidecar["env_steps"] == UPDATES * 512
    policy = load_policy(tmp_path / "m.pt")  # the deployed loader: sha256, structure, probe set against torch
    obs = probe_observations(512, seed=21)
    raw = KernelNetworks(agent).mean(torch.as_tensor(obs, dtype=torch.float32)).numpy()
    deployed = np.clip(raw, np.float32(-1), np.float32(1)) * np.float32(agent.action_scale)
    assert np.array_equal(policy(obs).astype(np.float32), deployed)  # the rollout's mean, clipped, is what deploys
