"""A batch of seeded shepherding episodes: the one episode runner behind the world node and the evaluator.

Episode ``b`` owns ``numpy.random.default_rng(seeds[b])``: it samples the episode's
scenario and then its noise, one draw per step, so a batch of B episodes reproduces B
single-episode runs bit for bit. Shapes: herders (B, N, 2), targets (B, M, 2), herder headings
``yaw`` (B, N) rad (unicycle herders, ``Params.herder_model``; zeros for holonomic ones), drawn
from a stream of their own (:func:`initial_headings`). Robot targets
(``Params.target_model: unicycle_robots``): their headings, held commands and command phase in
``target_robots`` (:mod:`shepherd_core.target_robots`); they use the draw of every command step.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from shepherd_core import dynamics
from shepherd_core.batch_rows import load_rows
from shepherd_core.geometry import Obstacles, facing_yaw
from shepherd_core.hold import HoldTracker
from shepherd_core.kernels.noise import fill_normals, state_addresses
from shepherd_core.metrics import EpisodeSummary, MetricsTracker
from shepherd_core.params import Params, TrackingConfig, TrainingConfig
from shepherd_core.scenario import Scenario, sample_scenario, sample_scenario_1h1t
from shepherd_core.target_robots import TargetRobots


HEADING_SALT = 0x7E4D1A6


def initial_headings(seeds: Sequence[int], num_herders: int) -> np.ndarray:
    """(B, N) initial headings of unicycle herders, rad, uniform in [-pi, pi): episode b's from
    ``numpy.random.default_rng([seeds[b], HEADING_SALT])``, a stream of their own, so the
    positions and the noise stay those of the holonomic episode of the same seed."""
    return np.array(
        [np.random.default_rng([s, HEADING_SALT]).uniform(-np.pi, np.pi, num_herders) for s in seeds], dtype=float
    ).reshape(len(seeds), num_herders)


class BatchSim:
    """B independent episodes stepped together; finished episodes freeze."""

    def __init__(
        self,
        params: Params,
        scenarios: Sequence[Scenario],
        rngs: Sequence[np.random.Generator],
        seeds: Sequence[int],
        max_steps: int,
        headings: np.ndarray | None = None,
        hold_steps: int = 0,
        tracking: TrackingConfig | None = None,
    ) -> None:
        """``headings`` (B, N) the herders' initial headings (None: :func:`initial_headings` for
        unicycles); ``tracking`` the point-offset law robot targets track with
        (``params.target_model: unicycle_robots``; None: ``unicycle.yaml``)."""
        self.params = params
        self.seeds = list(seeds)
        self.rngs = list(rngs)
        self.max_steps = max_steps
        self.herders = np.stack([s.herders for s in scenarios]).astype(float)
        self.targets = np.stack([s.targets for s in scenarios]).astype(float)
        if headings is None:
            n = self.herders.shape[1]
            headings = initial_headings(self.seeds, n) if params.unicycle else np.zeros((len(self.seeds), n))
        self.yaw = np.array(headings, dtype=float).reshape(self.herders.shape[:2])
        """(B, N) the herders' headings, rad in [-pi, pi] (0 for holonomic herders)."""
        self.target_robots = TargetRobots.start(params, self.seeds, self.targets.shape[1], tracking)
        """Robot targets' headings, held commands, noise, directions and phase (zero-size for points)."""
        centers = np.stack([s.obstacle_centers for s in scenarios]).astype(float)
        self.obstacles = Obstacles(centers, facing_yaw(centers))
        self.metrics = MetricsTracker(len(scenarios), self.herders.shape[1], params)
        self.metrics.start(self.targets)
        self.hold = HoldTracker(len(scenarios), self.targets.shape[1], hold_steps, params.goal_radius)
        """The hold phase (:mod:`shepherd_core.hold`): episodes run ``hold_steps`` steps past t_g."""
        self.hold.start(self.targets, self.metrics)
        # scratch of step(): the noise and the kernel's outputs (copied back into herders/targets)
        self._noise = np.zeros_like(self.targets)
        self._noise_for: list[np.random.Generator] = []
        self._noise_at: np.ndarray | None = None
        self._next = (np.empty_like(self.herders), np.empty_like(self.targets), np.empty_like(self.yaw))

    @classmethod
    def sample(
        cls,
        params: Params,
        num_herders: int,
        num_targets: int,
        num_obstacles: int,
        seeds: Sequence[int],
        max_steps: int | None = None,
        hold_steps: int = 0,
    ) -> "BatchSim":
        """Episodes with N herders, M targets and C obstacles sampled as in Sec. VI; ``hold_steps``
        steps past t_g (:mod:`shepherd_core.hold`)."""
        rngs = [np.random.default_rng(s) for s in seeds]
        scenarios = [sample_scenario(r, num_herders, num_targets, num_obstacles, params) for r in rngs]
        limit = params.episode_steps_multi if max_steps is None else max_steps
        return cls(params, scenarios, rngs, seeds, limit, hold_steps=hold_steps)

    @classmethod
    def sample_1h1t(
        cls,
        params: Params,
        training: TrainingConfig,
        seeds: Sequence[int],
        p_obs: float | None = None,
        max_steps: int | None = None,
    ) -> "BatchSim":
        """1H-1T validation episodes with the training curriculum: target in the cone w.p. ``p_obs``
        (default ``training.p_obs``), ``max_steps`` steps at most (default ``training.episode_steps_1h1t``)."""
        rngs = [np.random.default_rng(s) for s in seeds]
        scenarios = [sample_scenario_1h1t(r, params, training, p_obs)[0] for r in rngs]
        return cls(params, scenarios, rngs, seeds, training.episode_steps_1h1t if max_steps is None else max_steps)

    @property
    def size(self) -> int:
        return len(self.seeds)

    @property
    def done(self) -> np.ndarray:
        """(B,) episodes that reached chi* (and held it ``hold_steps`` steps) or, not gathered, the step limit."""
        gathered = self.metrics.gathered
        if not self.hold.hold_steps:
            return gathered | (self.metrics.steps >= self.max_steps)
        return np.where(gathered, self.hold.done(self.metrics), self.metrics.steps >= self.max_steps)

    @property
    def target_yaw(self) -> np.ndarray:
        """(B, M) the targets' headings, rad: the robot targets' (a view), zeros for points."""
        if self.target_robots.enabled:
            return self.target_robots.yaw
        return np.zeros(self.targets.shape[:2])

    @property
    def chi(self) -> np.ndarray:
        return self.metrics.chi

    def active_indices(self) -> np.ndarray:
        """Indices of the unfinished episodes."""
        return np.flatnonzero(~self.done)

    def step(self, commands: np.ndarray, indices: np.ndarray | None = None) -> None:
        """Advance unfinished episodes by dt.

        commands: (B, N, 2) for every episode, or (len(indices), N, 2) when ``indices`` (the
        active episodes, from :meth:`active_indices`) is given: velocities in a.u./s for
        holonomic herders, (v a.u./s, omega rad/s) for unicycles (``params.herder_model``; see
        :func:`shepherd_core.unicycle.track` for the conversion). Only unfinished episodes are
        computed and each draws noise from its own generator.
        """
        idx = self.active_indices() if indices is None else np.asarray(indices)
        if idx.size == 0:
            return
        if indices is not None:
            full = np.zeros_like(self.herders)
            full[idx] = commands
            commands = full
        episodes = np.zeros(self.size, dtype=bool)
        episodes[idx] = True
        if self._noise_addresses() is not None:
            fill_normals(self._noise_at, episodes, self._noise)
        else:
            for b in idx:
                self.rngs[b].standard_normal(out=self._noise[b])
        herders, targets, yaw = self._next
        dynamics.step_and_measure(
            self.herders,
            self.targets,
            commands,
            self.obstacles,
            self._noise,
            episodes,
            herders,
            targets,
            self.metrics,
            self.params,
            self.yaw,
            yaw,
            self.target_robots,
        )
        self.herders[...] = herders
        self.targets[...] = targets
        self.yaw[...] = yaw
        self.hold.update(self.targets, self.metrics, episodes)

    def load(self, rows: np.ndarray, fresh: "BatchSim") -> None:
        """Episodes ``rows`` (K,) of this batch become the K episodes of ``fresh`` (a batch of the
        same N, M, C, physics, limit and hold, not yet stepped), as if they had started in it: a
        batch's episodes are independent, so their steps and records are those of ``fresh`` run
        alone (:class:`shepherd_core.feed.Feed` refills finished slots this way)."""
        rows = np.asarray(rows, dtype=np.int64)
        load_rows(self, fresh, rows, ("herders", "targets", "yaw"))
        for k, b in enumerate(rows):
            self.seeds[b], self.rngs[b] = fresh.seeds[k], fresh.rngs[k]
        centers, yaw = self.obstacles.centers.copy(), self.obstacles.yaw.copy()
        centers[rows], yaw[rows] = fresh.obstacles.centers, fresh.obstacles.yaw
        self.obstacles = Obstacles(centers, yaw)  # a new set: its cached kernel arrays are the new ones
        self.target_robots.load(rows, fresh.target_robots)
        self.metrics.load(rows, fresh.metrics)
        self.hold.load(rows, fresh.hold)

    def _noise_addresses(self) -> np.ndarray | None:
        """Where each episode's PCG64 state lies, for drawing every episode's noise in one kernel call
        (kernels.noise: numpy's arithmetic on numpy's state); None: each generator draws its own.
        Taken again whenever ``rngs`` holds other generators than it was taken for (a load, a copy);
        ``_noise_for`` keeps those alive, so an address never outlives its generator."""
        # list equality compares generators by identity (they define no __eq__), in C: ~1 us, not 36
        if self._noise_for != self.rngs:
            self._noise_for = list(self.rngs)
            self._noise_at = state_addresses(self._noise_for)
        return self._noise_at

    def __getstate__(self) -> dict:
        """Pickled and copied without the noise addresses (they are this process's, of these generators)."""
        state = dict(self.__dict__)
        state["_noise_for"], state["_noise_at"] = [], None
        return state

    def summaries(self, indices: Sequence[int] | None = None) -> list[EpisodeSummary]:
        """The records of episodes ``indices`` (default: all, in order)."""
        rows = range(self.size) if indices is None else indices
        out = [self.metrics.summary(b, self.seeds[b]) for b in rows]
        if self.hold.hold_steps:
            for b, s in zip(rows, out):
                s.hold = self.hold.record(b, self.targets[b], self.params.dt, s.success)
        return out
