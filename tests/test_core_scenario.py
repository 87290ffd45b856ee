"""Scenario sampling: layout spacing and orientation, goal clearance, infeasible requests, Omega_0, the cone."""

import numpy as np
import pytest

from shepherd_core.geometry import Obstacles, facing_yaw, signed_distance
from shepherd_core.scenario import (
    ScenarioError,
    check_scenario_args,
    cone_half_angle,
    in_cone,
    max_obstacles,
    sample_cone,
    sample_free,
    sample_layout,
    sample_scenario,
    sample_scenario_1h1t,
    uniform_disc,
)


def as_obstacles(centers: np.ndarray) -> Obstacles:
    return Obstacles(centers[None], facing_yaw(centers[None]))


@pytest.mark.parametrize("count", [1, 2, 3, 4])
def test_layouts_meet_spacing_orientation_and_goal_rules(params, count):
    for seed in range(40):
        centers = sample_layout(np.random.default_rng(seed), count, params)
        assert centers.shape == (count, 2)
        assert (np.hypot(centers[:, 0], centers[:, 1]) <= params.domain_radius).all()
        # Spacing rule (eq. 1): every pair of centres farther than sqrt((S+2d*)^2 + (L+2d*)^2).
        gaps = np.hypot(*(centers[:, None] - centers[None]).transpose(2, 0, 1))
        assert (gaps[~np.eye(count, dtype=bool)] > params.obstacle_spacing).all()
        # Orientation rule: the long side (yaw direction) is orthogonal to the centre -> goal line.
        obstacles = as_obstacles(centers)
        long_side = np.stack((np.cos(obstacles.yaw[0]), np.sin(obstacles.yaw[0])), -1)
        radial = centers / np.hypot(centers[:, 0], centers[:, 1])[:, None]
        np.testing.assert_allclose((long_side * radial).sum(-1), 0.0, atol=1e-12)
        # Never overlapping the goal: the goal centre is farther than rho_G from every boundary,
        # and no point of the goal disc is inside an obstacle.
        sd_origin, _ = signed_distance(np.zeros((1, 1, 2)), obstacles, params)
        assert (sd_origin > params.goal_radius).all()
        goal_pts = uniform_disc(np.random.default_rng(seed), 500, params.goal_radius)
        assert (signed_distance(goal_pts[None], obstacles, params)[0] > 0).all()


def test_spacing_value(params):
    # sqrt((1 + 6)^2 + (10 + 6)^2) with Table I values.
    assert params.obstacle_spacing == pytest.approx(np.hypot(7.0, 16.0))


def test_layout_is_reproducible(params):
    a = sample_layout(np.random.default_rng(5), 3, params)
    b = sample_layout(np.random.default_rng(5), 3, params)
    assert np.array_equal(a, b)


def test_infeasible_layout_raises_clear_error(params):
    with pytest.raises(ScenarioError) as info:
        sample_layout(np.random.default_rng(0), 20, params)
    message = str(info.value)
    assert "\n" not in message
    for part in ("C=20", "R=25", "cannot place"):
        assert part in message
    # Also through the full scenario sampler, and with a smaller budget.
    with pytest.raises(ScenarioError, match="C=20"):
        sample_scenario(np.random.default_rng(0), 10, 100, 20, params.replace(layout_max_tries=50))


def test_packing_bound_is_sound_and_refuses_impossible_counts(params):
    most = max_obstacles(params)
    assert most == 12  # R = 25, spacing 17.46: Groemer's bound 2A/(sqrt3 d^2) + P/(2d) + 1 = 12.9
    rng = np.random.default_rng(0)
    assert len(sample_layout(rng, 5, params)) == 5  # below the bound the sampler succeeds
    # A denser rule (smaller d_o*) admits more obstacles.
    assert max_obstacles(params.replace(obstacle_activation=1.0)) > most
    check_scenario_args(10, 100, most, params, seed=0, episodes=1)  # allowed up front
    with pytest.raises(ScenarioError) as info:
        check_scenario_args(10, 100, 50, params)
    message = str(info.value)
    assert "\n" not in message and "C=50" in message and f"at most {most}" in message


@pytest.mark.parametrize(
    "args, part",
    [
        ((0, 100, 3, 0, 1), "herders N must be >= 1, got 0"),
        ((10, 0, 3, 0, 1), "targets M must be >= 1, got 0"),
        ((10, 100, -1, 0, 1), "obstacles C must be >= 0"),
        ((10, 100, 3, -1, 1), "seed must be >= 0, got -1"),
        ((10, 100, 3, 0, 0), "episodes must be >= 1, got 0"),
    ],
)
def test_check_scenario_args_names_the_bad_value(params, args, part):
    n, m, c, seed, episodes = args
    with pytest.raises(ScenarioError, match=part):
        check_scenario_args(n, m, c, params, seed=seed, episodes=episodes)


def test_sample_free_is_in_omega0(params):
    rng = np.random.default_rng(21)
    centers = sample_layout(rng, 4, params)
    obstacles = as_obstacles(centers)
    points = sample_free(rng, 3000, obstacles, params)
    assert points.shape == (3000, 2)
    assert (np.hypot(points[:, 0], points[:, 1]) <= params.domain_radius).all()
    assert (signed_distance(points[None], obstacles, params)[0] > 0).all()
    # Roughly uniform: the goal disc holds about (rho_G / R)^2 = 4 % of the points.
    in_goal = (np.hypot(points[:, 0], points[:, 1]) <= params.goal_radius).mean()
    assert 0.02 < in_goal < 0.07
    away = sample_free(rng, 1000, obstacles, params, outside_goal=True)
    assert (np.hypot(away[:, 0], away[:, 1]) > params.goal_radius).all()
    # No obstacles at all: plain disc.
    plain = sample_free(rng, 500, Obstacles(np.zeros((1, 0, 2)), np.zeros((1, 0))), params)
    assert (np.hypot(plain[:, 0], plain[:, 1]) <= params.domain_radius).all()


def test_cone_sampling_puts_points_in_the_cone(params, training):
    for seed in range(20):
        rng = np.random.default_rng(seed)
        centers = sample_layout(rng, 1, params)
        if np.hypot(*centers[0]) > params.domain_radius - 1.0:
            continue
        obstacles = as_obstacles(centers)
        points = sample_cone(rng, 200, obstacles, params, training.cone_scale)
        assert in_cone(points, centers[0], params, training.cone_scale).all()
        # Independently: farther from the goal than the centre, within R, inside the shadow angle.
        dist = np.hypot(points[:, 0], points[:, 1])
        c_dist = np.hypot(*centers[0])
        angle = np.abs(np.angle((points[:, 0] + 1j * points[:, 1]) / (centers[0, 0] + 1j * centers[0, 1])))
        half = training.cone_scale * np.arctan2(0.5 * params.obstacle_length, c_dist)
        assert cone_half_angle(centers[0], params, training.cone_scale) == pytest.approx(half)
        assert (dist > c_dist).all() and (dist <= params.domain_radius).all()
        assert (angle <= half + 1e-12).all()
        assert (signed_distance(points[None], obstacles, params)[0] > 0).all()


def test_in_cone_hand_points(params, training):
    center = np.array([10.0, 0.0])  # half-angle atan(5 / 10) ~ 26.6 deg
    points = np.array([[15.0, 0.0], [15.0, 7.0], [15.0, 8.0], [5.0, 0.0], [-15.0, 0.0], [26.0, 0.0]])
    assert in_cone(points, center, params, training.cone_scale).tolist() == [True, True, False, False, False, False]


def test_1h1t_curriculum(params, training):
    for seed in range(30):
        scenario, used = sample_scenario_1h1t(np.random.default_rng(seed), params, training, p_obs=1.0)
        assert used
        assert scenario.obstacle_centers.shape == (1, 2)
        assert in_cone(scenario.targets, scenario.obstacle_centers[0], params, training.cone_scale).all()
        scenario, used = sample_scenario_1h1t(np.random.default_rng(seed), params, training, p_obs=0.0)
        assert not used
        t, h = scenario.targets, scenario.herders
        assert not in_cone(t, scenario.obstacle_centers[0], params, training.cone_scale).any()
        assert not in_cone(h, scenario.obstacle_centers[0], params, training.cone_scale).any()
        assert np.hypot(*t[0]) > params.goal_radius
        for pts in (t, h):
            assert (signed_distance(pts[None], scenario.obstacles, params)[0] > 0).all()
            assert np.hypot(*pts[0]) <= params.domain_radius
    # With the default p_obs = 0.5 both kinds occur.
    kinds = [sample_scenario_1h1t(np.random.default_rng(s), params, training)[1] for s in range(40)]
    assert 5 < sum(kinds) < 35


def test_1h1t_redraws_a_layout_whose_cone_cannot_be_sampled(params, training, monkeypatch):
    from shepherd_core import scenario as scenario_mod

    real, calls = scenario_mod.sample_cone, []

    def cone_once_empty(rng, n, obstacles, *args):
        calls.append(obstacles.centers[0, 0].copy())
        if len(calls) == 1:  # what the rejection sampler raised in training at 1.87e7 steps
            raise scenario_mod.ScenarioError("cannot sample 1 points in the cone Omega_0*")
        return real(rng, n, obstacles, *args)

    monkeypatch.setattr(scenario_mod, "sample_cone", cone_once_empty)
    scenario, used = sample_scenario_1h1t(np.random.default_rng(0), params, training, p_obs=1.0)
    assert used and len(calls) == 2 and not np.array_equal(calls[0], calls[1])  # another layout
    np.testing.assert_array_equal(scenario.obstacle_centers[0], calls[1])
    assert in_cone(scenario.targets, scenario.obstacle_centers[0], params, training.cone_scale).all()


def test_multi_agent_scenario_shapes_and_placement(params):
    scenario = sample_scenario(np.random.default_rng(2), 10, 100, 3, params)
    assert scenario.herders.shape == (10, 2) and scenario.targets.shape == (100, 2)
    assert scenario.obstacle_centers.shape == (3, 2)
    for pts in (scenario.herders, scenario.targets):
        assert (signed_distance(pts[None], scenario.obstacles, params)[0] > 0).all()
        assert (np.hypot(pts[:, 0], pts[:, 1]) <= params.domain_radius).all()
