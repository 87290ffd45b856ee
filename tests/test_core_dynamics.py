"""Dynamics: element-wise saturation, herder repulsion, noise statistics, no obstacle penetration."""

import numpy as np
import pytest

from shepherd_core import dynamics
from shepherd_core.geometry import Obstacles, obstacles_facing_goal, project_outside, signed_distance
from shepherd_core.rollout import run_batch
from shepherd_core.scenario import Scenario, sample_layout, sample_scenario
from shepherd_core.sim import BatchSim


def no_obstacles(batch: int) -> Obstacles:
    return Obstacles(np.zeros((batch, 0, 2)), np.zeros((batch, 0)))


def test_saturate_is_element_wise():
    v = np.array([[10.0, -3.0], [-9.0, 9.0], [1.0, 2.0], [-20.0, 0.5]])
    out = dynamics.saturate(v, 8.0)
    # Each component is clipped on its own: no rescaling of the vector (that would be the 2-norm).
    np.testing.assert_array_equal(out, [[8.0, -3.0], [-8.0, 8.0], [1.0, 2.0], [-8.0, 0.5]])
    assert np.abs(out).max() <= 8.0


def test_herder_velocity_saturates_each_axis(params):
    herders = np.array([[[10.0, 10.0], [-10.0, 12.0]]])
    commands = np.array([[[20.0, 1.0], [-3.0, -100.0]]])
    h, _ = dynamics.step(herders, np.full((1, 1, 2), 50.0), commands, no_obstacles(1), np.zeros((1, 1, 2)), params)
    np.testing.assert_allclose((h - herders) / params.dt, [[[8.0, 1.0], [-3.0, -8.0]]], atol=1e-9)


def test_herder_repulsion_hand_value(params):
    # Target 1 from a herder (lambda = 2.5): beta (lambda - 1) d_hat = 3 * 1.5 = 4.5 away from it;
    # a second herder 3 away is out of range; a coincident herder has no direction and adds nothing.
    herders = np.array([[[0.0, 0.0], [10.0, 3.0], [10.0, 0.0]]])
    targets = np.array([[[0.0, 1.0], [10.0, 0.0]]])

    def drift(h: np.ndarray, t: np.ndarray) -> np.ndarray:
        """Target velocity of one noise-free step without obstacles."""
        _, new = dynamics.step(h, t, np.zeros_like(h), no_obstacles(1), np.zeros_like(t), params)
        return (new - t) / params.dt

    np.testing.assert_allclose(drift(herders, targets), [[[0.0, 4.5], [0.0, 0.0]]], atol=1e-9)
    # Target drift saturates at v_T per axis: 3 herders at 0.1 each push ~3 * 3 * 2.4 = 21.6.
    v = drift(np.array([[[0.0, -0.1], [0.1, -0.1], [-0.1, -0.1]]]), np.zeros((1, 1, 2)))
    assert v[0, 0, 1] == pytest.approx(params.target_speed, rel=1e-12) and abs(v[0, 0, 0]) < params.target_speed


def test_step_is_deterministic_given_noise(params):
    herders = np.array([[[1.0, 2.0]]])
    targets = np.array([[[1.5, 2.0]]])
    commands = np.array([[[3.0, -4.0]]])
    noise = np.array([[[0.3, -1.2]]])
    h, t = dynamics.step(herders, targets, commands, no_obstacles(1), noise, params)
    dt = params.dt
    np.testing.assert_allclose(h, herders + commands * dt, atol=1e-15)
    # Repulsion 3 * (2.5 - 0.5) along +x = 6 (below v_T), plus the noise term.
    expected = targets + np.sqrt(2 * params.diffusion * dt) * noise + np.array([6.0, 0.0]) * dt
    np.testing.assert_allclose(t, expected, atol=1e-15)


def test_noise_increments_have_variance_2_D_dt(params):
    # Targets far from the herder and no obstacles: the one-step increment is pure noise,
    # drawn by BatchSim from each episode's generator (the production path).
    m, b = 50_000, 4
    rng = np.random.default_rng(11)
    scenarios = [Scenario(np.zeros((0, 2)), np.array([[1e4, 1e4]]), rng.uniform(-20, 20, (m, 2))) for _ in range(b)]
    sim = BatchSim(params, scenarios, [np.random.default_rng(100 + i) for i in range(b)], list(range(b)), max_steps=10)
    before = sim.targets.copy()
    sim.step(np.zeros((b, 1, 2)))
    inc = (sim.targets - before).reshape(-1, 2)
    n = inc.shape[0]  # 200 000 samples per axis
    expected = 2 * params.diffusion * params.dt
    # For n Gaussian samples the sample variance has relative std sqrt(2 / (n - 1)) ~ 0.32 %
    # (chi-square with n-1 dof); 5 sigma (1.6 %) fails by chance with probability ~6e-7.
    tol = 5 * np.sqrt(2.0 / (n - 1))
    var = inc.var(axis=0, ddof=1)
    np.testing.assert_allclose(var, expected, rtol=tol)
    # Mean zero: the std of the mean is sqrt(expected / n); again 5 sigma. Axes uncorrelated.
    assert np.abs(inc.mean(axis=0)).max() < 5 * np.sqrt(expected / n)
    assert abs(np.corrcoef(inc.T)[0, 1]) < 5 / np.sqrt(n)


def test_noise_is_not_saturated(params):
    # The saturation {.}_vT applies to the deterministic drift only (eq. 3): a huge noise sample
    # moves the target by sqrt(2 D dt) xi, however large.
    noise = np.array([[[1e3, -1e3]]])
    _, t = dynamics.step(
        np.array([[[50.0, 50.0]]]), np.zeros((1, 1, 2)), np.zeros((1, 1, 2)), no_obstacles(1), noise, params
    )
    np.testing.assert_allclose(t, np.sqrt(2 * params.diffusion * params.dt) * noise, rtol=1e-12)


def _spawn_near_boundary(rng, n, obstacles, params):
    """(B, n, 2) points within 0.3 of some obstacle's surface (some exactly on it)."""
    b, c = obstacles.centers.shape[:2]
    k = rng.integers(0, c, size=(b, n))
    centre = np.take_along_axis(obstacles.centers, k[..., None], axis=1)
    yaw = np.take_along_axis(obstacles.yaw, k, axis=1)
    local = rng.uniform(-1.0, 1.0, (b, n, 2)) * [0.5 * params.obstacle_length + 0.3, 0.5 * params.obstacle_width + 0.3]
    rot = np.stack(
        (
            np.cos(yaw) * local[..., 0] - np.sin(yaw) * local[..., 1],
            np.sin(yaw) * local[..., 0] + np.cos(yaw) * local[..., 1],
        ),
        -1,
    )
    points = centre + rot
    sd, grad = signed_distance(points, obstacles, params)
    idx = np.argmin(sd, axis=-1)[..., None]
    s = np.take_along_axis(sd, idx, axis=-1)
    g = np.take_along_axis(grad, idx[..., None], axis=-2)[..., 0, :]
    # Move onto the surface, then out by 0..0.3 (a tenth exactly on it).
    out = rng.uniform(0.0, 0.3, (b, n, 1)) * (rng.random((b, n, 1)) > 0.1)
    return points + (out - s) * g


@pytest.mark.parametrize("diffusion", [0.1, 10.0])
def test_agents_never_end_a_step_inside_an_obstacle(params, diffusion):
    # 64 seeded episodes, 3 obstacles each, half the agents spawned against an obstacle,
    # random herder commands (a third of them pushing straight into the nearest obstacle).
    # diffusion=10 makes noise steps ~0.45 a.u., far beyond what the repulsion cancels.
    p = params.replace(diffusion=diffusion)
    rng = np.random.default_rng(12)
    b, n, m, steps = 64, 6, 20, 150
    centers = np.stack([sample_layout(rng, 3, p) for _ in range(b)])
    obstacles = obstacles_facing_goal(centers)
    herders = np.concatenate(
        [_spawn_near_boundary(rng, n // 2, obstacles, p), rng.uniform(-25, 25, (b, n - n // 2, 2))], axis=1
    )
    targets = np.concatenate(
        [_spawn_near_boundary(rng, m // 2, obstacles, p), rng.uniform(-25, 25, (b, m - m // 2, 2))], axis=1
    )
    herders = project_outside(herders, obstacles, p)
    targets = project_outside(targets, obstacles, p)
    for _ in range(steps):
        commands = rng.uniform(-2 * p.herder_speed, 2 * p.herder_speed, (b, n, 2))
        sd, grad = signed_distance(herders, obstacles, p)
        nearest = np.take_along_axis(grad, np.argmin(sd, axis=-1)[..., None, None], axis=2)[:, :, 0]
        into = rng.random((b, n)) < 1 / 3
        commands[into] = -p.herder_speed * nearest[into]
        herders, targets = dynamics.step(herders, targets, commands, obstacles, rng.standard_normal((b, m, 2)), p)
        assert (signed_distance(herders, obstacles, p)[0] >= 0.0).all()
        assert (signed_distance(targets, obstacles, p)[0] >= 0.0).all()
        assert np.isfinite(herders).all() and np.isfinite(targets).all()


def test_batchsim_episodes_never_enter_obstacles(params):
    sim = BatchSim.sample(params, 4, 30, 4, seeds=range(16), max_steps=200)
    rng = np.random.default_rng(13)
    for _ in range(200):
        sim.step(rng.uniform(-params.herder_speed, params.herder_speed, (sim.size, 4, 2)))
        assert (signed_distance(sim.herders, sim.obstacles, params)[0] >= 0.0).all()
        assert (signed_distance(sim.targets, sim.obstacles, params)[0] >= 0.0).all()


# --- reproducibility: same seed, same trajectory; a batch equals its single runs -----------


def push_from_behind(obs: np.ndarray) -> np.ndarray:
    """A simple deterministic controller (K, 6) -> (K, 2): head for 1.5 a.u. behind T* as seen from the goal."""
    h, t = obs[:, :2], obs[:, 2:4]
    behind = t + 1.5 * t / np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-9)
    return dynamics.saturate(20.0 * (behind - h), 8.0)


def run_recorded(sim: BatchSim) -> tuple[list[np.ndarray], list[np.ndarray], list]:
    herders, targets = [sim.herders.copy()], [sim.targets.copy()]

    def record(s):
        herders.append(s.herders.copy())
        targets.append(s.targets.copy())

    summaries = run_batch(sim, push_from_behind, on_step=record)
    return herders, targets, summaries


def same_summary(a, b) -> bool:
    # repr keeps every float bit (and NaN == NaN).
    return repr(a.as_dict()) == repr(b.as_dict())


def test_same_seed_same_trajectory_bit_for_bit(params):
    runs = [run_recorded(BatchSim.sample(params, 3, 12, 2, seeds=[42], max_steps=120)) for _ in range(2)]
    (h0, t0, s0), (h1, t1, s1) = runs
    assert len(h0) == len(h1) == 121
    assert all(np.array_equal(a, b) for a, b in zip(h0, h1))
    assert all(np.array_equal(a, b) for a, b in zip(t0, t1))
    assert same_summary(s0[0], s1[0])
    # A different seed gives a different episode.
    h2, _, _ = run_recorded(BatchSim.sample(params, 3, 12, 2, seeds=[43], max_steps=5))
    assert not np.array_equal(h2[0], h0[0])


def _check_batch_equals_singles(make, seeds):
    batch_h, batch_t, batch_s = run_recorded(make(seeds))
    assert len(batch_s) == len(seeds)
    for b, seed in enumerate(seeds):
        h, t, s = run_recorded(make([seed]))
        # The single run stops when its episode ends; in the batch the episode is frozen from then on.
        for k in range(len(batch_h)):
            kk = min(k, len(h) - 1)
            assert np.array_equal(batch_h[k][b], h[kk][0]), (seed, k)
            assert np.array_equal(batch_t[k][b], t[kk][0]), (seed, k)
        assert same_summary(batch_s[b], s[0]), seed


def test_batch_equals_single_runs_multi_agent(params):
    _check_batch_equals_singles(
        lambda seeds: BatchSim.sample(params, 3, 10, 2, seeds=seeds, max_steps=80), [0, 1, 2, 3, 4, 5]
    )


def test_batch_equals_single_runs_1h1t(params, training):
    _check_batch_equals_singles(
        lambda seeds: BatchSim.sample_1h1t(params, training, seeds=seeds, max_steps=150),
        [10, 11, 12, 13, 14, 15, 16, 17],
    )


def test_batch_with_early_finishers_equals_single_runs(params):
    # Episodes of different lengths: one gathered at the start, one one noise kick from the goal,
    # the rest ordinary. Finished episodes freeze and stop drawing noise.
    def scenario(seed):
        rng = np.random.default_rng(seed)
        if seed == 100:
            return Scenario(np.array([[0.0, 12.0]]), np.array([[8.0, 0.0]]), np.array([[0.0, 0.0]])), rng
        if seed == 101:
            return Scenario(np.array([[0.0, 12.0]]), np.array([[8.0, 0.0]]), np.array([[5.02, 0.0]])), rng
        return sample_scenario(rng, 1, 1, 1, params), rng

    def make(seeds):
        pairs = [scenario(s) for s in seeds]
        return BatchSim(params, [p[0] for p in pairs], [p[1] for p in pairs], seeds, max_steps=200)

    sim = make([100, 101, 7, 8])
    assert sim.done.tolist() == [True, False, False, False]
    _check_batch_equals_singles(make, [100, 101, 7, 8])
    steps = [s.steps for s in run_recorded(make([100, 101, 7, 8]))[2]]
    assert steps[:2] == [0, 1] and max(steps) > 100
