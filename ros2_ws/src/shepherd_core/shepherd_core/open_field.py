"""Open fields (C = 0 obstacles): the driving observation's virtual obstacle.

The driving observation is S = [H, T*, P] (K, 6): the herder, its target and the centre of its
closest obstacle. The committed policy's input stage is the obstacle frame (the features are
rotated into P's bearing and P - T*, H - P are scaled by L), so an observation needs some P even
where there is no obstacle. With C = 0 every herder sees a **virtual obstacle on the far side of
the goal from its target, at the domain radius R**:

    P = -R T* / |T*|        (T* outside the goal, so |T*| > rho_G > 0)

Why this point (docs/results.md, "Open fields"):

* it never lies between the target and the goal nor between the herder and the point behind
  the target it drives from, so the driving problem it poses is the obstacle-free one: the
  vortex heuristic sees an unshadowed target (``(T* - P) . P/|P| = -(|T*| + R) < 0``) and
  never detours; the policy sees a layout it met in training (obstacle centres uniform in the
  disc of radius R, targets anywhere), with the obstacle far from the action;
* the other choices measured with the committed model fail or slow it: P at the origin (an
  all-zero obstacle term, the kernel's value before this module) and P far away (1000 a.u.,
  features far outside the training range) gather 0 of 40 2H-5T episodes; P beyond the target
  (T* + R T*/|T*|) gathers but 26% slower.

A herder without a target gets the same formula with its own position (the row is not driven;
the value only keeps the array finite). The physics has no obstacle force at C = 0: nothing
else changes.
"""

from __future__ import annotations

import numpy as np

from shepherd_core.geometry import norm
from shepherd_core.params import Params


def virtual_obstacle(herders: np.ndarray, t_star: np.ndarray, params: Params) -> np.ndarray:
    """The virtual obstacle centre P (..., 2) a.u. of each herder in an open field (C = 0).

    ``herders`` (..., 2) and ``t_star`` (..., 2) a.u.: each herder and its chosen target (the
    observation's H and T* slots; T* = H where a herder has no target). Returns
    -R T*/|T*| (R = ``params.domain_radius``); where |T*| = 0 (a herder without a target at
    the goal centre), -R H/|H|, and R (1, 0) where that is 0 as well.
    """
    t_star = np.asarray(t_star, dtype=float)
    herders = np.asarray(herders, dtype=float)
    point = np.where((norm(t_star) > 0.0)[..., None], t_star, herders)
    r = norm(point)[..., None]  # sqrt and division only: the same bits on every CPU
    unit = np.where(r > 0.0, point / np.where(r > 0.0, r, 1.0), np.array([-1.0, 0.0]))
    return -params.domain_radius * unit


def fill_open_field(obs: np.ndarray, params: Params) -> np.ndarray:
    """Write the virtual obstacle into the P slot of driving observations ``obs`` (..., 6) in place; returns ``obs``."""
    obs[..., 4:6] = virtual_obstacle(obs[..., 0:2], obs[..., 2:4], params)
    return obs
