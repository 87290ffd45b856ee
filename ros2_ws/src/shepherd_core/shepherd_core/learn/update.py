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

import torch

from shepherd_core.learn.flat_params import FlatParameters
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


def agent_optimizer(
    agent: ActorCritic, learning_rate: float, fused: bool = False
) -> tuple[FlatParameters, torch.optim.Adam]:
    """The agent's flat buffers (groups actor with its log-std, and critic: clipped separately, so the
    critic's large early gradients do not shrink the actor's step through a shared norm) and its Adam:
    on the buffer, or with ``fused`` (torch's fused Adam rounds by tensor layout) on the layers one by
    one, views into the buffer."""
    flat = FlatParameters([[*agent.actor.parameters(), agent.log_std], list(agent.critic.parameters())])
    params = list(agent.parameters()) if fused else [flat.param]
    return flat, torch.optim.Adam(params, lr=learning_rate, eps=1e-5, fused=fused or None)


_CRITIC_THREAD: ThreadPoolExecutor | None = None


def _critic_thread() -> ThreadPoolExecutor:
    """The process's one worker thread for the critic's passes, made on first use and kept (a thread made
    per update costs the rollout after it)."""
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
    agent: ActorCritic, config: PPOConfig, rows: RolloutBatch, feats: torch.Tensor, mb: slice
) -> torch.Tensor:
    """0.5 x the critic's mean squared error on the minibatch's rows ``mb``, backward (times
    ``config.vf_coef``) into the critic's gradients. Returns the value loss (scalar)."""
    v_loss = 0.5 * ((agent.value_of(feats[mb]) - rows.ret[mb]) ** 2).mean()
    (config.vf_coef * v_loss).backward()
    return v_loss


def ppo_update(
    agent: ActorCritic,
    optimizer: torch.optim.Optimizer,
    config: PPOConfig,
    batch: RolloutBatch,
    ent_coef: float,
    flat: FlatParameters,
) -> UpdateStats:
    """``config.update_epochs`` epochs of shuffled minibatches (``torch.randperm``, one copy of the rollout
    in that order per epoch, its minibatches slices of it) of the clipped
    surrogate, the entropy bonus ``ent_coef`` and the value loss. ``flat`` holds the agent's parameters
    and gradients (:func:`agent_optimizer`): the two networks' gradients are clipped separately to
    ``config.max_grad_norm``.

    The actor and the critic share no parameter, so each minibatch's loss is backpropagated as its two
    terms, the actor's and the critic's, which give the gradients of their sum bit for bit. With
    ``config.critic_thread`` the critic's pass runs in a second thread while the actor's runs in this one
    (torch's kernels release the GIL): on two cores the update takes about the longer of the two."""
    stats = UpdateStats()
    last = None
    with torch.no_grad():  # the networks' fixed feature step, once for the whole rollout
        features, basis = agent.encode(batch.obs)
    pool = _critic_thread() if config.critic_thread else None
    for _ in range(config.update_epochs):
        # the rollout in the epoch's shuffled order, once: each minibatch is then a slice (a view)
        # of it instead of ten gathers, with the same rows in the same order
        perm = torch.randperm(config.batch_size)
        rows, feats = batch.take(perm), features[perm]
        frame = None if basis is None else basis[perm]
        every_row_acts = bool(rows.acting.all())
        for start in range(0, config.batch_size, config.minibatch_size):
            mb = slice(start, start + config.minibatch_size)
            # the policy's rows (all but a fleet's idle herders)
            pi = mb if every_row_acts else start + torch.nonzero(rows.acting[mb]).squeeze(-1)
            if not every_row_acts and len(pi) == 0:
                continue
            flat.zero_grad()
            critic = None if pool is None else pool.submit(_critic_pass, agent, config, rows, feats, mb)
            pg_loss, entropy = _actor_pass(agent, config, rows, feats, frame, pi, ent_coef, stats)
            v_loss = _critic_pass(agent, config, rows, feats, mb) if critic is None else critic.result()
            flat.clip(config.max_grad_norm)
            optimizer.step()
            last = (pg_loss, v_loss, entropy)
    flat.check()
    if last is not None:
        stats.pg_loss, stats.v_loss, stats.entropy = (x.item() for x in last)
    return stats
