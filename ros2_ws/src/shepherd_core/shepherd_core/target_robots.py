"""The state of robot targets (``Params.target_model: unicycle_robots``) over a batch of episodes.

Each target is a unicycle (x, y, theta) whose driver commands (v, omega) at the command rate
(``target_command_rate`` Hz of lab time, :func:`~shepherd_core.kernels.records.command_period`
steps) from the target law's velocity plus a noise velocity, through the herders' point-offset
tracking law, and holds it in between (kernels.robots has the law). The positions live in
BatchSim.targets; this holds the rest: headings (B, M) rad, drawn uniform in [-pi, pi) from a
stream of their own (:func:`initial_target_headings`) so that the positions and the noise stay
those of the point episode of the same seed; the held commands (B, M, 2) (v a.u./s, omega rad/s
of the policy's time); the last noise velocities (B, M, 2) a.u./s; the driving directions
(B, M) +-1; the step within the command period (B,) int64. For points every array is zero-size
in M and the record disabled: the kernels leave the targets' law as the paper's.

Outside the physics step (a driver node of real robot targets): :func:`target_commands` is one
command step of the same law (the kernels' :func:`~shepherd_core.kernels.target_law.target_commands`,
which runs the functions the step runs), with the drivers' state in a :class:`DriverState` and
the noise held for :func:`noise_commands` commands.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from shepherd_core.batch_rows import load_rows
from shepherd_core.geometry import Obstacles
from shepherd_core.kernels import target_commands as _target_commands
from shepherd_core.kernels.records import (
    Robots,
    bodies_of,
    force_of,
    motion_of,
    noise_period,
    robots_of,
    shape_of,
)
from shepherd_core.params import Params, TrackingConfig, load_tracking

TARGET_HEADING_SALT = 0x7A26E75
"""Salt of the target robots' heading stream (the herders' is sim.HEADING_SALT)."""


def initial_target_headings(seeds: Sequence[int], num_targets: int) -> np.ndarray:
    """(B, M) initial headings of robot targets, rad, uniform in [-pi, pi): episode b's from
    ``numpy.random.default_rng([seeds[b], TARGET_HEADING_SALT])``."""
    return np.array(
        [np.random.default_rng([s, TARGET_HEADING_SALT]).uniform(-np.pi, np.pi, num_targets) for s in seeds],
        dtype=float,
    ).reshape(len(seeds), num_targets)


@dataclass
class TargetRobots:
    """Robot targets' state of B episodes (module doc); ``record`` the kernels' parameters."""

    yaw: np.ndarray
    command: np.ndarray
    noise: np.ndarray
    direction: np.ndarray
    phase: np.ndarray
    record: Robots

    @classmethod
    def start(
        cls,
        params: Params,
        seeds: Sequence[int],
        num_targets: int,
        tracking: TrackingConfig | None = None,
        headings: np.ndarray | None = None,
    ) -> "TargetRobots":
        """The state at step 0 of the episodes ``seeds``: for ``params.robot_targets`` headings
        from :func:`initial_target_headings` (or ``headings`` (B, M) rad), no command yet (the
        first step is a command step), all driving forwards; ``tracking`` the point-offset
        law's settings (None: ``unicycle.yaml``). Points: :meth:`points`."""
        b = len(seeds)
        if not params.robot_targets:
            return cls.points(b, params)
        tracking = load_tracking() if tracking is None else tracking
        yaw = initial_target_headings(seeds, num_targets) if headings is None else np.array(headings, dtype=float)
        m = num_targets
        return cls(
            np.ascontiguousarray(yaw.reshape(b, m)),
            np.zeros((b, m, 2)),
            np.zeros((b, m, 2)),
            np.ones((b, m)),
            np.zeros(b, dtype=np.int64),
            robots_of(params, tracking),
        )

    @classmethod
    def points(cls, num_episodes: int, params: Params | None = None) -> "TargetRobots":
        """The paper's point targets: zero-size state, a disabled record (kernels untouched)."""
        b = num_episodes
        record = Robots(False, 1, 1, 0.0, 0.0, 0.0, 0.01, 1.0, False, 0.0, False)
        if params is not None:
            record = robots_of(params, None)  # no tracking: the disabled record, whatever target_model says
        return cls(
            np.zeros((b, 0)), np.zeros((b, 0, 2)), np.zeros((b, 0, 2)), np.zeros((b, 0)), np.zeros(b, np.int64), record
        )

    @property
    def enabled(self) -> bool:
        return bool(self.record.enabled)

    @property
    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(yaw, command, noise, direction, phase): the kernels' ``tstate``."""
        return self.yaw, self.command, self.noise, self.direction, self.phase

    def load(self, rows: np.ndarray, fresh: "TargetRobots") -> None:
        """Episodes ``rows`` (K,) become those of ``fresh`` (the state of K episodes)."""
        load_rows(self, fresh, rows, ("yaw", "command", "noise", "direction", "phase"))

    def copy(self) -> "TargetRobots":
        return TargetRobots(*(a.copy() for a in self.arrays), self.record)


def noise_commands(params: Params, rate_hz: float | None = None) -> int:
    """How many commands a driver holds one noise velocity for, at ``rate_hz`` commands per lab
    second (None: ``target_command_rate``): the noise period (:func:`~.kernels.records.noise_period`
    steps of dt policy s, k dt lab s each) over the command period 1 / rate_hz lab s, rounded, >= 1.
    The noise's correlation time stays the core's at any rate; at the command rate it is the
    core's count of command periods per noise period."""
    rate = float(params.target_command_rate) if rate_hz is None else float(rate_hz)
    lab_noise_s = noise_period(params) * float(params.dt) * float(params.time_scale)
    return max(1, int(round(lab_noise_s * rate)))


@dataclass
class DriverState:
    """What M robot targets' drivers keep between commands: the held noise velocities (M, 2)
    a.u./s, the driving directions (M,) +-1 and the commands sent so far (the noise is drawn anew
    where it is a multiple of the hold count, :func:`noise_commands`)."""

    noise: np.ndarray
    direction: np.ndarray
    commands: int = 0

    @classmethod
    def start(cls, num_targets: int) -> "DriverState":
        """No command yet (the first one draws the noise), all driving forwards."""
        return cls(np.zeros((num_targets, 2)), np.ones(num_targets), 0)


def target_commands(
    herders: np.ndarray,
    targets: np.ndarray,
    target_yaw: np.ndarray,
    obstacles: Obstacles,
    params: Params,
    state: DriverState,
    noise_draw: np.ndarray,
    tracking: TrackingConfig | None = None,
    hold: int | None = None,
) -> np.ndarray:
    """One command of M robot targets' drivers by the core's law (kernels.robots): (M, 2)
    (v a.u./s, omega rad/s) in the policy's time, within v_max and ``params.policy_omega_max``.

    herders (N, 2) a.u. (every herder repels, active or not, as in the physics step), targets
    (M, 2) a.u., target_yaw (M,) rad, ``obstacles`` one episode's (B = 1), ``noise_draw`` (M, 2)
    standard normals (taken where ``state.commands % hold == 0``, ``hold`` the commands per noise
    period, None: :func:`noise_commands` at the command rate), ``tracking`` the point-offset law
    (None: ``unicycle.yaml``). ``state`` is updated (noise, directions, count). On the same inputs
    (the step's positions, headings, held noise and directions) the result is the physics step's
    command bit for bit."""
    if not params.robot_targets:
        raise ValueError("target_commands needs params.target_model 'unicycle_robots' (points have no driver)")
    robots = robots_of(params, load_tracking() if tracking is None else tracking)
    hold = noise_commands(params) if hold is None else int(hold)
    cen, oc, os = obstacles.arrays
    m = len(targets)
    command = _target_commands(
        np.ascontiguousarray(herders, dtype=float).reshape(-1, 2),
        np.ascontiguousarray(targets, dtype=float).reshape(m, 2),
        np.ascontiguousarray(target_yaw, dtype=float).reshape(m),
        np.ascontiguousarray(cen[0]),
        np.ascontiguousarray(oc[0]),
        np.ascontiguousarray(os[0]),
        np.ascontiguousarray(noise_draw, dtype=float).reshape(m, 2),
        state.commands % hold == 0,
        state.noise,
        state.direction,
        motion_of(params),
        force_of(params),
        shape_of(params),
        bodies_of(params),
        robots,
    )
    state.commands += 1
    return command
