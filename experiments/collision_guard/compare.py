"""Bodies against points on the same seeds, from two ``scripts/evaluate`` results files.

``python experiments/collision_guard/compare.py POINTS/results.json BODIES/results.json [...]``
prints per bodies file: the guard that ran, success, mean t_g (steps) of the episodes both runs
gathered and its ratio to the points run's (paired), the episodes with any contact after the
start and per pair kind (hh, ht, tt), the fraction of steps with contact per kind, the minimum
distances (centre distance - radii, a.u.), and how many episodes start with an overlap (the
scenario sampler places bodies without their radii: a contact at step 1 is the start's).
"""

from __future__ import annotations

import json
import sys

import numpy as np

from shepherd_core.evaluation.record_files import read_json


def rows(path: str) -> tuple[dict, list[dict]]:
    report = read_json(path)
    return report, report["controllers"]["policy"]["episodes"]


def main(argv: list[str]) -> int:
    _, points = rows(argv[0])
    base = {r["seed"]: r for r in points}
    for path in argv[1:]:
        report, bodies = rows(path)
        both = [
            (b, base[b["seed"]]) for b in bodies if b["success"] and b["seed"] in base and base[b["seed"]]["success"]
        ]
        steps = np.array([b["steps"] for b in bodies], dtype=float)
        out = {
            "file": path,
            "guard": report["setup"].get("collision_guard"),
            "radii": [report["params"]["herder_radius"], report["params"]["target_radius"]],
            "episodes": len(bodies),
            "success": float(np.mean([b["success"] for b in bodies])),
            "success_points_same_seeds": float(np.mean([base[b["seed"]]["success"] for b in bodies])),
            "t_g_steps_bodies": float(np.mean([b["t_g_steps"] for b, _ in both])),
            "t_g_steps_points": float(np.mean([p["t_g_steps"] for _, p in both])),
            "t_g_ratio_paired": float(
                np.mean([b["t_g_steps"] for b, _ in both]) / np.mean([p["t_g_steps"] for _, p in both])
            ),
        }
        for kind in ("hh", "ht", "tt"):
            c = np.array([b.get(f"contact_steps_{kind}", 0) for b in bodies], dtype=float)
            out[f"episodes_with_contact_{kind}"] = int((c > 0).sum())
            out[f"contact_step_fraction_{kind}"] = float(c.sum() / steps.sum())
            d = [b.get(f"min_distance_{kind}") for b in bodies]
            out[f"min_distance_{kind}"] = float(np.nanmin([x if x is not None else np.nan for x in d]))
        print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
