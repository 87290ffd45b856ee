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
def press_command(herders, targets, idle, chosen, has, out, pressing, motion, gap, gain):
    """Commands (a.u./s) into ``out`` (B, N, 2) of the ``idle`` (B, N) herders whose own cell holds
    a target, and True into ``pressing`` (B, N) for them; other rows untouched.

    ``chosen`` (B, N), ``has`` (B, N): each herder's cell target farthest from the goal centre,
    from :func:`~.selection.select_targets` with a goal radius of 0 (eq. 10's nearest-herder
    cells, the targets inside the goal included, under the same sensing). The herder goes ``gap``
    a.u. beyond that target on its bearing, gain ``gain`` 1/s, saturated at v_H per axis
    (motion: a :class:`~.records.Motion`)."""
    herder_speed = motion.herder_speed
    n_ep, n = herders.shape[0], herders.shape[1]
    for b in range(n_ep):
        for j in range(n):
            if not (idle[b, j] and has[b, j]):
                continue
            hx, hy = herders[b, j, 0], herders[b, j, 1]
            tx, ty = targets[b, chosen[b, j], 0], targets[b, chosen[b, j], 1]
            k = 1.0 + gap / math.sqrt(tx * tx + ty * ty)
            out[b, j, 0] = _clip(gain * (tx * k - hx), herder_speed)
            out[b, j, 1] = _clip(gain * (ty * k - hy), herder_speed)
            pressing[b, j] = True
