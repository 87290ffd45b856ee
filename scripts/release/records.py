"""What the docs renderer reads from the release records, and how it writes numbers.

Every function takes repository-relative paths under results/ and reads them through the core's
own readers (plain or ``.json.gz``, bundles of pieces), so a table says exactly what the record holds.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from manifest import ROOT
from shepherd_core.evaluation.evaluate import read_results
from shepherd_core.evaluation.pack import iter_reports
from shepherd_core.evaluation.record_files import GZ
from shepherd_core.evaluation.validation import wilson_interval


def path(rel: str) -> Path:
    return ROOT / rel


def report(rel: str) -> dict[str, Any]:
    """An evaluator or validation record (``results.json`` / ``episodes.json``, plain or gz)."""
    return read_results(path(rel))


def json_file(rel: str) -> Any:
    return json.loads(path(rel).read_text())


def csv_rows(rel: str) -> list[dict[str, str]]:
    """The rows of a CSV record (a training run's progress.csv) as dicts by header."""
    with path(rel).open(newline="") as f:
        return list(csv.DictReader(f))


def episodes(rel: str, controller: str = "policy") -> list[dict[str, Any]]:
    """The per-episode records of one controller in one record file."""
    return report(rel)["controllers"][controller]["episodes"]


def pooled(rel: str, controller: str = "policy") -> list[dict[str, Any]]:
    """Every piece's episodes of ``controller`` under the folder ``rel`` (plain or bundled), by seed."""
    rows = [
        r
        for _, rep in iter_reports(path(rel))
        if controller in rep["controllers"]
        for r in rep["controllers"][controller]["episodes"]
    ]
    return sorted(rows, key=lambda r: r["seed"])


def tg(rows: Sequence[dict[str, Any]]) -> np.ndarray:
    """t_g [steps] of the successful episodes."""
    return np.array(
        [r["t_g_steps"] if "t_g_steps" in r else r["gathering_step"] for r in rows if r["success"]], dtype=float
    )


def successes(rows: Sequence[dict[str, Any]]) -> int:
    return sum(bool(r["success"]) for r in rows)


def rate(ok: int, n: int, digits: int = 1) -> str:
    """'99.9% (999/1000)'."""
    return f"{100 * ok / n:.{digits}f}% ({ok}/{n})" if n else "n/a"


def wilson(ok: int, n: int) -> str:
    """'99.4-100.0%': the 95% Wilson interval."""
    lo, hi = wilson_interval(ok, n)
    return f"{100 * lo:.1f}-{100 * hi:.1f}%"


def mean_std(values: Sequence[float] | np.ndarray, digits: int = 0, scale: float = 1.0) -> str:
    """'3974 ± 1836' (population std, as the evaluator's summaries); '-' when empty."""
    a = np.asarray(values, dtype=float) * scale
    return f"{a.mean():.{digits}f} ± {a.std():.{digits}f}" if a.size else "-"


def stat(summary_stat: dict[str, Any], digits: int = 0, scale: float = 1.0) -> str:
    """An evaluator summary's {mean, std} as 'mean ± std'."""
    if summary_stat.get("mean") is None:
        return "-"
    return f"{summary_stat['mean'] * scale:.{digits}f} ± {summary_stat['std'] * scale:.{digits}f}"


def seeds(rows: Sequence[dict[str, Any]]) -> str:
    """'0..199' or '0..49, 100..149': the runs of consecutive seeds."""
    s = sorted(r["seed"] for r in rows)
    if not s:
        return "-"
    out, start = [], s[0]
    for a, b in zip(s, s[1:] + [None]):
        if b != a + 1:
            out.append(f"{start}..{a}" if a != start else f"{a}")
            start = b
    return ", ".join(out)


def percentile(values: np.ndarray, q: float) -> float:
    return float(np.percentile(values, q)) if values.size else math.nan


def md_rows(rel: str) -> list[list[str]]:
    """The data rows (cells stripped) of the Markdown table in a record's .md, as its command wrote it."""
    lines = [ln for ln in path(rel).read_text().splitlines() if ln.startswith("| ")]
    return [[c.strip() for c in ln.strip("|").split("|")] for ln in lines[2:]]


def table(header: Sequence[str], rows: Sequence[Sequence[Any]], align: Sequence[str] | None = None) -> str:
    """A Markdown table; ``align`` per column: '' (default) or '---:' style markers."""
    marks = align or ["---"] * len(header)
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join(marks) + " |"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def link(rel: str, text: str | None = None, base: str = "") -> str:
    """A Markdown link to a repository file from a page at ``base`` ('' for the README, '../' for docs/);
    a record named ``X.json`` and stored as ``X.json.gz`` links to the stored file."""
    target = rel if (ROOT / rel).exists() or not (ROOT / (rel + GZ)).is_file() else rel + GZ
    return f"[{text or Path(target).name}]({base}{target})"
