"""us per batch step of evaluate.run_chunk with B slots for S steps, median of R runs: at B = 1 nearly all of
it is the step's fixed cost (the Python glue and the kernels' dispatch).

Usage (repository root, after source scripts/env.sh; PYTHONPATH=OLD/ros2_ws/src/shepherd_core:$PYTHONPATH
for an old tree): python experiments/speed/step_overhead.py B S R   (the README: 1 1000 5)
"""

import sys
import time
import numpy as np
from shepherd_core.evaluation import evaluate as ev
from shepherd_core import registry
from shepherd_core.params import load_params

params = load_params()
B, S, R = (int(a) for a in sys.argv[1:4])
cfg = ev.EvalConfig(
    herders=10, targets=100, obstacles=3, episodes=B, seed=0, controllers=("policy",), chunk=B, max_steps=S
)
controller = registry.make_controller("policy", params, cfg.model, cfg.command_limit(params))[0]
ev.run_chunk(params, cfg, list(range(1000, 1000 + B)), controller)
ts = []
for r in range(R):
    t0 = time.perf_counter()
    recs, _ = ev.run_chunk(params, cfg, list(range(B)), controller)
    ts.append((time.perf_counter() - t0) / S * 1e6)
print(B, "slots: us per step", round(float(np.median(ts)), 1), [round(t) for t in ts])
