"""results/sensing_memory: a quick screen of idle-rule settings on a few seeds, one process.

Runs 10H-100T C=3 episodes with the committed policy in one batch (BatchSim + run_batch, the
evaluator's closed loop) and prints success, mean t_g of the successes and the failed seeds' final
chi. Settings of config/herding.yaml are overridden as key=value. It is for choosing settings, not
for results tables (those come from scripts/evaluate through run.sh).

Usage: python results/sensing_memory/screen.py --seeds 35,41,76,81,104,144,0,1,2,3,4,5,6,7,8,9 \
           [--xi 2.5 | --xi inf] [--steps 30000] [idle_behavior=search] [search_sector_weight=3 ...]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from shepherd_core import registry
from shepherd_core.params import load_herding, load_params
from shepherd_core.paths import default_model_path
from shepherd_core.rollout import run_batch
from shepherd_core.sim import BatchSim


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", required=True, help="comma-separated seeds")
    ap.add_argument("--xi", type=float, default=2.5, help="sensing radius, a.u. (inf: unlimited)")
    ap.add_argument("--steps", type=int, default=30000)
    ap.add_argument("settings", nargs="*", help="herding.yaml overrides, key=value")
    args = ap.parse_args()
    overrides: dict[str, object] = {"idle_behavior": "search"}
    for item in args.settings:
        key, value = item.split("=", 1)
        overrides[key] = value if key == "idle_behavior" else float(value)
    params, herding = load_params(), load_herding(**overrides)
    controller, _ = registry.make_controller("policy", params, str(default_model_path()))
    seeds = [int(s) for s in args.seeds.split(",")]
    xi = None if math.isinf(args.xi) else args.xi
    start = time.perf_counter()
    sim = BatchSim.sample(params, 10, 100, 3, seeds, args.steps)
    res = run_batch(sim, controller, sensing_radius=xi, herding=herding)
    t_g = [r.gathering_step for r in res if r.success]
    print(
        f"{overrides} xi {args.xi:g}: {sum(r.success for r in res)}/{len(res)} gathered, "
        f"mean t_g {np.mean(t_g) if t_g else float('nan'):.0f} steps, "
        f"failed (seed, final chi) {[(s, round(r.final_chi, 2)) for s, r in zip(seeds, res) if not r.success]}, "
        f"{time.perf_counter() - start:.0f} s"
    )


if __name__ == "__main__":
    main()
