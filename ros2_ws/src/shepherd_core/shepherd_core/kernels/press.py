"""The ``press`` idle rule's kernel: an idle herder keeps pushing the outermost target of its own cell.

Why: under strong noise (the SINCRO group's D = 1) a target inside the goal disc of radius
rho_G = 5 leaves it within seconds (rms 2 a.u. per second per axis), so a fence at fixed slots
leaks, and chi = 1 needs all targets inside at once. The paper's selection (eq. 10) only admits
targets outside the goal, so a herder whose cell holds only targets inside the goal is idle. Under
``press`` it takes, among the visible targets for which it is the strictly closest visible herder
(the same nearest-herder cells as eq. 10, now with the targets inside the goal), the one farthest
from the goal centre, T, and goes to the point ``gap`` a.u. beyond it on its bearing,
T + gap T/|T|, with u = {gain (T + gap T/|T| - H)}_{v_H} per axis: there its repulsion,
beta (lambda - gap), pushes T toward the centre. This is the SINCRO group's heuristic herder
(their control_rules.herder_actions: gap lambda/2, gain 5/s) applied to the targets the paper's
rule leaves alone. Each herder decides from its own position and what it sees (no messages).
"""

from __future__ import annotations

import math

from numba import njit

from shepherd_core.kernels.numeric import _clip


@njit(cache=True, error_model="numpy")
def press_command(herders, targets, idle, out, pressing, sensing, motion, gap, gain):
    """Commands (a.u./s) into ``out`` (B, N, 2) of the ``idle`` (B, N) herders whose own cell holds
    a visible target, and True into ``pressing`` (B, N) for them; other rows untouched.

    A target i is in herder j's cell when j sees it (within xi, where sensing applies) and every
    other herder j sees is strictly farther from it. ``gap`` a.u. beyond the cell's target farthest
    from the goal centre (the first of equal ones), gain ``gain`` 1/s, saturated at v_H per axis.
    sensing = (rho_G, xi, limited); motion: a :class:`~.records.Motion`."""
    goal_radius, sensing_radius, limited = sensing
    herder_speed = motion.herder_speed
    n_ep, n = herders.shape[0], herders.shape[1]
    m = targets.shape[1]
    xi2 = sensing_radius * sensing_radius
    for b in range(n_ep):
        for j in range(n):
            if not idle[b, j]:
                continue
            hx, hy = herders[b, j, 0], herders[b, j, 1]
            best, best_r2 = -1, -1.0
            for i in range(m):
                tx, ty = targets[b, i, 0], targets[b, i, 1]
                r2 = tx * tx + ty * ty
                if not r2 > best_r2:
                    continue
                d2 = (tx - hx) * (tx - hx) + (ty - hy) * (ty - hy)
                if limited and d2 > xi2:
                    continue
                mine = True
                for k in range(n):
                    if k == j:
                        continue
                    kx, ky = herders[b, k, 0], herders[b, k, 1]
                    if limited and (kx - hx) * (kx - hx) + (ky - hy) * (ky - hy) > xi2:
                        continue
                    if not (tx - kx) * (tx - kx) + (ty - ky) * (ty - ky) > d2:
                        mine = False
                        break
                if mine:
                    best, best_r2 = i, r2
            if best < 0 or not best_r2 > 0.0:
                continue
            tx, ty = targets[b, best, 0], targets[b, best, 1]
            k = 1.0 + gap / math.sqrt(best_r2)
            out[b, j, 0] = _clip(gain * (tx * k - hx), herder_speed)
            out[b, j, 1] = _clip(gain * (ty * k - hy), herder_speed)
            pressing[b, j] = True
