"""Parameter records of the kernels: named tuples of floats, built once from the settings.

A kernel takes its scalar parameters as these records, never as long positional lists, so a
swapped argument is a type error, not a silently different run. numba passes a named tuple by
value (no cost in the compiled loops) and caches on its type.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from shepherd_core.params import Params, TrackingConfig


class Shape(NamedTuple):
    """A rounded-rectangle obstacle: half sides of its inner rectangle and the corner radius, a.u."""

    half_l: float
    half_s: float
    radius: float


class Force(NamedTuple):
    """The obstacle force F_o: activation distance d*, gain k_o, floor of the surface distance (a.u.)."""

    activation: float
    gain: float
    min_distance: float


class Motion(NamedTuple):
    """Agent dynamics: repulsion gain beta, target diffusion D, interaction radius lambda (a.u.),
    herder and target speed limits v_H, v_T (a.u./s), step dt (s), and the half width of the
    square arena's walls (a.u.; 0: the unbounded plane)."""

    beta: float
    diffusion: float
    interaction_radius: float
    herder_speed: float
    target_speed: float
    dt: float
    arena_half_width: float


class Bodies(NamedTuple):
    """Body radii of herders r_H and targets r_T (a.u.; 0: the paper's points), and the targets'
    contact repulsion: gain k_c (1/s) and margin m (a.u.). A target within r_i + r_j + m of another
    target or of a herder moves at k_c (r_i + r_j + m - d) a.u./s away from it (before the v_T
    saturation); obstacles are inflated by each body's radius."""

    herder_radius: float
    target_radius: float
    contact_gain: float
    contact_margin: float


class Drive(NamedTuple):
    """Herder kinematics: ``unicycle`` (False: the paper's holonomic point), the unicycle's limits
    v_max (a.u./s) and omega_max (rad/s), all in the policy's time, and the step dt (s)."""

    unicycle: bool
    v_max: float
    omega_max: float
    dt: float


class GuardSettings(NamedTuple):
    """The collision guard's barrier certificates (:mod:`.guard`): ``margin`` (a.u. kept beyond the
    two radii), ``gain`` gamma (1/s), ``sense_range`` (a.u.: bodies whose centre is farther are
    ignored), ``speed`` (a.u./s: the per-axis box of the guarded velocity; inf: none),
    ``target_drift`` (the fraction of a target's predicted deterministic drift credited, 0..1) and
    ``target_slack`` (a.u./s: the allowance for a target's unmodelled speed toward the herder);
    ``observe_bodies``: the fraction of r_H + r_T + margin by which the driving observation moves
    the herder's target toward it (:func:`shepherd_core.guard.body_observation`; not a kernel input)."""

    margin: float
    gain: float
    sense_range: float
    speed: float
    target_drift: float = 1.0
    target_slack: float = 0.0
    observe_bodies: float = 0.0


NO_GUARD = GuardSettings(0.0, 1.0, 0.0, 0.0)
"""The guard settings of a record without a guard (never read)."""


class Robots(NamedTuple):
    """Robot targets (``target_model: unicycle_robots``, kernels.robots): ``enabled`` (False: the
    paper's points), the command period in steps (>= 1), the noise period in steps (a whole
    number of command periods), the noise velocity per standard normal (a.u./s), the unicycle's
    limits v_max (a.u./s) and omega_max (rad/s of the policy's time), the step dt (s) and the
    point-offset law's settings (offset a.u., reverse, its hysteresis, slow_on_turn;
    ``unicycle.yaml``); the collision guard (``Params.target_guarded``, kernels.robots): ``guard``
    (False: none), its kernel settings ``guard_settings`` (a :class:`GuardSettings`: margin, gain
    capped at 1 / (period dt) and at Params.delay_gain_cap, range, box = v_max) and
    ``guard_herders`` (the responsibility toward herders; 0: no herder rows)."""

    enabled: bool
    period: int
    noise_period: int
    noise_scale: float
    v_max: float
    omega_max: float
    dt: float
    offset: float
    reverse: bool
    hysteresis: float
    slow_on_turn: bool
    guard: bool = False
    guard_settings: GuardSettings = NO_GUARD
    guard_herders: float = 0.0


class Sensing(NamedTuple):
    """What a herder sees: the goal radius rho_G, its sensing radius xi (a.u.) and whether xi applies."""

    goal_radius: float
    radius: float
    limited: bool


class Gathering(NamedTuple):
    """When an episode is gathered: goal radius rho_G (a.u.) and the fraction chi* of targets inside."""

    goal_radius: float
    chi_star: float


def shape_of(params: Params) -> Shape:
    r = float(params.corner_radius)
    return Shape(0.5 * float(params.obstacle_length) - r, 0.5 * float(params.obstacle_width) - r, r)


def bodies_of(params: Params) -> Bodies:
    p = params
    return Bodies(float(p.herder_radius), float(p.target_radius), float(p.contact_gain), float(p.contact_margin))


def force_of(params: Params) -> Force:
    return Force(float(params.obstacle_activation), float(params.obstacle_gain), float(params.min_surface_distance))


def motion_of(params: Params) -> Motion:
    p = params
    return Motion(
        float(p.beta),
        float(p.diffusion),
        float(p.interaction_radius),
        float(p.herder_speed),
        float(p.target_speed),
        float(p.dt),
        float(p.arena_half_width),
    )


def drive_of(params: Params) -> Drive:
    """The unicycle's limits in the policy's time: omega_max is ``Params.policy_omega_max`` (k x the lab's)."""
    return Drive(bool(params.unicycle), float(params.unicycle_v_max), float(params.policy_omega_max), float(params.dt))


def command_period(params: Params) -> int:
    """The robot targets' command period in steps: 1 / target_command_rate s of lab time, i.e.
    that / time_scale s of the policy's time, over dt, rounded to a whole number of steps >= 1."""
    period = 1.0 / (float(params.target_command_rate) * float(params.time_scale))
    return max(1, int(round(period / float(params.dt))))


def noise_period(params: Params) -> int:
    """The robot targets' noise period in steps: 1 / target_command_rate s of the policy's time
    (the command period at time_scale 1), as a whole number >= 1 of command periods. The noise
    is part of the problem the policy solves, so its correlation time is the same at every k;
    the command period (a lab property) shortens with k and the driver tracks it better."""
    period = command_period(params)
    steps = 1.0 / (float(params.target_command_rate) * float(params.dt))
    return period * max(1, int(round(steps / period)))


def robots_of(params: Params, tracking: TrackingConfig | None) -> Robots:
    """The robot targets' record; ``tracking`` the point-offset law's settings (the herders',
    ``unicycle.yaml``; only its offset, reverse, reverse_hysteresis and slow_on_turn are used).
    Points (``target_model: points``) or tracking None: a disabled record.
    The noise velocity is target_noise_gain x sqrt(2 D / T_n), T_n = noise_period x dt (policy
    s): held over T_n it is a random walk of diffusion D (x gain^2) for a point."""
    period = command_period(params)
    every = noise_period(params)
    if not params.robot_targets or tracking is None:
        return Robots(False, period, every, 0.0, 0.0, 0.0, float(params.dt), 1.0, False, 0.0, False)
    t_c = every * float(params.dt)
    return Robots(
        True,
        period,
        every,
        float(params.target_noise_gain) * float(np.sqrt(2.0 * float(params.diffusion) / t_c)),
        float(params.unicycle_v_max),
        float(params.policy_omega_max),
        float(params.dt),
        float(tracking.offset),
        bool(tracking.reverse),
        float(tracking.reverse_hysteresis),
        bool(tracking.slow_on_turn),
        *_target_guard(params, period),
    )


def _target_guard(params: Params, period: int) -> tuple:
    """(guard, guard_settings, guard_herders) of the robot targets' record."""
    if not params.target_guarded:
        return False, NO_GUARD, 0.0
    gain = min(float(params.target_guard_gain), 1.0 / (period * float(params.dt)), params.delay_gain_cap)
    settings = GuardSettings(
        float(params.target_guard_margin), gain, float(params.target_guard_range), float(params.unicycle_v_max)
    )
    return True, settings, float(params.target_guard_herders)


def sensing_of(params: Params, sensing_radius: float | None) -> Sensing:
    """None: unlimited sensing (xi = inf, not applied)."""
    if sensing_radius is None:
        return Sensing(float(params.goal_radius), np.inf, False)
    return Sensing(float(params.goal_radius), float(sensing_radius), True)


def gathering_of(params: Params) -> Gathering:
    return Gathering(float(params.goal_radius), float(params.chi_star))


class FollowSettings(NamedTuple):
    """The ``follow`` idle rule: standoff behind the followed target (a.u.), the sweep's period (s)
    and the radii its breathing orbit moves between (a.u.)."""

    standoff: float
    sweep_period: float
    sweep_min: float
    sweep_max: float


class SearchGrid(NamedTuple):
    """A herder's coverage map (the ``search`` idle rule): the grid's lower-left corner x0 (both
    axes, a.u.), the cell side (a.u.), the cells per side n, and the reach (a.u.): a cell whose
    centre is within it of the herder is seen whole (xi - cell / sqrt(2))."""

    x0: float
    cell: float
    n: int
    reach: float


class SearchSettings(NamedTuple):
    """How a searching herder weighs a cell: ``distance_weight`` (s of staleness per s of travel at
    v_H), ``sector_weight`` (s per rad of the cell's bearing away from the herder's own),
    ``stale`` (s: the age from which a cell is searched at all), ``explore`` (a.u.: the radius
    out to which it first explores its own sector; 0: it does not) and ``recalled`` (s: the mark
    a cell gets where the herder saw a target and left it, below the never-seen -``stale``; -inf:
    the herder does not recall, ``search_recall: 0``) and ``outward`` (a.u. of travel per a.u. of
    radius: how much the exploration prefers its sector's far cells, ``search_outward``) and
    ``box_speed`` (> 0: the herder travels at the per-axis limit, ``search_box_speed``)."""

    distance_weight: float
    sector_weight: float
    stale: float
    explore: float
    recalled: float = -np.inf
    outward: float = 0.0
    box_speed: float = 0.0
