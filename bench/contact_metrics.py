"""What the contact metrics (kernels/bodies.py contact_episode) add to an evaluator episode-step.

The evaluator's loop on one process (BatchSim.sample, the committed policy through
selection.herder_commands, BatchSim.step) for ``--episodes`` episodes of ``--config`` (default
10H-100T C=3, point bodies) and ``--steps`` steps. Timed, in microseconds per episode-step:

  sim.step        BatchSim.step: noise draws, the fused step + metrics kernel (kernels.step_measure,
                  which now includes the contact metrics), the state copies
  contact alone   kernels.bodies.contact_episode on each post-step state, on a copy of the
                  tracker's contact state (its target order kept across steps, as in the run)

Medians over ``--repeats``. Run it on a tree without the contact metrics (e.g. ``git archive
dcc45e2``, PYTHONPATH at its ros2_ws/src/shepherd_core, NUMBA_CACHE_DIR elsewhere) for the
"before" sim.step: that tree has no kernels.bodies, and the script then reports sim.step only.

Usage (repository root, after source scripts/env.sh):
  python bench/contact_metrics.py [--repeats 5] [--episodes 16] [--steps 1500] [--config 10,100,3]
      [--target-radius 0] [--herder-radius 0] [--out runs/contact_metrics.json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

from shepherd_core import selection
from shepherd_core.controllers.policy import load_policy
from shepherd_core.params import load_params
from shepherd_core.paths import default_model_path
from shepherd_core.sim import BatchSim

try:
    from shepherd_core.kernels.bodies import contact_episode
except ImportError:  # a tree from before the contact metrics
    contact_episode = None


def one_run(params, policy, n: int, m: int, c: int, episodes: int, steps: int) -> dict[str, float]:
    """One run: us per episode-step of sim.step and of contact_episode alone."""
    sim = BatchSim.sample(params, n, m, c, list(range(episodes)), max_steps=steps)
    if contact_episode is not None:
        min_d2, csteps, order, xs, touch = sim.metrics.state[5]
        mine = (min_d2.copy(), csteps.copy(), order.copy(), xs.copy(), touch)
    t_step = t_contact = 0.0
    count = 0
    for _ in range(steps):
        active = ~sim.done
        if not active.any():
            break
        u = selection.herder_commands(policy, sim.herders, sim.targets, sim.obstacles, params, episodes=active)
        t0 = time.perf_counter()
        sim.step(u)
        t_step += time.perf_counter() - t0
        count += int(active.sum())
        if contact_episode is not None:
            t0 = time.perf_counter()
            for b in np.flatnonzero(active):
                contact_episode(b, sim.herders[b], sim.targets[b], mine)
            t_contact += time.perf_counter() - t0
    out = {"sim.step": 1e6 * t_step / count, "episode_steps": count}
    if contact_episode is not None:
        out["contact alone"] = 1e6 * t_contact / count
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--episodes", type=int, default=16)
    ap.add_argument("--steps", type=int, default=1500)
    ap.add_argument("--config", default="10,100,3", help="N,M,C")
    ap.add_argument("--herder-radius", type=float, default=0.0)
    ap.add_argument("--target-radius", type=float, default=0.0)
    ap.add_argument("--out", type=Path, default=None, help="JSON of the medians and every repeat")
    args = ap.parse_args()
    n, m, c = (int(x) for x in args.config.split(","))
    params = load_params()
    if args.herder_radius or args.target_radius:
        params = params.replace(herder_radius=args.herder_radius, target_radius=args.target_radius)
    policy = load_policy(default_model_path())
    one_run(params, policy, n, m, c, 2, 5)  # compile / load the kernels
    runs = [one_run(params, policy, n, m, c, args.episodes, args.steps) for _ in range(args.repeats)]
    keys = [k for k in runs[0] if k != "episode_steps"]
    med = {k: statistics.median(r[k] for r in runs) for k in keys}
    print(f"{n}H-{m}T C={c}, {args.episodes} episodes x {args.steps} steps, {args.repeats} repeats (median):")
    for k in keys:
        print(f"  {k:14s} {med[k]:7.2f} us per episode-step   (repeats: {', '.join(f'{r[k]:.2f}' for r in runs)})")
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(
            json.dumps({"args": vars(args) | {"out": str(args.out)}, "median": med, "runs": runs}, indent=1)
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
