"""The policy's inference kernel: close to TorchScript, independent of batch and row, and the same bits on any
x86-64 CPU.

The portability test compiles the kernel (and the whole core) for the baseline x86-64 target
(SSE2, no FMA) and for the host CPU in subprocesses, each with its own numba cache, and runs
torch with MKL forced onto other code paths: the probe-set actions and a full 10H-100T episode
must be the same bits everywhere and equal the committed golden file
(``tests/data/policy_kernel_golden.json``; ``python -m shepherd_core.controllers.fingerprint --golden``
writes it). Those bits depend only on the kernel, the model and the pinned numba/llvmlite/numpy.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
import torch

from shepherd_core.controllers import policy_kernel
from shepherd_core.controllers.policy import (
    PROBE_TOLERANCE,
    PolicyError,
    export_policy,
    kernel_policy,
    load_policy,
    probe_observations,
)
from shepherd_core.learn.networks import ActorCritic
from shepherd_core.params import load_params
from shepherd_core.paths import default_model_path, repo_root

GOLDEN = repo_root() / "tests" / "data" / "policy_kernel_golden.json"


@pytest.fixture(scope="module")
def committed():
    return load_policy(default_model_path())


def closed_loop_observations(policy, steps: int = 300) -> np.ndarray:
    """Observations (K, 6) of a 10H-100T episode under ``policy`` (herders near targets and obstacles)."""
    from shepherd_core.selection import driving_observations, select_targets
    from shepherd_core.sim import BatchSim

    params = load_params()
    sim = BatchSim.sample(params, 10, 100, 3, [0], max_steps=steps)
    rows = []
    for _ in range(steps):
        chosen, _ = select_targets(sim.herders, sim.targets, params)
        obs = driving_observations(sim.herders, sim.targets, chosen, sim.obstacles, params)[0]
        rows.append(obs)
        sim.step(policy(obs)[None])
    return np.concatenate(rows)


def test_committed_kernel_is_within_tolerance_of_torchscript(committed):
    obs = probe_observations(20000, seed=5)  # not the probe set the loader checked
    err = np.abs(committed(obs) - committed.torch_actions(obs))
    assert err.max() <= PROBE_TOLERANCE
    assert committed.net.architecture == "frame 9-64-64-64-64-64-2"


def test_actions_do_not_depend_on_batch_size_or_row_position(committed):
    obs = np.concatenate((probe_observations(500, seed=7), closed_loop_observations(committed, 100)))
    batch = committed(obs)
    singles = np.concatenate([committed(obs[i : i + 1]) for i in range(len(obs))])
    order = np.random.default_rng(0).permutation(len(obs))
    assert np.array_equal(singles, batch)
    assert np.array_equal(committed(obs[order]), batch[order])
    assert np.array_equal(np.concatenate([committed(obs[i : i + 7]) for i in range(0, len(obs), 7)]), batch)


@pytest.mark.parametrize("limit", ["box", "disc"])
def test_act_into_writes_the_callers_bits_into_the_masked_rows_only(committed, limit):
    from shepherd_core.selection import drive

    policy = committed.with_command_limit(limit)
    obs = np.concatenate((probe_observations(300, seed=3), closed_loop_observations(committed, 30))).reshape(-1, 10, 6)
    rows = np.random.default_rng(1).random(obs.shape[:2]) < 0.8
    rows[0] = False  # an episode without a driving herder
    before = np.random.default_rng(2).normal(size=obs.shape[:2] + (2,))
    got = before.copy()
    policy.act_into(obs, rows, got)
    want = before.copy()
    want[rows] = policy(obs[rows])
    assert np.array_equal(got.view(np.uint64), want.view(np.uint64))
    assert np.array_equal(got[~rows], before[~rows])
    # selection.drive takes the same path, and a controller without act_into the plain call
    through_drive, plain = before.copy(), before.copy()
    drive(policy, obs, rows, through_drive)
    drive(lambda o: policy(o), obs, rows, plain)
    assert np.array_equal(through_drive, want) and np.array_equal(plain, want)
    with pytest.raises(ValueError):
        policy.act_into(obs, rows, np.zeros(obs.shape[:2] + (2,), dtype=np.float32))


def test_disc_limit_keeps_the_network_direction_and_limits_the_norm(committed):
    obs = np.concatenate((probe_observations(2000, seed=9), closed_loop_observations(committed, 50)))
    box, disc = committed(obs), committed.with_command_limit("disc")(obs)
    with torch.no_grad():
        raw = committed.module.actor(torch.from_numpy(obs.astype(np.float32))).numpy().astype(float)
    speed = np.hypot(disc[:, 0], disc[:, 1])
    assert np.all(speed <= 8.0 * (1 + 1e-6))
    outside = np.hypot(raw[:, 0], raw[:, 1]) > 1.0 + 1e-4  # (the committed net's output almost always is)
    np.testing.assert_allclose(speed[outside], 8.0, rtol=1e-5)
    cos = (disc[outside] * raw[outside]).sum(1) / (speed[outside] * np.hypot(*raw[outside].T))
    assert outside.mean() > 0.5 and np.all(cos > 1 - 1e-5)  # the network's direction; box snaps it to a diagonal
    assert not np.allclose(disc, box)
    assert committed.command_limit == "box" and committed.with_command_limit("disc").net is committed.net
    # an output inside the unit disc passes both limits unchanged; one outside: clipped per axis or scaled
    for bias, want_box, want_disc in (((0.3, -0.4), (0.3, -0.4), (0.3, -0.4)), ((3.0, -4.0), (1, -1), (0.6, -0.8))):
        layers = [(np.zeros((2, 6), np.float32), np.asarray(bias, np.float32))]
        net = policy_kernel.NetworkWeights.pack(layers, policy_kernel.LINEAR, None, (1.0, 1.0, 1.0, 8.0))
        got_box, got_disc = policy_kernel.run_kernel(net, obs[:3]), policy_kernel.run_kernel(net, obs[:3], True)
        np.testing.assert_allclose(got_box, np.tile(np.float32(want_box) * 8, (3, 1)), rtol=1e-6)
        np.testing.assert_allclose(got_disc, np.tile(np.float32(want_disc) * 8, (3, 1)), rtol=1e-6)


def test_nan_observation_gives_nan_action_only_in_its_row(committed):
    obs = probe_observations(3, seed=1)
    obs[1, 0] = np.nan
    out = committed(obs)
    assert np.isnan(out[1]).all() and np.isfinite(out[[0, 2]]).all()


@pytest.mark.parametrize("features", ["frame", "relative", "scaled"])
def test_every_trainer_feature_kind_loads_into_the_kernel(tmp_path, features):
    torch.manual_seed(1)
    agent = ActorCritic(load_params(), features=features)
    with torch.no_grad():
        for p in agent.actor.parameters():
            p.mul_(30.0)  # actions of order v_H, not the init's 0.01 scale
    export_policy(agent.actor, agent.action_scale, tmp_path / "m.pt", {"note": "test"})
    policy = load_policy(tmp_path / "m.pt")
    obs = probe_observations(2000, seed=3)
    assert np.abs(policy(obs)).max() > 1.0
    assert np.abs(policy(obs) - policy.torch_actions(obs)).max() <= PROBE_TOLERANCE


def test_a_module_of_another_structure_is_refused_in_one_line(tmp_path):
    plain = torch.nn.Sequential(torch.nn.Linear(6, 8), torch.nn.Tanh(), torch.nn.Linear(8, 2))
    export_policy(plain, 1.0, tmp_path / "plain.pt", {"source": "test"})
    with pytest.raises(PolicyError, match="inference kernel cannot compute it") as exc:
        load_policy(tmp_path / "plain.pt")
    assert "\n" not in str(exc.value)


def test_a_kernel_that_disagrees_with_the_module_is_refused(committed, monkeypatch):
    real = policy_kernel.network_weights

    def off_by_a_bias(module):
        net = real(module)
        net.biases[-1, 0] += 0.01
        return net

    monkeypatch.setattr("shepherd_core.controllers.policy.network_weights", off_by_a_bias)
    with pytest.raises(PolicyError, match="differs from the TorchScript module"):
        kernel_policy(committed.module, committed.sidecar, committed.path)


def fingerprint_in_subprocess(env_extra: dict[str, str], cache_dir, episode: bool = True) -> dict:
    env = {**os.environ, **env_extra, "NUMBA_CACHE_DIR": str(cache_dir)}
    args = [sys.executable, "-m", "shepherd_core.controllers.fingerprint"] + ([] if episode else ["--no-episode"])
    run = subprocess.run(args, env=env, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    return json.loads(run.stdout)


@pytest.mark.slow
def test_baseline_x86_64_and_host_builds_give_the_golden_bits(tmp_path):
    golden = json.loads(GOLDEN.read_text())
    builds = {
        "baseline x86-64 (SSE2, no FMA)": (
            {"NUMBA_CPU_NAME": "x86-64", "NUMBA_CPU_FEATURES": ""},
            tmp_path / "baseline",
        ),
        "host CPU": ({}, tmp_path / "host"),
    }
    results = {name: fingerprint_in_subprocess(env, cache) for name, (env, cache) in builds.items()}
    for name, got in results.items():
        assert got["machine"]["numba_cpu"] == ("x86-64" if "baseline" in name else "host")
        assert {k: got[k] for k in golden} == golden, name
    # torch on other MKL code paths (MKL_CBWR=COMPATIBLE changes torch's own bits on AMD EPYC;
    # MKL_ENABLE_INSTRUCTIONS=AVX2 moves an AVX-512 CPU off its kernels): the kernel's are unchanged.
    for mkl in ({"MKL_CBWR": "COMPATIBLE"}, {"MKL_ENABLE_INSTRUCTIONS": "AVX2"}, {"ATEN_CPU_CAPABILITY": "default"}):
        got = fingerprint_in_subprocess(mkl, tmp_path / "host", episode=False)
        assert got["probe_sha256"] == golden["probe_sha256"], mkl
