"""The policy file's torch-free parts: its error type, its sha256 and its sidecar's path.

Both the loader (:mod:`.policy`, torch-free until a file is read for the first time) and the
TorchScript side (:mod:`.policy_module`) use them.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from shepherd_core.registry import ControllerError


class PolicyError(ControllerError):
    """The policy file is missing, corrupt or does not match its sidecar (one-line message)."""


def sha256_of(path: Path) -> str:
    """The hex sha256 of the file at ``path``."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


def sidecar_path(model_path: Path) -> Path:
    """The sidecar JSON next to a ``.pt`` policy file."""
    return Path(model_path).with_suffix(".json")
