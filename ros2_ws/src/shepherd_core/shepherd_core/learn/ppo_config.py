"""PPO hyperparameters (:class:`PPOConfig`: the committed model's recipe), the named presets
(Table II, fast) and the polish phase's settings."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from shepherd_core.network import PAPER


@dataclass
class PPOConfig:
    """Hyperparameters. The defaults are the committed model's recipe (models/driving_policy.json).

    They equal Table II (see :data:`PRESETS`) except where marked as a departure; docs/training.md's
    "departures from Table II" table gives each one's reason.
    """

    learning_rate: float = 5e-4
    gamma: float = 0.995  # departure (Table II: 0.98): the detour around an obstacle must pay within the horizon
    gae_lambda: float = 0.95
    clip_coef: float = 0.2
    ent_coef: float = 0.01
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    # Departure: 128 x 256 (Table II: 8 x 4096) and 32 minibatches of 1024 (Table II: 128 of
    # 256): the same 32,768-step batch with 4x fewer, cheaper-per-row gradient steps.
    num_envs: int = 128
    num_steps: int = 256
    update_epochs: int = 10
    num_minibatches: int = 32
    hidden_layers: int = PAPER.hidden_layers
    hidden_units: int = PAPER.hidden_units
    obs_features: str = (
        PAPER.features
    )  # departure: the obstacle frame (see ObstacleFrame); "scaled" is the paper's S/R input
    # 310 updates of 32,768 steps: the committed snapshot agent_00010158080.pt is the run's last.
    # (That run was started with --total-steps 60000000 and stopped after this snapshot;
    # total_steps only sets the number of updates, so the updates up to it are the same.)
    total_steps: int = 10_158_080
    seed: int = 3
    norm_adv: bool = True  # departure: per-minibatch advantage normalisation (CleanRL default)
    anneal_lr: bool = False
    # Entropy coefficient linearly from ent_coef to 0 over the run (the deployed actor is the mean: less noise
    # late in training).
    anneal_ent: bool = False
    checkpoint_every: int = 10  # updates between checkpoints
    init_from: str = ""  # agent snapshot to start from (a second training phase), "" = fresh
    # > 0: the exploration std (units of v_H) held at this value instead of learned (the
    # polish phase below; no entropy bonus then).
    fixed_std: float = 0.0
    # Departure: a second, low-noise phase of this many env steps from the last snapshot,
    # with the settings of POLISH below and training.yaml's polish_p_obs, polish_p_face (0 = none). The
    # deployed actor is the mean: this phase trains on the states that mean visits.
    polish_steps: int = 6_000_000
    torch_threads: int = 1
    # The rollout's forward passes: "kernel" runs the actor's mean and the critic's value through the
    # inference kernel (learn/rollout_kernel.py) and draws the noise from numpy (a generator of its own under
    # the seed); "torch" runs the torch modules and torch's generator. The same distribution either way; the
    # update is torch's in both. The recipe's is torch (the committed model's run); the fast preset's is kernel.
    rollout: str = "torch"
    # Adam as one fused kernel per step (torch's fused=True): the same update rule, a third of the
    # per-step cost of the default implementation on 64-unit layers (its last bits differ).
    fused_adam: bool = False
    # The critic in a second thread (learn/update.py): with fused Adam its whole sequence of minibatch steps
    # beside the actor's, else its forward and backward of each minibatch beside the actor's. The same
    # bits, the update on two cores.
    critic_thread: bool = False
    # The critic's epochs over each rollout (0: update_epochs). Only with the critic's steps apart from the
    # actor's (fused Adam); with the critic thread its extra epochs run there while the actor's run in the
    # trainer's thread.
    critic_epochs: int = 0

    @property
    def value_epochs(self) -> int:
        """The critic's epochs per update."""
        return self.critic_epochs if self.critic_epochs > 0 else self.update_epochs

    def epochs_problem(self, fused: bool) -> str | None:
        """Why these epochs cannot train with an Adam that is ``fused`` or not (None: they can): the critic's own
        epochs need the networks' steps apart, which only the fused Adam's per-layer steps allow."""
        if self.value_epochs != self.update_epochs and not fused:
            return f"critic_epochs {self.critic_epochs} needs the fused Adam (the networks' steps apart)"
        return None

    @property
    def batch_size(self) -> int:
        return self.num_envs * self.num_steps

    @property
    def minibatch_size(self) -> int:
        return self.batch_size // self.num_minibatches


ROLLOUTS = ("kernel", "torch")
"""The values of :attr:`PPOConfig.rollout`."""

PRESETS: dict[str, dict[str, Any]] = {  # neither has the polish phase (as measured)
    # The paper's Table II, its S/R input and its 1.2e8 training steps (the reward gains k_a,
    # k_s, k_c of Table II are training.yaml's; effort_scale and the episode limit are there too).
    "table2": dict(
        learning_rate=5e-4,
        gamma=0.98,
        gae_lambda=0.95,
        clip_coef=0.2,
        ent_coef=0.01,
        vf_coef=0.5,
        max_grad_norm=0.5,
        num_envs=8,
        num_steps=4096,
        update_epochs=10,
        num_minibatches=128,
        hidden_layers=5,
        hidden_units=64,
        obs_features="scaled",
        total_steps=120_000_000,
        polish_steps=0,
    ),
    # Minutes to 99%: the recipe's 1024-row minibatches in 4 epochs instead of 10 over 256 envs x
    # 128 steps, learning rate and entropy bonus annealed to 0, the critic's update in a second thread
    # (the same bits). An update's cost is per row and
    # epoch, nearly independent of the minibatch size, so fewer epochs are what saves time; small
    # minibatches give 4x the gradient steps of 4096-row ones for the same cost, which reach 99%
    # in fewer env steps (results/training/fast_preset.md, docs/training.md).
    "fast": dict(
        num_envs=256,
        num_steps=128,
        update_epochs=4,
        num_minibatches=32,
        anneal_lr=True,
        anneal_ent=True,
        total_steps=20_000_000,
        polish_steps=0,
        critic_thread=True,
    ),
}
# The fast preset at a lower cost per step and sample: the rollout through the inference kernel, fused
# Adam, 64-step rollouts of the 256 envs (16 minibatches of 1024: twice the updates per sample at the
# same cost per sample), 6 critic epochs to the actor's 4, 7e6 steps and a snapshot every 5 updates
# (the time-to-99 protocol reads the snapshots). The 64-step rollouts reach 99% in fewer steps on
# seeds 1-4 than 128-step ones; 2 epochs halve an update but stall below 99% on seeds 1 and 2 within
# 7e6 steps, 1 epoch at 55%; the critic's 2 extra epochs, in its own thread beside the actor's,
# reach 99% in 0.79x the steps on seeds 1-5 (mean) for 7-18% more update time (two runs)
# (experiments/training/quick_preset.md, critic_epochs.md, experiments/training/README.md).
PRESETS["quick"] = dict(
    PRESETS["fast"],
    num_steps=64,
    num_minibatches=16,
    total_steps=7_000_000,
    rollout="kernel",
    fused_adam=True,
    critic_epochs=6,
    checkpoint_every=5,
)

POLISH: dict[str, Any] = dict(
    num_envs=256,
    num_steps=128,
    update_epochs=4,
    num_minibatches=8,
    learning_rate=2e-4,
    anneal_lr=True,
    anneal_ent=False,
    ent_coef=0.0,
    fixed_std=0.3,
    gamma=0.998,
)
"""The polish phase's settings over the main run's (docs/training.md): 256 envs
x 128 steps in 4 epochs of 8 minibatches, a learning rate annealed from 2e-4 to 0, the exploration
std fixed at 0.3 v_H (the main phase ends near 0.7), gamma 0.998 (a 5 s horizon: the slow detours
count); its episodes start in the cone with training.yaml's polish_p_obs and, of those, at the
obstacle's face with its polish_p_face (results/training/polish.md)."""
POLISH_DIR = "polish"
"""Sub-folder of a run directory that holds its polish phase (a run directory of its own)."""


def polish_config(config: PPOConfig, snapshot: Path) -> PPOConfig:
    """The polish phase of ``config``: :data:`POLISH` over it, ``polish_steps`` long, starting from ``snapshot``."""
    return dataclasses.replace(
        config, **POLISH, total_steps=config.polish_steps, polish_steps=0, init_from=str(snapshot)
    )


def preset(name: str) -> PPOConfig:
    """The defaults with a named preset applied (``"table2"``: the paper's Table II)."""
    return PPOConfig(**PRESETS[name])
