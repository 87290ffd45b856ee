"""PPO for the 1H-1T driving policy (Sec. IV.A, Table II), in the style of CleanRL's ppo_continuous_action.

Run ``python -m shepherd_core.learn.ppo --help`` (or ``scripts/train``). A run directory holds
``progress.csv`` (one row per update), ``episodes.csv`` (one row per finished episode),
``checkpoint.pt`` (resumable state) and, at the end, the exported policy.
"""
from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from torch import nn

from shepherd_core.params import Params, load_params

from shepherd_core.driving_env import DrivingBatch


@dataclass
class PPOConfig:
    """Hyperparameters. Defaults are Table II except where marked as a departure."""

    learning_rate: float = 5e-4
    gamma: float = 0.98
    gae_lambda: float = 0.95
    clip_coef: float = 0.2
    ent_coef: float = 0.01
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    num_envs: int = 8
    num_steps: int = 4096
    update_epochs: int = 10
    num_minibatches: int = 128
    hidden_layers: int = 5
    hidden_units: int = 64
    obs_features: str = "frame"  # departure: the obstacle frame (see ObstacleFrame); "scaled" is the paper's S/R input
    total_steps: int = 120_000_000
    seed: int = 1
    # Departures from Table II (documented in the README):
    norm_adv: bool = True  # per-minibatch advantage normalisation (CleanRL default)
    anneal_lr: bool = False
    checkpoint_every: int = 10  # updates between checkpoints
    init_from: str = ""  # agent snapshot to start from (a second training phase), "" = fresh
    torch_threads: int = 1

    @property
    def batch_size(self) -> int:
        return self.num_envs * self.num_steps

    @property
    def minibatch_size(self) -> int:
        return self.batch_size // self.num_minibatches


def mlp(inputs: int, outputs: int, layers: int, units: int, out_gain: float) -> nn.Sequential:
    """``layers`` hidden ReLU layers of ``units``; orthogonal init as in CleanRL."""
    mods: list[nn.Module] = []
    width = inputs
    for _ in range(layers):
        lin = nn.Linear(width, units)
        nn.init.orthogonal_(lin.weight, np.sqrt(2))
        nn.init.zeros_(lin.bias)
        mods += [lin, nn.ReLU()]
        width = units
    head = nn.Linear(width, outputs)
    nn.init.orthogonal_(head.weight, out_gain)
    nn.init.zeros_(head.bias)
    mods.append(head)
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
                w[4 + axis, 2 + axis], w[4 + axis, 4 + axis] = -1.0 / params.obstacle_length, 1.0 / params.obstacle_length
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
    """

    size = 9

    def __init__(self, params: Params) -> None:
        super().__init__()
        self.goal_radius = float(params.goal_radius)
        self.domain_radius = float(params.domain_radius)
        self.length = float(params.obstacle_length)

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
        """The features (K, 9) given the frame ``basis(obs)``."""
        h, t, p = obs[:, 0:2], obs[:, 2:4], obs[:, 4:6]
        return torch.cat((self.rotate(t - h, c, s) / self.goal_radius, self.rotate(t, c, s) / self.domain_radius, self.rotate(p - t, c, s) / self.length, self.rotate(h - p, c, s) / self.length, r[:, None] / self.domain_radius), -1)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        c, s, r = self.basis(obs)
        return self.embed(obs, c, s, r)


class FrameActor(nn.Module):
    """Equivariant actor: the MLP acts in the obstacle frame and its output is rotated back to the world."""

    def __init__(self, params: Params, layers: int, units: int) -> None:
        super().__init__()
        self.features = ObstacleFrame(params)
        self.net = mlp(ObstacleFrame.size, 2, layers, units, 0.01)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        c, s, r = ObstacleFrame.basis(obs)  # once per call: the features and the rotation back share it
        return ObstacleFrame.rotate(self.net(self.features.embed(obs, c, s, r)), c, -s)


def make_actor(params: Params, layers: int, units: int, features: str) -> nn.Module:
    """Raw S (K, 6) -> action mean (K, 2) in units of v_H."""
    if features == "frame":
        return FrameActor(params, layers, units)
    return nn.Sequential(ObsFeatures(features, params), mlp(6, 2, layers, units, 0.01))


def make_critic(params: Params, layers: int, units: int, features: str) -> nn.Module:
    """Raw S (K, 6) -> value (K, 1)."""
    if features == "frame":
        return nn.Sequential(ObstacleFrame(params), mlp(ObstacleFrame.size, 1, layers, units, 1.0))
    return nn.Sequential(ObsFeatures(features, params), mlp(6, 1, layers, units, 1.0))


class ActorCritic(nn.Module):
    """Separate actor and critic MLPs (on fixed observation features); Gaussian actor with state-independent log-std.

    ``actor`` maps the raw S (K, 6) to the action mean in units of v_H; the env action is
    clip(a, -1, 1) * v_H.
    """

    def __init__(self, params: Params, layers: int = 5, units: int = 64, features: str = "frame") -> None:
        super().__init__()
        self.action_scale = float(params.herder_speed)
        self.actor = make_actor(params, layers, units, features)
        self.critic = make_critic(params, layers, units, features)
        self.log_std = nn.Parameter(torch.zeros(2))

    def value(self, obs: torch.Tensor) -> torch.Tensor:
        return self.critic(obs).squeeze(-1)

    def dist(self, obs: torch.Tensor) -> torch.distributions.Normal:
        mean = self.actor(obs)
        return torch.distributions.Normal(mean, self.log_std.exp().expand_as(mean), validate_args=False)

    def sample(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Action (K, 2) and its log-probability (K,), without building a distribution (rollout hot path)."""
        mean = self.actor(obs)
        std = self.log_std.exp()
        noise = torch.randn_like(mean)
        logp = (-0.5 * noise**2 - self.log_std - 0.5 * math.log(2 * math.pi)).sum(-1)
        return mean + std * noise, logp

    def to_env_action(self, a: torch.Tensor) -> torch.Tensor:
        return a.clamp(-1.0, 1.0) * self.action_scale


class Logger:
    """CSV logs of updates and finished episodes (appending on resume)."""

    def __init__(self, run_dir: Path, resume: bool) -> None:
        mode = "a" if resume else "w"
        self._upd = open(run_dir / "progress.csv", mode, newline="")
        self._eps = open(run_dir / "episodes.csv", mode, newline="")
        self.updates = csv.writer(self._upd)
        self.episodes = csv.writer(self._eps)
        if not resume:
            self.updates.writerow(["update", "env_steps", "wall_s", "steps_per_s", "episodes", "success_rate_recent", "return_recent", "length_recent", "policy_loss", "value_loss", "entropy", "approx_kl", "std"])
            self.episodes.writerow(["env_steps", "episode_return", "length", "success"])

    def flush(self) -> None:
        self._upd.flush()
        self._eps.flush()


def save_checkpoint(path: Path, agent: ActorCritic, optimizer: torch.optim.Optimizer, state: dict) -> None:
    tmp = path.with_suffix(".tmp")
    torch.save({"agent": agent.state_dict(), "optimizer": optimizer.state_dict(), **state}, tmp)
    tmp.replace(path)  # atomic: an interrupted save never corrupts the previous checkpoint


def train(config: PPOConfig, run_dir: Path, params: Params | None = None, resume: bool = False, progress: bool = True) -> ActorCritic:
    """Train with PPO; returns the final agent. Resumes from ``run_dir/checkpoint.pt`` if asked."""
    params = params if params is not None else load_params()
    run_dir.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(config.torch_threads)
    torch.manual_seed(config.seed)
    rng = np.random.default_rng(config.seed)
    agent = ActorCritic(params, config.hidden_layers, config.hidden_units, config.obs_features)
    optimizer = torch.optim.Adam(agent.parameters(), lr=config.learning_rate, eps=1e-5)
    ckpt_path = run_dir / "checkpoint.pt"
    num_updates = max(1, config.total_steps // config.batch_size)
    start_update, global_step, wall_before, episodes_done = 1, 0, 0.0, 0
    envs = DrivingBatch(config.num_envs, params, rng)
    resuming = resume and ckpt_path.exists()
    if resuming:
        ck = torch.load(ckpt_path, weights_only=False)
        agent.load_state_dict(ck["agent"])
        optimizer.load_state_dict(ck["optimizer"])
        start_update, global_step, wall_before, episodes_done = ck["update"] + 1, ck["global_step"], ck["wall_s"], ck["episodes"]
        rng.bit_generator.state = ck["rng"]
        torch.set_rng_state(ck["torch_rng"])
        for name in ("herder", "target", "center", "in_cone", "steps"):
            setattr(envs, name, ck["envs"][name])
    else:
        if config.init_from:
            agent.load_state_dict(torch.load(config.init_from, weights_only=True))
        envs.reset()
    (run_dir / "config.json").write_text(json.dumps({"ppo": dataclasses.asdict(config), "params": params.as_dict()}, indent=2))
    log = Logger(run_dir, resuming)

    T, B = config.num_steps, config.num_envs
    obs_buf = torch.zeros((T, B, 6))
    act_buf = torch.zeros((T, B, 2))
    logp_buf = torch.zeros((T, B))
    rew_buf = torch.zeros((T, B))
    done_buf = torch.zeros((T, B))
    val_buf = torch.zeros((T, B))
    ep_return = np.zeros(B)
    recent: list[tuple[float, int, bool]] = []
    actor_params = list(agent.actor.parameters()) + [agent.log_std]
    critic_params = list(agent.critic.parameters())

    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=num_updates * config.batch_size, initial=global_step, unit="step", unit_scale=True, dynamic_ncols=True)
    t0 = time.time()
    next_obs = torch.as_tensor(envs.observations(), dtype=torch.float32)
    for update in range(start_update, num_updates + 1):
        if config.anneal_lr:
            optimizer.param_groups[0]["lr"] = config.learning_rate * (1.0 - (update - 1.0) / num_updates)
        for t in range(T):
            obs_buf[t] = next_obs
            with torch.no_grad():
                action, logp_buf[t] = agent.sample(next_obs)
                val_buf[t] = agent.value(next_obs)
            act_buf[t] = action
            reward, terminated, truncated = envs.step(agent.to_env_action(action).numpy().astype(float))
            ep_return += reward
            done = terminated | truncated
            if truncated.any():
                # Time-limit truncation is not a terminal state: bootstrap from V(s_T).
                with torch.no_grad():
                    v_last = agent.value(torch.as_tensor(envs.observations()[truncated], dtype=torch.float32)).numpy()
                reward = reward.copy()
                reward[truncated] += config.gamma * v_last
            rew_buf[t] = torch.as_tensor(reward, dtype=torch.float32)
            done_buf[t] = torch.as_tensor(done, dtype=torch.float32)
            if done.any():
                idx = np.flatnonzero(done)
                for i in idx:
                    recent.append((ep_return[i], int(envs.steps[i]), bool(terminated[i])))
                    log.episodes.writerow([global_step + (t + 1) * B, f"{ep_return[i]:.4f}", int(envs.steps[i]), int(terminated[i])])
                ep_return[idx] = 0.0
                episodes_done += len(idx)
                envs.reset(idx)
            next_obs = torch.as_tensor(envs.observations(), dtype=torch.float32)
        global_step += T * B

        with torch.no_grad():
            next_value = agent.value(next_obs)
            adv = torch.zeros((T, B))
            last = torch.zeros(B)
            for t in reversed(range(T)):
                nv = next_value if t == T - 1 else val_buf[t + 1]
                nonterminal = 1.0 - done_buf[t]
                delta = rew_buf[t] + config.gamma * nv * nonterminal - val_buf[t]
                last = delta + config.gamma * config.gae_lambda * nonterminal * last
                adv[t] = last
            returns = adv + val_buf

        b_obs, b_act, b_logp = obs_buf.reshape(-1, 6), act_buf.reshape(-1, 2), logp_buf.reshape(-1)
        b_adv, b_ret, b_val = adv.reshape(-1), returns.reshape(-1), val_buf.reshape(-1)
        kls = []
        for _ in range(config.update_epochs):
            perm = torch.randperm(config.batch_size)
            for start in range(0, config.batch_size, config.minibatch_size):
                mb = perm[start : start + config.minibatch_size]
                dist = agent.dist(b_obs[mb])
                logp = dist.log_prob(b_act[mb]).sum(-1)
                entropy = dist.entropy().sum(-1).mean()
                ratio = (logp - b_logp[mb]).exp()
                with torch.no_grad():
                    kls.append(((ratio - 1) - (logp - b_logp[mb])).mean().item())
                mb_adv = b_adv[mb]
                if config.norm_adv:
                    mb_adv = (mb_adv - mb_adv.mean()) / (mb_adv.std() + 1e-8)
                pg_loss = torch.max(-mb_adv * ratio, -mb_adv * ratio.clamp(1 - config.clip_coef, 1 + config.clip_coef)).mean()
                v_loss = 0.5 * ((agent.value(b_obs[mb]) - b_ret[mb]) ** 2).mean()
                loss = pg_loss - config.ent_coef * entropy + config.vf_coef * v_loss
                optimizer.zero_grad()
                loss.backward()
                # Separate networks, separate clipping: the critic's large early gradients
                # must not shrink the actor's step through a shared norm.
                nn.utils.clip_grad_norm_(actor_params, config.max_grad_norm)
                nn.utils.clip_grad_norm_(critic_params, config.max_grad_norm)
                optimizer.step()

        wall = wall_before + time.time() - t0
        window = recent[-200:]
        succ = float(np.mean([w[2] for w in window])) if window else float("nan")
        ret = float(np.mean([w[0] for w in window])) if window else float("nan")
        length = float(np.mean([w[1] for w in window])) if window else float("nan")
        log.updates.writerow([update, global_step, f"{wall:.1f}", f"{global_step / max(wall, 1e-9):.0f}", episodes_done, f"{succ:.4f}", f"{ret:.3f}", f"{length:.1f}", f"{pg_loss.item():.5f}", f"{v_loss.item():.4f}", f"{entropy.item():.4f}", f"{np.mean(kls):.5f}", f"{agent.log_std.exp().mean().item():.4f}"])
        log.flush()
        if bar is not None:
            bar.update(T * B)
            bar.set_postfix(success=f"{succ:.3f}", ret=f"{ret:.1f}", eps=episodes_done)
        if update % config.checkpoint_every == 0 or update == num_updates:
            envs_state = {n: getattr(envs, n).copy() for n in ("herder", "target", "center", "in_cone", "steps")}
            # Unfinished episodes' returns are not saved: after a resume they restart at 0.
            save_checkpoint(ckpt_path, agent, optimizer, {"update": update, "global_step": global_step, "wall_s": wall, "episodes": episodes_done, "rng": rng.bit_generator.state, "torch_rng": torch.get_rng_state(), "envs": envs_state})
            torch.save(agent.state_dict(), run_dir / f"agent_{global_step:011d}.pt")
    if bar is not None:
        bar.close()
    return agent


def parse_args(argv: list[str] | None = None) -> tuple[PPOConfig, argparse.Namespace]:
    parser = argparse.ArgumentParser(description="Train the 1H-1T driving policy with PPO (Table II defaults).")
    defaults = PPOConfig()
    for field in dataclasses.fields(PPOConfig):
        value = getattr(defaults, field.name)
        flag = "--" + field.name.replace("_", "-")
        if isinstance(value, bool):
            parser.add_argument(flag, type=lambda s: s.lower() in ("1", "true", "yes"), default=value, help=f"(default {value})")
        else:
            parser.add_argument(flag, type=type(value), default=value, help=f"(default {value})")
    parser.add_argument("--run-dir", type=Path, default=Path("runs/ppo"), help="where logs and checkpoints go")
    parser.add_argument("--params", type=Path, default=None, help="parameter YAML (default: the packaged one)")
    parser.add_argument("--resume", action="store_true", help="continue from run-dir/checkpoint.pt")
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    config = PPOConfig(**{f.name: getattr(args, f.name) for f in dataclasses.fields(PPOConfig)})
    return config, args


def main(argv: list[str] | None = None) -> int:
    config, args = parse_args(argv)
    params = load_params(args.params)
    train(config, args.run_dir, params, resume=args.resume, progress=not args.no_progress)
    return 0


if __name__ == "__main__":
    sys.exit(main())
