"""Why 1H-1T episodes fail: replay each failed seed and classify how it ends.

A failed episode (target not in the goal at the limit) is ``pinned`` when the herder moved less
than ``--still`` a.u. over the last ``--window`` steps next to the obstacle (surface distance
below ``--touch`` a.u.): the deterministic actor pushes toward the obstacle and the obstacle's
repulsion holds it off the surface, a fixed point; ``stalled`` when it stands still elsewhere; ``moving``
otherwise (too slow). For each failure it also records on which side of the obstacle the herder
ends (``goal side``: between the goal and the obstacle's centre, along the goal-to-centre ray)
and whether the target started in the cone behind the obstacle.

Usage: python -m shepherd_core.studies.failures --model models/driving_policy.pt --seeds 359,368
       python -m shepherd_core.studies.failures --model M --from results/1h1t/episodes.json
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from shepherd_core.controllers.policy import PolicyError, load_policy
from shepherd_core.geometry import Obstacles, facing_yaw, surface_distance
from shepherd_core.params import Params, ParamsError, TrainingConfig, load_params, load_training
from shepherd_core.provenance import provenance
from shepherd_core.selection import Controller

from shepherd_core.evaluation.episodes_1h1t import initial_conditions, record_trajectory
from shepherd_core.evaluation.evaluate import read_results


def classify(
    herder: np.ndarray, center: np.ndarray, params: Params, window: int, still: float, touch: float
) -> dict[str, Any]:
    """How an episode with herder path ``herder`` (K+1, 2) around the obstacle at ``center`` (2,) ends."""
    c = np.asarray(center, dtype=float)[None, None]
    obstacles = Obstacles(c, facing_yaw(c))
    end = herder[-1]
    moved = float(np.linalg.norm(end - herder[max(0, len(herder) - 1 - window)]))
    gap = float(surface_distance(end[None, None], obstacles, params).min())
    goal_side = float(np.dot(end - center, center)) < 0.0
    kind = "moving" if moved >= still else "pinned" if gap < touch else "stalled"
    return {"kind": kind, "moved_last_window": moved, "surface_distance": gap, "goal_side": goal_side}


def failure_modes(
    controller: Controller,
    params: Params,
    training: TrainingConfig,
    seeds: Sequence[int],
    window: int = 200,
    still: float = 0.5,
    touch: float = 1.0,
) -> list[dict[str, Any]]:
    """One record per seed that fails under ``controller`` (seeds that succeed are left out)."""
    starts = {r["seed"]: r for r in initial_conditions(params, training, seeds)}
    out = []
    for seed in seeds:
        rec = record_trajectory(controller, params, training, int(seed))
        if rec["summary"].success:
            continue
        out.append(
            {
                "seed": int(seed),
                "in_cone": starts[seed]["in_cone"],
                **classify(rec["herder"], rec["center"], params, window, still, touch),
            }
        )
    return out


def failed_seeds(episodes_json: Path, controller: str) -> list[int]:
    """The failed seeds of ``controller`` in a validation episodes.json."""
    report = read_results(episodes_json)
    runs = report["controllers"]
    name = controller if controller in runs else next(n for n in runs if n in ("policy", "ppo"))
    return [int(e["seed"]) for e in runs[name]["episodes"] if not e["success"]]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m shepherd_core.studies.failures", description=__doc__.splitlines()[0])
    ap.add_argument("--model", required=True, help="TorchScript policy")
    group = ap.add_mutually_exclusive_group(required=True)
    group.add_argument("--seeds", help="comma-separated 1H-1T seeds")
    group.add_argument(
        "--from", dest="from_json", type=Path, help="a validation episodes.json: its policy's failed seeds"
    )
    ap.add_argument(
        "--window",
        type=int,
        default=200,
        help="steps at the end over which a still herder moves < --still (default 200)",
    )
    ap.add_argument("--still", type=float, default=0.5, help="a.u. (default 0.5)")
    ap.add_argument(
        "--touch",
        type=float,
        default=1.0,
        help="surface distance in a.u. below which the herder is next to the obstacle (default 1.0)",
    )
    args = ap.parse_args(argv)
    try:
        params, training = load_params(), load_training()
        policy = load_policy(args.model)
        seeds = [int(s) for s in args.seeds.split(",")] if args.seeds else failed_seeds(args.from_json, "policy")
    except (PolicyError, ParamsError, OSError, ValueError, KeyError, StopIteration) as exc:
        print(f"failures: error: {exc}", file=sys.stderr)
        return 2
    records = failure_modes(policy, params, training, seeds, args.window, args.still, args.touch)
    counts = Counter(r["kind"] for r in records)
    print(
        json.dumps(
            {
                "model": args.model,
                "sha256": policy.sha256,
                "seeds": seeds,
                "provenance": provenance(),
                "counts": dict(counts),
                "pinned_on_goal_side": sum(r["kind"] == "pinned" and r["goal_side"] for r in records),
                "failures": records,
            },
            indent=1,
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
