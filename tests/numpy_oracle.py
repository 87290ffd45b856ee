"""Test oracle: the plain numpy core that the compiled kernels (shepherd_core.kernels) replaced.

These are the numpy implementations of geometry, dynamics, selection and metrics as they were
before the kernels (commit 998d33f), unchanged, plus :class:`OracleSim` / :func:`run_batch`,
the numpy BatchSim.step and rollout loop. tests/test_kernels.py holds the core equal to them
bit for bit; bench/core_steps.py times them as "old". Not part of the installed package.
Shapes and units as in the core modules: herders (B, N, 2), targets (B, M, 2), a.u. and s.

Bodies (added with kernels/bodies.py): ``body`` r inflates an obstacle's corner radius by r for
that body's force and projection, :func:`add_contacts` is the targets' contact repulsion and
:meth:`MetricsTracker.update` the contact metrics, in plain numpy; radii 0 leave every function
as it was. Robot targets' collision guard: :mod:`oracle_guard`.
"""

from __future__ import annotations

import dataclasses
from typing import Callable

import numpy as np

import oracle_guard
from shepherd_core import portable_math as pm
from shepherd_core import metrics
from shepherd_core.geometry import Obstacles, norm
from shepherd_core.kernels.records import drive_of
from shepherd_core.params import Params, TrackingConfig
from shepherd_core.sim import BatchSim
from shepherd_core.target_robots import TargetRobots
from shepherd_core.unicycle import track

Controller = Callable[[np.ndarray], np.ndarray]


def saturate(v: np.ndarray, limit: float) -> np.ndarray:
    return np.clip(v, -limit, limit)


def _local(points: np.ndarray, obstacles: Obstacles, params: Params):
    """Points in every obstacle's frame, and their offsets from the shrunk inner rectangle."""
    half_l = 0.5 * params.obstacle_length - params.corner_radius
    half_s = 0.5 * params.obstacle_width - params.corner_radius
    cos = pm.cos(obstacles.yaw)[:, None, :]  # (B, 1, C); the core's portable cos/sin (Obstacles.arrays)
    sin = pm.sin(obstacles.yaw)[:, None, :]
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


def _corner(params: Params, body: float) -> float:
    """The corner radius of the obstacles inflated by a body of radius ``body`` a.u."""
    return params.corner_radius if body == 0.0 else params.corner_radius + body


def surface_distance(points: np.ndarray, obstacles: Obstacles, params: Params, body: float = 0.0) -> np.ndarray:
    """Signed distance (B, P, C) from points (B, P, 2) to every obstacle's boundary, a.u. (negative inside)."""
    _, _, _, _, qx, qy = _local(points, obstacles, params)
    return _distance(qx, qy, _corner(params, body))[0]


def signed_distance(
    points: np.ndarray, obstacles: Obstacles, params: Params, body: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Signed distance from points to every obstacle's boundary, and its gradient.

    points: (B, P, 2). Returns ``sd`` (B, P, C) in a.u. (negative inside) and ``grad``
    (B, P, C, 2), the unit outward direction of steepest increase of ``sd``.
    """
    cos, sin, lx, ly, qx, qy = _local(points, obstacles, params)
    sd, ox, oy, outer = _distance(qx, qy, _corner(params, body))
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


def obstacle_force(points: np.ndarray, obstacles: Obstacles, params: Params, body: float = 0.0) -> np.ndarray:
    """Repulsive force F_o = -sum_k grad U_k at each point (eq. 5), (B, P, 2).

    U_k = 0.5 k_o (1/s - 1/d*)^2 for s <= d*, else 0, with s the distance to obstacle k's
    boundary. Distances below ``min_surface_distance`` (including points inside, s < 0) are
    clamped there, so the force stays finite and always points out of the obstacle.
    """
    if obstacles.count == 0:
        return np.zeros_like(points)
    sd, grad = signed_distance(points, obstacles, params, body)
    d_star = params.obstacle_activation
    s = np.maximum(sd, params.min_surface_distance)
    magnitude = np.where(sd <= d_star, params.obstacle_gain * (1.0 / s - 1.0 / d_star) / s**2, 0.0)
    return (magnitude[..., None] * grad).sum(axis=2)


def project_outside(points: np.ndarray, obstacles: Obstacles, params: Params, body: float = 0.0) -> np.ndarray:
    """Move any point inside an obstacle onto its boundary along the signed-distance gradient.

    points: (B, P, 2) -> (B, P, 2). Points outside every obstacle are returned unchanged.
    """
    if obstacles.count == 0:
        return points
    if not (surface_distance(points, obstacles, params, body) < 0.0).any():
        return points
    sd, grad = signed_distance(points, obstacles, params, body)
    inside = sd < 0.0
    # The small extra margin keeps the projected point strictly outside after rounding.
    push = np.where(inside, -sd + 1e-9, 0.0)[..., None] * grad
    return points + push.sum(axis=2)


def closest_obstacle(
    points: np.ndarray, obstacles: Obstacles, params: Params, rng: np.random.Generator | None = None
) -> np.ndarray:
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


def herder_repulsion(herders: np.ndarray, targets: np.ndarray, params: Params) -> np.ndarray:
    """beta * sum over herders within lambda of (lambda - |d|) d_hat, d = T - H; (B, M, 2)."""
    d = targets[:, :, None, :] - herders[:, None, :, :]  # (B, M, N, 2)
    dist = norm(d)
    lam = params.interaction_radius
    # Coincident points have no direction and get no push.
    gain = np.where((dist <= lam) & (dist > 0.0), (lam - dist) / np.where(dist > 0.0, dist, 1.0), 0.0)
    return params.beta * (gain[..., None] * d).sum(axis=2)


def _contact_terms(d: np.ndarray, reach: float, gain: float) -> np.ndarray:
    """k_c (s - |d|) d / |d| where 0 < |d| < s, else 0.0 (masked product), for offsets d (..., 2)."""
    dist = norm(d)
    ok = (dist < reach) & (dist > 0.0)
    g = gain * (reach - dist) / np.where(dist > 0.0, dist, 1.0)
    return np.where(ok[..., None], g[..., None] * d, 0.0)


def add_contacts(force: np.ndarray, herders: np.ndarray, targets: np.ndarray, params: Params) -> np.ndarray:
    """The targets' contact repulsion added onto ``force`` (B, M, 2) (their F_o) in order: herders
    j = 0..N-1 (reach r_H + r_T + m), then, with r_T > 0, targets j = 0..M-1 (reach 2 r_T + m)."""
    p = params
    if not p.bodies:
        return force
    acc = force
    reach = p.herder_radius + p.target_radius + p.contact_margin
    for j in range(herders.shape[1]):
        acc = acc + _contact_terms(targets - herders[:, j : j + 1, :], reach, p.contact_gain)
    if p.target_radius > 0.0 and targets.shape[1] > 1:
        reach = (p.target_radius + p.target_radius) + p.contact_margin
        for j in range(targets.shape[1]):
            acc = acc + _contact_terms(targets - targets[:, j : j + 1, :], reach, p.contact_gain)
    return acc


def target_drift(herders: np.ndarray, targets: np.ndarray, obstacles: Obstacles, params: Params) -> np.ndarray:
    """Deterministic target velocity {beta sum(...) + F_o(T)}_{v_T} (+ {contacts}_{v_T} with bodies), (B, M, 2)."""
    f_o = obstacle_force(targets, obstacles, params, params.target_radius)
    force = herder_repulsion(herders, targets, params) + f_o
    if not params.bodies:
        return saturate(force, params.target_speed)
    # the contact repulsion, saturated on its own
    contact = add_contacts(np.zeros_like(targets), herders, targets, params)
    return saturate(force, params.target_speed) + saturate(contact, params.target_speed)


def herder_velocity(herders: np.ndarray, commands: np.ndarray, obstacles: Obstacles, params: Params) -> np.ndarray:
    """Herder velocity {u + F_o(H)}_{v_H} with u clipped to [-v_H, v_H]^2, (B, N, 2)."""
    u = saturate(commands, params.herder_speed)
    return saturate(u + obstacle_force(herders, obstacles, params, params.herder_radius), params.herder_speed)


def step(
    herders: np.ndarray,
    targets: np.ndarray,
    commands: np.ndarray,
    obstacles: Obstacles,
    noise: np.ndarray,
    params: Params,
) -> tuple[np.ndarray, np.ndarray]:
    """Advance every episode by one step dt; returns new (herders, targets).

    Targets: T += sqrt(2 D dt) xi + {beta sum(...) + F_o(T)}_{v_T} dt, xi = ``noise``.
    Herders: H += {u + F_o(H)}_{v_H} dt. Both use the positions at the start of the step.
    An agent that would end the step inside an obstacle (possible through the noise term,
    which the bounded repulsion cannot always cancel) is projected onto the boundary; with walls
    (arena_half_width a > 0) every agent is then clipped into [-a, a]^2.
    """
    dt = params.dt
    new_targets = (
        targets + np.sqrt(2.0 * params.diffusion * dt) * noise + target_drift(herders, targets, obstacles, params) * dt
    )
    new_herders = herders + herder_velocity(herders, commands, obstacles, params) * dt
    new_herders, new_targets = (
        project_outside(new_herders, obstacles, params, params.herder_radius),
        project_outside(new_targets, obstacles, params, params.target_radius),
    )
    a = params.arena_half_width
    if a > 0:  # the square arena's walls, after the projection (inflated by the radii)
        ah, at = a - params.herder_radius, a - params.target_radius
        new_herders, new_targets = np.clip(new_herders, -ah, ah), np.clip(new_targets, -at, at)
    return new_herders, new_targets


def arc(pos: np.ndarray, theta: np.ndarray, v: np.ndarray, omega: np.ndarray, dt: float):
    """Exact unicycle step under constant (v, omega): pos (..., 2), theta (...,) -> (pos', theta' in [-pi, pi))."""
    half = 0.5 * omega * dt
    nz = half != 0.0
    sinc = np.where(nz, pm.sin(half) / np.where(nz, half, 1.0), 1.0)
    chord = v * dt * sinc
    mid = theta + half
    out = np.empty(pos.shape)
    out[..., 0] = pos[..., 0] + chord * pm.cos(mid)
    out[..., 1] = pos[..., 1] + chord * pm.sin(mid)
    return out, np.remainder(theta + omega * dt + np.pi, 2.0 * np.pi) - np.pi


def step_robots(
    herders: np.ndarray,
    targets: np.ndarray,
    commands: np.ndarray,
    obstacles: Obstacles,
    noise: np.ndarray,
    params: Params,
    yaw: np.ndarray,
    robots: TargetRobots,
    tracking: TrackingConfig,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`step` with unicycle herders (``params.herder_model``; commands (v, omega)) and/or robot
    targets (``robots`` enabled; its state updated in place): the noise velocity noise_scale * xi
    is drawn at phase 0 and held; on command steps (phase % period 0) each target's driver tracks
    w = target_drift + noise by unicycle.track (point_offset), and every step it moves along the
    arc of its held (v, omega). Returns (herders, targets, yaw)."""
    dt = params.dt
    rec = robots.record
    if rec.enabled:
        law = dataclasses.replace(tracking, law="point_offset")
        draw_rows = robots.phase == 0
        robots.noise[draw_rows] = (rec.noise_scale * noise)[draw_rows]
        cmd_rows = robots.phase % rec.period == 0
        w = target_drift(herders, targets, obstacles, params) + robots.noise
        if rec.guard:  # the drivers' collision guard (oracle_guard), on the episodes at a command step
            for b in np.flatnonzero(cmd_rows):
                w[b] = oracle_guard.guard_targets(
                    w[b],
                    targets[b],
                    robots.yaw[b],
                    robots.direction[b],
                    herders[b],
                    rec,
                    params.herder_radius,
                    params.target_radius,
                )
        m = targets.shape[1]
        direction = robots.direction[cmd_rows].reshape(-1)
        vw = track(
            w[cmd_rows].reshape(-1, 2), robots.yaw[cmd_rows].reshape(-1), law, rec.v_max, rec.omega_max, direction
        )
        robots.command[cmd_rows] = vw.reshape(-1, m, 2)
        robots.direction[cmd_rows] = direction.reshape(-1, m)
        v = np.clip(robots.command[..., 0], -rec.v_max, rec.v_max)
        om = np.clip(robots.command[..., 1], -rec.omega_max, rec.omega_max)
        new_targets, robots.yaw[...] = arc(targets, robots.yaw, v, om, dt)
        robots.phase[...] = (robots.phase + 1) % rec.noise_period
    else:
        new_targets = (
            targets
            + np.sqrt(2.0 * params.diffusion * dt) * noise
            + target_drift(herders, targets, obstacles, params) * dt
        )
    if params.unicycle:
        drive = drive_of(params)
        v = np.clip(commands[..., 0], -drive.v_max, drive.v_max)
        om = np.clip(commands[..., 1], -drive.omega_max, drive.omega_max)
        new_herders, new_yaw = arc(herders, yaw, v, om, drive.dt)
    else:
        new_herders, new_yaw = herders + herder_velocity(herders, commands, obstacles, params) * dt, yaw.copy()
    new_herders, new_targets = (
        project_outside(new_herders, obstacles, params, params.herder_radius),
        project_outside(new_targets, obstacles, params, params.target_radius),
    )
    a = params.arena_half_width
    if a > 0:  # the walls, inflated by the radii
        ah, at = a - params.herder_radius, a - params.target_radius
        new_herders, new_targets = np.clip(new_herders, -ah, ah), np.clip(new_targets, -at, at)
    return new_herders, new_targets, new_yaw


def _pairwise(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances (B, A, K) between a (B, A, 2) and b (B, K, 2)."""
    return norm(a[:, :, None, :] - b[:, None, :, :])


def admissible_targets(
    herders: np.ndarray, targets: np.ndarray, params: Params, sensing_radius: float | None = None
) -> np.ndarray:
    """Mask (B, N, M): target i is admissible for herder j.

    Admissible means outside the goal and strictly closer to herder j than to any other
    herder j can see (eq. 10). With ``sensing_radius`` xi, herder j only sees targets and
    herders within xi of itself; with None it sees everything.
    """
    d_ht = _pairwise(herders, targets)  # (B, N, M)
    outside = norm(targets) > params.goal_radius  # (B, M)
    n = herders.shape[1]
    if sensing_radius is None:
        # Strictly closest herder: the minimum over herders, and unique.
        if n == 1:
            return outside[:, None, :].copy()
        part = np.partition(d_ht, 1, axis=1)
        nearest, second = part[:, 0], part[:, 1]  # (B, M)
        return (d_ht == nearest[:, None]) & (nearest < second)[:, None] & outside[:, None, :]
    sees = _pairwise(herders, herders) <= sensing_radius  # (B, N, N)
    visible = (sees & ~np.eye(n, dtype=bool)[None])[..., None]  # (B, N, N, 1)
    competitor = np.where(visible, d_ht[:, None, :, :], np.inf).min(axis=2)  # (B, N, M)
    return (d_ht < competitor) & (d_ht <= sensing_radius) & outside[:, None, :]


def select_targets(
    herders: np.ndarray, targets: np.ndarray, params: Params, sensing_radius: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Each herder's target T*: the admissible target farthest from the goal.

    Returns ``chosen`` (B, N) target indices (-1 where none is admissible) and
    ``has_target`` (B, N) bool.
    """
    mask = admissible_targets(herders, targets, params, sensing_radius)
    radius = norm(targets)  # (B, M)
    score = np.where(mask, radius[:, None, :], -np.inf)
    chosen = np.argmax(score, axis=-1)
    has_target = mask.any(axis=-1)
    return np.where(has_target, chosen, -1), has_target


def driving_observations(
    herders: np.ndarray,
    targets: np.ndarray,
    chosen: np.ndarray,
    obstacles: Obstacles,
    params: Params,
    rng: np.random.Generator | None = None,
) -> np.ndarray:
    """Observation S = [H, T*, P] (B, N, 6) of every herder: itself, its target, its closest obstacle centre.

    Where a herder has no target (``chosen`` = -1) the target slot holds the herder's own
    position; such rows are not used for driving.
    """
    idx = np.maximum(chosen, 0)
    t_star = np.take_along_axis(targets, idx[..., None], axis=1)  # (B, N, 2)
    t_star = np.where((chosen >= 0)[..., None], t_star, herders)
    nearest = closest_obstacle(herders, obstacles, params, rng)  # (B, N)
    p = np.take_along_axis(obstacles.centers, nearest[..., None], axis=1)
    return np.concatenate((herders, t_star, p), axis=-1)


def idle_command(herders: np.ndarray, params: Params) -> np.ndarray:
    """Command (B, N, 2) of a herder without a target: toward the goal boundary at v_H.

    The speed drops to reach the boundary exactly instead of overshooting it in one step.
    """
    r = np.hypot(herders[..., 0], herders[..., 1])
    # Nearest point of the goal circle; a herder exactly at the centre heads along +x.
    direction = np.where(r[..., None] > 0, herders / np.where(r > 0, r, 1.0)[..., None], np.array([1.0, 0.0]))
    offset = params.goal_radius * direction - herders
    dist = np.hypot(offset[..., 0], offset[..., 1])
    speed = np.minimum(params.herder_speed, dist / params.dt)
    return np.where(dist[..., None] > 0, offset / np.where(dist > 0, dist, 1.0)[..., None] * speed[..., None], 0.0)


def herder_commands(
    controller: Controller,
    herders: np.ndarray,
    targets: np.ndarray,
    obstacles: Obstacles,
    params: Params,
    rng: np.random.Generator | None = None,
    sensing_radius: float | None = None,
) -> np.ndarray:
    """Commands (B, N, 2) for every herder: select, observe, drive (one controller call)."""
    chosen, has_target = select_targets(herders, targets, params, sensing_radius)
    obs = driving_observations(herders, targets, chosen, obstacles, params, rng)
    commands = idle_command(herders, params)
    if has_target.any():
        commands[has_target] = controller(obs[has_target])
    return commands


def chi(targets: np.ndarray, goal_radius: float) -> np.ndarray:
    """Fraction of targets inside the closed goal disc, (B,)."""
    return (norm(targets) <= goal_radius).mean(axis=-1)


class MetricsTracker(metrics.MetricsTracker):
    """The numpy start / update of chi, t_g and path length (the arrays and summaries are the core's)."""

    def start(self, targets: np.ndarray) -> None:
        """Record the initial state (step 0)."""
        self.chi = chi(targets, self.params.goal_radius)
        self._mark_gathered(np.ones(len(self.steps), dtype=bool))

    def update(
        self, old_herders: np.ndarray, new_herders: np.ndarray, targets: np.ndarray, active: np.ndarray | None = None
    ) -> None:
        """Account one step of the episodes in ``active`` (B,) bool (default: all)."""
        if active is None:
            active = np.ones(len(self.steps), dtype=bool)
        moved = norm(new_herders - old_herders)
        self.path += np.where(active[:, None], moved, 0.0)
        self.steps += active
        self.chi = np.where(active, chi(targets, self.params.goal_radius), self.chi)
        self._mark_gathered(active)
        self._contacts(new_herders, targets, active)

    def _contacts(self, herders: np.ndarray, targets: np.ndarray, active: np.ndarray) -> None:
        """The contact metrics: all pairs' squared distances (NaN ignored), their minimum per kind."""

        def min_d2(a: np.ndarray, b: np.ndarray, same_kind: bool) -> np.ndarray:
            d = a[:, :, None, :] - b[:, None, :, :]
            d2 = d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1]
            if same_kind:
                d2 = np.where(np.triu(np.ones(d2.shape[1:], dtype=bool), 1), d2, np.inf)
            d2 = np.where(np.isnan(d2), np.inf, d2).reshape(len(d2), -1)
            return d2.min(axis=1) if d2.shape[1] else np.full(len(d2), np.inf)

        step = np.stack(
            (min_d2(herders, herders, True), min_d2(herders, targets, False), min_d2(targets, targets, True)), 1
        )
        self.min_d2 = np.where(active[:, None], np.minimum(self.min_d2, step), self.min_d2)
        touching = active[:, None] & (np.sqrt(step) < self.touch)
        self.contact_steps = self.contact_steps + np.concatenate((touching.any(1, keepdims=True), touching), 1)

    def _mark_gathered(self, active: np.ndarray) -> None:
        new = active & (self.gathering_step < 0) & (self.chi >= self.params.chi_star - 1e-12)
        self.gathering_step[new] = self.steps[new]
        self.path_at_gathering[new] = self.path[new].mean(axis=-1)


class OracleSim(BatchSim):
    """numpy BatchSim.step and metrics on a copy of a freshly sampled BatchSim's state.

    ``sim`` must not be stepped elsewhere: its per-episode generators are used (and advanced) here.
    """

    def __init__(self, sim: BatchSim, tracking: TrackingConfig | None = None) -> None:  # a copy, not __init__
        from shepherd_core.params import load_tracking

        self.tracking = load_tracking() if tracking is None else tracking
        self.__dict__.update(sim.__dict__)
        self.herders = sim.herders.copy()
        self.targets = sim.targets.copy()
        self.obstacles = Obstacles(sim.obstacles.centers.copy(), sim.obstacles.yaw.copy())
        self.yaw = sim.yaw.copy()
        self.target_robots = sim.target_robots.copy()
        self.metrics = MetricsTracker(self.size, self.herders.shape[1], self.params)
        self.metrics.start(self.targets)

    def step(self, commands: np.ndarray, idx: np.ndarray) -> None:
        """The pre-kernel BatchSim.step with ``indices`` = idx, commands (len(idx), N, 2)."""
        if idx.size == 0:
            return
        noise = np.stack([self.rngs[b].standard_normal(self.targets.shape[1:]) for b in idx])
        obstacles = Obstacles(self.obstacles.centers[idx], self.obstacles.yaw[idx])
        old = self.herders.copy()
        if self.target_robots.enabled or self.params.unicycle:
            r = self.target_robots
            sub = TargetRobots(*(a[idx] for a in r.arrays), r.record)
            self.herders[idx], self.targets[idx], self.yaw[idx] = step_robots(
                self.herders[idx],
                self.targets[idx],
                commands,
                obstacles,
                noise,
                self.params,
                self.yaw[idx],
                sub,
                self.tracking,
            )
            for whole, part in zip(r.arrays, sub.arrays):
                whole[idx] = part
        else:
            self.herders[idx], self.targets[idx] = step(
                self.herders[idx], self.targets[idx], commands, obstacles, noise, self.params
            )
        active = np.zeros(self.size, dtype=bool)
        active[idx] = True
        self.metrics.update(old, self.herders, self.targets, active)

    def step_closed_loop(
        self, controller: Controller, rng: np.random.Generator | None = None, sensing_radius: float | None = None
    ) -> bool:
        """One iteration of the pre-kernel rollout.run_batch loop; False once every episode is done."""
        idx = self.active_indices()
        if idx.size == 0:
            return False
        commands = herder_commands(
            controller, self.herders[idx], self.targets[idx], self.obstacles.take(idx), self.params, rng, sensing_radius
        )
        self.step(commands, idx)
        return True


def run_batch(
    sim: OracleSim, controller: Controller, rng: np.random.Generator | None = None, sensing_radius: float | None = None
) -> None:
    """The pre-kernel rollout.run_batch (without hooks and summaries): step until every episode is done."""
    while sim.step_closed_loop(controller, rng, sensing_radius):
        pass
