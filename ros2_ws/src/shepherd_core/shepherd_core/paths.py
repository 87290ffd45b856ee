"""Where the repository's files are, from any working directory.

The core is installed in development mode (colcon ``--symlink-install`` or ``pip install -e``),
so its source file lies in ``<repo>/ros2_ws/src/shepherd_core/shepherd_core/``. ``$SHEPHERD_ROOT``
(set by ``scripts/env.sh``) names the repository explicitly and wins.
"""

from __future__ import annotations

import os
from pathlib import Path

MODEL_NAME = "driving_policy.pt"
RUNS_DIR = Path("runs")
"""Where the tools write when no ``--out`` is given: ``runs/`` of the working directory (git-ignored)."""
COMMITTED_DIRS = ("results", "models")
"""The repository's committed outputs: a tool writes there only where ``--out`` (or ``--force``) says so."""


def repo_root() -> Path:
    """The repository root: ``$SHEPHERD_ROOT``, else the first parent of this file holding ``models/``, else the cwd."""
    if os.environ.get("SHEPHERD_ROOT"):
        return Path(os.environ["SHEPHERD_ROOT"])
    for parent in Path(__file__).resolve().parents:
        if (parent / "models").is_dir() and (parent / "ros2_ws").is_dir():
            return parent
    return Path.cwd()


def committed_dir_of(path: Path) -> str | None:
    """The committed folder (results or models) of the repository that ``path`` lies in; None elsewhere."""
    resolved = Path(path).resolve()
    for name in COMMITTED_DIRS:
        if resolved.is_relative_to((repo_root() / name).resolve()):
            return name
    return None


def default_model_path() -> Path:
    """The committed driving policy, ``<repo>/models/driving_policy.pt``."""
    return repo_root() / "models" / MODEL_NAME
