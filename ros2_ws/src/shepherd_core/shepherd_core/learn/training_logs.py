"""Join the CSV logs of a training run made of phases (``ppo --init-from``) into one run folder.

``python -m shepherd_core.learn.training_logs --out results/training/combined \
    --phase runs/ppo_final:6881280 --phase runs/ppo_g995`` (how results/training/relative_two_phase was made)
keeps each phase's rows up to its cut (the env-step count of the snapshot the next phase
started from; none for the last) and offsets env steps, wall time and episode counts so the
result reads as one run (``progress.csv``, ``episodes.csv``, ``phases.json``).
"""

from __future__ import annotations

import argparse
import csv
import json
import shutil
import sys
from pathlib import Path


def _rows(path: Path) -> tuple[list[str], list[dict]]:
    with open(path) as f:
        reader = csv.DictReader(f)
        return list(reader.fieldnames or []), list(reader)


def merge(phases: list[tuple[Path, int | None]], out: Path) -> dict:
    """Write the joined logs into ``out``; returns the phase record."""
    out.mkdir(parents=True, exist_ok=True)
    progress_out, episodes_out, record = [], [], []
    step0 = wall0 = eps0 = 0.0
    fields_p = fields_e = None
    for run_dir, cut in phases:
        fields_p, progress = _rows(run_dir / "progress.csv")
        fields_e, episodes = _rows(run_dir / "episodes.csv")
        progress = [r for r in progress if cut is None or int(r["env_steps"]) <= cut]
        episodes = [r for r in episodes if cut is None or int(r["env_steps"]) <= cut]
        for r in progress:
            r["env_steps"] = str(int(int(r["env_steps"]) + step0))
            r["wall_s"] = f"{float(r['wall_s']) + wall0:.1f}"
            r["episodes"] = str(int(int(r["episodes"]) + eps0))
        for r in episodes:
            r["env_steps"] = str(int(int(r["env_steps"]) + step0))
        progress_out += progress
        episodes_out += episodes
        last = progress[-1]
        config = json.loads((run_dir / "config.json").read_text())
        record.append(
            {
                "run": run_dir.name,
                "cut_env_steps": cut,
                "ends_at_env_steps": int(last["env_steps"]),
                "ends_at_wall_s": float(last["wall_s"]),
                "gamma": config["ppo"]["gamma"],
                "seed": config["ppo"]["seed"],
                "init_from": config["ppo"].get("init_from", ""),
            }
        )
        step0, wall0, eps0 = float(last["env_steps"]), float(last["wall_s"]), float(last["episodes"])
        shutil.copy(run_dir / "config.json", out / f"config_{len(record)}_{run_dir.name}.json")
    for name, fields, rows in (("progress.csv", fields_p, progress_out), ("episodes.csv", fields_e, episodes_out)):
        with open(out / name, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=fields)
            writer.writeheader()
            writer.writerows(rows)
    (out / "phases.json").write_text(json.dumps(record, indent=2) + "\n")
    # Fig. 2 and time-to-99 read config.json of the run: the last phase's.
    shutil.copy(phases[-1][0] / "config.json", out / "config.json")
    return {"phases": record}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Join phased PPO training logs into one run folder.")
    parser.add_argument("--phase", action="append", required=True, help="RUN_DIR[:CUT_ENV_STEPS], in order")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args(argv)
    phases = []
    for spec in args.phase:
        path, _, cut = spec.partition(":")
        phases.append((Path(path), int(cut) if cut else None))
    print(json.dumps(merge(phases, args.out), indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
