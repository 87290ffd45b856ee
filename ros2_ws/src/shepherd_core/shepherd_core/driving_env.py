"""The 1H-1T driving task (Sec. IV.A): one herder, one target, one obstacle (with
``training.targets`` > 1, one herder and several targets: the 1H-kT task).

:class:`DrivingBatch` steps ``B`` independent episodes as one array operation through the
core's batch step (the training path); :class:`DrivingEnv` is the standard single-episode
Gymnasium env on top of a batch of one. Observation S = [H, T, P] (6,) in a.u., goal at
the origin; action u in [-v_H, v_H]^2 a.u./s. The physics comes from :class:`Params`, the
reward gains, curriculum and episode limit from :class:`TrainingConfig`.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from shepherd_core import dynamics
from shepherd_core.geometry import Obstacles, facing_yaw
from shepherd_core.params import Params, TrackingConfig, TrainingConfig, load_params, load_tracking, load_training
from shepherd_core.scenario import sample_cluster, sample_face_start, sample_scenario_1h1t
from shepherd_core.unicycle import command_limit, driving_headings, driving_points, track


def driving_reward(
    herder: np.ndarray, target: np.ndarray, action: np.ndarray, params: Params, training: TrainingConfig
) -> np.ndarray:
    """r_D of eq. 9, (B,), from herder (B, 2), target (B, 2) and the applied action (B, 2).

    The approach and goal terms apply only while the target is outside the goal disc. The
    paper writes the indicator of Omega_0 minus Omega_G; read literally, a target pushed
    beyond R would stop costing anything, so we use "outside the goal" (docs/training.md, choices where the paper
    is silent).
    The effort term is k_c |u| / effort_scale (see training.yaml for why).
    """
    t_norm = np.hypot(target[:, 0], target[:, 1])
    outside = t_norm > params.goal_radius
    approach = training.k_a * np.hypot(*(target - herder).T)
    goal = training.k_s * (t_norm - params.goal_radius)
    effort = training.k_c * np.hypot(action[:, 0], action[:, 1]) / training.effort_scale
    return -np.where(outside, approach + goal, 0.0) - effort


class DrivingBatch:
    """``B`` 1H-1T episodes stepped together; each is reset on demand.

    positions: herder (B, 2), target (B, 2), obstacle centre (B, 2). One generator drives
    every episode's sampling and noise. Episodes end at ``training.episode_steps_1h1t`` steps
    and start in the cone with probability ``training.p_obs``; such an episode starts with the
    herder at the obstacle's goal-side face with probability ``training.p_face``.

    Unicycle herders (``params.herder_model``): the heading ``yaw`` (B,) rad is drawn at reset
    (uniform, after the positions, from the same generator: holonomic runs draw nothing more),
    the action u is limited as ``tracking.command_limit`` says and converted by ``tracking``
    (default ``config/unicycle.yaml``) with :func:`shepherd_core.unicycle.track`, each episode
    keeping its driving direction ``direction`` (B,) (+1 forwards); the observation's H is the
    point the herder drives (:func:`shepherd_core.unicycle.driving_points`); the reward's
    approach term uses the axle centre and the effort term the holonomic action. With
    ``heading_obs`` the observation also carries the driving direction (``frame_heading``
    policies): (B, 8) = [H, T, P, d] with d the unit vector ``direction`` (cos yaw, sin yaw).

    Several targets (``training.targets`` = k > 1): ``target`` (B, 2) is the first (the
    curriculum's), ``extra`` (B, k - 1, 2) the others, drawn after it within
    ``training.cluster_radius`` (:func:`~shepherd_core.scenario.sample_cluster`). The observation's
    T and the reward's target are the farthest of them outside the goal (:meth:`selected`); an
    episode terminates when every one is in the goal. k = 1 draws and steps exactly as before.
    """

    STATE = ("herder", "target", "center", "in_cone", "steps", "yaw", "direction", "extra")
    """The attributes a training checkpoint saves and restores."""

    def __init__(
        self,
        num_envs: int,
        params: Params,
        training: TrainingConfig,
        rng: np.random.Generator,
        tracking: TrackingConfig | None = None,
        heading_obs: bool = False,
    ) -> None:
        if heading_obs and not params.unicycle:
            raise ValueError("a heading observation needs unicycle herders (herder_model: unicycle)")
        self.heading_obs = heading_obs
        self.params = params
        self.tracking = (tracking if tracking is not None else load_tracking()) if params.unicycle else None
        self.yaw = np.zeros(num_envs)
        self.direction = np.ones(num_envs)
        self.command_limit = command_limit(params, self.tracking)
        self.training = training
        self.rng = rng
        self.num_envs = num_envs
        self.max_steps = training.episode_steps_1h1t
        self.herder = np.zeros((num_envs, 2))
        self.target = np.zeros((num_envs, 2))
        self.extra = np.zeros((num_envs, training.targets - 1, 2))
        self.center = np.zeros((num_envs, 2))
        self.in_cone = np.zeros(num_envs, dtype=bool)
        self.steps = np.zeros(num_envs, dtype=np.int64)

    def reset(self, indices: np.ndarray | None = None) -> None:
        """Sample new initial conditions for the episodes in ``indices`` (default: all)."""
        indices = np.arange(self.num_envs) if indices is None else indices
        for i in indices:
            scenario, cone = sample_scenario_1h1t(self.rng, self.params, self.training)
            self.herder[i] = scenario.herders[0]
            self.target[i] = scenario.targets[0]
            self.center[i] = scenario.obstacle_centers[0]
            self.in_cone[i] = cone
            self.steps[i] = 0
            # p_face = 0 draws nothing: runs without face starts keep their random stream
            if cone and self.training.p_face > 0 and self.rng.random() < self.training.p_face:
                self.herder[i] = sample_face_start(self.rng, self.center[i], self.params)
            if self.tracking is not None:
                self.yaw[i] = self.rng.uniform(-np.pi, np.pi)
                self.direction[i] = 1.0
            if self.extra.shape[1] > 0:
                obstacle = self.obstacles.take([i])  # episode i's, a batch of one
                self.extra[i] = sample_cluster(
                    self.rng, self.extra.shape[1], self.target[i], self.training.cluster_radius, obstacle, self.params
                )

    @property
    def acting(self) -> np.ndarray:
        """(B,) bool, all True: every episode's herder drives with the policy (see FleetBatch)."""
        return np.ones(self.num_envs, dtype=bool)

    @property
    def targets(self) -> np.ndarray:
        """Every target of every episode, (B, k, 2): the first, then ``extra``."""
        return np.concatenate((self.target[:, None], self.extra), axis=1)

    def selected(self) -> np.ndarray:
        """The target each herder drives, (B, 2): the farthest from the goal centre (the paper's
        selection with one herder; while all are in the goal, the farthest of those)."""
        if self.extra.shape[1] == 0:
            return self.target
        targets = self.targets
        far = np.argmax(np.hypot(targets[..., 0], targets[..., 1]), axis=1)
        return targets[np.arange(self.num_envs), far]

    def observations(self) -> np.ndarray:
        """S = [H, T, P] for every episode, (B, 6); (B, 8) with ``heading_obs``."""
        seen = (
            self.herder
            if self.tracking is None
            else driving_points(self.herder, self.yaw, self.tracking, self.direction)
        )
        parts = (seen, self.selected(), self.center)
        if self.heading_obs:
            parts += (driving_headings(self.yaw, self.direction),)
        return np.concatenate(parts, axis=1)

    @property
    def obstacles(self) -> Obstacles:
        c = self.center[:, None, :]
        return Obstacles(c, facing_yaw(c))

    def step(self, actions: np.ndarray, noise: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Advance all episodes one step with ``actions`` (B, 2).

        Returns reward (B,), terminated (B,) (target reached the goal) and truncated (B,)
        (episode limit). Finished episodes are not reset here.
        """
        u = dynamics.limit_command(np.asarray(actions, dtype=float), self.params.herder_speed, self.command_limit)
        if noise is None:
            noise = self.rng.standard_normal((self.num_envs, self.training.targets, 2))
        if self.tracking is None:
            herders, targets = dynamics.step(
                self.herder[:, None], self.targets, u[:, None], self.obstacles, noise, self.params
            )
        else:
            vw = track(
                u, self.yaw, self.tracking, self.params.unicycle_v_max, self.params.policy_omega_max, self.direction
            )
            herders, targets, yaw = dynamics.step_unicycle(
                self.herder[:, None], self.targets, vw[:, None], self.obstacles, noise, self.params, self.yaw
            )
            self.yaw = yaw[:, 0]
        self.herder, self.target, self.extra = herders[:, 0], targets[:, 0], targets[:, 1:]
        self.steps += 1
        reward = driving_reward(self.herder, self.selected(), u, self.params, self.training)
        terminated = (np.hypot(targets[..., 0], targets[..., 1]) <= self.params.goal_radius).all(axis=1)
        truncated = ~terminated & (self.steps >= self.max_steps)
        return reward, terminated, truncated


class DrivingEnv(gym.Env):
    """Gymnasium env of one 1H-1T episode (S = [H, T, P], u in [-v_H, v_H]^2).

    ``params`` and ``training`` default to the packaged files; ``max_steps`` and ``p_obs``
    (e.g. as ``gymnasium.make`` keyword arguments) override the training config's
    ``episode_steps_1h1t`` and ``p_obs``, validated the same way.
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        params: Params | None = None,
        training: TrainingConfig | None = None,
        max_steps: int | None = None,
        p_obs: float | None = None,
    ) -> None:
        self.params = params if params is not None else load_params()
        training = training if training is not None else load_training()
        overrides = {k: v for k, v in (("episode_steps_1h1t", max_steps), ("p_obs", p_obs)) if v is not None}
        self.training = training.replace(**overrides) if overrides else training
        bound = np.float32(4.0 * self.params.domain_radius)
        self.observation_space = gym.spaces.Box(-bound, bound, shape=(6,), dtype=np.float32)
        v = np.float32(self.params.herder_speed)
        self.action_space = gym.spaces.Box(-v, v, shape=(2,), dtype=np.float32)
        self._batch: DrivingBatch | None = None

    def _obs(self) -> np.ndarray:
        # Agents can be pushed beyond R; clip only to keep the observation inside its space.
        obs = self._batch.observations()[0]
        return np.clip(obs, self.observation_space.low, self.observation_space.high).astype(np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        self._batch = DrivingBatch(1, self.params, self.training, self.np_random)
        self._batch.reset()
        return self._obs(), {"in_cone": bool(self._batch.in_cone[0])}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        if self._batch is None:
            raise RuntimeError("call reset() before step()")
        reward, terminated, truncated = self._batch.step(np.asarray(action, dtype=float).reshape(1, 2))
        info = {"success": bool(terminated[0])}
        return self._obs(), float(reward[0]), bool(terminated[0]), bool(truncated[0]), info
