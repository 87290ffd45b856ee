"""The PPO rollout's forward passes through the project's inference kernel (``controllers/policy_kernel.py``).

:class:`KernelNetworks` packs the live :class:`~shepherd_core.learn.networks.ActorCritic`'s actor and critic
(their input stage and MLP) for :func:`~shepherd_core.controllers.policy_kernel.network_outputs`, and gives what
``agent.actor`` and ``agent.value`` give under ``no_grad``: the action mean (K, 2) in the world frame in units of
v_H (no clip, no action scale) and the value (K,), float32 tensors, equal to torch's up to the last bits
(float32 sums in another order). The weights are copied when it is made: the trainer makes one per update,
after the optimizer's steps, and the rollout's steps share it.

:func:`noise_generator` is the numpy generator the rollout draws the actions' standard normal noise from.
:class:`ValuesBehind` computes the rollout's values V(s_t) in a worker thread a few steps behind the rollout:
a row's value does not depend on the rows computed with it, so they are the bits of one call per step.
"""

from __future__ import annotations

from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np
import torch

from shepherd_core.controllers.policy_kernel import NetworkWeights, network_outputs, stage_weights
from shepherd_core.learn.networks import ActorCritic, FrameActor

NOISE_STREAM = 1
"""The noise generator's spawn key under the run's seed: a stream of its own, independent of the env's
``default_rng(seed)``."""


def noise_generator(seed: int) -> np.random.Generator:
    """The rollout's noise generator of a run with ``seed`` (its state goes into the checkpoint)."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(NOISE_STREAM,)))


def pack_agent(agent: ActorCritic) -> tuple[NetworkWeights, NetworkWeights]:
    """The actor's and the critic's packed weights (the action scale is 1: the kernel's outputs are raw)."""
    actor = agent.actor
    stage, net = (actor.features, actor.net) if isinstance(actor, FrameActor) else (actor[0], actor[1])
    packed = stage_weights(stage, net, 1.0), stage_weights(agent.critic[0], agent.critic[1], 1.0)
    if None in packed:
        raise ValueError(
            "the agent's actor or critic is no input stage followed by a ReLU MLP: the kernel cannot run it"
        )
    return packed


def _outputs(net: NetworkWeights, obs: torch.Tensor, rotate: bool) -> np.ndarray:
    obs32 = np.ascontiguousarray(obs.detach().numpy(), dtype=np.float32)
    return network_outputs(obs32, net.weights, net.biases, net.dims, net.stage, net.feature_map, net.consts, rotate)


class KernelNetworks:
    """The agent's actor and critic as they are now, run by the inference kernel (see the module docstring)."""

    def __init__(self, agent: ActorCritic) -> None:
        self.actor, self.critic = pack_agent(agent)

    def mean(self, obs: torch.Tensor) -> torch.Tensor:
        """The action mean (K, 2) of obs (K, 6) (or (K, 8)), as ``agent.actor(obs)``."""
        return torch.from_numpy(_outputs(self.actor, obs, True))

    def value(self, obs: torch.Tensor) -> torch.Tensor:
        """The value (K,) of obs (K, 6) (or (K, 8)), as ``agent.value(obs)``."""
        return torch.from_numpy(_outputs(self.critic, obs, False)[:, 0])


class ValuesBehind:
    """The rollout's values V(s_t) (T, B) of its observations (T, B, D), ``chunk`` steps at a time in ``pool``'s
    thread while the rollout goes on (the kernel releases the GIL), the last steps in the caller's at
    :meth:`finish`. The rollout writes ``obs[t]`` before calling :meth:`stepped` (t) and reads ``values`` only
    after :meth:`finish`; the worker reads rows the rollout no longer writes and writes rows it does not read."""

    def __init__(
        self, nets: KernelNetworks, obs: torch.Tensor, values: torch.Tensor, pool: ThreadPoolExecutor, chunk: int = 8
    ) -> None:
        self.nets, self.obs, self.values, self.pool, self.chunk = nets, obs, values, pool, chunk
        self.done = 0  # steps submitted
        self.jobs: list[Future] = []

    def _fill(self, start: int, stop: int) -> None:
        rows = self.obs[start:stop]
        self.values[start:stop] = self.nets.value(rows.reshape(-1, rows.shape[-1])).reshape(rows.shape[:2])

    def stepped(self, t: int) -> None:
        """Step ``t``'s observation is in ``obs[t]``: submit the chunk it completes."""
        if t + 1 - self.done >= self.chunk:
            self.jobs.append(self.pool.submit(self._fill, self.done, t + 1))
            self.done = t + 1

    def finish(self) -> None:
        """The values of the steps not yet submitted, here, then wait for the worker's (its errors raise)."""
        if self.done < len(self.obs):
            self._fill(self.done, len(self.obs))
        self.done = len(self.obs)
        for job in self.jobs:
            job.result()
        self.jobs.clear()
