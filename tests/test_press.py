"""The ``press`` idle rule: an idle herder pushes the outermost target of its own cell toward the
goal centre (shepherd_core/kernels/press.py), and otherwise does what ``contain`` does."""

from __future__ import annotations

import numpy as np

from shepherd_core.contain import contain
from shepherd_core.controllers.vortex import VortexController
from shepherd_core.params import load_herding, load_params
from shepherd_core.rollout import run_batch
from shepherd_core.selection import apply_idle_rule
from shepherd_core.sim import BatchSim


def press_herding():
    return load_herding("config/sincro_herding.yaml")


def test_an_idle_herder_goes_beyond_the_outermost_target_of_its_own_cell(params):
    herding = press_herding()
    assert herding.idle_behavior == "press"
    herders = np.array([[[6.0, 0.5], [-6.0, 0.0]]])
    targets = np.array([[[3.0, 0.0], [4.0, 0.0], [-4.5, 0.0], [0.5, 3.5]]])  # all inside the goal
    out = np.zeros_like(herders)
    apply_idle_rule(out, herders, targets, np.ones((1, 2), bool), 0.0, params, herding)
    gap, gain, vh = herding.press_gap, herding.press_gain, params.herder_speed
    # herder 0's cell: (3, 0), (4, 0) and (0.5, 3.5) (nearer to it than to herder 1); the outermost is (4, 0)
    goal0 = np.array([4.0 + gap, 0.0])
    np.testing.assert_allclose(out[0, 0], np.clip(gain * (goal0 - herders[0, 0]), -vh, vh))
    goal1 = np.array([-4.5 - gap, 0.0])
    np.testing.assert_allclose(out[0, 1], np.clip(gain * (goal1 - herders[0, 1]), -vh, vh))


def test_a_target_nearer_to_another_herder_is_not_pressed_and_sensing_limits_the_cell(params):
    herding = press_herding()
    herders = np.array([[[4.5, 0.0], [0.0, 6.0]]])
    targets = np.array([[[4.0, 0.0], [0.5, 4.6]]])  # target 1 is farther out but in herder 1's cell
    out = np.zeros_like(herders)
    idle = np.array([[True, False]])
    apply_idle_rule(out, herders, targets, idle, 0.0, params, herding)
    goal = np.array([4.0 + herding.press_gap, 0.0])
    np.testing.assert_allclose(out[0, 0], np.clip(herding.press_gain * (goal - herders[0, 0]), -8, 8))
    assert (out[0, 1] == 0).all()  # not idle: untouched
    # with xi = 2.5 herder 0 sees neither herder 1 nor target 1 (6.1 away): the same cell, the same command
    limited = np.zeros_like(herders)
    apply_idle_rule(limited, herders, targets, idle, 0.0, params, herding, sensing_radius=2.5)
    np.testing.assert_allclose(limited[0, 0], out[0, 0])


def test_with_an_empty_cell_it_is_contain(params):
    herding = press_herding()
    herders = np.array([[[2.0, 9.0], [-9.0, 1.0], [8.0, -3.0]]])
    targets = np.array([[[1.0, 8.0], [-1.0, 7.0]]])  # outside the goal, both in herder 0's cell
    idle = np.array([[False, True, True]])
    mine, theirs = np.zeros_like(herders), np.zeros_like(herders)
    apply_idle_rule(mine, herders, targets, idle, 0.0, params, herding)
    contain(theirs, herders, targets, idle, np.zeros(1), params, herding, None)
    np.testing.assert_array_equal(mine, theirs)


def test_press_gathers_and_holds_in_the_sincro_setting():
    """The SINCRO group's setting (D = 1, dt = 0.05, walls at +-25): 3 vortex herders with press
    bring 9 targets to chi = 1 on 4 seeds, every agent inside the walls."""
    params = load_params("config/sincro_open_field.yaml")
    herding = press_herding()
    sim = BatchSim.sample(params, 3, 9, 0, [0, 1, 2, 3], 20000)
    records = run_batch(sim, VortexController(params), None, None, None, herding)
    assert all(r.success for r in records), [r.final_chi for r in records]
    assert np.abs(sim.targets).max() <= params.arena_half_width
