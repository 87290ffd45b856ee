"""Candidate virtual obstacles for C = 0, measured before open_field.py fixed one (results.txt).

Run on the tree before commit af52018 (BatchSim.sample does not check C, so C = 0 ran there): it
overwrites the P slot of every observation with MODE's point, on top of the kernel's P = 0.
Usage: python compare_candidates.py MODE N M E CONTROLLER (MODE: mirrorR, mirrorHalf, origin, far,
behindT, mirrorH; see results.txt). With open_field.py in place every mode still overwrites P.
"""

import sys
import time
import numpy as np
from shepherd_core import selection, registry
from shepherd_core.params import load_params, load_herding
from shepherd_core.sim import BatchSim
from shepherd_core.rollout import run_batch
from shepherd_core.paths import default_model_path

mode, n, m, eps, ctrl = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
params = load_params()
R = params.domain_radius
orig_obs = selection.observe


def patched(herders, targets, obstacles, params, episodes=None, rng=None, sensing_radius=None, active=None):
    obs, has, idle = orig_obs(herders, targets, obstacles, params, episodes, rng, sensing_radius, active)
    if obstacles.centers.shape[1] == 0:
        t = obs[..., 2:4]
        h = obs[..., 0:2]

        def unit(v):
            r = np.hypot(v[..., 0], v[..., 1])[..., None]
            return v / np.maximum(r, 1e-9)

        if mode == "mirrorR":
            p = -R * unit(t)
        elif mode == "mirrorHalf":
            p = -0.5 * R * unit(t)
        elif mode == "origin":
            p = np.zeros_like(t)
        elif mode == "far":
            p = -1e3 * unit(t)
        elif mode == "behindT":
            p = unit(t) * (np.hypot(t[..., 0], t[..., 1])[..., None] + R)
        elif mode == "mirrorH":
            p = -R * unit(h)
        obs[..., 4:6] = p
    return obs, has, idle


selection.observe = patched
controller, _ = registry.make_controller(ctrl, params, str(default_model_path()))
t0 = time.time()
sim = BatchSim.sample(params, n, m, 0, list(range(eps)), None)
summ = run_batch(sim, controller, None, None, None, load_herding(), None, None)
succ = [s.success for s in summ]
tg = [s.gathering_step for s in summ if s.success]
print(
    mode,
    f"{n}H-{m}T",
    ctrl,
    "success",
    sum(succ),
    "/",
    eps,
    "t_g mean",
    np.mean(tg) if tg else None,
    "wall",
    round(time.time() - t0, 1),
)
