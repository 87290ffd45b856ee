"""The twin study's record file (scripts/studies/twin): results/twin/episodes.jsonl, one line per
twin episode with its cell's name (``cell``), cells in the order they ran.

    python scripts/studies/twin_records.py has CELL FILE        exit 0 when FILE holds CELL's episodes
    python scripts/studies/twin_records.py merge CELL RUN FILE  put RUN/episodes.jsonl in FILE as CELL
    python scripts/studies/twin_records.py eval-flags PARAMS    scripts/evaluate's flags of a physics file
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import yaml

EVAL_KEYS = (
    "herder_model",
    "omega_max",
    "unicycle_speed",
    "time_scale",
    "herder_radius",
    "target_radius",
    "target_model",
    "target_noise_gain",
    "loop_delay_s",
)


def read(path: Path) -> list[dict]:
    """The records of ``path`` ([] when it does not exist)."""
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def merge(cell: str, run: Path, path: Path) -> None:
    """Replace ``cell``'s records in ``path`` with the twin run's (each tagged with the cell)."""
    kept = [r for r in read(path) if r["cell"] != cell]
    new = [{"cell": cell, **r} for r in read(run / "episodes.jsonl")]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("".join(json.dumps(r) + "\n" for r in kept + new))


def eval_flags(params_file: Path) -> str:
    """``--key value`` for the physics keys the evaluator needs to run the twin's episodes."""
    p = yaml.safe_load(params_file.read_text())
    return " ".join(f"--{k.replace('_', '-')} {p[k]}" for k in EVAL_KEYS)


def main(argv: list[str]) -> int:
    if argv[:1] == ["has"] and len(argv) == 3:
        return 0 if any(r["cell"] == argv[1] for r in read(Path(argv[2]))) else 1
    if argv[:1] == ["merge"] and len(argv) == 4:
        merge(argv[1], Path(argv[2]), Path(argv[3]))
        return 0
    if argv[:1] == ["eval-flags"] and len(argv) == 2:
        print(eval_flags(Path(argv[1])))
        return 0
    print("usage: twin_records.py has CELL FILE | merge CELL RUN FILE | eval-flags PARAMS", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
