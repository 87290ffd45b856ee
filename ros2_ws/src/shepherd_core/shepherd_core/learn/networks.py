"""The trainer's torch networks: the actor and critic MLPs on fixed observation features.

Their architecture is :class:`shepherd_core.network.Architecture` (the paper's 5 x 64 by default);
the export scripts the actor (``controllers/policy.py``) and the inference kernel reads its
layers from that file. Observations S = [H, T, P] (K, 6) in a.u.; actions in units of v_H.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn

from shepherd_core.network import FEATURES, PAPER, Architecture
from shepherd_core.params import Params


def mlp(widths: tuple[int, ...], out_gain: float) -> nn.Sequential:
    """Linear layers of ``widths`` (:meth:`Architecture.widths`) with ReLU between them; orthogonal init as in
    CleanRL. The ReLUs work in place on their Linear's output (which no backward reads): the same values
    and gradients, one (rows, units) tensor less written per layer (experiments/speed/README.md, the
    PPO update's memory traffic)."""
    mods: list[nn.Module] = []
    for i, (n_in, n_out) in enumerate(zip(widths, widths[1:])):
        lin = nn.Linear(n_in, n_out)
        last = i == len(widths) - 2
        nn.init.orthogonal_(lin.weight, out_gain if last else np.sqrt(2))
        nn.init.zeros_(lin.bias)
        mods += [lin] if last else [lin, nn.ReLU(inplace=True)]
    return nn.Sequential(*mods)


class ObsFeatures(nn.Module):
    """Fixed, invertible linear map of the raw observation S = [H, T, P] (K, 6).

    ``scaled``: S / R (the paper's input, only rescaled). ``relative``: [(T - H)/rho_G,
    T/R, (P - T)/L]: the same information, but the herder-target offset that decides the
    push is an input instead of a difference the network must learn to take at 1/25 scale.
    """

    def __init__(self, kind: str, params: Params) -> None:
        super().__init__()
        w = torch.zeros(6, 6)
        if kind == "scaled":
            w = torch.eye(6) / params.domain_radius
        elif kind == "relative":
            for axis in range(2):
                w[axis, axis], w[axis, 2 + axis] = -1.0 / params.goal_radius, 1.0 / params.goal_radius
                w[2 + axis, 2 + axis] = 1.0 / params.domain_radius
                w[4 + axis, 2 + axis], w[4 + axis, 4 + axis] = (
                    -1.0 / params.obstacle_length,
                    1.0 / params.obstacle_length,
                )
        else:
            raise ValueError(f"unknown observation features '{kind}' (use 'scaled', 'relative' or 'frame')")
        self.register_buffer("weight", w)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return obs @ self.weight.T


class ObstacleFrame(nn.Module):
    """Rotation-invariant features of S = [H, T, P] (K, 6): the relative features in the obstacle's frame.

    The task is symmetric under rotations about the goal: the obstacle's orientation is a
    function of P alone (long side orthogonal to P), so a policy need not learn the same
    detour once for every bearing of P. The frame's x axis points from the goal to P;
    features (K, 9): [R(T - H)/rho_G, R T/R, R(P - T)/L, R(H - P)/L, |P|/R] with R the
    rotation into that frame. (The per-axis saturations break the symmetry slightly; the
    policy's output is clipped to the box after rotating back.)

    With ``heading`` (unicycle herders, ``frame_heading``) the observation is (K, 8): S and the
    unit vector d (cos, sin) of the herder's driving direction (its heading, reversed while it
    drives backwards); the features (K, 11) add R d, so the policy knows where it can move fast.
    """

    def __init__(self, params: Params, heading: bool = False) -> None:
        super().__init__()
        self.goal_radius = float(params.goal_radius)
        self.domain_radius = float(params.domain_radius)
        self.length = float(params.obstacle_length)
        self.heading = heading
        self.size = FEATURES["frame_heading" if heading else "frame"]

    @staticmethod
    def basis(obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """cos, sin and |P| (K,) of the bearing of P (never at the origin: obstacles avoid the goal)."""
        p = obs[:, 4:6]
        r = torch.sqrt((p * p).sum(-1))
        safe = r.clamp_min(1e-6)
        return p[:, 0] / safe, p[:, 1] / safe, r

    @staticmethod
    def rotate(v: torch.Tensor, c: torch.Tensor, s: torch.Tensor) -> torch.Tensor:
        """World -> frame: R(-phi) v for v (K, 2); (c, -s) rotates back, frame -> world."""
        return torch.stack((c * v[:, 0] + s * v[:, 1], -s * v[:, 0] + c * v[:, 1]), -1)

    def embed(self, obs: torch.Tensor, c: torch.Tensor, s: torch.Tensor, r: torch.Tensor) -> torch.Tensor:
        """The features (K, 9), or (K, 11) with ``heading``, given the frame ``basis(obs)``."""
        h, t, p = obs[:, 0:2], obs[:, 2:4], obs[:, 4:6]
        features = torch.cat(
            (
                self.rotate(t - h, c, s) / self.goal_radius,
                self.rotate(t, c, s) / self.domain_radius,
                self.rotate(p - t, c, s) / self.length,
                self.rotate(h - p, c, s) / self.length,
                r[:, None] / self.domain_radius,
            ),
            -1,
        )
        if self.heading:
            features = torch.cat((features, self.rotate(obs[:, 6:8], c, s)), -1)
        return features

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        c, s, r = self.basis(obs)
        return self.embed(obs, c, s, r)


class FrameActor(nn.Module):
    """Equivariant actor: the MLP acts in the obstacle frame and its output is rotated back to the world."""

    def __init__(self, params: Params, arch: Architecture) -> None:
        super().__init__()
        self.features = ObstacleFrame(params, arch.heading)
        self.net = mlp(arch.widths(2), 0.01)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        c, s, r = ObstacleFrame.basis(obs)  # once per call: the features and the rotation back share it
        return ObstacleFrame.rotate(self.net(self.features.embed(obs, c, s, r)), c, -s)

    def head(self, features: torch.Tensor, basis: torch.Tensor) -> torch.Tensor:
        """The action mean (K, 2) of the frame features (K, F) and the frame's basis (K, 2) (cos, sin):
        :meth:`forward` after its feature step."""
        return ObstacleFrame.rotate(self.net(features), basis[:, 0], -basis[:, 1])


def make_actor(params: Params, arch: Architecture) -> nn.Module:
    """Raw S (K, 6) (or (K, 8) with the driving direction) -> action mean (K, 2) in units of v_H."""
    if arch.features.startswith("frame"):
        return FrameActor(params, arch)
    return nn.Sequential(ObsFeatures(arch.features, params), mlp(arch.widths(2), 0.01))


def make_critic(params: Params, arch: Architecture) -> nn.Module:
    """Raw S (K, 6) (or (K, 8)) -> value (K, 1)."""
    frame = arch.features.startswith("frame")
    first = ObstacleFrame(params, arch.heading) if frame else ObsFeatures(arch.features, params)
    return nn.Sequential(first, mlp(arch.widths(1), 1.0))


class ActorCritic(nn.Module):
    """Separate actor and critic MLPs (on fixed observation features); Gaussian actor with state-independent log-std.

    ``actor`` maps the raw S (K, 6) to the action mean in units of v_H; the env action is
    clip(a, -1, 1) * v_H.
    """

    def __init__(
        self,
        params: Params,
        layers: int = PAPER.hidden_layers,
        units: int = PAPER.hidden_units,
        features: str = PAPER.features,
    ) -> None:
        super().__init__()
        arch = Architecture(features, layers, units)
        self.action_scale = float(params.herder_speed)
        self.frame = arch.features.startswith("frame")
        self.actor = make_actor(params, arch)
        self.critic = make_critic(params, arch)
        self.log_std = nn.Parameter(torch.zeros(2))

    def value(self, obs: torch.Tensor) -> torch.Tensor:
        return self.critic(obs).squeeze(-1)

    def dist(self, obs: torch.Tensor) -> torch.distributions.Normal:
        mean = self.actor(obs)
        return torch.distributions.Normal(mean, self.log_std.exp().expand_as(mean), validate_args=False)

    def encode(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor | None]:
        """What the two MLPs read of raw S (K, 6) (or (K, 8)), with no parameters in it: the obstacle-frame
        features (K, F) and the frame's basis (K, 2) (cos, sin of P's bearing) the actor rotates its output back
        with; the raw S and None for the other architectures. Row by row, so the trainer encodes a whole
        rollout once and :meth:`dist_of` / :meth:`value_of` of its rows equal :meth:`dist` / :meth:`value` of
        theirs, bit for bit."""
        if not self.frame:
            return obs, None
        c, s, r = ObstacleFrame.basis(obs)
        return self.actor.features.embed(obs, c, s, r), torch.stack((c, s), -1)

    def dist_of(self, features: torch.Tensor, basis: torch.Tensor | None) -> torch.distributions.Normal:
        """:meth:`dist` of encoded rows (:meth:`encode`)."""
        mean = self.actor(features) if basis is None else self.actor.head(features, basis)
        return torch.distributions.Normal(mean, self.log_std.exp().expand_as(mean), validate_args=False)

    def value_of(self, features: torch.Tensor) -> torch.Tensor:
        """:meth:`value` (K,) of encoded rows (:meth:`encode`): the critic after its feature step."""
        return (self.critic[1](features) if self.frame else self.critic(features)).squeeze(-1)

    def sample(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Action (K, 2) and its log-probability (K,), without building a distribution (rollout hot path)."""
        mean = self.actor(obs)
        return self.perturb(mean, torch.randn_like(mean))

    def perturb(self, mean: torch.Tensor, noise: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The action mean + std * noise (K, 2) of a mean and standard normal noise (K, 2), and its log-probability
        (K,) (:meth:`sample`'s arithmetic; the kernel rollout's means and numpy's noise come this way)."""
        std = self.log_std.exp()
        logp = (-0.5 * noise**2 - self.log_std - 0.5 * math.log(2 * math.pi)).sum(-1)
        return mean + std * noise, logp

    def to_env_action(self, a: torch.Tensor, command_limit: str = "box") -> torch.Tensor:
        """The env's action (K, 2) a.u./s of the network's a (K, 2): each axis clamped to [-1, 1]
        (``box``) or a scaled onto the unit disc (``disc``, unicycle herders), times v_H."""
        if command_limit == "box":
            return a.clamp(-1.0, 1.0) * self.action_scale
        return a / a.norm(dim=-1, keepdim=True).clamp(min=1.0) * self.action_scale
