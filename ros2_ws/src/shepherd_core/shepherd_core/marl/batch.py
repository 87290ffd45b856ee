"""B multi-agent herding episodes at once: the batched interface of the PettingZoo env.

A thin adapter over :class:`shepherd_core.sim.BatchSim` (the evaluator's episodes, physics and
seeding: episode b of ``reset(seeds)`` is the evaluator's episode of ``seeds[b]``), with the
observations of :mod:`shepherd_core.marl.spaces`, the rewards of :mod:`shepherd_core.marl.rewards`
and the herder loss of :class:`shepherd_core.rollout.HerderLoss`. Arrays: actions (B, N, 2),
observations (B, N, D) float32, rewards (B, N), terminated / truncated (B, N) (per herder),
``alive`` (B, N) the herders that are agents now. Episodes are independent, so a batch of B equals B
batches of one bit for bit (:class:`shepherd_core.marl.parallel.HerdingParallelEnv` is one).
"""

from __future__ import annotations

from typing import NamedTuple, Sequence

import numpy as np

from shepherd_core.hold import hold_steps_of
from shepherd_core.marl.rewards import herder_rewards, team_reward
from shepherd_core.marl.rule import RuleState
from shepherd_core.marl.settings import MarlConfig, load_marl
from shepherd_core.marl.spaces import Hints, action_space, observation_space, observations
from shepherd_core.params import HerdingConfig, Params, TrackingConfig, load_herding, load_params, load_tracking
from shepherd_core.rollout import HerderLoss
from shepherd_core.scenario import check_scenario_args
from shepherd_core.sim import BatchSim


class StepResult(NamedTuple):
    """One step of every episode: observations (B, N, D) float32, rewards (B, N), terminated and
    truncated (B, N) bool (per herder: its episode ended, or it was lost this step), alive (B, N) bool
    (the herders that are agents after the step)."""

    obs: np.ndarray
    reward: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    alive: np.ndarray


class HerdingBatch:
    """B episodes of N herders, M targets and C obstacles (Sec. VI's scenarios), stepped together.

    ``params`` (default shepherd.yaml; ``herder_model`` overrides its herder model), ``config``
    (default marl.yaml), ``herding`` the baseline's idle rule and ``tracking`` the unicycles'
    law (defaults: the packaged files), ``sensing_radius`` xi a.u. (None: unlimited, the paper's),
    ``kill`` herders lost at ``kill_at`` s (back at ``revive_at`` s, None: never; which ones is
    drawn from the episode's seed, as in the evaluator), ``hold_s`` s each episode runs past t_g.
    Bad arguments raise ValueError with one line.
    """

    def __init__(
        self,
        herders: int,
        targets: int,
        obstacles: int,
        params: Params | None = None,
        config: MarlConfig | None = None,
        sensing_radius: float | None = None,
        herding: HerdingConfig | None = None,
        tracking: TrackingConfig | None = None,
        kill: int = 0,
        kill_at: float = 10.0,
        revive_at: float | None = None,
        hold_s: float = 0.0,
        herder_model: str | None = None,
    ) -> None:
        params = load_params() if params is None else params
        self.params = params.replace(herder_model=herder_model) if herder_model is not None else params
        check_scenario_args(herders, targets, obstacles, self.params)
        if sensing_radius is not None and not sensing_radius > 0:
            raise ValueError(f"sensing_radius must be > 0 a.u. (None: unlimited), got {sensing_radius}")
        if not 0 <= kill <= herders:
            raise ValueError(f"kill must be in 0..{herders} (the herders), got {kill}")
        if revive_at is not None and not revive_at > kill_at:
            raise ValueError(f"revive_at must be after kill_at ({kill_at} s), got {revive_at}")
        self.shape = (herders, targets, obstacles)
        self.config = load_marl() if config is None else config
        self.sensing_radius = sensing_radius
        self.herding = load_herding() if herding is None else herding
        self.tracking = (load_tracking() if tracking is None else tracking) if self.params.unicycle else None
        self.loss = HerderLoss(kill, kill_at, revive_at) if kill else None
        self.hold_steps = hold_steps_of(hold_s, self.params.dt)
        self.max_steps = self.config.steps(self.params)
        self.observation_space = observation_space(self.config, self.params.unicycle)
        self.action_space = action_space(self.params)
        high = self.params.unicycle_v_max, self.params.policy_omega_max
        self._high = np.array(high if self.params.unicycle else (self.params.herder_speed,) * 2)
        self.sim: BatchSim | None = None
        self.rule: RuleState | None = None

    def _sample(self, seeds: Sequence[int]) -> BatchSim:
        return BatchSim.sample(self.params, *self.shape, list(seeds), self.max_steps, self.hold_steps)

    def reset(self, seeds: Sequence[int]) -> np.ndarray:
        """Start episode b from ``seeds[b]`` (the evaluator's episode of that seed); returns the observations
        (B, N, D). ScenarioError (a ValueError) for a seed whose obstacle layout cannot be sampled."""
        self.sim = self._sample(seeds)
        self.rule = None
        self._hints = Hints(self.sim.herders.shape[:2], self.config)
        self._observe()
        return self.obs

    def reset_rows(self, rows: np.ndarray, seeds: Sequence[int]) -> None:
        """Episodes ``rows`` (K,) start anew from ``seeds`` (K,), the others run on (autoreset of a trainer)."""
        rows = np.asarray(rows, dtype=np.int64)
        self.sim.load(rows, self._sample(seeds))
        if self.rule is not None:
            self.rule.load(rows, self.sim)
        self._observe()

    def _observe(self) -> None:
        sim = self.sim
        active = self.loss.active(sim) if self.loss is not None else None
        live = ~sim.done
        self.alive = (np.ones(sim.herders.shape[:2], dtype=bool) if active is None else active) & live[:, None]
        # every episode's, so that an episode's last step returns its final observation
        self.obs, self.has_target = observations(sim, self.config, self.sensing_radius, active, None, self._hints)

    @property
    def size(self) -> int:
        return self.sim.size

    @property
    def done(self) -> np.ndarray:
        """(B,) bool: the episodes that ended (chi* reached and held, or the step cap)."""
        return self.sim.done

    def step(self, actions: np.ndarray) -> StepResult:
        """Advance every unfinished episode one step dt with ``actions`` (B, N, 2), clipped to the action
        space; lost herders' actions are ignored (they stand still). Finished episodes stay as they are."""
        sim = self.sim
        actions = np.asarray(actions, dtype=float)
        if actions.shape != sim.herders.shape:
            raise ValueError(f"actions have shape {actions.shape}, expected {sim.herders.shape} (episodes, herders, 2)")
        commands = np.clip(actions, -self._high, self._high)
        commands[~self.alive] = 0.0
        before = self.alive
        chi, gathered = sim.chi.copy(), sim.metrics.gathered.copy()
        sim.step(commands)
        team = team_reward(chi, sim.chi, gathered, sim.metrics.gathered, self.config, self.params.dt)
        self._observe()
        rho = self.params.goal_radius / self.params.domain_radius
        reward = herder_rewards(team, self.obs, self.has_target, self.config, self.params.unicycle, rho)
        reward = reward * before
        ended = sim.done[:, None] & before
        success = sim.metrics.gathered[:, None]
        terminated = (ended & success) | (before & ~self.alive & ~ended)
        return StepResult(self.obs, reward, terminated, ended & ~success, self.alive)

    def rule_actions(self) -> np.ndarray:
        """The committed rule's actions (B, N, 2) in the current state (:mod:`shepherd_core.marl.rule`),
        from what each herder senses. Its state starts at the first call after a reset: a run whose every
        step takes these actions is the evaluator's run of the same seeds."""
        if self.rule is None:
            self.rule = RuleState(self.sim, self.herding, self.tracking, self.sensing_radius)
        return self.rule.commands(self.sim, self.loss)

    def info(self, b: int) -> dict:
        """Episode b's state: chi, t_g s (None until chi* is reached), the steps made and the contact counts."""
        m = self.sim.metrics
        t_g = float(m.gathering_step[b] * self.params.dt) if m.gathering_step[b] >= 0 else None
        contacts = m.contact_steps[b]
        return {
            "chi": float(m.chi[b]),
            "t_g": t_g,
            "steps": int(m.steps[b]),
            "contact_steps": int(contacts[0]),
            "contact_steps_hh": int(contacts[1]),
            "contact_steps_ht": int(contacts[2]),
            "contact_steps_tt": int(contacts[3]),
        }
