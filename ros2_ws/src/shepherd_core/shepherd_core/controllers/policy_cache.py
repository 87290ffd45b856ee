"""The packed weights of policy files already read and checked, so that a later load needs no torch.

:func:`~.policy.load_policy` reads a TorchScript file with torch (about 2 s of import on a 2-core
machine, in every evaluator process and every herder node), checks the inference kernel against it
and packs its weights (:class:`~.policy_kernel.NetworkWeights`). The packed weights then go here,
keyed by the file's sha256, and the next load of the same bytes reads them back instead. The key
is the sha256 that the loader computes of the file and compares with its sidecar at every load, so
a changed or replaced file never hits an old entry.

Location: ``$SHEPHERD_CACHE_DIR``, else ``$XDG_CACHE_HOME/shepherd``, else ``~/.cache/shepherd``;
entries in its ``policies/`` folder, ``<sha256>.npz``. An entry that cannot be read is ignored (the
file is read with torch again and the entry rewritten); a cache that cannot be written is skipped.
"""

from __future__ import annotations

import os
import tempfile
import zipfile
from pathlib import Path

import numpy as np

from shepherd_core.controllers.policy_kernel import NetworkWeights

FORMAT = 1
"""Layout version of an entry: an entry of another version is not read."""
_ARRAYS = ("weights", "biases", "dims", "feature_map", "consts")


def cache_dir() -> Path:
    """The folder of the policy entries (not created here)."""
    root = os.environ.get("SHEPHERD_CACHE_DIR")
    if not root:
        xdg = os.environ.get("XDG_CACHE_HOME")
        root = str(Path(xdg) / "shepherd") if xdg else str(Path.home() / ".cache" / "shepherd")
    return Path(root) / "policies"


def entry_path(sha256: str) -> Path:
    return cache_dir() / f"{sha256}.npz"


def read(sha256: str) -> NetworkWeights | None:
    """The packed weights of the file with ``sha256``, or None (no entry, or one that cannot be read)."""
    path = entry_path(sha256)
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as z:
            if int(z["format"]) != FORMAT or str(z["sha256"]) != sha256:
                return None
            arrays = {name: np.ascontiguousarray(z[name]) for name in _ARRAYS}
            stage = int(z["stage"])
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return None
    if arrays["weights"].dtype != np.float32 or arrays["dims"].dtype != np.int64:
        return None
    return NetworkWeights(stage=stage, **arrays)


def write(sha256: str, net: NetworkWeights) -> None:
    """Store ``net`` under ``sha256`` (written to a temporary file and renamed: a reader never sees half an
    entry); nothing if the cache folder cannot be written."""
    folder = cache_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
    except OSError:
        return
    try:
        with os.fdopen(fd, "wb") as f:
            np.savez(
                f,
                format=np.int64(FORMAT),
                sha256=np.str_(sha256),
                stage=np.int64(net.stage),
                **{name: getattr(net, name) for name in _ARRAYS},
            )
        os.replace(tmp, entry_path(sha256))
    except OSError:
        Path(tmp).unlink(missing_ok=True)
