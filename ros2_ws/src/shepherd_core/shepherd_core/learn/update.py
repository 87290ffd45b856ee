"""PPO's update: the clipped-surrogate epochs over one rollout's minibatches (CleanRL's loop).

The trainer (:mod:`shepherd_core.learn.ppo`) and the multi-agent example (:mod:`shepherd_core.marl.ippo`)
both call :func:`ppo_update`, once per rollout. Tensors are flat over the rollout's rows: ``config.batch_size``
rows.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Iterator

import torch

from shepherd_core.learn.flat_params import FlatParameters
from shepherd_core.learn.group_adam import GroupSteps
from shepherd_core.learn.networks import ActorCritic
from shepherd_core.learn.ppo_config import PPOConfig


@dataclass(frozen=True)
class RolloutBatch:
    """One rollout, flat over its rows (R = ``config.batch_size``): observations (R, D), actions (R, 2)
    in the network's units, their log-probabilities (R,), advantages and returns (R,), and ``acting``
    (R,) bool, the rows whose action the policy chose (the others train the critic only)."""

    obs: torch.Tensor
    act: torch.Tensor
    logp: torch.Tensor
    adv: torch.Tensor
    ret: torch.Tensor
    acting: torch.Tensor

    def take(self, rows: torch.Tensor) -> "RolloutBatch":
        """The batch of ``rows`` (K,) int64, in that order."""
        return RolloutBatch(*(t[rows] for t in (self.obs, self.act, self.logp, self.adv, self.ret, self.acting)))


@dataclass
class UpdateStats:
    """The last minibatch's policy loss, value loss and entropy, and every minibatch's approximate KL
    and clip fraction (NaN where no minibatch had a policy row)."""

    pg_loss: float = math.nan
    v_loss: float = math.nan
    entropy: float = math.nan
    kls: list[float] = field(default_factory=list)
    clip_fracs: list[float] = field(default_factory=list)


ACTOR, CRITIC = 0, 1
"""The parameter groups of :func:`network_groups`."""


def network_groups(agent: ActorCritic) -> list[list[torch.nn.Parameter]]:
    """The agent's parameters by network: [actor's layers and the log-std, critic's layers]."""
    return [[*agent.actor.parameters(), agent.log_std], list(agent.critic.parameters())]


def agent_optimizer(
    agent: ActorCritic, learning_rate: float, fused: bool = False
) -> tuple[FlatParameters, torch.optim.Adam]:
    """The agent's flat buffers (groups: :func:`network_groups`, clipped separately, so the critic's large
    early gradients do not shrink the actor's step through a shared norm) and its Adam: on the buffer, or
    with ``fused`` (torch's fused Adam rounds by tensor layout) on the layers one by one, views into the
    buffer."""
    flat = FlatParameters(network_groups(agent))
    params = list(agent.parameters()) if fused else [flat.param]
    return flat, torch.optim.Adam(params, lr=learning_rate, eps=1e-5, fused=fused or None)


_CRITIC_THREAD: ThreadPoolExecutor | None = None


def critic_thread() -> ThreadPoolExecutor:
    """The process's one worker thread for the critic's work (its passes, the kernel rollout's values), made on
    first use and kept (a thread made per update costs the rollout after it)."""
    global _CRITIC_THREAD
    if _CRITIC_THREAD is None:
        _CRITIC_THREAD = ThreadPoolExecutor(max_workers=1, thread_name_prefix="critic")
    return _CRITIC_THREAD


def _forget_critic_thread() -> None:
    """A forked child has no copy of the parent's thread: it makes its own on first use."""
    global _CRITIC_THREAD
    _CRITIC_THREAD = None


os.register_at_fork(after_in_child=_forget_critic_thread)


def _actor_pass(
    agent: ActorCritic,
    config: PPOConfig,
    rows: RolloutBatch,
    feats: torch.Tensor,
    frame: torch.Tensor | None,
    pi: slice | torch.Tensor,
    ent_coef: float,
    stats: UpdateStats,
) -> tuple[torch.Tensor, torch.Tensor]:
    """The clipped surrogate and the entropy bonus of the minibatch's policy rows ``pi``, backward into the
    actor's gradients; appends the minibatch's KL and clip fraction to ``stats``. Returns the policy loss
    and the entropy (scalars)."""
    dist = agent.dist_of(feats[pi], None if frame is None else frame[pi])
    logp = dist.log_prob(rows.act[pi]).sum(-1)
    entropy = dist.entropy().sum(-1).mean()
    log_ratio = logp - rows.logp[pi]
    ratio = log_ratio.exp()
    with torch.no_grad():
        stats.kls.append(((ratio - 1) - log_ratio).mean().item())
        stats.clip_fracs.append(((ratio - 1.0).abs() > config.clip_coef).float().mean().item())
    mb_adv = rows.adv[pi]
    if config.norm_adv:
        mb_adv = (mb_adv - mb_adv.mean()) / (mb_adv.std() + 1e-8)
    pg_loss = torch.max(-mb_adv * ratio, -mb_adv * ratio.clamp(1 - config.clip_coef, 1 + config.clip_coef)).mean()
    (pg_loss - ent_coef * entropy).backward()
    return pg_loss, entropy


def _critic_pass(
    agent: ActorCritic, config: PPOConfig, feats: torch.Tensor, ret: torch.Tensor, mb: slice
) -> torch.Tensor:
    """0.5 x the critic's mean squared error on the minibatch's rows ``mb`` of the returns ``ret``, backward
    (times ``config.vf_coef``) into the critic's gradients. Returns the value loss (scalar)."""
    v_loss = 0.5 * ((agent.value_of(feats[mb]) - ret[mb]) ** 2).mean()
    (config.vf_coef * v_loss).backward()
    return v_loss


def _minibatches(config: PPOConfig, acting: torch.Tensor) -> Iterator[tuple[slice, slice | torch.Tensor]]:
    """The minibatches of one epoch's shuffled rows that take a step: (rows ``mb``, policy rows ``pi``), given
    the rows' ``acting`` (R,) in that order; a minibatch without a policy row (only a fleet's idle
    herders) is skipped by both networks."""
    every_row_acts = bool(acting.all())
    for start in range(0, config.batch_size, config.minibatch_size):
        mb = slice(start, start + config.minibatch_size)
        if every_row_acts:
            yield mb, mb
            continue
        pi = start + torch.nonzero(acting[mb]).squeeze(-1)
        if len(pi) > 0:
            yield mb, pi


@dataclass
class _Update:
    """One update's inputs: the rollout ``batch``, its :meth:`ActorCritic.encode` ``encoded`` (features, basis)
    and the epochs' row orders ``perms``; ``stats`` collects the actor's KL and clip fractions."""

    agent: ActorCritic
    optimizer: torch.optim.Optimizer
    config: PPOConfig
    batch: RolloutBatch
    encoded: tuple[torch.Tensor, torch.Tensor | None]
    perms: list[torch.Tensor]
    ent_coef: float
    flat: FlatParameters
    stats: UpdateStats


def _epoch_rows(u: _Update, perm: torch.Tensor) -> tuple[RolloutBatch, torch.Tensor, torch.Tensor | None]:
    """The rollout, its features and its frame basis in the epoch's shuffled order ``perm``, once: each
    minibatch is then a slice (a view) of them instead of ten gathers, with the same rows in the same order."""
    features, basis = u.encoded
    return u.batch.take(perm), features[perm], None if basis is None else basis[perm]


def _actor_epochs(u: _Update, steps: GroupSteps) -> tuple[torch.Tensor, torch.Tensor] | None:
    """Every epoch's minibatch steps of the actor alone (group 0: its gradients, clip and Adam step); returns
    the last step's policy loss and entropy (None: no step)."""
    last = None
    for perm in u.perms[: u.config.update_epochs]:
        rows, feats, frame = _epoch_rows(u, perm)
        for _, pi in _minibatches(u.config, rows.acting):
            u.flat.zero_grad(ACTOR)
            last = _actor_pass(u.agent, u.config, rows, feats, frame, pi, u.ent_coef, u.stats)
            u.flat.clip(u.config.max_grad_norm, ACTOR)
            steps.step(ACTOR)
    return last


def _critic_epochs(u: _Update, steps: GroupSteps) -> torch.Tensor | None:
    """Every epoch's minibatch steps of the critic alone (group 1); returns the last value loss (None: no step)."""
    last = None
    for perm in u.perms[: u.config.value_epochs]:
        feats, ret = u.encoded[0][perm], u.batch.ret[perm]
        for mb, _ in _minibatches(u.config, u.batch.acting[perm]):
            u.flat.zero_grad(CRITIC)
            last = _critic_pass(u.agent, u.config, feats, ret, mb)
            u.flat.clip(u.config.max_grad_norm, CRITIC)
            steps.step(CRITIC)
    return last


def _networks_apart(u: _Update) -> tuple | None:
    """The update with the actor's and the critic's sequences of minibatch steps apart (fused Adam:
    :class:`~shepherd_core.learn.group_adam.GroupSteps`): with ``config.critic_thread`` the critic's in the
    worker thread beside the actor's, else after it in this one; (pg_loss, v_loss, entropy) of the last step."""
    steps = GroupSteps(u.optimizer, network_groups(u.agent))
    critic = critic_thread().submit(_critic_epochs, u, steps) if u.config.critic_thread else None
    actor = _actor_epochs(u, steps)
    v_loss = _critic_epochs(u, steps) if critic is None else critic.result()
    return None if actor is None else (actor[0], v_loss, actor[1])


def _in_step(u: _Update) -> tuple | None:
    """The update with both networks' passes in each minibatch, then one clip and ``optimizer.step()``;
    with ``config.critic_thread`` the critic's pass runs in the worker thread beside the actor's."""
    config = u.config
    pool = critic_thread() if config.critic_thread else None
    last = None
    for perm in u.perms:
        rows, feats, frame = _epoch_rows(u, perm)
        for mb, pi in _minibatches(config, rows.acting):
            u.flat.zero_grad()
            critic = None if pool is None else pool.submit(_critic_pass, u.agent, config, feats, rows.ret, mb)
            pg_loss, entropy = _actor_pass(u.agent, config, rows, feats, frame, pi, u.ent_coef, u.stats)
            v_loss = _critic_pass(u.agent, config, feats, rows.ret, mb) if critic is None else critic.result()
            u.flat.clip(config.max_grad_norm)
            u.optimizer.step()
            last = (pg_loss, v_loss, entropy)
    return last


def ppo_update(
    agent: ActorCritic,
    optimizer: torch.optim.Optimizer,
    config: PPOConfig,
    batch: RolloutBatch,
    ent_coef: float,
    flat: FlatParameters,
) -> UpdateStats:
    """``config.update_epochs`` epochs of shuffled minibatches (``torch.randperm`` per epoch, drawn before the
    first step; one copy of the rollout in that order per epoch, its minibatches slices of it) of the clipped
    surrogate, the entropy bonus ``ent_coef`` and the value loss. ``flat`` holds the agent's parameters
    and gradients (:func:`agent_optimizer`): the two networks' gradients are clipped separately to
    ``config.max_grad_norm``.

    The actor and the critic share no parameter, and each has its own clip, so each minibatch's loss is
    backpropagated as its two terms, the actor's and the critic's, which give the gradients of their sum bit
    for bit. With a fused Adam the two networks' sequences of minibatch steps (pass, clip, Adam step) run apart,
    the critic's for ``config.value_epochs`` epochs; with ``config.critic_thread`` the critic's runs in a second
    thread (torch's kernels release the GIL) while the actor's runs in this one, meeting once at the end. With
    the unfused Adam (one step on the flat buffer) each minibatch steps both networks, the critic's pass in the
    second thread with ``config.critic_thread``. Every way gives the same bits."""
    stats = UpdateStats()
    with torch.no_grad():  # the networks' fixed feature step, once for the whole rollout
        encoded = agent.encode(batch.obs)
    apart = bool(optimizer.param_groups[0].get("fused"))
    problem = config.epochs_problem(apart)
    if problem:
        raise ValueError(problem)
    epochs = max(config.update_epochs, config.value_epochs)
    perms = [torch.randperm(config.batch_size) for _ in range(epochs)]
    work = _Update(agent, optimizer, config, batch, encoded, perms, ent_coef, flat, stats)
    last = _networks_apart(work) if apart else _in_step(work)
    flat.check()
    if last is not None:
        stats.pg_loss, stats.v_loss, stats.entropy = (x.item() for x in last)
    return stats
