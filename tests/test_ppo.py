"""PPO trainer: GAE with truncation bootstrap, a short run learns, a resumed run equals an uninterrupted one,
the defaults are the committed model's recipe, the sidecar's command runs as written, export/load round trip."""

import csv
import dataclasses
import json
import math
import shlex
from pathlib import Path

import numpy as np
import pytest
import torch

from shepherd_core.driving_env import DrivingBatch
from shepherd_core.learn.export import export_run, run_training_settings, main as export_main
from shepherd_core.controllers.policy import (
    PROBE_TOLERANCE,
    DeterministicActor,
    PolicyError,
    export_policy,
    kernel_policy,
    load_policy,
    sha256_of,
)
from shepherd_core.learn.flat_params import FlatParameters
from shepherd_core.learn.networks import ActorCritic
from shepherd_core.learn.advantages import explained_variance, gae, step_and_bootstrap
from shepherd_core.learn.ppo import build_parser, main, parse_args, train
from shepherd_core.learn.ppo_config import POLISH, PPOConfig, polish_config, preset
from shepherd_core.params import TrainingConfig, load_params, load_training
from shepherd_core.paths import default_model_path, repo_root

SHORT_LIMIT = 300  # steps per episode in the learning test (3 s): enough to reach the target and push


@pytest.fixture(scope="module")
def short_params():
    return load_params()


@pytest.fixture(scope="module")
def short_training():
    return load_training(episode_steps_1h1t=SHORT_LIMIT)


def test_gae_bootstraps_a_truncated_episode_and_not_a_terminated_one():
    # Two episodes with the same rewards r = 1 and values V = 2 over T = 3 steps, both ending
    # at t = 1; gamma = lambda = 0.5, V(s_3) = 2 after the rollout. Column 0 is truncated with
    # V(s_T) = 4 for its final observation, column 1 terminated. By hand:
    #   col 0: r_1 = 1 + 0.5 * 4 = 3;  A_2 = 1 + 0.5*2 - 2 = 0;  A_1 = 3 - 2 = 1 (the end cuts A_2);
    #          A_0 = (1 + 0.5*2 - 2) + 0.25 * A_1 = 0.25
    #   col 1: r_1 = 1;  A_2 = 0;  A_1 = 1 - 2 = -1;  A_0 = 0 + 0.25 * (-1) = -0.25
    gamma = lam = 0.5
    final_value = {0: 4.0}
    rewards = np.ones((3, 2))
    rewards[1] = np.array([1.0 + gamma * final_value[0], 1.0])
    adv, ret = gae(
        torch.tensor(rewards, dtype=torch.float32),
        torch.full((3, 2), 2.0),
        torch.tensor([[0.0, 0.0], [1.0, 1.0], [0.0, 0.0]]),
        torch.full((2,), 2.0),
        gamma,
        lam,
    )
    assert adv.tolist() == [[0.25, -0.25], [1.0, -1.0], [0.0, 0.0]]
    assert ret.tolist() == [[2.25, 1.75], [3.0, 1.0], [2.0, 2.0]]


def test_step_bootstraps_truncation_from_the_final_observation(short_params, short_training):
    # Limit 1: episode 0 starts inside the goal (terminated at step 1), episode 1 far out (truncated).
    batch = DrivingBatch(2, short_params, short_training.replace(episode_steps_1h1t=1), np.random.default_rng(0))
    batch.reset()
    batch.target[:] = [[1.0, 0.5], [20.0, 0.0]]
    batch.herder[:] = [[10.0, 10.0], [-20.0, 0.0]]
    seen = []

    def value(obs: torch.Tensor) -> torch.Tensor:
        seen.append(obs.clone())
        return obs.sum(-1)

    reward, train_reward, terminated, truncated = step_and_bootstrap(batch, np.zeros((2, 2)), value, 0.9)
    assert terminated.tolist() == [True, False] and truncated.tolist() == [False, True]
    final = batch.observations()  # after the step: no reset has happened
    assert len(seen) == 1 and torch.equal(seen[0], torch.as_tensor(final[1:], dtype=torch.float32))
    assert train_reward[0] == reward[0]
    assert train_reward[1] == pytest.approx(reward[1] + 0.9 * final[1].sum(), rel=1e-6)


def test_explained_variance_hand_values():
    target = torch.tensor([1.0, 2.0, 3.0, 4.0])
    assert explained_variance(target, target) == 1.0
    assert explained_variance(torch.full((4,), 2.5), target) == 0.0  # the mean explains nothing
    assert explained_variance(target + 1.0, target) == 1.0  # a constant offset is not variance
    assert math.isnan(explained_variance(target, torch.ones(4)))


def deterministic_return(agent: ActorCritic, params, training, episodes: int = 16, seed: int = 123) -> float:
    """Mean undiscounted return of the actor's mean action on fixed seeded episodes."""
    batch = DrivingBatch(episodes, params, training, np.random.default_rng(seed))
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


@pytest.mark.parametrize("features", ["frame", "frame_heading", "scaled", "relative"])
def test_encoded_rows_give_the_networks_outputs_bit_for_bit(features):
    """The trainer encodes a rollout once and reads minibatches of it: the same mean, log-probability and
    value as the networks on those rows' raw observations."""
    params = load_params()
    if features == "frame_heading":
        params = dataclasses.replace(params, herder_model="unicycle")
    agent = ActorCritic(params, 2, 16, features)
    width = 8 if features == "frame_heading" else 6
    obs = torch.randn(512, width) * 40.0
    obs[:, 4:6] += 30.0  # obstacles avoid the goal
    rows = torch.randperm(512)[:100]
    with torch.no_grad():
        features_all, basis_all = agent.encode(obs)
        mine = agent.dist_of(features_all[rows], None if basis_all is None else basis_all[rows])
        theirs = agent.dist(obs[rows])
        assert torch.equal(mine.mean, theirs.mean)
        action = torch.randn(100, 2)
        assert torch.equal(mine.log_prob(action), theirs.log_prob(action))
        assert torch.equal(agent.value_of(features_all[rows]), agent.value(obs[rows]))


def _agent_with_gradients(seed: int) -> ActorCritic:
    torch.manual_seed(seed)
    agent = ActorCritic(load_params(), 2, 16, "frame")
    obs = torch.randn(64, 6) * 40.0
    obs[:, 4:6] += 30.0
    dist = agent.dist(obs)
    loss = dist.log_prob(dist.mean + 1.0).sum() + dist.mean.square().sum() * 50.0 + agent.value(obs).square().sum()
    loss.backward()
    return agent


def test_flat_parameters_clip_and_adam_give_the_per_layer_bits():
    """The trainer's flat buffers: the gradient clip and Adam on them equal clip_grad_norm_ and Adam on the
    layers, and an Adam state saved layer by layer (an older checkpoint) resumes on the buffer."""
    ref, mine = _agent_with_gradients(0), _agent_with_gradients(0)
    layers_ref, layers = list(ref.parameters()), list(mine.parameters())
    adam_ref = torch.optim.Adam(layers_ref, lr=1e-3, eps=1e-5)
    adam_ref.step()  # one step layer by layer, saved as an older trainer's checkpoint would be
    saved = adam_ref.state_dict()
    for p, q in zip(layers_ref, layers):
        q.data.copy_(p.data)
    flat = FlatParameters([[*mine.actor.parameters(), mine.log_std], list(mine.critic.parameters())])
    adam = torch.optim.Adam([flat.param], lr=1e-3, eps=1e-5)
    adam.load_state_dict(flat.adam_state(saved, layers))
    for p, q in zip(layers_ref, layers):
        q.grad.copy_(p.grad)
    torch.nn.utils.clip_grad_norm_([*ref.actor.parameters(), ref.log_std], 0.5)
    torch.nn.utils.clip_grad_norm_(list(ref.critic.parameters()), 0.5)
    flat.clip(0.5)
    assert all(torch.equal(p.grad, q.grad) for p, q in zip(layers_ref, layers))
    adam_ref.step()
    adam.step()
    assert all(torch.equal(p, q) for p, q in zip(layers_ref, layers))
    flat.check()
    mine.log_std.grad = torch.zeros(2)  # a gradient that left the buffer is caught
    with pytest.raises(RuntimeError, match="left the flat buffer"):
        flat.check()


def test_short_training_improves_the_return(tmp_path, short_params, short_training):
    # 32 updates of 1024 steps, 5 epochs, lr 1e-3: on seeds 1-3 this gains 7-10% over the
    # untrained actor (which barely moves: head gain 0.01); the assertion asks for 3%.
    config = PPOConfig(
        num_envs=16,
        num_steps=64,
        num_minibatches=4,
        update_epochs=5,
        total_steps=32 * 1024,
        learning_rate=1e-3,
        seed=1,
        checkpoint_every=1000,
        gamma=0.98,
        polish_steps=0,
    )
    torch.manual_seed(config.seed)  # the same initial weights train() starts from
    untrained = ActorCritic(short_params, config.hidden_layers, config.hidden_units, config.obs_features)
    trained = train(config, tmp_path / "run", short_params, short_training, progress=False)
    before, after = (
        deterministic_return(untrained, short_params, short_training),
        deterministic_return(trained, short_params, short_training),
    )
    assert after > before + 0.03 * abs(before), (before, after)
    with open(tmp_path / "run" / "progress.csv") as f:
        rows = list(csv.DictReader(f))
    # CleanRL's diagnostics are logged every update: clip fraction in [0, 1] (some ratios are
    # clipped: up to 0.16 here), and the critic explains most of the return's variance by the
    # end (0.994 on this seed).
    assert all(0.0 <= float(r["clip_fraction"]) <= 1.0 for r in rows)
    assert any(float(r["clip_fraction"]) > 0.0 for r in rows)
    assert float(rows[-1]["explained_variance"]) > 0.9


TINY = dict(num_envs=4, num_steps=32, num_minibatches=2, update_epochs=2, seed=3, checkpoint_every=1, polish_steps=0)


@pytest.mark.parametrize("rollout, apart", [("kernel", False), ("torch", False), ("kernel", True)])
def test_resume_continues_exactly_where_the_run_stopped(tmp_path, short_params, short_training, rollout, apart):
    tiny = dict(TINY, rollout=rollout)  # the kernel's noise generator and torch's are in the checkpoint
    if apart:  # the quick preset's update: fused Adam, the critic's steps in the worker thread
        tiny.update(fused_adam=True, critic_thread=True)
    straight = train(
        PPOConfig(total_steps=3 * 128, **tiny), tmp_path / "a", short_params, short_training, progress=False
    )
    train(PPOConfig(total_steps=2 * 128, **tiny), tmp_path / "b", short_params, short_training, progress=False)
    resumed = train(
        PPOConfig(total_steps=3 * 128, **tiny),
        tmp_path / "b",
        short_params,
        short_training,
        resume=True,
        progress=False,
    )
    for (name, a), (_, b) in zip(straight.state_dict().items(), resumed.state_dict().items()):
        assert torch.equal(a, b), name
    with open(tmp_path / "b" / "progress.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["update"]) for r in rows] == [1, 2, 3]
    assert [int(r["env_steps"]) for r in rows] == [128, 256, 384]
    assert sorted(p.name for p in (tmp_path / "b").glob("agent_*.pt")) == [
        f"agent_{s:011d}.pt" for s in (128, 256, 384)
    ]


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory, short_params, short_training):
    run_dir = tmp_path_factory.mktemp("tiny_run")
    agent = train(PPOConfig(total_steps=2 * 128, **TINY), run_dir, short_params, short_training, progress=False)
    return run_dir, agent


SIDECAR = json.loads(default_model_path().with_suffix(".json").read_text())


def test_defaults_are_the_committed_models_recipe():
    # The committed sidecar's command, parsed by the trainer's own parser, is the defaults: the
    # main run up to its last snapshot, then the polish phase from it (polish/ in the run).
    written = shlex.split(SIDECAR["training_command"])
    assert written[0] == "scripts/train"
    config, args = parse_args(written[1:])
    assert config == PPOConfig(**SIDECAR["ppo"]) == PPOConfig()
    assert parse_args(["--run-dir", "RUN"])[0] == PPOConfig()
    batch = PPOConfig().batch_size
    assert PPOConfig().total_steps % batch == 0
    polish = SIDECAR["polish"]
    assert (
        polish["main_env_steps"] == PPOConfig().total_steps
        and polish["env_steps"] == PPOConfig().polish_steps // batch * batch
    )
    assert Path(polish["ppo"]["init_from"]).name == f"agent_{PPOConfig().total_steps:011d}.pt"
    assert PPOConfig(**polish["ppo"]) == polish_config(PPOConfig(), Path(polish["ppo"]["init_from"]))
    assert SIDECAR["snapshot"] == f"polish/agent_{polish['env_steps']:011d}.pt"
    assert SIDECAR["env_steps"] == polish["main_env_steps"] + polish["env_steps"]
    # ... with the packaged training settings, and the polish phase's p_obs from them.
    run_config = json.loads(
        (repo_root() / "tests" / "data" / "recipe2_config.json").read_text()
    )  # results/training/recipe2 (tests/make_fixtures.py)
    # (read through the loader: keys added since, such as targets, take their defaults, the task they trained on)
    settings = TrainingConfig.from_mapping
    assert settings(SIDECAR["training"]) == settings(run_training_settings(run_config)) == load_training()
    assert settings(polish["training"]) == load_training().replace(
        p_obs=load_training().polish_p_obs, p_face=load_training().polish_p_face
    )


def test_table_two_is_one_flag_away():
    config, _ = parse_args(["--preset", "table2"])
    assert config == preset("table2")
    table2 = dict(
        learning_rate=5e-4,
        gamma=0.98,
        gae_lambda=0.95,
        clip_coef=0.2,
        ent_coef=0.01,
        vf_coef=0.5,
        max_grad_norm=0.5,
        num_envs=8,
        num_steps=4096,
        update_epochs=10,
        num_minibatches=128,
        hidden_layers=5,
        hidden_units=64,
    )
    assert {k: getattr(config, k) for k in table2} == table2
    assert (config.obs_features, config.total_steps) == ("scaled", 120_000_000)
    assert parse_args(["--preset", "table2", "--gamma", "0.99"])[0].gamma == 0.99  # flags override the preset


def test_fast_preset_changes_only_batching_and_annealing(tmp_path):
    config, _ = parse_args(["--preset", "fast"])
    changed = {f.name for f in dataclasses.fields(PPOConfig) if getattr(config, f.name) != getattr(PPOConfig(), f.name)}
    assert changed == {
        "num_envs",
        "num_steps",
        "update_epochs",
        "anneal_lr",
        "anneal_ent",
        "total_steps",
        "polish_steps",
        "critic_thread",
    }
    assert (config.batch_size, config.minibatch_size) == (PPOConfig().batch_size, PPOConfig().minibatch_size)
    # an annealed run trains end to end (its last update has lr and entropy bonus near 0)
    short = dataclasses.replace(
        config,
        num_envs=4,
        num_steps=16,
        num_minibatches=2,
        update_epochs=1,
        total_steps=128,
        hidden_layers=1,
        hidden_units=8,
    )
    train(short, tmp_path / "run", progress=False)
    assert len((tmp_path / "run" / "progress.csv").read_text().splitlines()) == 1 + 2


def test_polish_phase_starts_from_the_main_runs_last_snapshot_and_exports_both(
    tmp_path, short_params, short_training, monkeypatch
):
    monkeypatch.setitem(POLISH, "num_envs", 4)  # the phase's own layout, small
    monkeypatch.setitem(POLISH, "num_steps", 16)
    config = PPOConfig(total_steps=2 * 128, **{**TINY, "polish_steps": 3 * 64})
    run = tmp_path / "run"
    agent = train(config, run, short_params, short_training.replace(polish_p_obs=1.0), progress=False)
    polish = json.loads((run / "polish" / "config.json").read_text())
    assert polish["ppo"]["init_from"] == str(run / "agent_00000000256.pt")
    assert polish["training"]["p_obs"] == 1.0 and polish["ppo"]["fixed_std"] == POLISH["fixed_std"]
    assert [r.split(",")[1] for r in (run / "polish" / "progress.csv").read_text().splitlines()[1:]] == [
        "64",
        "128",
        "192",
    ]
    assert agent.log_std.exp().tolist() == pytest.approx([POLISH["fixed_std"]] * 2)  # held, not learned
    sidecar = export_run(run, None, tmp_path / "m.pt")  # the polish phase's last snapshot, counting both phases
    assert sidecar["snapshot"] == "polish/agent_00000000192.pt" and sidecar["env_steps"] == 256 + 192
    assert (
        sidecar["polish"]["main_env_steps"] == 256
        and sidecar["ppo"] == json.loads((run / "config.json").read_text())["ppo"]
    )
    obs = np.random.default_rng(2).uniform(-30, 30, (64, 6))
    exported = load_policy(tmp_path / "m.pt")(obs)
    assert np.array_equal(exported, in_memory_kernel_action(agent, obs))  # the file holds the agent's weights
    assert exported == pytest.approx(in_memory_action(agent, obs), abs=PROBE_TOLERANCE)  # torch: CPU-dependent bits
    # a resumed run whose main phase is complete goes on with the polish phase only
    resumed = train(
        dataclasses.replace(config, polish_steps=4 * 64),
        run,
        short_params,
        short_training.replace(polish_p_obs=1.0),
        resume=True,
        progress=False,
    )
    assert (run / "polish" / "agent_00000000256.pt").is_file() and len(
        (run / "progress.csv").read_text().splitlines()
    ) == 1 + 2
    assert resumed.log_std.exp().tolist() == pytest.approx([POLISH["fixed_std"]] * 2)


def test_boolean_flags_reject_a_typo(capsys):
    assert parse_args(["--norm-adv", "false"])[0].norm_adv is False
    with pytest.raises(SystemExit):
        build_parser().parse_args(["--norm-adv", "flase"])
    assert "expected true or false" in capsys.readouterr().err


def test_rollout_flag_takes_kernel_or_torch(tmp_path, capsys):
    assert PPOConfig().rollout == "torch" and preset("quick").rollout == "kernel"
    assert parse_args(["--rollout", "kernel"])[0].rollout == "kernel"
    with pytest.raises(SystemExit):
        build_parser().parse_args(["--rollout", "gpu"])
    assert "invalid choice" in capsys.readouterr().err
    with pytest.raises(ValueError, match="unknown rollout 'gpu'"):
        train(PPOConfig(rollout="gpu", **TINY), tmp_path / "run", progress=False)
    assert not (tmp_path / "run").exists()


def test_init_from_a_model_export_or_missing_file_is_one_line_error(tmp_path, capsys):
    # models/*.pt are TorchScript exports, not the agent snapshots a second phase starts from.
    export = Path(__file__).resolve().parent.parent / "models" / "driving_policy.pt"
    for path, says in ((export, "TorchScript export"), (tmp_path / "none.pt", "no such file")):
        assert main(["--init-from", str(path), "--run-dir", str(tmp_path / "run"), "--no-progress"]) == 2
        err = capsys.readouterr().err
        assert says in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "run").exists()


def test_export_of_a_missing_or_misnamed_snapshot_is_one_line_error(tmp_path, tiny_run, capsys):
    run_dir, _ = tiny_run
    misnamed = tmp_path / "init.pt"
    misnamed.write_bytes(next(run_dir.glob("agent_*.pt")).read_bytes())
    cases = (
        (["--run-dir", str(run_dir), "--agent", str(misnamed)], "agent_<env steps>.pt"),
        (["--run-dir", str(run_dir), "--agent", str(tmp_path / "none.pt")], "no snapshot"),
        (["--run-dir", str(tmp_path)], "not a training run"),
    )
    for argv, says in cases:
        with pytest.raises(SystemExit) as exit_:
            export_main([*argv, "--out", str(tmp_path / "m.pt")])
        err = capsys.readouterr().err
        assert exit_.value.code == 2 and says in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "m.pt").exists()


def test_export_refuses_to_overwrite_a_committed_model_without_force(tiny_run, capsys):
    # The default --out is the committed model: one line, exit 2, nothing written; a new path is fine.
    run_dir, _ = tiny_run
    committed = default_model_path()
    before = committed.read_bytes()
    with pytest.raises(SystemExit) as exit_:
        export_main(["--run-dir", str(run_dir)])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and "--force" in err and len(err.strip().splitlines()) == 1
    assert committed.read_bytes() == before


def test_exported_training_command_runs_as_written(tmp_path, monkeypatch, short_training):
    # A run started from the command line: the sidecar's command is that command line, quoted.
    monkeypatch.setattr("shepherd_core.learn.ppo.load_training", lambda path=None: short_training)
    run_dir = tmp_path / "cli run"
    argv = [
        "--run-dir",
        str(run_dir),
        "--total-steps",
        "128",
        "--num-envs",
        "4",
        "--num-steps",
        "32",
        "--num-minibatches",
        "2",
        "--update-epochs",
        "1",
        "--init-from",
        "",
        "--polish-steps",
        "0",
        "--no-progress",
    ]
    assert main(argv) == 0
    sidecar = export_run(run_dir, None, tmp_path / "m.pt")
    assert sidecar["training_command"] == shlex.join(["scripts/train", *argv])
    assert parse_args(shlex.split(sidecar["training_command"])[1:])[0] == PPOConfig(**sidecar["ppo"])


def test_training_command_of_a_run_from_python_names_every_flag(tmp_path, tiny_run):
    run_dir, _ = tiny_run
    sidecar = export_run(run_dir, None, tmp_path / "m.pt")
    words = shlex.split(sidecar["training_command"])
    config, args = parse_args(words[1:])
    assert config == PPOConfig(total_steps=2 * 128, **TINY) and args.run_dir == run_dir
    assert "''" in sidecar["training_command"]  # the empty --init-from is quoted, not dropped


def in_memory_action(agent: ActorCritic, obs: np.ndarray) -> np.ndarray:
    """torch's actions of the in-memory actor: the last bits depend on the CPU's GEMM path."""
    with torch.no_grad():
        return agent.to_env_action(agent.actor(torch.as_tensor(obs, dtype=torch.float32))).numpy()


def in_memory_kernel_action(agent: ActorCritic, obs: np.ndarray) -> np.ndarray:
    """The inference kernel's actions of the in-memory actor: equal to its exported file's bit for bit."""
    return kernel_policy(
        DeterministicActor(agent.actor, agent.action_scale).eval(), {"sha256": None}, Path("in-memory")
    )(obs)


def test_export_load_round_trip_matches_the_in_memory_actor(tmp_path, tiny_run):
    run_dir, agent = tiny_run
    model = tmp_path / "policy.pt"
    sidecar = export_run(run_dir, None, model)
    policy = load_policy(model)
    assert policy.sha256 == sidecar["sha256"] == sha256_of(model)
    assert sidecar["env_steps"] == 256 and sidecar["seed"] == TINY["seed"]
    assert sidecar["training"]["episode_steps_1h1t"] == SHORT_LIMIT
    obs = np.random.default_rng(0).uniform(-30, 30, (256, 6))
    assert np.array_equal(policy(obs), in_memory_kernel_action(agent, obs))  # the file holds the agent's weights
    assert policy(obs) == pytest.approx(in_memory_action(agent, obs), abs=PROBE_TOLERANCE)  # torch: CPU-dependent bits


def test_exported_action_bound_is_inside_the_module(tmp_path, short_params):
    agent = ActorCritic(short_params)
    with torch.no_grad():
        agent.actor.net[-1].weight.mul_(1000.0)  # saturate the mean: the clamp must act
    model = tmp_path / "big.pt"
    export_policy(agent.actor, agent.action_scale, model, {})
    obs = np.random.default_rng(1).uniform(-25, 25, (64, 6))
    out = load_policy(model)(obs)
    assert np.abs(out).max() == pytest.approx(short_params.herder_speed)
    assert out == pytest.approx(in_memory_action(agent, obs), abs=PROBE_TOLERANCE)  # float32 sums in the kernel's order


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
