"""PPO trainer: a short run learns, a resumed run equals an uninterrupted one, export/load round trip."""
import csv
import json

import numpy as np
import pytest
import torch

from shepherd_core.driving_env import DrivingBatch
from shepherd_core.learn.export import export_run
from shepherd_core.controllers.policy import PolicyError, export_policy, load_policy, sha256_of
from shepherd_core.learn.ppo import ActorCritic, PPOConfig, train
from shepherd_core.params import load_params

SHORT_LIMIT = 300  # steps per episode in the learning test (3 s): enough to reach the target and push


@pytest.fixture(scope="module")
def short_params():
    return load_params().replace(episode_steps_1h1t=SHORT_LIMIT)


def deterministic_return(agent: ActorCritic, params, episodes: int = 16, seed: int = 123) -> float:
    """Mean undiscounted return of the actor's mean action on fixed seeded episodes."""
    batch = DrivingBatch(episodes, params, np.random.default_rng(seed))
    batch.reset()
    total, alive = np.zeros(episodes), np.ones(episodes, dtype=bool)
    for _ in range(batch.max_steps):
        with torch.no_grad():
            action = agent.to_env_action(agent.actor(torch.as_tensor(batch.observations(), dtype=torch.float32)))
        reward, terminated, truncated = batch.step(action.numpy().astype(float))
        total += np.where(alive, reward, 0.0)
        alive &= ~(terminated | truncated)
        if not alive.any():
            break
    return float(total.mean())


def test_short_training_improves_the_return(tmp_path, short_params):
    # 32 updates of 1024 steps, 5 epochs, lr 1e-3: on seeds 1-3 this gains 7-10% over the
    # untrained actor (which barely moves: head gain 0.01); the assertion asks for 3%.
    config = PPOConfig(num_envs=16, num_steps=64, num_minibatches=4, update_epochs=5, total_steps=32 * 1024, learning_rate=1e-3, seed=1, checkpoint_every=1000)
    torch.manual_seed(config.seed)  # the same initial weights train() starts from
    untrained = ActorCritic(short_params, config.hidden_layers, config.hidden_units, config.obs_features)
    trained = train(config, tmp_path / "run", short_params, progress=False)
    before, after = deterministic_return(untrained, short_params), deterministic_return(trained, short_params)
    assert after > before + 0.03 * abs(before), (before, after)


TINY = dict(num_envs=4, num_steps=32, num_minibatches=2, update_epochs=2, seed=3, checkpoint_every=1)


def test_resume_continues_exactly_where_the_run_stopped(tmp_path, short_params):
    straight = train(PPOConfig(total_steps=3 * 128, **TINY), tmp_path / "a", short_params, progress=False)
    train(PPOConfig(total_steps=2 * 128, **TINY), tmp_path / "b", short_params, progress=False)
    resumed = train(PPOConfig(total_steps=3 * 128, **TINY), tmp_path / "b", short_params, resume=True, progress=False)
    for (name, a), (_, b) in zip(straight.state_dict().items(), resumed.state_dict().items()):
        assert torch.equal(a, b), name
    with open(tmp_path / "b" / "progress.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["update"]) for r in rows] == [1, 2, 3]
    assert [int(r["env_steps"]) for r in rows] == [128, 256, 384]
    assert sorted(p.name for p in (tmp_path / "b").glob("agent_*.pt")) == [f"agent_{s:011d}.pt" for s in (128, 256, 384)]


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory, short_params):
    run_dir = tmp_path_factory.mktemp("tiny_run")
    agent = train(PPOConfig(total_steps=2 * 128, **TINY), run_dir, short_params, progress=False)
    return run_dir, agent


def in_memory_action(agent: ActorCritic, obs: np.ndarray) -> np.ndarray:
    with torch.no_grad():
        return agent.to_env_action(agent.actor(torch.as_tensor(obs, dtype=torch.float32))).numpy()


def test_export_load_round_trip_matches_the_in_memory_actor(tmp_path, tiny_run):
    run_dir, agent = tiny_run
    model = tmp_path / "policy.pt"
    sidecar = export_run(run_dir, None, model)
    policy = load_policy(model)
    assert policy.sha256 == sidecar["sha256"] == sha256_of(model)
    assert sidecar["env_steps"] == 256 and sidecar["seed"] == TINY["seed"]
    obs = np.random.default_rng(0).uniform(-30, 30, (256, 6))
    assert policy(obs) == pytest.approx(in_memory_action(agent, obs), abs=1e-6)


def test_exported_action_bound_is_inside_the_module(tmp_path, short_params):
    agent = ActorCritic(short_params)
    with torch.no_grad():
        agent.actor.net[-1].weight.mul_(1000.0)  # saturate the mean: the clamp must act
    model = tmp_path / "big.pt"
    export_policy(agent.actor, agent.action_scale, model, {})
    obs = np.random.default_rng(1).uniform(-25, 25, (64, 6))
    out = load_policy(model)(obs)
    assert np.abs(out).max() == pytest.approx(short_params.herder_speed)
    assert out == pytest.approx(in_memory_action(agent, obs), abs=1e-5)


@pytest.fixture
def exported(tmp_path, short_params):
    model = tmp_path / "p.pt"
    export_policy(ActorCritic(short_params).actor, short_params.herder_speed, model, {"note": "test"})
    return model


def _one_line_error(model) -> str:
    with pytest.raises(PolicyError) as info:
        load_policy(model)
    message = str(info.value)
    assert "\n" not in message
    return message


def test_load_rejects_a_missing_file(tmp_path):
    assert "not found" in _one_line_error(tmp_path / "nothing.pt")


def test_load_rejects_a_missing_sidecar(exported):
    exported.with_suffix(".json").unlink()
    assert "sidecar" in _one_line_error(exported)


def test_load_rejects_a_sha256_mismatch(exported):
    side = exported.with_suffix(".json")
    meta = json.loads(side.read_text())
    meta["sha256"] = "0" * 64
    side.write_text(json.dumps(meta))
    assert "sha256" in _one_line_error(exported)


def test_load_rejects_a_modified_file(exported):
    data = bytearray(exported.read_bytes())
    data[len(data) // 2] ^= 0xFF
    exported.write_bytes(bytes(data))
    assert "sha256" in _one_line_error(exported)


def test_load_rejects_a_corrupt_file_even_with_a_matching_hash(exported):
    exported.write_bytes(b"this is not a TorchScript archive")
    side = exported.with_suffix(".json")
    meta = json.loads(side.read_text())
    meta["sha256"] = sha256_of(exported)
    side.write_text(json.dumps(meta))
    assert "not a loadable TorchScript module" in _one_line_error(exported)


def test_frame_actor_is_equivariant_under_rotations_about_the_goal(short_params):
    # Rotating the whole scene about the goal rotates the action and leaves the value unchanged.
    agent = ActorCritic(short_params, features="frame")
    obs = torch.as_tensor(np.random.default_rng(2).uniform(-25, 25, (64, 6)), dtype=torch.float32)
    for angle in (0.3, 2.0, -2.7):
        c, s = np.cos(angle), np.sin(angle)
        rot = torch.tensor([[c, -s], [s, c]], dtype=torch.float32)
        turned = torch.cat([obs[:, k : k + 2] @ rot.T for k in (0, 2, 4)], dim=1)
        with torch.no_grad():
            assert agent.actor(turned) == pytest.approx((agent.actor(obs) @ rot.T).numpy(), abs=1e-5)
            assert agent.value(turned) == pytest.approx(agent.value(obs).numpy(), abs=1e-5)
