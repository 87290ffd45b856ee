"""The deployed driving policy: TorchScript export with a checked sidecar, and its loader.

The scripted module maps the raw observation S = [H, T, P] (K, 6) in a.u. to the
deterministic action (K, 2) in a.u./s: observation scaling and the action bound live
inside it, so a deployment cannot mismatch them. The sidecar JSON records how the file
was made and its sha256; :func:`load_policy` refuses a file whose hash or shapes differ.
"""
from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn


MIN_BATCH_ROWS = 16
"""Smallest batch the scripted module is called with (see TorchScriptPolicy.__call__)."""


class PolicyError(RuntimeError):
    """The policy file is missing, corrupt or does not match its sidecar (one-line message)."""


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


def sha256_of(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


def sidecar_path(model_path: Path) -> Path:
    return Path(model_path).with_suffix(".json")


def export_policy(actor: nn.Module, action_scale: float, model_path: Path, metadata: dict[str, Any]) -> dict[str, Any]:
    """Script ``actor`` into ``model_path`` and write its sidecar; returns the sidecar dict."""
    import copy
    import warnings

    model_path = Path(model_path)
    model_path.parent.mkdir(parents=True, exist_ok=True)
    module = DeterministicActor(copy.deepcopy(actor).cpu().eval(), float(action_scale))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # torch 2.13 deprecates jit.script but saves/loads fine
        scripted = torch.jit.script(module)
        scripted.save(str(model_path))
    sidecar = {**metadata, "file": model_path.name, "sha256": sha256_of(model_path), "input_shape": [-1, 6], "output_shape": [-1, 2], "action_scale": action_scale}
    sidecar_path(model_path).write_text(json.dumps(sidecar, indent=2) + "\n")
    return sidecar


class TorchScriptPolicy:
    """A loaded driving policy: ``policy(obs)`` maps (K, 6) float arrays to (K, 2) commands."""

    def __init__(self, module: torch.jit.ScriptModule, sidecar: dict[str, Any], path: Path) -> None:
        self.module = module
        self.sidecar = sidecar
        self.path = path

    @property
    def sha256(self) -> str:
        return self.sidecar["sha256"]

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float32)
        k = len(obs)
        if 0 < k < MIN_BATCH_ROWS:
            # CPU torch uses other GEMM kernels below ~16 rows, whose results differ in the
            # last bits: padding makes a row's action independent of the batch it came in,
            # so a herder node (1 row) and the batch evaluator (many) act identically.
            obs = np.concatenate((obs, np.repeat(obs[:1], MIN_BATCH_ROWS - k, axis=0)))
        with torch.no_grad():
            out = self.module(torch.from_numpy(obs))
        return out.numpy()[:k].astype(float)


def load_policy(model_path: str | Path, check_sha256: bool = True) -> TorchScriptPolicy:
    """Load a scripted policy after checking its sidecar's sha256 and its input/output shapes."""
    model_path = Path(model_path)
    if not model_path.is_file():
        raise PolicyError(f"policy file not found: {model_path}")
    side = sidecar_path(model_path)
    if not side.is_file():
        raise PolicyError(f"policy sidecar not found: {side} (export writes it next to the .pt file)")
    try:
        sidecar = json.loads(side.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise PolicyError(f"policy sidecar {side} is not valid JSON: {exc}") from None
    if check_sha256:
        actual = sha256_of(model_path)
        if actual != sidecar.get("sha256"):
            raise PolicyError(f"policy file {model_path} has sha256 {actual[:12]}..., its sidecar says {str(sidecar.get('sha256'))[:12]}...: the file is corrupt or replaced")
    try:
        module = torch.jit.load(str(model_path), map_location="cpu")
    except Exception as exc:  # torch raises several types for a bad archive
        raise PolicyError(f"policy file {model_path} is not a loadable TorchScript module: {type(exc).__name__}") from None
    module.eval()
    try:
        with torch.no_grad():
            probe = module(torch.zeros((3, 6)))
    except Exception as exc:
        raise PolicyError(f"policy {model_path} does not accept a (K, 6) observation: {type(exc).__name__}") from None
    if tuple(probe.shape) != (3, 2):
        raise PolicyError(f"policy {model_path} maps (3, 6) to {tuple(probe.shape)}, expected (3, 2)")
    return TorchScriptPolicy(module, sidecar, model_path)
