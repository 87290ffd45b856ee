"""The ``contain`` idle rule (registered in :mod:`shepherd_core.registry`): hold the gathered swarm.

An idle herder (no admissible target) fences: it parks on a circle just outside the goal rim, at
its own slot, and opens a gate for a target beyond the fence (:mod:`shepherd_core.kernels.contain`
explains the physics and the rule). A herder that sees a target outside the goal beyond
``contain_radius``, or with a sensing radius sees no target at all, does what ``follow`` does:
gathering away from the goal is unchanged. Same call as every idle rule
(:mod:`shepherd_core.idle_rules`): commands (B, N, 2) a.u./s overwritten in place for ``idle`` (B, N).
"""

from __future__ import annotations

import numpy as np

from shepherd_core.idle_rules import follow
from shepherd_core.kernels.contain import fence_command, fence_mask
from shepherd_core.kernels.records import Motion, Sensing, motion_of, sensing_of
from shepherd_core.params import HerdingConfig, Params


def contain(
    commands: np.ndarray,
    herders: np.ndarray,
    targets: np.ndarray,
    idle: np.ndarray,
    times: np.ndarray,
    params: Params,
    herding: HerdingConfig,
    sensing_radius: float | None,
) -> None:
    """``contain``: fence at rho_G + ``fence_gap`` (slot 2 pi j / N, gate at lambda +
    ``gate_clearance`` from a target beyond the fence); ``follow`` for the herders that see a
    target beyond ``contain_radius`` or, with a sensing radius, nothing."""
    sensing = sensing_of(params, sensing_radius)
    fencing = fence_mask(herders, targets, idle, sensing, float(herding.contain_radius))
    others = idle & ~fencing
    if others.any():
        follow(commands, herders, targets, np.ascontiguousarray(others), times, params, herding, sensing_radius)
    fence(commands, herders, targets, fencing, params, herding, sensing)


def fence(
    commands: np.ndarray,
    herders: np.ndarray,
    targets: np.ndarray,
    fencing: np.ndarray,
    params: Params,
    herding: HerdingConfig,
    sensing: Sensing,
) -> None:
    """Commands (B, N, 2) a.u./s of the herders marked in ``fencing`` (B, N) bool: to their slot
    on the fence at rho_G + ``fence_gap``, gated at lambda + ``gate_clearance`` from a target beyond it."""
    if fencing.any():
        fence_command(
            herders,
            targets,
            fencing,
            commands,
            sensing,
            motion_of(params),
            float(params.goal_radius + herding.fence_gap),
            float(params.interaction_radius + herding.gate_clearance),
        )


def warm_contain() -> None:
    """Compile the contain kernels for unlimited and limited sensing."""
    h, t = np.zeros((1, 2, 2)), np.ones((1, 3, 2)) * 6.5
    idle = np.ones((1, 2), dtype=np.bool_)
    for sensing in (Sensing(5.0, np.inf, False), Sensing(5.0, 6.0, True)):
        fence = fence_mask(h, t, idle, sensing, 10.0)
        fence_command(h, t, fence, np.zeros((1, 2, 2)), sensing, Motion(1.0, 0.05, 2.5, 5.0, 1.0, 0.01, 0.0), 6.0, 3.0)
