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
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from shepherd_core.kernels.records import Robots, robots_of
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
            record = robots_of(params.replace(target_model="points"), None)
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

    def copy(self) -> "TargetRobots":
        return TargetRobots(*(a.copy() for a in self.arrays), self.record)
