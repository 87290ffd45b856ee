"""The PettingZoo ParallelEnv of one multi-agent herding episode: a batch of one of :class:`HerdingBatch`.

Agents ``herder_0`` .. ``herder_{N-1}``; spaces, rewards and the rule: :mod:`shepherd_core.marl.spaces`,
:mod:`shepherd_core.marl.rewards`, :mod:`shepherd_core.marl.rule`. ``reset(seed=s)`` starts the
evaluator's episode of seed s; a reset without a seed takes the seed after the last one (the first
one, unseeded, draws it from the OS's entropy). A herder lost to the ``kill`` settings is terminated
at the step it stops and leaves ``agents`` (agents never come back in PettingZoo, so ``revive_at``
is refused). ``infos[agent]`` carries the episode's chi, t_g (s, None until chi* is reached), steps and
contact counts, and whether the herder has a target T*. ``render()`` (``render_mode="rgb_array"``)
draws the state with the animation's frame renderer.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from shepherd_core.marl.batch import HerdingBatch
from shepherd_core.scenario import ScenarioError

SEED_TRIES = 1000  # an unseeded reset skips at most this many infeasible seeds


class HerdingParallelEnv(ParallelEnv):
    """N herders, M targets, C obstacles; the other keyword arguments are :class:`HerdingBatch`'s."""

    metadata = {"name": "herding_v0", "render_modes": ["rgb_array"], "is_parallelizable": True, "render_fps": 10}

    def __init__(
        self, herders: int = 10, targets: int = 100, obstacles: int = 3, render_mode: str | None = None, **kwargs: Any
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if kwargs.get("revive_at") is not None:
            raise ValueError("revive_at: a lost herder cannot rejoin a PettingZoo episode (use HerdingBatch)")
        self.batch = HerdingBatch(herders, targets, obstacles, **kwargs)
        self.render_mode = render_mode
        self.possible_agents = [f"herder_{j}" for j in range(herders)]
        self.agents: list[str] = []
        self._index = {a: j for j, a in enumerate(self.possible_agents)}
        self._observation_spaces = {a: _copy(self.batch.observation_space) for a in self.possible_agents}
        self._action_spaces = {a: _copy(self.batch.action_space) for a in self.possible_agents}
        self._next_seed: int | None = None
        self.seed: int | None = None

    def observation_space(self, agent: str) -> spaces.Box:
        """The agent's observation Box (its own object, the same at every call)."""
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Box:
        """The agent's action Box (its own object and random generator, the same at every call)."""
        return self._action_spaces[agent]

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        """Start the evaluator's episode of ``seed`` (None: the seed after the last one); ``options`` unused."""
        if seed is not None:
            self.batch.reset([int(seed)])
            self.seed = int(seed)
        else:
            self._reset_unseeded()
        self._next_seed = self.seed + 1
        self.agents = self._alive()
        return self._observations(), self._infos()

    def _reset_unseeded(self) -> None:
        start = self._next_seed
        if start is None:
            start = int(np.random.SeedSequence().entropy % 2**31)
        for s in range(start, start + SEED_TRIES):
            try:
                self.batch.reset([s])
            except ScenarioError:
                continue
            self.seed = s
            return
        raise ScenarioError(f"no feasible seed in {start}..{start + SEED_TRIES - 1}")

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        """One step dt; a live agent without an action stands still (zero command)."""
        if self.batch.sim is None:
            raise RuntimeError("call reset() before step()")
        before = self.agents
        a = np.zeros((1, len(self.possible_agents), 2))
        for agent, act in actions.items():
            if agent in self._index:
                a[0, self._index[agent]] = np.asarray(act, dtype=float).reshape(2)
        result = self.batch.step(a)
        idx = [self._index[x] for x in before]
        obs = {x: result.obs[0, j] for x, j in zip(before, idx)}
        rewards = {x: float(result.reward[0, j]) for x, j in zip(before, idx)}
        terminated = {x: bool(result.terminated[0, j]) for x, j in zip(before, idx)}
        truncated = {x: bool(result.truncated[0, j]) for x, j in zip(before, idx)}
        infos = self._infos(before)
        self.agents = self._alive()
        return obs, rewards, terminated, truncated, infos

    def rule_actions(self) -> dict[str, np.ndarray]:
        """The committed rule's action of every live agent, from what it senses (:meth:`HerdingBatch.rule_actions`)."""
        commands = self.batch.rule_actions()
        return {x: commands[0, self._index[x]] for x in self.agents}

    def _alive(self) -> list[str]:
        alive = self.batch.alive[0]
        return [x for x in self.possible_agents if alive[self._index[x]]]

    def _observations(self) -> dict[str, np.ndarray]:
        return {x: self.batch.obs[0, self._index[x]] for x in self.agents}

    def _infos(self, agents: list[str] | None = None) -> dict[str, dict]:
        info = self.batch.info(0)
        has = self.batch.has_target[0]
        agents = self.agents if agents is None else agents
        return {x: {**info, "has_target": bool(has[self._index[x]])} for x in agents}

    def render(self) -> np.ndarray | None:
        """The current state as pixels (H, W, 3) uint8 (``render_mode="rgb_array"``; None otherwise)."""
        if self.render_mode != "rgb_array" or self.batch.sim is None:
            return None
        from shepherd_core.marl.render import render_state

        return render_state(self.batch, 0, self.seed)

    def close(self) -> None:
        pass


def _copy(space: spaces.Box) -> spaces.Box:
    """An independent copy of a Box (its own random generator, for per-agent seeding)."""
    return spaces.Box(space.low, space.high, dtype=space.dtype)
