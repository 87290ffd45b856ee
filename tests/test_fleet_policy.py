"""The herder's numba policy kernel equals the TorchScript policy bit for bit (single-row calls),
and a policy of another structure keeps the TorchScript call.

Marked ``ros`` only because shepherd_herder is installed by the colcon build (no rclpy is used).
"""
from __future__ import annotations

import numpy as np
import pytest

from ros_nodes_helpers import synthetic_policy

pytestmark = pytest.mark.ros


def single_rows(policy, obs: np.ndarray) -> np.ndarray:
    return np.concatenate([policy(obs[i : i + 1]) for i in range(len(obs))])


@pytest.fixture(scope="module")
def committed():
    from shepherd_core.controllers.policy import load_policy
    from shepherd_core.paths import default_model_path

    return load_policy(default_model_path())


def test_committed_policy_kernel_equals_torchscript_on_20000_rows(committed):
    from shepherd_herder.fast_policy import fast_policy, probe_observations

    fast = fast_policy(committed)
    assert fast is not None and fast.sha256 == committed.sha256
    obs = probe_observations(20000, seed=5)  # not the probe set the kernel was accepted on
    assert np.array_equal(single_rows(fast, obs), single_rows(committed, obs))


def test_kernel_equals_torchscript_on_closed_loop_observations(committed, params):
    """Observations of a real 10H-100T episode (herders near targets and obstacles)."""
    from shepherd_core.selection import driving_observations, select_targets
    from shepherd_core.sim import BatchSim
    from shepherd_herder.fast_policy import fast_policy

    fast = fast_policy(committed)
    sim = BatchSim.sample(params, 10, 100, 3, [0], max_steps=400)
    rows = []
    for _ in range(400):
        chosen, _ = select_targets(sim.herders, sim.targets, params)
        obs = driving_observations(sim.herders, sim.targets, chosen, sim.obstacles, params)[0]
        rows.append(obs)
        sim.step(committed(obs)[None])
    rows = np.concatenate(rows)
    assert np.array_equal(single_rows(fast, rows), single_rows(committed, rows))


def test_synthetic_policy_kernel_and_other_structures(tmp_path):
    import torch

    from shepherd_core.controllers.policy import export_policy, load_policy
    from shepherd_herder.fast_policy import fast_policy, probe_observations

    synthetic = load_policy(synthetic_policy(tmp_path / "synthetic.pt"))
    fast = fast_policy(synthetic)
    assert fast is not None
    obs = probe_observations(2000, seed=9)
    assert np.array_equal(single_rows(fast, obs), single_rows(synthetic, obs))
    plain = torch.nn.Sequential(torch.nn.Linear(6, 8), torch.nn.Tanh(), torch.nn.Linear(8, 2))
    export_policy(plain, 1.0, tmp_path / "plain.pt", {"source": "test"})
    assert fast_policy(load_policy(tmp_path / "plain.pt")) is None  # not a FrameActor: TorchScript stays
