"""Rounded-rectangle obstacles: signed distance, its gradient, and the repulsive force.

Shapes: a batch of ``B`` episodes, each with ``C`` obstacles and ``P`` query points.
Obstacle ``k`` of episode ``b`` is a rectangle of length ``L`` (local x) and width ``S``
(local y) with corners rounded to radius ``r``, centred at ``centers[b, k]`` and rotated by
``yaw[b, k]`` (rad, angle of the long side). The signed distance is negative inside.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shepherd_core.params import Params


@dataclass(frozen=True)
class Obstacles:
    """Obstacle set of a batch of episodes.

    centers: (B, C, 2) a.u.; yaw: (B, C) rad, orientation of the long side.
    """

    centers: np.ndarray
    yaw: np.ndarray

    @property
    def count(self) -> int:
        return self.centers.shape[1]

    def take(self, episodes: np.ndarray) -> "Obstacles":
        """The obstacles of the episodes with indices ``episodes`` (K,), as a batch of K."""
        return Obstacles(self.centers[episodes], self.yaw[episodes])


def norm(v: np.ndarray) -> np.ndarray:
    """Euclidean norm over the last axis of (..., 2) vectors (several times faster than np.hypot)."""
    x, y = v[..., 0], v[..., 1]
    return np.sqrt(x * x + y * y)


def facing_yaw(centers: np.ndarray) -> np.ndarray:
    """Yaw that puts the long side orthogonal to the line from each centre to the goal (origin).

    centers: (..., 2) -> (...,) rad.
    """
    return np.arctan2(centers[..., 1], centers[..., 0]) + 0.5 * np.pi


def obstacles_facing_goal(centers: np.ndarray) -> Obstacles:
    """Obstacles at ``centers`` (B, C, 2), oriented by the paper's rule."""
    centers = np.asarray(centers, dtype=float)
    return Obstacles(centers, facing_yaw(centers))


def obstacle_outline(centers: np.ndarray, yaw: np.ndarray | float, params: Params, points_per_corner: int = 12) -> np.ndarray:
    """Closed outline of each obstacle: the boundary ``signed_distance`` = 0, in a.u.

    centers: (..., 2); yaw: (...) rad (angle of the long side, broadcast against the centres).
    Returns (..., K, 2) with K = 4 * points_per_corner + 1, counter-clockwise, the first point
    repeated last; e.g. one obstacle (2,), () -> (K, 2), an episode (C, 2), (C,) -> (C, K, 2).
    """
    r = params.corner_radius
    hx, hy = 0.5 * params.obstacle_length - r, 0.5 * params.obstacle_width - r
    arcs = []
    for (cx, cy), start in (((hx, hy), 0.0), ((-hx, hy), 0.5 * np.pi), ((-hx, -hy), np.pi), ((hx, -hy), 1.5 * np.pi)):
        a = np.linspace(start, start + 0.5 * np.pi, points_per_corner)
        arcs.append(np.stack((cx + r * np.cos(a), cy + r * np.sin(a)), axis=-1))
    local = np.concatenate(arcs + [arcs[0][:1]])  # (K, 2)
    centers = np.asarray(centers, dtype=float)
    yaw = np.asarray(yaw, dtype=float)[..., None]  # (..., 1)
    c, s = np.cos(yaw), np.sin(yaw)
    x = c * local[:, 0] - s * local[:, 1]  # (..., K)
    y = s * local[:, 0] + c * local[:, 1]
    return np.stack((x, y), axis=-1) + centers[..., None, :]


def _local(points: np.ndarray, obstacles: Obstacles, params: Params):
    """Points in every obstacle's frame, and their offsets from the shrunk inner rectangle."""
    half_l = 0.5 * params.obstacle_length - params.corner_radius
    half_s = 0.5 * params.obstacle_width - params.corner_radius
    cos = np.cos(obstacles.yaw)[:, None, :]  # (B, 1, C)
    sin = np.sin(obstacles.yaw)[:, None, :]
    rel = points[:, :, None, :] - obstacles.centers[:, None, :, :]  # (B, P, C, 2)
    lx = cos * rel[..., 0] + sin * rel[..., 1]
    ly = -sin * rel[..., 0] + cos * rel[..., 1]
    qx = np.abs(lx) - half_l
    qy = np.abs(ly) - half_s
    return cos, sin, lx, ly, qx, qy


def _distance(qx: np.ndarray, qy: np.ndarray, r: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    ox = np.maximum(qx, 0.0)
    oy = np.maximum(qy, 0.0)
    outer = np.sqrt(ox * ox + oy * oy)
    return outer + np.minimum(np.maximum(qx, qy), 0.0) - r, ox, oy, outer


def surface_distance(points: np.ndarray, obstacles: Obstacles, params: Params) -> np.ndarray:
    """Signed distance (B, P, C) from points (B, P, 2) to every obstacle's boundary, a.u. (negative inside)."""
    _, _, _, _, qx, qy = _local(points, obstacles, params)
    return _distance(qx, qy, params.corner_radius)[0]


def signed_distance(points: np.ndarray, obstacles: Obstacles, params: Params) -> tuple[np.ndarray, np.ndarray]:
    """Signed distance from points to every obstacle's boundary, and its gradient.

    points: (B, P, 2). Returns ``sd`` (B, P, C) in a.u. (negative inside) and ``grad``
    (B, P, C, 2), the unit outward direction of steepest increase of ``sd``.
    """
    cos, sin, lx, ly, qx, qy = _local(points, obstacles, params)
    sd, ox, oy, outer = _distance(qx, qy, params.corner_radius)
    sx = np.where(lx >= 0.0, 1.0, -1.0)
    sy = np.where(ly >= 0.0, 1.0, -1.0)
    outside_core = outer > 0.0
    safe = np.where(outside_core, outer, 1.0)
    # Outside the inner (shrunk) rectangle the gradient points along the clipped offset;
    # inside it, toward the nearer pair of sides.
    x_side = qx >= qy
    gx_local = np.where(outside_core, ox / safe, np.where(x_side, 1.0, 0.0)) * sx
    gy_local = np.where(outside_core, oy / safe, np.where(x_side, 0.0, 1.0)) * sy
    grad = np.stack((cos * gx_local - sin * gy_local, sin * gx_local + cos * gy_local), axis=-1)
    return sd, grad


def obstacle_force(points: np.ndarray, obstacles: Obstacles, params: Params) -> np.ndarray:
    """Repulsive force F_o = -sum_k grad U_k at each point (eq. 5), (B, P, 2).

    U_k = 0.5 k_o (1/s - 1/d*)^2 for s <= d*, else 0, with s the distance to obstacle k's
    boundary. Distances below ``min_surface_distance`` (including points inside, s < 0) are
    clamped there, so the force stays finite and always points out of the obstacle.
    """
    if obstacles.count == 0:
        return np.zeros_like(points)
    sd, grad = signed_distance(points, obstacles, params)
    d_star = params.obstacle_activation
    s = np.maximum(sd, params.min_surface_distance)
    magnitude = np.where(sd <= d_star, params.obstacle_gain * (1.0 / s - 1.0 / d_star) / s**2, 0.0)
    return (magnitude[..., None] * grad).sum(axis=2)


def project_outside(points: np.ndarray, obstacles: Obstacles, params: Params) -> np.ndarray:
    """Move any point inside an obstacle onto its boundary along the signed-distance gradient.

    points: (B, P, 2) -> (B, P, 2). Points outside every obstacle are returned unchanged.
    """
    if obstacles.count == 0:
        return points
    if not (surface_distance(points, obstacles, params) < 0.0).any():
        return points
    sd, grad = signed_distance(points, obstacles, params)
    inside = sd < 0.0
    # The small extra margin keeps the projected point strictly outside after rounding.
    push = np.where(inside, -sd + 1e-9, 0.0)[..., None] * grad
    return points + push.sum(axis=2)


def closest_obstacle(points: np.ndarray, obstacles: Obstacles, params: Params, rng: np.random.Generator | None = None) -> np.ndarray:
    """Index (B, P) of the obstacle whose boundary is nearest to each point.

    Exact ties are broken uniformly at random with ``rng`` (first index if ``rng`` is None).
    """
    sd = surface_distance(points, obstacles, params)
    best = np.argmin(sd, axis=-1)
    if rng is not None and obstacles.count > 1:
        ties = sd == sd.min(axis=-1, keepdims=True)
        tied = ties.sum(axis=-1) > 1
        if tied.any():
            for b, p in zip(*np.nonzero(tied)):
                best[b, p] = rng.choice(np.flatnonzero(ties[b, p]))
    return best
