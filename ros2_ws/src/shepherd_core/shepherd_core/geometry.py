"""Rounded-rectangle obstacles: signed distance, its gradient, and the repulsive force.

Shapes: a batch of ``B`` episodes, each with ``C`` obstacles and ``P`` query points.
Obstacle ``k`` of episode ``b`` is a rectangle of length ``L`` (local x) and width ``S``
(local y) with corners rounded to radius ``r``, centred at ``centers[b, k]`` and rotated by
``yaw[b, k]`` (rad, angle of the long side). The signed distance is negative inside.
The computations are the compiled kernels of :mod:`shepherd_core.kernels`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from shepherd_core import kernels
from shepherd_core import portable_math as pm
from shepherd_core.kernels.records import force_of, shape_of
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

    @cached_property
    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """What the kernels take: centers (B, C, 2) float64 C-contiguous, cos and sin of the yaw (B, C).

        cos/sin from :mod:`shepherd_core.portable_math` (glibc's on every CPU), computed once per
        obstacle set: the kernels never evaluate trigonometric functions (see shepherd_core.kernels)."""
        yaw = np.ascontiguousarray(self.yaw, dtype=float)
        return np.ascontiguousarray(self.centers, dtype=float), pm.cos(yaw), pm.sin(yaw)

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
    return pm.arctan2(centers[..., 1], centers[..., 0]) + 0.5 * np.pi


def obstacles_facing_goal(centers: np.ndarray) -> Obstacles:
    """Obstacles at ``centers`` (B, C, 2), oriented by the paper's rule."""
    centers = np.asarray(centers, dtype=float)
    return Obstacles(centers, facing_yaw(centers))


def obstacle_outline(
    centers: np.ndarray, yaw: np.ndarray | float, params: Params, points_per_corner: int = 12
) -> np.ndarray:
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
        arcs.append(np.stack((cx + r * pm.cos(a), cy + r * pm.sin(a)), axis=-1))
    local = np.concatenate(arcs + [arcs[0][:1]])  # (K, 2)
    centers = np.asarray(centers, dtype=float)
    yaw = np.asarray(yaw, dtype=float)[..., None]  # (..., 1)
    c, s = pm.cos(yaw), pm.sin(yaw)
    x = c * local[:, 0] - s * local[:, 1]  # (..., K)
    y = s * local[:, 0] + c * local[:, 1]
    return np.stack((x, y), axis=-1) + centers[..., None, :]


def as_points(points: np.ndarray) -> np.ndarray:
    """(B, P, 2) float64 C-contiguous (a copy only where needed)."""
    return np.ascontiguousarray(points, dtype=float)


def surface_distance(points: np.ndarray, obstacles: Obstacles, params: Params) -> np.ndarray:
    """Signed distance (B, P, C) from points (B, P, 2) to every obstacle's boundary, a.u. (negative inside)."""
    return kernels.surface_distance(as_points(points), *obstacles.arrays, shape_of(params))


def signed_distance(points: np.ndarray, obstacles: Obstacles, params: Params) -> tuple[np.ndarray, np.ndarray]:
    """Signed distance from points to every obstacle's boundary, and its gradient.

    points: (B, P, 2). Returns ``sd`` (B, P, C) in a.u. (negative inside) and ``grad``
    (B, P, C, 2), the unit outward direction of steepest increase of ``sd``. Outside the
    inner (shrunk) rectangle the gradient points along the clipped offset; inside it, toward
    the nearer pair of sides.
    """
    return kernels.signed_distance(as_points(points), *obstacles.arrays, shape_of(params))


def obstacle_force(points: np.ndarray, obstacles: Obstacles, params: Params) -> np.ndarray:
    """Repulsive force F_o = -sum_k grad U_k at each point (eq. 5), (B, P, 2).

    U_k = 0.5 k_o (1/s - 1/d*)^2 for s <= d*, else 0, with s the distance to obstacle k's
    boundary. Distances below ``min_surface_distance`` (including points inside, s < 0) are
    clamped there, so the force stays finite and always points out of the obstacle.
    """
    return kernels.obstacle_force(as_points(points), *obstacles.arrays, shape_of(params), force_of(params))


def project_outside(points: np.ndarray, obstacles: Obstacles, params: Params) -> np.ndarray:
    """Move any point inside an obstacle onto its boundary along the signed-distance gradient
    (plus 1e-9 a.u., strictly outside after rounding).

    points: (B, P, 2) -> new (B, P, 2). Points outside every obstacle keep their coordinates.
    """
    return kernels.project_outside(as_points(points), *obstacles.arrays, shape_of(params))


def break_ties(
    best: np.ndarray,
    ntied: np.ndarray,
    points: np.ndarray,
    obstacles: Obstacles,
    params: Params,
    rng: np.random.Generator | None,
) -> np.ndarray:
    """Resolve exact closest-obstacle ties in ``best`` (B, P) in place: for every (b, p) with
    ``ntied`` > 1, row-major, ``rng.choice`` among the tied obstacle indices. No draw without ties."""
    tied = ntied > 1
    if rng is None or not tied.any():
        return best
    sd = surface_distance(points, obstacles, params)
    ties = sd == sd.min(axis=-1, keepdims=True)
    for b, p in zip(*np.nonzero(tied)):
        best[b, p] = rng.choice(np.flatnonzero(ties[b, p]))
    return best


def closest_obstacle(
    points: np.ndarray, obstacles: Obstacles, params: Params, rng: np.random.Generator | None = None
) -> np.ndarray:
    """Index (B, P) of the obstacle whose boundary is nearest to each point.

    Exact ties are broken uniformly at random with ``rng`` (first index if ``rng`` is None).
    """
    points = as_points(points)
    best, ntied = kernels.closest_obstacle(points, *obstacles.arrays, shape_of(params))
    return break_ties(best, ntied, points, obstacles, params, rng)
