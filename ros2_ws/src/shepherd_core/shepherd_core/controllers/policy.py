"""The deployed driving policy: TorchScript export with a checked sidecar, and its loader.

The scripted module maps the raw observation S = [H, T, P] (K, 6) in a.u. (a unicycle policy
that observes its driving direction d: [H, T, P, d] (K, 8), the sidecar's ``input_shape``) to the
deterministic action (K, 2) in a.u./s: observation scaling and the action bound live
inside it, so a deployment cannot mismatch them. The sidecar JSON records how the file
was made and its sha256; :func:`load_policy` refuses a file whose hash or shapes differ.

The file is the exchange format only: the loader reads its weights into the project's own
inference kernel (:mod:`~shepherd_core.controllers.policy_kernel`), whose actions are the same
bits on every x86-64 CPU, and checks the kernel against the module on a probe set. It then keeps
the packed weights under the file's sha256 (:mod:`~shepherd_core.controllers.policy_cache`), so
a later load of the same file imports no torch. The torch side (``DeterministicActor``,
``export_policy``) lives in :mod:`~shepherd_core.controllers.policy_module`; its names are
importable from here too.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from shepherd_core.controllers import policy_cache
from shepherd_core.controllers.policy_files import PolicyError, sha256_of, sidecar_path
from shepherd_core.controllers.policy_kernel import NetworkWeights, network_weights, run_kernel, run_kernel_into
from shepherd_core.network import Architecture

_TORCH_SIDE = ("DeterministicActor", "export_policy")


def __getattr__(name: str) -> Any:
    """The torch side's names (:mod:`.policy_module`), imported on first use."""
    if name in _TORCH_SIDE:
        from shepherd_core.controllers import policy_module

        return getattr(policy_module, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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
    ``module`` is the torch module they were read from (the reference, never called for actions),
    read from ``path`` on first use when the weights came from :mod:`.policy_cache`.
    ``command_limit``: ``box`` (each axis clipped to v_H, as trained and exported) or ``disc`` (the
    norm limited to v_H, the network's direction kept: for unicycle herders, see
    :class:`~shepherd_core.params.TrackingConfig`).
    """

    def __init__(
        self,
        net: NetworkWeights,
        module: Any,
        sidecar: dict[str, Any],
        path: Path,
        command_limit: str = "box",
    ) -> None:
        if command_limit not in ("box", "disc"):
            raise PolicyError(f"unknown command limit {command_limit!r}: use 'box' or 'disc'")
        self.net = net
        self._module = module
        self.sidecar = sidecar
        self.path = path
        self.command_limit = command_limit

    @property
    def module(self) -> Any:
        """The TorchScript module (torch.nn.Module) of the weights, read from :attr:`path` if not yet read."""
        if self._module is None:
            from shepherd_core.controllers.policy_module import load_module

            self._module = load_module(self.path, self.inputs)
        return self._module

    @property
    def inputs(self) -> int:
        """Observation columns: 6 (S), or 8 (S and the driving direction, a unicycle policy)."""
        return self.net.inputs

    def with_command_limit(self, command_limit: str) -> "Policy":
        """The same network with ``command_limit`` (the weights are shared, not copied)."""
        return Policy(self.net, self._module, self.sidecar, self.path, command_limit)

    @property
    def sha256(self) -> str:
        return self.sidecar["sha256"]

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return run_kernel(self.net, obs, self.command_limit == "disc")

    def act_into(self, obs: np.ndarray, rows: np.ndarray, out: np.ndarray) -> None:
        """out[rows] = self(obs[rows]) in place, the same bits in one kernel call: obs (..., inputs) a.u.,
        rows (...) bool, out (..., 2) float64 a.u./s, C-contiguous."""
        run_kernel_into(self.net, obs, rows, out, self.command_limit == "disc")

    def torch_actions(self, obs: np.ndarray) -> np.ndarray:
        """The torch module's actions (K, 2) on obs (K, 6): the reference, CPU-dependent in the last bits."""
        from shepherd_core.controllers.policy_module import module_actions

        return module_actions(self.module, obs)

    def probe_error(self, rows: int = PROBE_ROWS) -> tuple[float, float]:
        """(max |kernel - torch| in a.u./s, the limit PROBE_TOLERANCE allows) over the probe set."""
        from shepherd_core.controllers.policy_module import pre_clip_peak

        obs = probe_observations(rows, width=self.inputs)
        pre_clip = pre_clip_peak(self.module, obs)
        return float(np.max(np.abs(self(obs) - self.torch_actions(obs)))), PROBE_TOLERANCE * max(1.0, pre_clip)


def check_against_sidecar(net: NetworkWeights, sidecar: dict[str, Any], path: Path) -> None:
    """PolicyError (one line) unless the packed network's layers are the sidecar's run's and it reads the
    sidecar's observation columns."""
    if "ppo" in sidecar:  # the exported run's architecture (shepherd_core.network): the layers must be it
        arch = Architecture.of(sidecar["ppo"])
        if net.architecture != arch.describe():
            raise PolicyError(f"policy {path} has layers {net.architecture}, its sidecar's run says {arch.describe()}")
    shape = sidecar.get("input_shape")
    if isinstance(shape, list) and len(shape) == 2 and shape[1] != net.inputs:
        raise PolicyError(f"policy {path} reads {net.inputs} observation columns, its sidecar says {shape[1]}")


def kernel_policy(module: Any, sidecar: dict[str, Any], path: Path) -> Policy:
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
    check_against_sidecar(net, sidecar, path)
    policy = Policy(net, module, sidecar, Path(path))
    err, limit = policy.probe_error()
    if not err <= limit:
        raise PolicyError(
            f"policy {path}: the inference kernel differs from the TorchScript module by {err:.3g} a.u./s on "
            f"the probe set (limit {limit:.3g})"
        )
    return policy


def read_sidecar(model_path: Path) -> dict[str, Any]:
    """The sidecar of ``model_path`` (both files must exist); PolicyError (one line) otherwise."""
    if not model_path.is_file():
        raise PolicyError(f"policy file not found: {model_path}")
    side = sidecar_path(model_path)
    if not side.is_file():
        raise PolicyError(f"policy sidecar not found: {side} (export writes it next to the .pt file)")
    try:
        return json.loads(side.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise PolicyError(f"policy sidecar {side} is not valid JSON: {exc}") from None


def load_policy(model_path: str | Path, check_sha256: bool = True) -> Policy:
    """Load a scripted policy after checking its sidecar's sha256, its shapes, its structure and the kernel against
    it.

    A file whose sha256 matches its sidecar and whose packed weights are in :mod:`.policy_cache` loads from
    there, without torch (its checks against torch passed when the entry was written); the sidecar's shapes
    are checked against them again. Otherwise torch reads the file and the checked weights go to the cache.
    ``check_sha256`` False skips the hash check, and with it the cache.
    """
    model_path = Path(model_path)
    sidecar = read_sidecar(model_path)
    sha = None
    if check_sha256:
        sha = sha256_of(model_path)
        if sha != sidecar.get("sha256"):
            raise PolicyError(
                f"policy file {model_path} has sha256 {sha[:12]}..., its sidecar says "
                f"{str(sidecar.get('sha256'))[:12]}...: the file is corrupt or replaced"
            )
    shape = sidecar.get("input_shape", [-1, 6])
    width = shape[1] if isinstance(shape, list) and len(shape) == 2 and shape[1] in (6, 8) else None
    if width is None:
        raise PolicyError(
            f"policy sidecar {sidecar_path(model_path)} has input_shape {shape!r}: expected [-1, 6] or [-1, 8]"
        )
    cached = policy_cache.read(sha) if sha is not None else None
    if cached is not None:
        check_against_sidecar(cached, sidecar, model_path)
        return Policy(cached, None, sidecar, model_path)
    from shepherd_core.controllers.policy_module import load_module

    policy = kernel_policy(load_module(model_path, width), sidecar, model_path)
    if sha is not None:
        policy_cache.write(sha, policy.net)
    return policy


def controller_from_file(params: Any, model_path: str | Path) -> tuple[Policy, dict[str, Any]]:
    """The registry's factory of the ``policy`` controller: the loaded policy and its record
    (path, sha256, sidecar); ``params`` is unused (the module carries its own scales)."""
    policy = load_policy(model_path)
    return policy, {"path": str(model_path), "sha256": policy.sha256, "sidecar": policy.sidecar}
