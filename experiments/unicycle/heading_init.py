"""results/unicycle: an agent snapshot that starts a frame_heading training from the holonomic policy.

The actor is the committed holonomic driving policy (``models/driving_policy.pt``, TorchScript)
with its first layer widened from the 9 obstacle-frame features to the 11 of ``frame_heading``:
the two columns that read the driving direction d are zero, so at step 0 it commands exactly what
the converted holonomic policy commands (the screen gives the same t_g). The critic is a fresh one
(``torch.manual_seed(SEED)``): the holonomic run's critic is not in git. The file is written as
``OUT/agent_00000000000.pt``, a snapshot ``scripts/train --init-from`` takes
(experiments/unicycle/README.md, "Fine-tuning the converted policy with its heading in view").

Usage: python experiments/unicycle/heading_init.py --out DIR [--model models/driving_policy.pt] [--seed 0]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch

from shepherd_core.learn.networks import ActorCritic
from shepherd_core.learn.ppo import PPOConfig
from shepherd_core.params import load_params
from shepherd_core.paths import default_model_path

HEADING_COLUMNS = 2  # the rotated d of ObstacleFrame(heading=True), after the 9 frame features


def widened_agent(model: Path, seed: int) -> ActorCritic:
    """A frame_heading ActorCritic whose actor equals the holonomic TorchScript ``model`` on d = any."""
    torch.manual_seed(seed)
    config = PPOConfig()
    agent = ActorCritic(load_params(), config.hidden_layers, config.hidden_units, "frame_heading")
    holonomic = torch.jit.load(str(model), map_location="cpu").state_dict()
    actor = agent.actor.state_dict()
    for name, value in holonomic.items():
        if name.startswith("actor.") and name.removeprefix("actor.") in actor:
            name = name.removeprefix("actor.")
        if name not in actor:
            raise SystemExit(f"{model}: no parameter {name} in a frame_heading actor")
        if actor[name].shape == value.shape:
            actor[name] = value.clone()
        elif actor[name].shape[1] == value.shape[1] + HEADING_COLUMNS:  # the first layer
            actor[name] = torch.cat((value, torch.zeros(value.shape[0], HEADING_COLUMNS)), 1)
        else:
            raise SystemExit(f"{model}: {name} has shape {tuple(value.shape)}, expected {tuple(actor[name].shape)}")
    agent.actor.load_state_dict(actor)
    return agent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, required=True, help="folder of the snapshot agent_00000000000.pt")
    ap.add_argument("--model", type=Path, default=default_model_path())
    ap.add_argument("--seed", type=int, default=0, help="the fresh critic's torch seed")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "agent_00000000000.pt"
    torch.save(widened_agent(args.model, args.seed).state_dict(), path)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
