"""Screen of the targets' contact repulsion (contact_gain, contact_margin) with bodies and the default
collision guard: success, mean t_g and the share of steps with a target-target / herder contact.

    python experiments/bodies/screen.py --cells 5,10,1,50 10,100,3,16 --radius 0.3 \
        --variants 20:0.1 50:0.2 50:0.3 100:0.2
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from shepherd_core import registry
from shepherd_core.params import load_herding, load_params
from shepherd_core.paths import default_model_path
from shepherd_core.rollout import run_batch
from shepherd_core.sim import BatchSim


def run(params, n, m, c, episodes, seed, controller):
    sim = BatchSim.sample(params, n, m, c, list(range(seed, seed + episodes)))
    rows = [s.as_dict() for s in run_batch(sim, controller, None, None, None, load_herding())]
    steps = sum(r["steps"] for r in rows)
    tg = [r["gathering_step"] for r in rows if r["success"]]
    return {
        "success": sum(r["success"] for r in rows) / len(rows),
        "t_g": float(np.mean(tg)) if tg else None,
        **{f"contact_{k}": sum(r[f"contact_steps_{k}"] for r in rows) / steps for k in ("hh", "ht", "tt")},
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cells", nargs="+", default=["5,10,1,50"], help="N,M,C,E")
    ap.add_argument("--radius", type=float, default=0.3)
    ap.add_argument("--variants", nargs="+", default=["20:0.1"], help="gain:margin")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    base = load_params()
    controller, _ = registry.make_controller("policy", base, str(default_model_path()))
    for cell in args.cells:
        n, m, c, e = (int(x) for x in cell.split(","))
        ref = run(base, n, m, c, e, args.seed, controller)
        print(json.dumps({"cell": cell, "points": True, **ref}), flush=True)
        for v in args.variants:
            gain, margin = (float(x) for x in v.split(":"))
            bodies = {"herder_radius": args.radius, "target_radius": args.radius}
            p = base.replace(**bodies, contact_gain=gain, contact_margin=margin)
            out = run(p, n, m, c, e, args.seed, controller)
            out["t_g_ratio"] = out["t_g"] / ref["t_g"] if out["t_g"] else None
            print(json.dumps({"cell": cell, "gain": gain, "margin": margin, **out}), flush=True)


if __name__ == "__main__":
    main()
