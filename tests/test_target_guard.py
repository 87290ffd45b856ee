"""The robot targets' collision guard (shepherd.yaml's target_guard, kernels.robots.guard_targets).

Two robot targets pushed at each other keep r_1 + r_2 apart with the guard (and touch without it,
on the contact repulsion alone); a target pushed into a standing herder keeps r_H + r_T; the
settings resolve (auto: barrier for unicycle_robots with bodies, never for points) and refuse
bad values in one line; the kernel equals the oracle (tests/oracle_guard.py) with the guard on,
unicycle herders included (test_robot_targets.test_robot_targets_step_equals_oracle too).
"""

from __future__ import annotations

import numpy as np
import pytest

import numpy_oracle as O
from shepherd_core import dynamics
from shepherd_core.geometry import Obstacles
from shepherd_core.kernels.records import robots_of
from shepherd_core.params import ParamsError, load_params, load_tracking
from shepherd_core.target_robots import TargetRobots
from test_kernels import random_state, same

R = 0.3
EMPTY = Obstacles(np.zeros((1, 0, 2)), np.zeros((1, 0)))


def _lab(**changes):
    base = dict(target_model="unicycle_robots", herder_radius=R, target_radius=R, time_scale=11.0)
    return load_params(**{**base, **changes})


def _push_together(params, lateral, steps=600):
    """Targets at (-3, 0), (3, lateral) facing each other; a herder 1 a.u. behind each (moved along
    every step) pushes it toward the other at beta (lambda - 1) = 4.5 a.u./s; no noise."""
    t = np.array([[[-3.0, 0.0], [3.0, lateral]]])
    state = TargetRobots.start(params, [0], 2, load_tracking(), headings=np.array([[0.0, np.pi]]))
    yaw = np.zeros((1, 2))
    closest = np.inf
    for _ in range(steps):
        h = t + np.array([[[-1.0, 0.0], [1.0, 0.0]]])
        _, t, yaw = dynamics.step_unicycle(h, t, np.zeros((1, 2, 2)), EMPTY, np.zeros((1, 2, 2)), params, yaw, state)
        closest = min(closest, float(np.linalg.norm(t[0, 0] - t[0, 1])))
    return closest


@pytest.mark.parametrize("lateral", [0.0, 0.05])
def test_two_robot_targets_pushed_at_each_other_keep_their_radii(lateral):
    guarded = _lab()
    assert guarded.target_guarded and robots_of(guarded, load_tracking()).guard
    assert _push_together(guarded, lateral) >= 2 * R
    # a soft contact repulsion alone (k_c 20, margin 0.1) lets them close to within 0.02 a.u. of contact
    soft = guarded.replace(target_guard="none", contact_gain=20.0, contact_margin=0.1)
    assert _push_together(soft, lateral) < 2 * R + 0.02


def test_robot_target_pushed_into_a_standing_herder_keeps_the_radii():
    """A herder at the origin does not move; a second herder pushes the target into it."""
    params = _lab(herder_radius=0.4)
    t = np.array([[[-2.0, 0.1]]])
    state = TargetRobots.start(params, [0], 1, load_tracking(), headings=np.array([[0.0]]))
    yaw = np.zeros((1, 2))
    for _ in range(500):
        h = np.array([[[0.0, 0.0], [t[0, 0, 0] - 1.0, t[0, 0, 1]]]])
        _, t, yaw = dynamics.step_unicycle(h, t, np.zeros((1, 2, 2)), EMPTY, np.zeros((1, 1, 2)), params, yaw, state)
        assert np.linalg.norm(t[0, 0]) >= 0.4 + R


def test_settings_resolve_and_refuse():
    assert _lab().target_guarded
    assert not _lab(target_guard="none").target_guarded
    assert not _lab(herder_radius=0.0, target_radius=0.0).target_guarded  # auto without bodies: none
    assert _lab(herder_radius=0.0, target_radius=0.0, target_guard="barrier").target_guarded
    assert not load_params(herder_radius=R, target_radius=R, target_guard="barrier").target_guarded  # points
    rec = robots_of(_lab(time_scale=1.0), load_tracking())
    assert rec.guard_settings.gain == pytest.approx(10.0)  # capped at 1 / (10 steps x 0.01 s)
    assert robots_of(_lab(), load_tracking()).guard_settings.gain == 50.0
    for key, value in [("target_guard", "wall"), ("target_guard_gain", 0.0), ("target_guard_herders", 1.5)]:
        with pytest.raises(ParamsError, match=key) as err:
            _lab(**{key: value})
        assert "\n" not in str(err.value)


@pytest.mark.parametrize(
    "changes",
    [
        {},
        {"herder_model": "unicycle"},
        {"target_guard_herders": 1.0, "time_scale": 1.0},
        {"target_guard_herders": 0.0, "target_radius": 0.9},
        {"herder_radius": 0.0, "target_radius": 0.0, "target_guard": "barrier", "herder_model": "unicycle"},
    ],
)
def test_guarded_step_equals_oracle(changes):
    """Crowded episodes (targets and herders within the guard's range, some overlapping): kernel = oracle."""
    p = _lab(**changes)
    assert robots_of(p, load_tracking()).guard
    rng = np.random.default_rng(11)
    tracking = load_tracking()
    for nb, n, m, c in [(3, 5, 40, 1), (2, 3, 12, 0)]:
        h, t, obs = random_state(rng, p, nb, n, m, c, spread=6.0)
        yaw = rng.uniform(-np.pi, np.pi, (nb, n))
        u = rng.uniform(-8, 8, (nb, n, 2))
        state = TargetRobots.start(p, list(range(nb)), m, tracking)
        state.direction[...] = rng.choice([-1.0, 1.0], state.direction.shape)
        ref = state.copy()
        for _ in range(4):
            xi = rng.standard_normal((nb, m, 2))
            hk, tk, yk = dynamics.step_unicycle(h, t, u, obs, xi, p, yaw, state)
            hn, tn, yn = O.step_robots(h, t, u, obs, xi, p, yaw, ref, tracking)
            for a, b_, what in [(hk, hn, "herders"), (tk, tn, "targets"), (yk, yn, "yaw")]:
                same(a, b_, f"{what} {changes} {nb, n, m, c}")
            for a, b_ in zip(state.arrays, ref.arrays):
                same(a, b_, "robot state")
            h, t, yaw = hk, tk, yk
