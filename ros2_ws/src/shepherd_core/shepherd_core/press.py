"""The ``press`` idle rule (registered in :mod:`shepherd_core.registry`): ``contain`` that keeps
pushing the targets inside the goal.

An idle herder whose own nearest-herder cell holds a visible target (then all of them are inside
the goal, or it would have an admissible one) pushes the outermost of them toward the centre
(:mod:`shepherd_core.kernels.press` has the rule and why); one whose cell is empty does what
``contain`` does. Built for strong noise (the SINCRO group's setting, config/sincro_herding.yaml);
with the paper's D = 0.1 the ``contain`` fence holds the swarm without it. Same call as every idle
rule (:mod:`shepherd_core.idle_rules`): commands (B, N, 2) a.u./s overwritten in place for ``idle`` (B, N).
"""

from __future__ import annotations

import numpy as np

from shepherd_core.contain import contain
from shepherd_core.kernels.press import press_command
from shepherd_core.kernels.selection import select_targets
from shepherd_core.kernels.records import Motion, Sensing, motion_of, sensing_of
from shepherd_core.params import HerdingConfig, Params


def press(
    commands: np.ndarray,
    herders: np.ndarray,
    targets: np.ndarray,
    idle: np.ndarray,
    times: np.ndarray,
    params: Params,
    herding: HerdingConfig,
    sensing_radius: float | None,
) -> None:
    """``press``: ``press_gap`` a.u. beyond the outermost target of the own cell, gain
    ``press_gain`` 1/s; ``contain`` for the idle herders with an empty cell."""
    sensing = sensing_of(params, sensing_radius)
    # eq. 10's cells with the goal radius set to 0: every target counts, the inside ones included
    cells = Sensing(0.0, sensing.radius, sensing.limited)
    chosen, has = select_targets(herders, targets, np.ones(idle.shape, dtype=np.bool_), cells)
    pressing = np.zeros_like(idle)
    press_command(
        herders,
        targets,
        idle,
        chosen,
        has,
        commands,
        pressing,
        motion_of(params),
        float(herding.press_gap),
        float(herding.press_gain),
    )
    rest = np.ascontiguousarray(idle & ~pressing)
    if rest.any():
        contain(commands, herders, targets, rest, times, params, herding, sensing_radius)


def warm_press() -> None:
    """Compile the press kernel (the selection's are warmed with the other kernels)."""
    h, t = np.zeros((1, 2, 2)), np.ones((1, 3, 2)) * 4.0
    idle = np.ones((1, 2), dtype=np.bool_)
    chosen, has = np.zeros((1, 2), dtype=np.int64), np.ones((1, 2), dtype=np.bool_)
    motion = Motion(1.0, 0.05, 2.5, 5.0, 1.0, 0.01, 0.0)
    press_command(h, t, idle, chosen, has, np.zeros((1, 2, 2)), np.zeros_like(idle), motion, 1.25, 5.0)
