"""The fleet training env (training.yaml ``fleet_herders`` > 0): the N-herder task, one policy row per herder."""

import copy
import json

import numpy as np
import pytest
import torch

from shepherd_core.fleet_env import FleetBatch
from shepherd_core.learn.ppo import PPOConfig, main, train
from shepherd_core.params import ParamsError, TrainingConfig, load_herding, load_training
from shepherd_core.rollout import closed_loop_commands
from shepherd_core.scenario import Scenario
from shepherd_core.selection import select_targets
from shepherd_core.sim import BatchSim
from shepherd_core.unicycle import observed_positions


def toward_target(obs: np.ndarray) -> np.ndarray:
    """A deterministic controller inside every command limit: 5 a.u./s from H toward T*."""
    d = obs[:, 2:4] - obs[:, 0:2]
    return 5.0 * d / np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-9)[:, None]


def fleet(params, training, episodes=2, herders=4, targets=12, obstacles=2, seed=0, **kw):
    tr = training.replace(fleet_herders=herders, fleet_targets=targets, fleet_obstacles=obstacles, **kw)
    env = FleetBatch(episodes * herders, params, tr, np.random.default_rng(seed), herding=load_herding())
    env.reset()
    return env


def test_files_without_the_fleet_keys_mean_the_driving_task(training):
    old = {k: v for k, v in training.as_dict().items() if not k.startswith(("fleet_", "episode_steps_fleet"))}
    assert TrainingConfig.from_mapping(old).fleet_herders == 0
    with pytest.raises(ParamsError, match="fleet_herders"):
        load_training(fleet_herders=-1)


@pytest.mark.parametrize("model", ["holonomic", "unicycle"])
def test_the_fleet_env_steps_as_the_evaluators_closed_loop(params, training, model):
    p = params.replace(herder_model=model, omega_max=2.84)
    env = fleet(p, training, episodes=1)
    rng = copy.deepcopy(env.rng)  # the noise the env draws next
    scenario = Scenario(env.center[0].copy(), env.herders[0].copy(), env.targets[0].copy())
    sim = BatchSim(p, [scenario], [rng], [0], 10_000, headings=env.yaw.copy())
    direction = np.ones((1, 4)) if p.unicycle else None
    for _ in range(150):
        env.step(toward_target(env.observations()))
        t = sim.metrics.steps * p.dt
        sim.step(
            closed_loop_commands(
                toward_target,
                sim.herders,
                sim.yaw,
                sim.targets,
                sim.obstacles,
                p,
                t,
                direction,
                env.tracking,
                herding=env.herding,
            )
        )
    np.testing.assert_array_equal(env.herders, sim.herders)
    np.testing.assert_array_equal(env.targets, sim.targets)
    np.testing.assert_array_equal(env.yaw, sim.yaw)


def test_acting_rows_are_the_herders_with_an_admissible_target(params, training):
    env = fleet(params.replace(herder_model="unicycle", omega_max=2.84), training, episodes=3)
    env.targets[1] = 0.0  # episode 1: every target in the goal, no herder has one
    _, has = select_targets(observed_positions(env.herders, env.yaw, env.tracking), env.targets, env.params)
    env._obs = None
    assert np.array_equal(env.acting, has.reshape(-1)) and not env.acting[4:8].any() and env.acting.any()
    obs = env.observations()
    assert (obs[~env.acting] == 0).all()
    np.testing.assert_array_equal(
        obs[env.acting, 0:2], observed_positions(env.herders, env.yaw, env.tracking).reshape(-1, 2)[env.acting]
    )


def test_the_team_goal_term_is_shared_and_ends_come_per_episode(params, training):
    env = fleet(params, training, k_a=0.0, k_c=0.0, episode_steps_fleet=1000, fleet_reward="team")
    env.targets[0] = 0.5  # episode 0 gathered; episode 1 not
    env._obs = None
    reward, terminated, truncated = env.step(np.zeros((8, 2)))
    outside = np.maximum(np.hypot(env.targets[1, :, 0], env.targets[1, :, 1]) - params.goal_radius, 0).mean()
    np.testing.assert_allclose(reward[4:], -training.k_s * outside)
    assert (reward[:4] == 0).all() and terminated.tolist() == [True] * 4 + [False] * 4 and not truncated.any()


def test_the_own_reward_is_eq_9_on_the_target_each_herder_drives(params, training):
    env = fleet(params, training, fleet_reward="own")
    actions = toward_target(env.observations())
    was_acting = env.acting.copy()
    reward, _, _ = env.step(actions)
    obs, now = env.observations(), env.acting
    t_star, h = obs[:, 2:4], env.herders.reshape(-1, 2)
    goal = np.where(now, np.hypot(t_star[:, 0], t_star[:, 1]) - params.goal_radius, 0.0)
    approach = np.where(now, np.hypot(*(t_star - h).T), 0.0)
    effort = np.where(was_acting, 5.0, 0.0) / training.effort_scale
    np.testing.assert_allclose(reward, -training.k_s * goal - training.k_a * approach - training.k_c * effort)
    assert now.any() and (reward[~now & ~was_acting] == 0).all()


def test_first_episodes_end_at_different_times_later_ones_at_the_limit(params, training):
    env = fleet(params, training, episodes=6, episode_steps_fleet=50)
    first = env.limit.reshape(6, 4)
    assert (first == first[:, :1]).all() and len(set(first[:, 0])) > 1 and first.max() <= 50
    before = env.targets.copy()
    env.reset(np.array([5]))  # a row of episode 1: its episode, and only it, restarts
    assert not np.array_equal(env.targets[1], before[1]) and np.array_equal(
        np.delete(env.targets, 1, 0), np.delete(before, 1, 0)
    )
    assert (env.limit[4:8] == 50).all() and (env.steps[4:8] == 0).all()


def test_the_env_refuses_a_row_count_off_the_team_size(params, training):
    with pytest.raises(ValueError, match="multiple of"):
        FleetBatch(10, params, training.replace(fleet_herders=4), np.random.default_rng(0))


def test_the_trainer_refuses_a_fleet_run_it_cannot_batch_in_one_line(tmp_path, capsys):
    (tmp_path / "t.yaml").write_text(json.dumps({**load_training().as_dict(), "fleet_herders": 3}))
    code = main(["--num-envs", "8", "--training", str(tmp_path / "t.yaml"), "--run-dir", str(tmp_path / "r")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "multiple of fleet_herders 3" in err and "\n" not in err
    (tmp_path / "h.yaml").write_text(json.dumps(load_herding().as_dict()))
    code = main(["--herding", str(tmp_path / "h.yaml"), "--run-dir", str(tmp_path / "r")])
    assert code == 2 and "only the fleet task" in capsys.readouterr().err
    (tmp_path / "c.yaml").write_text(
        json.dumps({**load_training().as_dict(), "fleet_herders": 2, "fleet_obstacles": 99})
    )
    code = main(["--num-envs", "8", "--training", str(tmp_path / "c.yaml"), "--run-dir", str(tmp_path / "r")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "C=99 obstacles cannot be placed" in err and "\n" not in err


def test_a_short_fleet_training_resumes_exactly_and_records_its_idle_rule(tmp_path):
    config = dict(
        num_envs=8, num_steps=16, num_minibatches=2, update_epochs=2, seed=3, checkpoint_every=1, polish_steps=0
    )
    training = load_training(fleet_herders=4, fleet_targets=10, fleet_obstacles=1, episode_steps_fleet=40)
    straight = train(PPOConfig(total_steps=3 * 128, **config), tmp_path / "a", None, training, progress=False)
    train(PPOConfig(total_steps=2 * 128, **config), tmp_path / "b", None, training, progress=False)
    resumed = train(
        PPOConfig(total_steps=3 * 128, **config), tmp_path / "b", None, training, resume=True, progress=False
    )
    for (name, a), (_, b) in zip(straight.state_dict().items(), resumed.state_dict().items()):
        assert torch.equal(a, b), name  # the fleet's state is in the checkpoint
    run = json.loads((tmp_path / "a" / "config.json").read_text())
    assert run["training"]["fleet_herders"] == 4 and run["herding"]["idle_behavior"] == load_herding().idle_behavior
    episodes = (tmp_path / "a" / "episodes.csv").read_text().splitlines()
    assert len(episodes) > 1  # episodes ended (the first ones at their drawn limits)
