"""The 1H-1T driving env: Gymnasium API, the reward of eq. 9, the curriculum, episode ends."""

import math

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from shepherd_core.driving_env import DrivingBatch, DrivingEnv, driving_reward
from shepherd_core.geometry import signed_distance
from shepherd_core.scenario import FACE_GAP, FACE_SPREAD, in_cone


def test_env_checker_passes(params):
    check_env(DrivingEnv(params), skip_render_check=True)


def test_reward_gains_are_table_ii(training):
    assert (training.k_a, training.k_s, training.k_c) == (0.05, 0.1, 0.02)


def test_reward_outside_goal_has_all_three_terms(params, training):
    # |T - H| = 5, |T| = 10 (5 beyond rho_G), |u| = 5 a.u./s, i.e. 5/8 in units of v_H.
    herder, target, action = np.array([[9.0, 12.0]]), np.array([[6.0, 8.0]]), np.array([[3.0, 4.0]])
    assert training.effort_scale == params.herder_speed == 8.0
    expected = -(0.05 * 5.0 + 0.1 * 5.0) - 0.02 * 5.0 / 8.0
    assert driving_reward(herder, target, action, params, training) == pytest.approx([expected])


def test_reward_inside_goal_is_only_the_effort_term(params, training):
    herder, target = (
        np.array([[20.0, -3.0], [0.0, 0.0]]),
        np.array([[1.0, 2.0], [0.0, -5.0]]),
    )  # second: on the boundary
    action = np.array([[-6.0, 8.0], [0.0, 0.0]])
    assert driving_reward(herder, target, action, params, training) == pytest.approx([-0.02 * 10.0 / 8.0, 0.0])


def test_reward_effort_scale_one_is_the_literal_formula(params, training):
    literal = training.replace(effort_scale=1.0)
    herder, target, action = np.array([[9.0, 12.0]]), np.array([[6.0, 8.0]]), np.array([[3.0, 4.0]])
    assert driving_reward(herder, target, action, params, literal) == pytest.approx(
        [-(0.05 * 5.0 + 0.1 * 5.0) - 0.02 * 5.0]
    )


def test_reward_is_batched_row_by_row(params, training):
    rng = np.random.default_rng(3)
    h, t, u = rng.uniform(-25, 25, (8, 2)), rng.uniform(-25, 25, (8, 2)), rng.uniform(-8, 8, (8, 2))
    rows = [driving_reward(h[i : i + 1], t[i : i + 1], u[i : i + 1], params, training)[0] for i in range(8)]
    assert driving_reward(h, t, u, params, training) == pytest.approx(rows)


def test_curriculum_puts_the_target_in_the_cone_with_probability_p_obs(params, training):
    # n = 1500 draws: the count is Binomial(n, 0.5), std sqrt(n/4) = 19.4. A 4-sigma band
    # (+-0.052) has a two-sided false-failure probability of 6e-5; the seed makes it fixed.
    n = 1500
    batch = DrivingBatch(n, params, training, np.random.default_rng(11))
    batch.reset()
    geometric = np.array(
        [in_cone(batch.target[i : i + 1], batch.center[i], params, training.cone_scale)[0] for i in range(n)]
    )
    assert np.array_equal(geometric, batch.in_cone)  # the flag tells the truth about the geometry
    assert abs(geometric.mean() - 0.5) < 4 * math.sqrt(0.25 / n)
    # No target starts in the goal, and all positions are within R.
    assert (np.hypot(*batch.target.T) > params.goal_radius).all()
    assert (np.hypot(*batch.target.T) <= params.domain_radius).all()


@pytest.mark.parametrize("p_obs, expected", [(0.0, False), (1.0, True)])
def test_curriculum_extremes(params, training, p_obs, expected):
    batch = DrivingBatch(200, params, training.replace(p_obs=p_obs), np.random.default_rng(5))
    batch.reset()
    geometric = [in_cone(batch.target[i : i + 1], batch.center[i], params, training.cone_scale)[0] for i in range(200)]
    assert all(g == expected for g in geometric)


def test_face_start_puts_the_herder_off_the_goal_side_face(params, training):
    # p_obs = p_face = 1: every herder starts FACE_GAP a.u. off the face that looks at the goal,
    # within +-FACE_SPREAD L of its middle, with the target still in the cone behind.
    n = 300
    batch = DrivingBatch(n, params, training.replace(p_obs=1.0, p_face=1.0), np.random.default_rng(7))
    batch.reset()
    sd, _ = signed_distance(batch.herder[:, None], batch.obstacles, params)
    assert (sd[:, 0, 0] >= FACE_GAP[0] - 1e-9).all() and (sd[:, 0, 0] <= FACE_GAP[1] + 1e-9).all()
    assert (np.hypot(*batch.herder.T) < np.hypot(*batch.center.T)).all()  # between goal and obstacle
    toward_goal = -batch.center / np.hypot(*batch.center.T)[:, None]
    offset = batch.herder - batch.center
    along = np.abs(toward_goal[:, 0] * offset[:, 1] - toward_goal[:, 1] * offset[:, 0])
    assert (along <= FACE_SPREAD * params.obstacle_length + 1e-9).all()
    assert batch.in_cone.all()
    # p_face = 0 (the main phase) leaves the herder uniform: almost never that close to a face
    plain = DrivingBatch(n, params, training.replace(p_obs=1.0, p_face=0.0), np.random.default_rng(7))
    plain.reset()
    assert (signed_distance(plain.herder[:, None], plain.obstacles, params)[0][:, 0, 0] > FACE_GAP[1]).mean() > 0.9


def test_truncation_at_the_step_limit(params):
    env = DrivingEnv(params, max_steps=5)
    obs, _ = env.reset(seed=4)
    assert np.hypot(obs[2], obs[3]) > params.goal_radius + 2.0  # cannot reach the goal in 5 steps
    for k in range(1, 6):
        obs, reward, terminated, truncated, info = env.step(np.zeros(2, dtype=np.float32))
        assert not terminated and not info["success"]
        assert truncated == (k == 5)


def test_env_options_override_the_training_config(params, training):
    env = DrivingEnv(params, training, max_steps=7, p_obs=1.0)
    assert (env.training.episode_steps_1h1t, env.training.p_obs) == (7, 1.0)
    assert (training.episode_steps_1h1t, training.p_obs) == (2000, 0.5)  # the shared config is untouched
    _, info = env.reset(seed=0)
    assert info["in_cone"]
    ends = [env.step(np.zeros(2, dtype=np.float32))[3] for _ in range(7)]
    assert ends == [False] * 6 + [True]


def test_termination_on_success_and_not_truncated(params, training):
    batch = DrivingBatch(2, params, training.replace(episode_steps_1h1t=1), np.random.default_rng(0))
    batch.reset()
    batch.target[:] = [[1.0, 0.5], [20.0, 0.0]]  # first inside the goal, second far out
    batch.herder[:] = [[10.0, 10.0], [-20.0, 0.0]]
    _, terminated, truncated = batch.step(np.zeros((2, 2)))
    assert terminated.tolist() == [True, False]
    assert truncated.tolist() == [False, True]  # the limit does not override success


def test_batch_of_one_reproduces_the_gym_env(params, training):
    seed = 7
    env = DrivingEnv(params, max_steps=60)
    obs, _ = env.reset(seed=seed)
    batch = DrivingBatch(1, params, training.replace(episode_steps_1h1t=60), np.random.default_rng(seed))
    batch.reset()
    assert obs == pytest.approx(batch.observations()[0].astype(np.float32))
    actions = np.random.default_rng(1).uniform(-10, 10, (60, 2))  # also beyond v_H: both saturate
    for a in actions:
        obs, r, te, tr, _ = env.step(a.astype(np.float32))
        rb, teb, trb = batch.step(a.astype(np.float32).astype(float)[None])
        assert obs == pytest.approx(batch.observations()[0].astype(np.float32), abs=1e-5)
        assert r == pytest.approx(rb[0])
        assert (te, tr) == (bool(teb[0]), bool(trb[0]))
        if te or tr:
            break


def test_batch_rows_are_independent_episodes(params, training):
    rng = np.random.default_rng(2)
    batch = DrivingBatch(3, params, training, rng)
    batch.reset()
    state = (batch.herder.copy(), batch.target.copy(), batch.center.copy())
    actions, noise = rng.uniform(-8, 8, (3, 2)), rng.standard_normal((3, 1, 2))
    rewards, _, _ = batch.step(actions, noise)
    for i in range(3):
        one = DrivingBatch(1, params, training, np.random.default_rng(0))
        one.herder, one.target, one.center = (s[i : i + 1].copy() for s in state)
        r, _, _ = one.step(actions[i : i + 1], noise[i : i + 1])
        assert one.herder[0] == pytest.approx(batch.herder[i], abs=1e-12)
        assert one.target[0] == pytest.approx(batch.target[i], abs=1e-12)
        assert r[0] == pytest.approx(rewards[i])
