"""What the contact metrics (kernels/bodies.py contact_episode) add to an evaluator episode-step.

The evaluator's loop on one process (BatchSim.sample, the committed policy through
selection.herder_commands, BatchSim.step) for ``--episodes`` episodes of ``--config`` (default
10H-100T C=3, point bodies) and ``--steps`` steps. Timed, in microseconds per episode-step:

  sim.step        BatchSim.step: noise draws, the fused step + metrics kernel (kernels.step_measure,
                  which now includes the contact metrics), the state copies
  metrics before  the metrics kernel as it was before the contacts (path, steps, chi, t_g: a
                  replica here, from kernels.metrics' own pieces), over the run's recorded states,
                  one call per step on the whole batch
  metrics after   kernels.metrics_update (the same plus kernels.bodies.contact_episode) on the same
                  states; "after - before" is what the contact metrics add (the two interleaved,
                  in the same process, so the machine's load is shared)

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
from numba import njit

from shepherd_core import selection
from shepherd_core.controllers.policy import load_policy
from shepherd_core.params import load_params
from shepherd_core.paths import default_model_path
from shepherd_core.sim import BatchSim

from shepherd_core.kernels import metrics as km
from shepherd_core.kernels.records import gathering_of
from shepherd_core.metrics import MetricsTracker

CONTACTS = hasattr(MetricsTracker(1, 1, load_params()), "min_d2")  # False on a tree from before them


@njit(cache=False, error_model="numpy")
def metrics_update_before(old_herders, new_herders, targets, ep_mask, state, gathering):
    """kernels.metrics_update before the contact metrics (its _metrics_episode without contact_episode)."""
    steps, path, chi = state[0], state[1], state[2]
    for b in range(targets.shape[0]):
        if ep_mask[b]:
            for j in range(old_herders.shape[1]):
                dx = new_herders[b, j, 0] - old_herders[b, j, 0]
                dy = new_herders[b, j, 1] - old_herders[b, j, 1]
                path[b, j] += np.sqrt(dx * dx + dy * dy)
            steps[b] += 1
            chi[b] = km._chi_episode(targets[b], gathering.goal_radius)
            km._mark_gathered(b, state, gathering.chi_star)


def one_run(params, policy, n: int, m: int, c: int, episodes: int, steps: int) -> tuple[dict[str, float], list]:
    """One run: us per episode-step of sim.step, and the recorded (herders, targets, active) per step."""
    sim = BatchSim.sample(params, n, m, c, list(range(episodes)), max_steps=steps)
    t_step = 0.0
    count = 0
    states = [(sim.herders.copy(), sim.targets.copy(), None)]
    for _ in range(steps):
        active = ~sim.done
        if not active.any():
            break
        u = selection.herder_commands(policy, sim.herders, sim.targets, sim.obstacles, params, episodes=active)
        t0 = time.perf_counter()
        sim.step(u)
        t_step += time.perf_counter() - t0
        count += int(active.sum())
        states.append((sim.herders.copy(), sim.targets.copy(), active))
    return {"sim.step": 1e6 * t_step / count}, states


def time_metrics(params, states: list, contacts: bool) -> float:
    """us per episode-step of the metrics kernel (after: with the contacts) over the recorded states."""
    b, n = states[0][0].shape[:2]
    tracker = MetricsTracker(b, n, params)
    tracker.start(states[0][1])
    g = gathering_of(params)
    state = tracker.state
    kernel = km.metrics_update if contacts else metrics_update_before
    count = 0
    t0 = time.perf_counter()
    for (h0, _, _), (h1, t1, act) in zip(states, states[1:]):
        kernel(h0, h1, t1, act, state, g)
        count += int(act.sum())
    return 1e6 * (time.perf_counter() - t0) / count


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
    _, warm = one_run(params, policy, n, m, c, 2, 5)  # compile / load the kernels
    if CONTACTS:
        time_metrics(params, warm, True)
        time_metrics(params, warm, False)
    runs = []
    for _ in range(args.repeats):
        run, states = one_run(params, policy, n, m, c, args.episodes, args.steps)
        if CONTACTS:
            before, after = [], []
            for _ in range(3):  # interleaved; the best of three of each
                before.append(time_metrics(params, states, False))
                after.append(time_metrics(params, states, True))
            run |= {"metrics before": min(before), "metrics after": min(after)}
            run["after - before"] = run["metrics after"] - run["metrics before"]
        runs.append(run)
    keys = list(runs[0])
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
