"""Reading and writing the evaluation tools' JSON records, plain or gzip-compressed.

A record ``X.json`` may be stored as ``X.json.gz`` (release records under ``results/`` are, to keep
the repository small): :func:`read_json` reads either, given either name. :func:`write_json` writes
gzip when the name ends in ``.gz`` (no timestamp in the header, so the same record gives the same
bytes) and names files inside the repository by their path relative to it, never by this machine's
absolute path.
"""

from __future__ import annotations

import gzip
import json
from pathlib import Path
from typing import Any

from shepherd_core.paths import repo_root

GZ = ".gz"


def stored_path(path: Path | str) -> Path:
    """The file that holds the record named ``path``: ``path`` itself, else ``path + '.gz'``, else
    (for a ``.gz`` name) the plain file. Raises FileNotFoundError naming ``path`` when neither exists."""
    path = Path(path)
    candidates = [path, path.with_name(path.name[: -len(GZ)])] if path.name.endswith(GZ) else [path]
    candidates.append(path.with_name(path.name + GZ))
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    raise FileNotFoundError(f"{path}: no such record (nor {path.name}{GZ})")


def read_json(path: Path | str) -> Any:
    """The JSON document of the record ``path`` (plain or ``.gz``, see :func:`stored_path`)."""
    source = stored_path(path)
    raw = gzip.decompress(source.read_bytes()) if source.name.endswith(GZ) else source.read_bytes()
    return json.loads(raw)


def relative_paths(obj: Any, root: Path | None = None) -> Any:
    """``obj`` with every string's ``<repo root>/`` prefix (anywhere in the string) removed."""
    prefix = str(root or repo_root()).rstrip("/") + "/"
    if isinstance(obj, str):
        return obj.replace(prefix, "")
    if isinstance(obj, dict):
        return {k: relative_paths(v, root) for k, v in obj.items()}
    if isinstance(obj, list):
        return [relative_paths(v, root) for v in obj]
    return obj


def dumps(obj: Any, indent: int | None = 1) -> str:
    """The record's JSON text as the tools write it (NaN refused, trailing newline)."""
    return json.dumps(obj, indent=indent, allow_nan=False) + "\n"


def write_json(path: Path | str, obj: Any, indent: int | None = 1) -> Path:
    """Write ``obj`` to ``path`` (gzip when it ends in ``.gz``), repository paths made relative."""
    path = Path(path)
    text = dumps(relative_paths(obj), indent).encode()
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(gzip.compress(text, compresslevel=9, mtime=0) if path.name.endswith(GZ) else text)
    return path


def write_section(path: Path | str, key: str, obj: Any) -> Path:
    """Write ``obj`` as the section ``key`` of the JSON record ``path``, keeping its other sections (a record
    that several commands fill, one section each)."""
    path = Path(path)
    doc = read_json(path) if path.exists() else {}
    if not isinstance(doc, dict):
        raise ValueError(f"{path} holds no sections (a JSON object), so it cannot take {key!r}")
    return write_json(path, {**doc, key: obj})
