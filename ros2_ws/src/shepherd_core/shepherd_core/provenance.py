"""Which code made a result: the git commit, whether the tree was dirty, a hash of the core's sources.

Every results file of the evaluation tools records :func:`provenance` (through
``machine.machine_info`` or directly); study caches compare :func:`source_sha256`, which also
changes with uncommitted edits and works where the core is installed without git.
"""

from __future__ import annotations

import hashlib
import subprocess
from functools import lru_cache
from pathlib import Path
from typing import Any

from shepherd_core.paths import repo_root

PACKAGE_DIR = Path(__file__).resolve().parent
SOURCE_PATTERNS = ("**/*.py", "config/*.yaml")  # what decides a result: the core's code and its packaged settings


def _git(*args: str) -> str | None:
    """Output of ``git args`` in the repository root, None without git or outside a work tree."""
    try:
        out = subprocess.run(["git", *args], capture_output=True, text=True, timeout=10, cwd=repo_root())
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout if out.returncode == 0 else None


def git_commit() -> str | None:
    """The checked-out commit (40 hex digits), None outside a git work tree."""
    out = _git("rev-parse", "HEAD")
    return (out.strip() or None) if out is not None else None


def git_dirty() -> bool | None:
    """True if tracked files differ from the commit or untracked, non-ignored files exist; None without git."""
    out = _git("status", "--porcelain")
    return None if out is None else bool(out.strip())


@lru_cache(maxsize=1)
def source_sha256() -> str:
    """sha256 over the relative path and bytes of every core source file (SOURCE_PATTERNS), in path order."""
    digest = hashlib.sha256()
    files = sorted(
        {
            p
            for pattern in SOURCE_PATTERNS
            for p in PACKAGE_DIR.glob(pattern)
            if p.is_file() and "__pycache__" not in p.parts
        }
    )
    for path in files:
        digest.update(path.relative_to(PACKAGE_DIR).as_posix().encode() + b"\0")
        digest.update(path.read_bytes() + b"\0")
    return digest.hexdigest()


def provenance() -> dict[str, Any]:
    """``git_commit`` (str | None), ``git_dirty`` (bool | None) and ``source_sha256`` of the running code."""
    return {"git_commit": git_commit(), "git_dirty": git_dirty(), "source_sha256": source_sha256()}


def describe(prov: dict[str, Any]) -> str:
    """One line for reports, e.g. 'git 1a2b3c4d5e (dirty), sources 9f8e7d6c5b4a'."""
    commit = prov.get("git_commit")
    state = "" if prov.get("git_dirty") is None else (" (dirty)" if prov["git_dirty"] else " (clean)")
    return f"git {str(commit)[:10]}{state}, sources {str(prov.get('source_sha256'))[:12]}"
