"""Rounded-rectangle geometry: signed distance, gradient, repulsive force, projection, closest obstacle.

Hand-computed points use the default parameters: L = 10, S = 1, corner radius r = 0.25,
d_o* = 3, k_o = 3. For an obstacle at the origin with yaw 0 the flat sides are x = +-5,
y = +-0.5 and the upper-right corner arc is centred at (4.75, 0.25).
"""

import numpy as np
import pytest

from shepherd_core.geometry import (
    Obstacles,
    closest_obstacle,
    facing_yaw,
    obstacle_force,
    obstacle_outline,
    obstacles_facing_goal,
    project_outside,
    signed_distance,
)
from shepherd_core.params import load_params


@pytest.fixture(scope="module")
def params():
    return load_params()


def one_obstacle(center=(0.0, 0.0), yaw=0.0) -> Obstacles:
    return Obstacles(np.array([[center]], dtype=float), np.array([[yaw]], dtype=float))


def sd_grad(points, obstacles, params):
    sd, grad = signed_distance(np.asarray(points, dtype=float)[None], obstacles, params)
    return sd[0, :, 0], grad[0, :, 0]


# (point, expected signed distance, expected gradient) for the axis-aligned obstacle at the origin.
HAND_POINTS = [
    ((0.0, 2.0), 1.5, (0.0, 1.0)),  # above the long side
    ((1.0, -3.5), 3.0, (0.0, -1.0)),  # below the long side
    ((7.0, 0.0), 2.0, (1.0, 0.0)),  # beyond the short side
    ((-5.5, 0.1), 0.5, (-1.0, 0.0)),  # beyond the other short side
    ((4.75 + 0.6, 0.25 + 0.8), 0.75, (0.6, 0.8)),  # rounded corner: 1.0 from the arc centre
    ((-4.75 - 0.3, -0.25 - 0.4), 0.25, (-0.6, -0.8)),  # opposite corner: 0.5 from the arc centre
    ((4.75 + 0.25 / np.sqrt(2), 0.25 + 0.25 / np.sqrt(2)), 0.0, (1 / np.sqrt(2), 1 / np.sqrt(2))),  # on the arc
    ((0.0, 0.0), -0.5, (0.0, 1.0)),  # centre: nearest sides are the long ones
    ((3.0, 0.2), -0.3, (0.0, 1.0)),  # inside, near the upper side
    ((-2.0, -0.4), -0.1, (0.0, -1.0)),  # inside, near the lower side
    ((4.9, 0.0), -0.1, (1.0, 0.0)),  # inside, near the short side
    ((4.75 + 0.1 * 0.6, 0.25 + 0.1 * 0.8), -0.15, (0.6, 0.8)),  # inside the rounded corner
]


@pytest.mark.parametrize("point, expected_sd, expected_grad", HAND_POINTS)
def test_signed_distance_hand_points(params, point, expected_sd, expected_grad):
    sd, grad = sd_grad([point], one_obstacle(), params)
    assert sd[0] == pytest.approx(expected_sd, abs=1e-12)
    np.testing.assert_allclose(grad[0], expected_grad, atol=1e-12)


def test_signed_distance_rotated_and_translated(params):
    center = np.array([3.0, 4.0])
    # Rotating the obstacle and the hand points together must not change sd; grad rotates.
    for yaw in (0.3, np.pi / 2, -2.0, np.pi):
        rot = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
        points = np.array([p for p, _, _ in HAND_POINTS]) @ rot.T + center
        sd, grad = sd_grad(points, one_obstacle(center, yaw), params)
        np.testing.assert_allclose(sd, [s for _, s, _ in HAND_POINTS], atol=1e-12)
        np.testing.assert_allclose(grad, np.array([g for _, _, g in HAND_POINTS]) @ rot.T, atol=1e-12)


def test_facing_yaw_puts_long_side_orthogonal_to_goal_line(params):
    # Obstacle at (0, 10): long side horizontal, so (0, 10 - 0.5 - 1) is 1 from its near face.
    obstacles = obstacles_facing_goal(np.array([[[0.0, 10.0]]]))
    sd, grad = sd_grad([(0.0, 8.5), (6.0, 10.0)], obstacles, params)
    np.testing.assert_allclose(sd, [1.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(grad, [(0.0, -1.0), (1.0, 0.0)], atol=1e-12)


def test_gradient_matches_finite_differences(params):
    rng = np.random.default_rng(3)
    obstacles = Obstacles(np.array([[[2.0, -1.0], [-12.0, 9.0]]]), np.array([[0.7, -1.9]]))
    points = rng.uniform(-20.0, 20.0, size=(1, 4000, 2))
    sd, grad = signed_distance(points, obstacles, params)
    # Inside, sd has a kink on the medial axis (equidistant from two sides): skip points near it.
    half = np.array([0.5 * params.obstacle_length, 0.5 * params.obstacle_width]) - params.corner_radius
    cos, sin = np.cos(obstacles.yaw)[:, None, :], np.sin(obstacles.yaw)[:, None, :]
    rel = points[:, :, None, :] - obstacles.centers[:, None, :, :]
    q = (
        np.stack((np.abs(cos * rel[..., 0] + sin * rel[..., 1]), np.abs(-sin * rel[..., 0] + cos * rel[..., 1])), -1)
        - half
    )
    smooth = (sd > 1e-3) | (np.abs(q[..., 0] - q[..., 1]) > 1e-3)
    h = 1e-6
    fd = np.empty_like(grad)
    for axis in range(2):
        e = np.zeros(2)
        e[axis] = h
        fd[..., axis] = (
            signed_distance(points + e, obstacles, params)[0] - signed_distance(points - e, obstacles, params)[0]
        ) / (2 * h)
    assert smooth.mean() > 0.99
    np.testing.assert_allclose(grad[smooth], fd[smooth], atol=1e-6)
    # Points inside are rare in this box; check a dense set of interior points too.
    inner = rng.uniform([-4.9, -0.45], [4.9, 0.45], size=(1, 2000, 2))
    ob0 = one_obstacle()
    sd_in, grad_in = signed_distance(inner, ob0, params)
    qi = np.abs(inner[..., None, :]) - half
    keep = np.abs(qi[..., 0] - qi[..., 1]) > 1e-3
    fd_in = np.stack(
        [
            (signed_distance(inner + e, ob0, params)[0] - signed_distance(inner - e, ob0, params)[0]) / (2 * h)
            for e in (np.array([h, 0]), np.array([0, h]))
        ],
        -1,
    )
    assert (sd_in < 0).all()
    np.testing.assert_allclose(grad_in[keep], fd_in[keep], atol=1e-6)


def test_gradient_is_unit_everywhere(params):
    rng = np.random.default_rng(4)
    points = rng.uniform(-8.0, 8.0, size=(1, 5000, 2))
    _, grad = signed_distance(points, one_obstacle((0.5, 0.5), 1.1), params)
    np.testing.assert_allclose(np.linalg.norm(grad, axis=-1), 1.0, atol=1e-12)


def potential(points, obstacles, params):
    """U = sum_k 0.5 k_o (1/s - 1/d*)^2 for s <= d* (eq. 4), evaluated independently of the core's force."""
    sd, _ = signed_distance(points, obstacles, params)
    d_star = params.obstacle_activation
    u = 0.5 * params.obstacle_gain * (1.0 / sd - 1.0 / d_star) ** 2
    return np.where(sd <= d_star, u, 0.0).sum(axis=-1)


def test_force_is_minus_gradient_of_potential(params):
    rng = np.random.default_rng(5)
    obstacles = one_obstacle((1.0, 2.0), 0.4)
    # Points with 0.2 < s < 2.9 (the clamp at min_surface_distance is not involved).
    points = rng.uniform(-8.0, 10.0, size=(1, 20000, 2))
    sd, _ = signed_distance(points, obstacles, params)
    points = points[:, (sd[0, :, 0] > 0.2) & (sd[0, :, 0] < 2.9)][:, :500]
    force = obstacle_force(points, obstacles, params)
    h = 1e-6
    fd = np.stack(
        [
            -(potential(points + e, obstacles, params) - potential(points - e, obstacles, params)) / (2 * h)
            for e in (np.array([h, 0]), np.array([0, h]))
        ],
        -1,
    )
    assert points.shape[1] == 500
    np.testing.assert_allclose(force, fd, rtol=1e-5, atol=1e-6)


def test_force_hand_value(params):
    # At s = 1 above the long side: |F| = k_o (1/s - 1/d*) / s^2 = 3 (1 - 1/3) = 2, along +y.
    force = obstacle_force(np.array([[[0.0, 1.5]]]), one_obstacle(), params)
    np.testing.assert_allclose(force[0, 0], [0.0, 2.0], atol=1e-12)


def test_force_zero_beyond_activation_distance(params):
    rng = np.random.default_rng(6)
    obstacles = Obstacles(np.array([[[0.0, 0.0], [20.0, 5.0]]]), np.array([[0.0, 1.0]]))
    points = rng.uniform(-30.0, 30.0, size=(1, 20000, 2))
    sd, _ = signed_distance(points, obstacles, params)
    far = (sd[0] > params.obstacle_activation).all(axis=-1)
    force = obstacle_force(points, obstacles, params)
    assert far.sum() > 1000 and (~far).sum() > 1000
    assert (force[0, far] == 0.0).all()
    near = (sd[0] < params.obstacle_activation).any(axis=-1)
    assert (np.linalg.norm(force[0, near], axis=-1) > 0.0).all()
    # Continuous at d*: the potential and its force vanish there.
    just_inside = obstacle_force(np.array([[[0.0, 0.5 + params.obstacle_activation - 1e-9]]]), obstacles, params)
    assert np.linalg.norm(just_inside) < 1e-8


def test_force_points_away_and_is_finite_inside(params):
    rng = np.random.default_rng(7)
    obstacles = one_obstacle((-2.0, 3.0), 2.5)
    points = rng.uniform(-10.0, 6.0, size=(1, 20000, 2)) + np.array([0.0, 3.0])
    sd, grad = signed_distance(points, obstacles, params)
    near = sd[0, :, 0] < params.obstacle_activation
    inside = sd[0, :, 0] < 0.0
    force = obstacle_force(points, obstacles, params)
    assert inside.sum() > 100 and near.sum() > 1000
    assert np.isfinite(force).all()
    # Away from the obstacle: along the outward gradient of sd, inside and out.
    dots = (force[0] * grad[0, :, 0]).sum(axis=-1)
    assert (dots[near] > 0.0).all()
    # Bounded by the value at the clamp distance.
    s = params.min_surface_distance
    bound = params.obstacle_gain * (1.0 / s - 1.0 / params.obstacle_activation) / s**2
    assert np.linalg.norm(force, axis=-1).max() <= bound * (1 + 1e-12)


def test_no_obstacles_gives_zero_force(params):
    empty = Obstacles(np.zeros((2, 0, 2)), np.zeros((2, 0)))
    points = np.ones((2, 3, 2))
    assert (obstacle_force(points, empty, params) == 0.0).all()
    np.testing.assert_array_equal(project_outside(points, empty, params), points)


def test_project_outside_moves_inside_points_onto_boundary_only(params):
    rng = np.random.default_rng(8)
    obstacles = Obstacles(np.array([[[0.0, 0.0], [-15.0, 10.0]]]), np.array([[0.2, -0.8]]))
    points = np.concatenate(
        [rng.uniform(-5.5, 5.5, (1, 3000, 2)) * [1.0, 0.2], rng.uniform(-20, 20, (1, 3000, 2))], axis=1
    )
    sd_before, _ = signed_distance(points, obstacles, params)
    projected = project_outside(points, obstacles, params)
    sd_after, _ = signed_distance(projected, obstacles, params)
    inside = (sd_before[0] < 0).any(axis=-1)
    assert inside.sum() > 500
    assert (sd_after >= 0.0).all()
    # Inside points land on the surface; outside points are untouched.
    np.testing.assert_allclose(sd_after[0, inside].min(axis=-1), 0.0, atol=1e-8)
    assert np.array_equal(projected[0, ~inside], points[0, ~inside])


def test_closest_obstacle_and_random_tie_break(params):
    obstacles = Obstacles(np.array([[[0.0, 5.0], [0.0, -5.0], [0.0, 30.0]]]), np.zeros((1, 3)))
    points = np.array([[[0.0, 0.0], [1.0, 4.0], [2.0, -9.0], [0.0, 20.0]]])
    assert closest_obstacle(points, obstacles, params).tolist() == [[0, 0, 1, 2]]
    # The origin is exactly equidistant from obstacles 0 and 1: the rng picks either, never 2.
    rng = np.random.default_rng(9)
    picks = {int(closest_obstacle(points, obstacles, params, rng)[0, 0]) for _ in range(50)}
    assert picks == {0, 1}
    # The choice is reproducible from the generator's seed.
    a = [closest_obstacle(points, obstacles, params, np.random.default_rng(1))[0, 0] for _ in range(5)]
    assert len(set(a)) == 1


def test_signed_distance_batched_over_episodes(params):
    rng = np.random.default_rng(10)
    centers = rng.uniform(-20, 20, (4, 3, 2))
    obstacles = Obstacles(centers, facing_yaw(centers))
    points = rng.uniform(-25, 25, (4, 7, 2))
    sd, grad = signed_distance(points, obstacles, params)
    assert sd.shape == (4, 7, 3) and grad.shape == (4, 7, 3, 2)
    for b in range(4):
        sd_b, grad_b = signed_distance(points[b : b + 1], obstacles.take([b]), params)
        assert np.array_equal(sd_b[0], sd[b]) and np.array_equal(grad_b[0], grad[b])


def test_obstacle_outline_lies_on_the_rounded_boundary(params):
    center = np.array([[-7.0, 12.0]])
    obstacles = obstacles_facing_goal(center[None])
    outline = obstacle_outline(center[0], obstacles.yaw[0, 0], params)
    assert outline.shape == (4 * 12 + 1, 2)
    sd, _ = signed_distance(outline[None], obstacles, params)
    assert np.abs(sd).max() < 1e-9
    assert np.array_equal(outline[0], outline[-1])  # closed


def test_obstacle_outline_batched_equals_one_by_one(params):
    centers = np.array([[3.0, -9.0], [-11.0, 4.0], [0.5, 15.0]])
    yaw = facing_yaw(centers)
    batch = obstacle_outline(centers, yaw, params, points_per_corner=6)
    assert batch.shape == (3, 4 * 6 + 1, 2)
    for k in range(3):
        assert np.array_equal(batch[k], obstacle_outline(centers[k], yaw[k], params, points_per_corner=6))
    sd, _ = signed_distance(batch.reshape(1, -1, 2), obstacles_facing_goal(centers[None]), params)
    per_own = sd[0].reshape(3, -1, 3)[np.arange(3), :, np.arange(3)]  # each outline against its own obstacle
    assert np.abs(per_own).max() < 1e-9
