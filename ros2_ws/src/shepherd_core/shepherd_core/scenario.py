"""Scenario sampling: obstacle layouts, initial positions in Omega_0, the curriculum cone.

All samplers take a ``numpy.random.Generator`` and work on one episode; positions are
(K, 2) arrays in a.u., goal at the origin.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shepherd_core import portable_math as pm
from shepherd_core.geometry import Obstacles, facing_yaw, signed_distance
from shepherd_core.params import Params, TrainingConfig


class ScenarioError(ValueError):
    """A requested scenario cannot be sampled; the message names the infeasible parameters."""


def max_obstacles(params: Params) -> int:
    """Upper bound on how many obstacle centres the spacing rule admits in the disc of radius R.

    Centres lie in the disc of radius R (area A, perimeter P) with pairwise distance above
    d = ``obstacle_spacing``; Groemer's inequality for points at mutual distance >= d in a
    convex set bounds their number by 2 A / (sqrt(3) d^2) + P / (2 d) + 1. A count above it
    can never be sampled; one at or below it may still exhaust ``layout_max_tries`` for
    some seeds (``sample_layout`` then raises ScenarioError for that seed).
    """
    r, d = params.domain_radius, params.obstacle_spacing
    bound = 2.0 * np.pi * r * r / (np.sqrt(3.0) * d * d) + np.pi * r / d + 1.0
    return int(np.floor(bound))


def check_scenario_args(
    num_herders: int, num_targets: int, num_obstacles: int, params: Params, seed: int = 0, episodes: int = 1
) -> None:
    """Refuse a request that no seed can satisfy; raise ScenarioError with a one-line message.

    N herders >= 1, M targets >= 1, 0 <= C obstacles <= ``max_obstacles(params)`` (C = 0: an open
    field, the driving observation's virtual obstacle of :mod:`shepherd_core.open_field`), first
    seed >= 0 (numpy seeds are non-negative), episodes >= 1 (episode e uses seed + e).
    """
    for what, value, low in (
        ("number of herders N", num_herders, 1),
        ("number of targets M", num_targets, 1),
        ("number of episodes", episodes, 1),
        ("seed", seed, 0),
    ):
        if value < low:
            raise ScenarioError(f"{what} must be >= {low}, got {value}")
    if num_obstacles < 0:
        raise ScenarioError(f"number of obstacles C must be >= 0 (0: an open field), got {num_obstacles}")
    most = max_obstacles(params)
    if num_obstacles > most:
        raise ScenarioError(
            f"C={num_obstacles} obstacles cannot be placed: at most {most} centres with spacing > "
            f"{params.obstacle_spacing:.2f} "
            f"fit in the disc R={params.domain_radius:g} (packing bound): lower C or d_o*, or raise R"
        )


@dataclass(frozen=True)
class Scenario:
    """Initial condition of one episode: obstacle centres (C, 2), herders (N, 2), targets (M, 2)."""

    obstacle_centers: np.ndarray
    herders: np.ndarray
    targets: np.ndarray

    @property
    def obstacles(self) -> Obstacles:
        """The obstacles as a batch of one episode."""
        c = self.obstacle_centers[None]
        return Obstacles(c, facing_yaw(c))


def uniform_disc(rng: np.random.Generator, n: int, radius: float) -> np.ndarray:
    """``n`` points uniform in the disc of ``radius`` about the origin, (n, 2)."""
    r = radius * np.sqrt(rng.random(n))
    theta = rng.uniform(-np.pi, np.pi, n)
    return np.stack((r * pm.cos(theta), r * pm.sin(theta)), axis=-1)


def _layout_ok(candidate: np.ndarray, placed: list[np.ndarray], params: Params) -> bool:
    # Oriented tangentially, the obstacle's point nearest the goal is at |P| - S/2.
    if np.hypot(*candidate) - 0.5 * params.obstacle_width <= params.goal_radius + params.goal_clearance:
        return False
    return all(np.hypot(*(candidate - p)) > params.obstacle_spacing for p in placed)


def sample_layout(rng: np.random.Generator, count: int, params: Params) -> np.ndarray:
    """Obstacle centres (count, 2), uniform in the disc of radius R, meeting the spacing rule.

    Centres are placed one at a time by rejection; after ``layout_max_tries`` failed draws
    in total the request is declared infeasible and a :class:`ScenarioError` is raised.
    """
    placed: list[np.ndarray] = []
    tries = 0
    while len(placed) < count:
        if tries >= params.layout_max_tries:
            raise ScenarioError(
                f"cannot place C={count} obstacles of {params.obstacle_length:g}x{params.obstacle_width:g} "
                f"with centre spacing > {params.obstacle_spacing:.2f} outside the goal (rho_G={params.goal_radius:g}) "
                f"in the disc R={params.domain_radius:g} ({params.layout_max_tries} tries): lower C or d_o*, or raise R"
            )
        tries += 1
        candidate = uniform_disc(rng, 1, params.domain_radius)[0]
        if _layout_ok(candidate, placed, params):
            placed.append(candidate)
    return np.array(placed, dtype=float).reshape(count, 2)


def _free(points: np.ndarray, obstacles: Obstacles, params: Params) -> np.ndarray:
    """Mask (K,) of points outside every obstacle."""
    if obstacles.count == 0:
        return np.ones(len(points), dtype=bool)
    sd, _ = signed_distance(points[None], obstacles, params)
    return (sd[0] > 0.0).all(axis=-1)


def _rejection(rng: np.random.Generator, n: int, draw, accept, what: str, max_rounds: int = 1000) -> np.ndarray:
    """Draw candidates in rounds until ``n`` are accepted."""
    out: list[np.ndarray] = []
    have = 0
    for _ in range(max_rounds):
        if have >= n:
            break
        cand = draw(max(2 * (n - have), 8))
        cand = cand[accept(cand)]
        out.append(cand)
        have += len(cand)
    if have < n:
        raise ScenarioError(f"cannot sample {n} {what}: the admissible region is (nearly) empty")
    return np.concatenate(out)[:n]


def sample_free(
    rng: np.random.Generator, n: int, obstacles: Obstacles, params: Params, outside_goal: bool = False
) -> np.ndarray:
    """``n`` points uniform in Omega_0 (disc of radius R minus obstacles), (n, 2).

    With ``outside_goal`` the goal disc is excluded as well.
    """

    def accept(p: np.ndarray) -> np.ndarray:
        ok = _free(p, obstacles, params)
        if outside_goal:
            ok &= np.hypot(p[:, 0], p[:, 1]) > params.goal_radius
        return ok

    return _rejection(rng, n, lambda k: uniform_disc(rng, k, params.domain_radius), accept, "points in Omega_0")


def sample_cluster(
    rng: np.random.Generator, n: int, around: np.ndarray, radius: float, obstacles: Obstacles, params: Params
) -> np.ndarray:
    """``n`` points uniform in the disc of ``radius`` about ``around`` (2,), within Omega_0 (the disc of
    radius R minus obstacles), (n, 2): the further targets of a 1H-kT training episode."""

    def accept(p: np.ndarray) -> np.ndarray:
        return _free(p, obstacles, params) & (np.hypot(p[:, 0], p[:, 1]) <= params.domain_radius)

    return _rejection(rng, n, lambda k: around + uniform_disc(rng, k, radius), accept, "cluster points in Omega_0")


def cone_half_angle(center: np.ndarray, params: Params, cone_scale: float) -> float:
    """Half-angle (rad) of the cone Omega_0* behind an obstacle at ``center`` (2,).

    ``cone_scale`` (``TrainingConfig.cone_scale``) multiplies the obstacle's angular half-width seen from the goal.
    """
    return cone_scale * float(pm.arctan2(0.5 * params.obstacle_length, np.hypot(*center)))


def in_cone(points: np.ndarray, center: np.ndarray, params: Params, cone_scale: float) -> np.ndarray:
    """Mask (K,) of points (K, 2) in Omega_0*: farther than the obstacle and within its shadow cone."""
    dist = np.hypot(points[:, 0], points[:, 1])
    c_dist = np.hypot(*center)
    cos_angle = (points @ center) / np.maximum(dist * c_dist, 1e-12)
    angle = pm.arccos(np.clip(cos_angle, -1.0, 1.0))
    return (dist > c_dist) & (angle <= cone_half_angle(center, params, cone_scale)) & (dist <= params.domain_radius)


def sample_cone(
    rng: np.random.Generator, n: int, obstacles: Obstacles, params: Params, cone_scale: float
) -> np.ndarray:
    """``n`` points uniform in Omega_0* behind obstacle 0 (as seen from the goal), (n, 2)."""
    center = obstacles.centers[0, 0]
    c_dist = float(np.hypot(*center))
    r_min, r_max = c_dist, params.domain_radius
    if r_min >= r_max:
        raise ScenarioError(f"no cone behind an obstacle at distance {c_dist:.2f} >= R={r_max:g}")
    half = cone_half_angle(center, params, cone_scale)
    phi = pm.arctan2(center[1], center[0])

    def draw(k: int) -> np.ndarray:
        # Uniform in area of the annular sector: r^2 uniform on [r_min^2, r_max^2].
        r = np.sqrt(rng.uniform(r_min**2, r_max**2, k))
        theta = phi + rng.uniform(-half, half, k)
        return np.stack((r * pm.cos(theta), r * pm.sin(theta)), axis=-1)

    return _rejection(rng, n, draw, lambda p: _free(p, obstacles, params), "points in the cone Omega_0*")


def sample_scenario(
    rng: np.random.Generator, num_herders: int, num_targets: int, num_obstacles: int, params: Params
) -> Scenario:
    """A multi-agent initial condition: layout first, then herders and targets uniform in Omega_0
    (with bodies, :func:`separate_bodies` moves the few that overlap)."""
    centers = sample_layout(rng, num_obstacles, params)
    obstacles = Obstacles(centers[None], facing_yaw(centers[None]))
    herders = sample_free(rng, num_herders, obstacles, params)
    targets = sample_free(rng, num_targets, obstacles, params)
    if params.bodies:
        herders, targets = separate_bodies(rng, herders, targets, obstacles, params)
    return Scenario(centers, herders, targets)


def separate_bodies(
    rng: np.random.Generator, herders: np.ndarray, targets: np.ndarray, obstacles: Obstacles, params: Params
) -> tuple[np.ndarray, np.ndarray]:
    """Herders (N, 2) and targets (M, 2) a.u. where no two bodies start closer than r_i + r_j +
    contact_margin and no body reaches within contact_margin of an obstacle: a robot is placed apart
    from the others. Each agent in turn (herders, then targets) that breaks the rule is redrawn uniform
    in Omega_0 until it keeps it, from an independent stream (``rng``'s jumped copy: ``rng`` itself
    does not advance), so every other position and the episode's noise are those of the same seed
    with point bodies."""
    extra = np.random.Generator(rng.bit_generator.jumped())
    margin = params.contact_margin
    points = np.concatenate([herders, targets]).astype(float)
    radii = np.concatenate([np.full(len(herders), params.herder_radius), np.full(len(targets), params.target_radius)])

    def clear(k: int, p: np.ndarray) -> bool:
        gaps = np.hypot(*(points[:k] - p).T) - radii[:k] - radii[k]
        if (gaps < margin).any():
            return False
        if obstacles.count == 0:
            return True
        sd, _ = signed_distance(p[None, None], obstacles, params)
        return bool((sd[0, 0] > radii[k] + margin).all())

    for k in range(len(points)):
        for _ in range(10_000):
            if clear(k, points[k]):
                break
            points[k] = sample_free(extra, 1, obstacles, params)[0]
        else:
            raise ScenarioError("cannot place the bodies apart: the radii are too large for the domain")
    return points[: len(herders)], points[len(herders) :]


def sample_scenario_1h1t(
    rng: np.random.Generator, params: Params, training: TrainingConfig, p_obs: float | None = None
) -> tuple[Scenario, bool]:
    """The training/validation initial condition: one herder, one target, one obstacle.

    With probability ``p_obs`` (default ``training.p_obs``) the target is uniform in the cone
    behind the obstacle and the herder uniform in Omega_0; otherwise both are uniform in
    Omega_0 minus the cone. The target never starts inside the goal (such an episode is
    already solved and carries no signal). Returns the scenario and whether the cone was used.
    """
    p_obs = training.p_obs if p_obs is None else p_obs
    while True:
        centers = sample_layout(rng, 1, params)
        if np.hypot(*centers[0]) < params.domain_radius - 0.5 * params.obstacle_width:
            break  # the cone behind this obstacle is not empty
    obstacles = Obstacles(centers[None], facing_yaw(centers[None]))
    use_cone = bool(rng.random() < p_obs)
    center = centers[0]

    def outside_cone(k: int, goal: bool) -> np.ndarray:
        def accept(p: np.ndarray) -> np.ndarray:
            ok = _free(p, obstacles, params) & ~in_cone(p, center, params, training.cone_scale)
            if goal:
                ok &= np.hypot(p[:, 0], p[:, 1]) > params.goal_radius
            return ok

        return _rejection(
            rng, k, lambda n: uniform_disc(rng, n, params.domain_radius), accept, "points in Omega_0 outside the cone"
        )

    if use_cone:
        try:
            target = sample_cone(rng, 1, obstacles, params, training.cone_scale)
        except ScenarioError:  # a free sliver of cone beside an obstacle near R (once in ~1e7 episodes): redraw
            return sample_scenario_1h1t(rng, params, training, p_obs)
        herder = sample_free(rng, 1, obstacles, params)
    else:
        target = outside_cone(1, goal=True)
        herder = outside_cone(1, goal=False)
    return Scenario(centers, herder, target), use_cone


FACE_GAP = (0.2, 2.0)
"""a.u. between the obstacle's goal-side face and a herder started at it (:func:`sample_face_start`)."""
FACE_SPREAD = 0.3
"""Half-width of the face start along the face, in units of the obstacle length L."""


def sample_face_start(rng: np.random.Generator, center: np.ndarray, params: Params) -> np.ndarray:
    """A herder position (2,) a.u. just off the goal-side face of the obstacle at ``center`` (2,).

    Uniform FACE_GAP a.u. from the face and within +-FACE_SPREAD L of its middle: where a
    deterministic actor that goes round by the nearer side meets the line on which both sides
    are equally near, and can stall against the obstacle's repulsion (docs/training.md, the polish phase).
    """
    toward_goal = -center / np.hypot(*center)
    along = np.array([toward_goal[1], -toward_goal[0]])
    gap = rng.uniform(*FACE_GAP)
    offset = rng.uniform(-FACE_SPREAD, FACE_SPREAD) * params.obstacle_length
    return center + toward_goal * (0.5 * params.obstacle_width + gap) + along * offset
