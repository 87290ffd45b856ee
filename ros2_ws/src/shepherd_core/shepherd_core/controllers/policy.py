"""The deployed driving policy: TorchScript export with a checked sidecar, and its loader.

The scripted module maps the raw observation S = [H, T, P] (K, 6) in a.u. (a unicycle policy
that observes its driving direction d: [H, T, P, d] (K, 8), the sidecar's ``input_shape``) to the
deterministic action (K, 2) in a.u./s: observation scaling and the action bound live
inside it, so a deployment cannot mismatch them. The sidecar JSON records how the file
was made and its sha256; :func:`load_policy` refuses a file whose hash or shapes differ.

The file is the exchange format only: the loader reads its weights into the project's own
inference kernel (:mod:`~shepherd_core.controllers.policy_kernel`), whose actions are the same
bits on every x86-64 CPU, and checks the kernel against the module on a probe set.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from shepherd_core.controllers.policy_kernel import NetworkWeights, network_weights, run_kernel
from shepherd_core.network import Architecture
from shepherd_core.registry import ControllerError


class PolicyError(ControllerError):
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


PROBE_ROWS = 4096
"""Random observations on which the loader compares the kernel with the TorchScript module."""
PROBE_TOLERANCE = 1e-4
"""Largest |kernel - TorchScript| action difference (a.u./s, on an 8 a.u./s scale) the loader
accepts on the probe set, per unit of the actor's largest pre-clip output there (at least 1):
float32 sums in another order differ by ~1e-6 relative; a wrong weight or feature differs by
far more."""


def probe_observations(rows: int = PROBE_ROWS, seed: int = 0, width: int = 6) -> np.ndarray:
    """(rows, width) observations spanning the domain (herder, target, obstacle up to ~60 a.u. from the
    goal); with width 8 the last two columns are a unit driving direction."""
    rng = np.random.default_rng(seed)
    obs = rng.normal(scale=20.0, size=(rows, 6))
    if width == 6:
        return obs
    angle = rng.uniform(-np.pi, np.pi, size=rows)
    return np.concatenate((obs, np.stack((np.cos(angle), np.sin(angle)), -1)), axis=1)


class Policy:
    """A loaded driving policy: ``policy(obs)`` maps (K, 6) a.u. to (K, 2) a.u./s (float64).

    The actions come from the project's own kernel (:mod:`~shepherd_core.controllers.policy_kernel`)
    on the module's weights, the same bits on every x86-64 CPU and for every batch size;
    ``module`` is the torch module they were read from (kept as the reference, never called here).
    ``command_limit``: ``box`` (each axis clipped to v_H, as trained and exported) or ``disc`` (the
    norm limited to v_H, the network's direction kept: for unicycle herders, see
    :class:`~shepherd_core.params.TrackingConfig`).
    """

    def __init__(
        self,
        net: NetworkWeights,
        module: torch.nn.Module,
        sidecar: dict[str, Any],
        path: Path,
        command_limit: str = "box",
    ) -> None:
        if command_limit not in ("box", "disc"):
            raise PolicyError(f"unknown command limit {command_limit!r}: use 'box' or 'disc'")
        self.net = net
        self.module = module
        self.sidecar = sidecar
        self.path = path
        self.command_limit = command_limit

    @property
    def inputs(self) -> int:
        """Observation columns: 6 (S), or 8 (S and the driving direction, a unicycle policy)."""
        return self.net.inputs

    def with_command_limit(self, command_limit: str) -> "Policy":
        """The same network with ``command_limit`` (the weights are shared, not copied)."""
        return Policy(self.net, self.module, self.sidecar, self.path, command_limit)

    @property
    def sha256(self) -> str:
        return self.sidecar["sha256"]

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return run_kernel(self.net, obs, self.command_limit == "disc")

    def torch_actions(self, obs: np.ndarray) -> np.ndarray:
        """The torch module's actions (K, 2) on obs (K, 6): the reference, CPU-dependent in the last bits."""
        with torch.no_grad():
            return self.module(torch.from_numpy(np.asarray(obs, dtype=np.float32))).numpy().astype(np.float64)

    def probe_error(self, rows: int = PROBE_ROWS) -> tuple[float, float]:
        """(max |kernel - torch| in a.u./s, the limit PROBE_TOLERANCE allows) over the probe set."""
        obs = probe_observations(rows, width=self.inputs)
        with torch.no_grad():
            pre_clip = float(self.module.actor(torch.from_numpy(obs.astype(np.float32))).abs().max())
        return float(np.max(np.abs(self(obs) - self.torch_actions(obs)))), PROBE_TOLERANCE * max(1.0, pre_clip)


def kernel_policy(module: torch.nn.Module, sidecar: dict[str, Any], path: Path) -> Policy:
    """The kernel policy of a DeterministicActor ``module`` (scripted or eager), checked on the probe set.

    PolicyError (one line) if the module's structure is not one the kernel computes, or if the
    kernel and torch disagree by more than PROBE_TOLERANCE.
    """
    net = network_weights(module)
    if net is None:
        raise PolicyError(
            f"policy {path} is not a DeterministicActor of a FrameActor or of Sequential(ObsFeatures, MLP): the "
            "inference kernel cannot compute it"
        )
    if "ppo" in sidecar:  # the exported run's architecture (shepherd_core.network): the layers must be it
        arch = Architecture.of(sidecar["ppo"])
        if net.architecture != arch.describe():
            raise PolicyError(f"policy {path} has layers {net.architecture}, its sidecar's run says {arch.describe()}")
    shape = sidecar.get("input_shape")
    if isinstance(shape, list) and len(shape) == 2 and shape[1] != net.inputs:
        raise PolicyError(f"policy {path} reads {net.inputs} observation columns, its sidecar says {shape[1]}")
    policy = Policy(net, module, sidecar, Path(path))
    err, limit = policy.probe_error()
    if not err <= limit:
        raise PolicyError(
            f"policy {path}: the inference kernel differs from the TorchScript module by {err:.3g} a.u./s on "
            f"the probe set (limit {limit:.3g})"
        )
    return policy


def load_policy(model_path: str | Path, check_sha256: bool = True) -> Policy:
    """Load a scripted policy after checking its sidecar's sha256, its shapes, its structure and the kernel against
    it."""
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
            raise PolicyError(
                f"policy file {model_path} has sha256 {actual[:12]}..., its sidecar says "
                f"{str(sidecar.get('sha256'))[:12]}...: the file is corrupt or replaced"
            )
    try:
        module = torch.jit.load(str(model_path), map_location="cpu")
    except Exception as exc:  # torch raises several types for a bad archive
        raise PolicyError(
            f"policy file {model_path} is not a loadable TorchScript module: {type(exc).__name__}"
        ) from None
    module.eval()
    shape = sidecar.get("input_shape", [-1, 6])
    width = shape[1] if isinstance(shape, list) and len(shape) == 2 and shape[1] in (6, 8) else None
    if width is None:
        raise PolicyError(f"policy sidecar {side} has input_shape {shape!r}: expected [-1, 6] or [-1, 8]")
    try:
        with torch.no_grad():
            probe = module(torch.zeros((3, width)))
    except Exception as exc:
        raise PolicyError(
            f"policy {model_path} does not accept a (K, {width}) observation: {type(exc).__name__}"
        ) from None
    if tuple(probe.shape) != (3, 2):
        raise PolicyError(f"policy {model_path} maps (3, {width}) to {tuple(probe.shape)}, expected (3, 2)")
    return kernel_policy(module, sidecar, model_path)


def controller_from_file(params: Any, model_path: str | Path) -> tuple[Policy, dict[str, Any]]:
    """The registry's factory of the ``policy`` controller: the loaded policy and its record
    (path, sha256, sidecar); ``params`` is unused (the module carries its own scales)."""
    policy = load_policy(model_path)
    return policy, {"path": str(model_path), "sha256": policy.sha256, "sidecar": policy.sidecar}
