"""One process running N episodes of 10H-100T C=3 in a batch of C slots: wall, and where the steps with a
full batch and with a draining one go.

Usage (repository root, after source scripts/env.sh): python experiments/speed/slots_one_process.py N C
(the README: 500 128, then 500 256)
"""

import time
import sys
import numpy as np
from shepherd_core.evaluation import evaluate as ev
from shepherd_core import sim as simmod, registry
from shepherd_core.params import load_params

params = load_params()
n = int(sys.argv[1])
chunk = int(sys.argv[2])
cfg = ev.EvalConfig(herders=10, targets=100, obstacles=3, episodes=n, seed=0, controllers=("policy",), chunk=chunk)
controller = registry.make_controller("policy", params, cfg.model, cfg.command_limit(params))[0]
log = []
orig = simmod.BatchSim.step


def step(self, commands, indices=None):
    log.append((time.perf_counter(), int((~self.done).sum())))
    return orig(self, commands, indices)


simmod.BatchSim.step = step
t0 = time.perf_counter()
recs, _ = ev.run_chunk(params, cfg, cfg.seeds, controller)
t1 = time.perf_counter()
log = np.array(log)
dt = np.diff(np.append(log[:, 0], t1))
act = log[:, 1]
print("episodes", len(recs), "wall", round(t1 - t0, 2), "steps", len(log), "episode-steps", int(act.sum()))


def report(name: str, steps: np.ndarray) -> None:
    """Steps, wall s, episode-steps and us per episode-step of the batch steps marked in ``steps``."""
    work = max(1, int(act[steps].sum()))
    print(
        f"{name} steps {int(steps.sum())}, time {dt[steps].sum():.2f}s, ep-steps {work}, "
        f"us/ep-step {dt[steps].sum() / work * 1e6:.2f}"
    )


full = act == act.max()
report("full-batch", full)
report("partial", ~full)
for lo, hi in ((1, 8), (8, 32), (32, 64), (64, 127)):
    m = (act >= lo) & (act < hi)
    if m.any():
        print(
            f"active {lo}-{hi}: steps {m.sum()}, time {dt[m].sum():.2f}s, us/step {dt[m].mean() * 1e6:.0f}, "
            f"us/ep-step {dt[m].sum() / act[m].sum() * 1e6:.1f}"
        )
