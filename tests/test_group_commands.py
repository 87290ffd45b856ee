"""A herder process's batched decision (selection.group_commands) equals each herder's own, bit for bit.

The herder processes compute all their herders' commands with one selection, one inference call
and one idle-rule call; each command must be exactly what that herder alone would send
(single_herder_command), whatever the other rows of the batch are.
"""

import numpy as np
import pytest

from shepherd_core import registry, selection
from shepherd_core.params import load_herding
from shepherd_core.paths import default_model_path
from shepherd_core.sim import BatchSim


def states(params, n, m, c, seed, steps):
    """(herders (1, N, 2), targets (1, M, 2), obstacles, active (1, N)) after 0, steps, 2*steps random-command steps."""
    sim = BatchSim.sample(params, n, m, c, [seed])
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(3):
        active = rng.random((1, n)) < 0.8
        active[0, 0] = True
        out.append((sim.herders.copy(), sim.targets.copy(), sim.obstacles, active))
        for _ in range(steps):
            sim.step(rng.uniform(-8, 8, (1, n, 2)))
    return out


@pytest.mark.parametrize("controller", ["policy", "vortex"])
@pytest.mark.parametrize("idle", ["follow", "goal_rim"])
@pytest.mark.parametrize("radius", [None, 2.5])
def test_group_equals_each_herder_alone(params, controller, idle, radius):
    ctrl, _ = registry.make_controller(controller, params, default_model_path())
    herding = load_herding(None, idle_behavior=idle)
    for herders, targets, obstacles, active in states(params, 10, 100, 3, 7, 150):
        for rows in (np.arange(10), np.array([3]), np.array([9, 0, 4]), np.arange(5, 10)):
            got = selection.group_commands(
                rows, ctrl, herders, targets, obstacles, params, radius, active, herding, t=1.5
            )
            want = np.stack(
                [
                    selection.single_herder_command(
                        int(j),
                        ctrl,
                        herders,
                        targets,
                        obstacles,
                        params,
                        sensing_radius=radius,
                        active=active,
                        herding=herding,
                        t=1.5,
                    )
                    for j in rows
                ]
            )
            assert got.shape == (rows.size, 2) and got.dtype == np.float64
            assert np.array_equal(got, want), (controller, idle, radius, rows)


def test_group_rows_of_the_evaluator(params):
    """The evaluator's herder_commands rows (all herders at once) equal the group's."""
    ctrl, _ = registry.make_controller("policy", params, default_model_path())
    herding = load_herding(None)
    for herders, targets, obstacles, active in states(params, 12, 60, 3, 11, 100):
        full = selection.herder_commands(
            ctrl, herders, targets, obstacles, params, active=active, herding=herding, t=2.0
        )
        got = selection.group_commands(
            np.arange(12), ctrl, herders, targets, obstacles, params, None, active, herding, 2.0
        )
        live = active[0]
        assert np.array_equal(got[live], full[0, live])
