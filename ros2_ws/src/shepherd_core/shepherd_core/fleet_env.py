"""The N-herder task as a training env: every herder of E episodes is one row of the driving policy.

A shared-parameter, decentralized-execution (MAPPO-style) setting: each herder sees what it sees in
deployment (its driving observation from the pieces of the evaluator's closed loop,
:func:`shepherd_core.rollout.closed_loop_commands`: the paper's selection, its target, its closest
obstacle) and acts alone;
only the reward carries the team's state. Rows are episode-major: row e * N + n is herder n of
episode e. A herder with no admissible target follows the idle rule, not the policy, and its row
is not ``acting`` that step (the trainer leaves such rows out of the policy loss).

Reward of herder n, per step, eq. 9 in the fleet:
``-k_s G_n - k_a |T*_n - H_n| [n has a target] - k_c |u_n| / effort_scale``, the approach term on
the herder's own target T* (after the step) and its axle centre H, the effort term on its holonomic
command u (0 while idle). The goal term G_n (``training.fleet_reward``): ``own``, |T*_n| - rho_G
(0 without a target: eq. 9 on the target it drives, as in 1H-1T); ``team``, the mean of
max(|T_j| - rho_G, 0) over the episode's targets, shared by the team (the 1H-1T scale). An
episode terminates at chi >= chi* and is truncated at ``training.episode_steps_fleet`` steps (its
first episodes earlier, see :meth:`FleetBatch.reset`).
"""

from __future__ import annotations

import numpy as np

from shepherd_core import dynamics
from shepherd_core.geometry import Obstacles, facing_yaw
from shepherd_core.metrics import chi
from shepherd_core.params import HerdingConfig, Params, TrackingConfig, TrainingConfig, load_herding, load_tracking
from shepherd_core.rollout import herder_views, robot_commands
from shepherd_core.scenario import sample_scenario
from shepherd_core.selection import herder_commands
from shepherd_core.unicycle import command_limit


class FleetBatch:
    """E episodes of N herders, M targets and C obstacles (``training.fleet_*``) as E * N rows.

    The trainer's env interface (that of :class:`~shepherd_core.driving_env.DrivingBatch`):
    ``reset(rows)`` restarts the episodes of those rows, ``observations()`` (E N, 6) = [H, T*, P]
    ((E N, 8) with ``heading_obs``, [H, T*, P, d]; zeros where a herder has no target),
    ``step(actions (E N, 2))`` -> reward, terminated, truncated (E N,), plus ``acting`` (E N,)
    bool. One generator draws every episode's scenario, headings and noise. State (a.u., rad):
    herders (E, N, 2) axle centres, targets (E, M, 2), center (E, C, 2), yaw and direction
    (E, N), steps (E N,) (each row its episode's).
    """

    STATE = ("herders", "targets", "center", "yaw", "direction", "steps", "limit")
    """The attributes a training checkpoint saves and restores."""

    def __init__(
        self,
        num_envs: int,
        params: Params,
        training: TrainingConfig,
        rng: np.random.Generator,
        tracking: TrackingConfig | None = None,
        heading_obs: bool = False,
        herding: HerdingConfig | None = None,
    ) -> None:
        n = training.fleet_herders
        if n < 1 or num_envs % n:
            raise ValueError(f"num_envs {num_envs} must be a multiple of training.fleet_herders ({n})")
        if heading_obs and not params.unicycle:
            raise ValueError("a heading observation needs unicycle herders (herder_model: unicycle)")
        self.params, self.training, self.rng, self.num_envs = params, training, rng, num_envs
        self.tracking = (tracking if tracking is not None else load_tracking()) if params.unicycle else None
        self.command_limit = command_limit(params, self.tracking)
        self.herding = herding if herding is not None else load_herding()
        self.heading_obs = heading_obs
        self.max_steps = training.episode_steps_fleet
        e, m, c = num_envs // n, training.fleet_targets, training.fleet_obstacles
        self.herders = np.zeros((e, n, 2))
        self.targets = np.zeros((e, m, 2))
        self.center = np.zeros((e, c, 2))
        self.yaw = np.zeros((e, n))
        self.direction = np.ones((e, n))
        self.steps = np.zeros(num_envs, dtype=np.int64)  # per row: the episode's step count
        self.limit = np.full(num_envs, self.max_steps, dtype=np.int64)  # per row: its episode's step limit
        self._obs: np.ndarray | None = None
        self._acting = np.zeros(num_envs, dtype=bool)
        self._idle: np.ndarray | None = None  # (E, N, 2) the idle rule's commands, NaN on acting rows

    @property
    def shape(self) -> tuple[int, int]:
        """(E, N): episodes, herders per episode."""
        return self.herders.shape[:2]

    @property
    def obstacles(self) -> Obstacles:
        return Obstacles(self.center, facing_yaw(self.center))

    @property
    def acting(self) -> np.ndarray:
        """(E N,) bool: the rows whose herder has a target in the current state (they drive with the policy)."""
        self.observations()
        return self._acting

    def reset(self, indices: np.ndarray | None = None) -> None:
        """Sample new episodes for the episodes of the rows in ``indices``.

        Default: all, the first episodes, whose step limits are drawn uniform in 1..max_steps so that
        the episodes end at different times (a batch of updates then holds every phase of the
        task, not one cohort's); every later episode runs up to ``max_steps``.
        """
        e_count, n = self.shape
        episodes = range(e_count) if indices is None else np.unique(np.asarray(indices) // n)
        if indices is None:
            self.limit[:] = np.repeat(self.rng.integers(1, self.max_steps + 1, e_count), n)
        p, tr = self.params, self.training
        for e in episodes:
            scenario = sample_scenario(self.rng, n, tr.fleet_targets, tr.fleet_obstacles, p)
            self.herders[e], self.targets[e] = scenario.herders, scenario.targets
            self.center[e] = scenario.obstacle_centers
            self.yaw[e] = self.rng.uniform(-np.pi, np.pi, n) if p.unicycle else 0.0
            self.direction[e] = 1.0
            self.steps[e * n : (e + 1) * n] = 0
            if indices is not None:
                self.limit[e * n : (e + 1) * n] = self.max_steps
        self._obs = None

    def observations(self) -> np.ndarray:
        """The driving observations (E N, 6 | 8) of the current state, as the closed loop computes them."""
        if self._obs is None:
            capture = _Capture(8 if self.heading_obs else 6)
            seen, own, heading = herder_views(self.herders, self.yaw, self.params, self.tracking, self.direction)
            t = self.steps[:: self.shape[1]] * self.params.dt
            self._idle = herder_commands(
                capture,
                seen,
                self.targets,
                self.obstacles,
                self.params,
                herding=self.herding,
                t=t,
                own=own,
                heading=heading,
            )
            self._acting = np.isnan(self._idle[..., 0]).reshape(-1)
            self._obs = np.zeros((self.num_envs, capture.inputs))
            if capture.seen is not None:
                self._obs[self._acting] = capture.seen
        return self._obs

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Advance every episode one step; ``actions`` (E N, 2) a.u./s drive the ``acting`` rows.

        Returns reward, terminated (chi >= chi*) and truncated (step limit), each (E N,).
        Finished episodes are not reset here.
        """
        n = self.shape[1]
        p, tr = self.params, self.training
        acting = self.acting.copy()
        u = dynamics.limit_command(np.asarray(actions, dtype=float), p.herder_speed, self.command_limit)
        holonomic = self._idle.copy()
        holonomic.reshape(-1, 2)[acting] = u[acting]
        commands = robot_commands(holonomic, self.yaw, p, self.tracking, self.direction)
        noise = self.rng.standard_normal(self.targets.shape)
        self.herders, self.targets, self.yaw = dynamics.step_unicycle(
            self.herders, self.targets, commands, self.obstacles, noise, p, self.yaw
        )
        self.steps += 1
        self._obs = None
        obs = self.observations()
        if tr.fleet_reward == "team":
            outside = np.maximum(np.hypot(self.targets[..., 0], self.targets[..., 1]) - p.goal_radius, 0.0)
            goal = np.repeat(outside.mean(axis=1), n)
        else:
            goal = np.where(self._acting, np.hypot(obs[:, 2], obs[:, 3]) - p.goal_radius, 0.0)
        approach = np.where(self._acting, np.hypot(*(obs[:, 2:4] - self.herders.reshape(-1, 2)).T), 0.0)
        effort = np.where(acting, np.hypot(u[:, 0], u[:, 1]), 0.0) / tr.effort_scale
        reward = -tr.k_s * goal - tr.k_a * approach - tr.k_c * effort
        gathered = chi(self.targets, p.goal_radius) >= p.chi_star - 1e-12
        terminated = np.repeat(gathered, n)
        truncated = ~terminated & (self.steps >= self.limit)
        return reward, terminated, truncated


class _Capture:
    """A controller for :func:`~shepherd_core.selection.herder_commands` that keeps the observations
    (K, inputs) it is called with (``seen``) and answers NaN commands (K, 2), which mark those rows."""

    def __init__(self, inputs: int) -> None:
        self.inputs, self.seen = inputs, None

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        self.seen = np.array(obs, dtype=float)
        return np.full((len(obs), 2), np.nan)
