"""The policy's TorchScript side: the exported module, its export and reading it back (torch).

:mod:`.policy` imports this only when it needs torch: to read a file it has not packed before
(:mod:`.policy_cache`), or for the torch module's own actions (the reference).
"""

from __future__ import annotations

import copy
import json
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from shepherd_core.controllers.policy_files import PolicyError, sha256_of, sidecar_path


class DeterministicActor(nn.Module):
    """clip(actor(S), -1, 1) * action_scale: the Gaussian mean, std = 0.

    The trainer's actor carries its own fixed observation features, so S goes in raw.
    """

    def __init__(self, actor: nn.Module, action_scale: float) -> None:
        super().__init__()
        self.actor = actor
        self.action_scale = action_scale

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return torch.clamp(self.actor(obs), -1.0, 1.0) * self.action_scale


def export_policy(actor: nn.Module, action_scale: float, model_path: Path, metadata: dict[str, Any]) -> dict[str, Any]:
    """Script ``actor`` into ``model_path`` and write its sidecar; returns the sidecar dict."""
    model_path = Path(model_path)
    model_path.parent.mkdir(parents=True, exist_ok=True)
    module = DeterministicActor(copy.deepcopy(actor).cpu().eval(), float(action_scale))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # torch 2.13 deprecates jit.script but saves/loads fine
        scripted = torch.jit.script(module)
        scripted.save(str(model_path))
    features = getattr(module.actor, "features", None)
    sidecar = {
        **metadata,
        "file": model_path.name,
        "sha256": sha256_of(model_path),
        "input_shape": [-1, 8 if bool(getattr(features, "heading", False)) else 6],
        "output_shape": [-1, 2],
        "action_scale": action_scale,
    }
    sidecar_path(model_path).write_text(json.dumps(sidecar, indent=2) + "\n")
    return sidecar


def load_module(model_path: Path, width: int) -> torch.nn.Module:
    """The scripted module of ``model_path`` (its sha256 already checked), in eval mode, checked to map a
    (K, ``width``) observation to (K, 2); PolicyError (one line) otherwise."""
    try:
        module = torch.jit.load(str(model_path), map_location="cpu")
    except Exception as exc:  # torch raises several types for a bad archive
        raise PolicyError(
            f"policy file {model_path} is not a loadable TorchScript module: {type(exc).__name__}"
        ) from None
    module.eval()
    try:
        with torch.no_grad():
            probe = module(torch.zeros((3, width)))
    except Exception as exc:
        raise PolicyError(
            f"policy {model_path} does not accept a (K, {width}) observation: {type(exc).__name__}"
        ) from None
    if tuple(probe.shape) != (3, 2):
        raise PolicyError(f"policy {model_path} maps (3, {width}) to {tuple(probe.shape)}, expected (3, 2)")
    return module


def module_actions(module: torch.nn.Module, obs: np.ndarray) -> np.ndarray:
    """The module's actions (K, 2) float64 on obs (K, 6) (or (K, 8)), as numpy."""
    with torch.no_grad():
        return module(torch.from_numpy(np.asarray(obs, dtype=np.float32))).numpy().astype(np.float64)


def pre_clip_peak(module: torch.nn.Module, obs: np.ndarray) -> float:
    """The largest |actor(obs)| before the clip (the probe tolerance's scale)."""
    with torch.no_grad():
        return float(module.actor(torch.from_numpy(np.asarray(obs, dtype=np.float32))).abs().max())
