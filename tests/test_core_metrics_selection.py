"""Metrics (chi, t_g, path length) on hand-made trajectories; target selection on hand-made configurations."""

import math

import numpy as np
import pytest

from shepherd_core.geometry import Obstacles
from shepherd_core.metrics import CONTACT_KEYS, MetricsTracker, chi
from shepherd_core.params import load_params
from shepherd_core.selection import (
    admissible_targets,
    driving_observations,
    herder_commands,
    idle_command,
    select_targets,
)


@pytest.fixture(scope="module")
def params():
    return load_params()


# --- metrics -----------------------------------------------------------------


def test_chi_counts_closed_goal_disc():
    targets = np.array(
        [[[0.0, 0.0], [5.0, 0.0], [5.0001, 0.0], [10.0, 10.0]], [[1.0, 1.0], [0.0, -4.9], [3.0, 4.0], [-2.0, 0.0]]]
    )
    np.testing.assert_array_equal(chi(targets, 5.0), [0.5, 1.0])


def test_tracker_gathering_time_and_path_length(params):
    # Two episodes, two herders, two targets. Episode 0: target 0 is in the goal from the start,
    # target 1 enters at step 3, so t_g = 3 dt. Episode 1 never gathers.
    tracker = MetricsTracker(2, 2, params)
    out, inside = np.array([10.0, 0.0]), np.array([1.0, 0.0])
    targets = [np.array([[inside, out], [out, out]])] * 3 + [np.array([[inside, inside], [out, inside]])] * 3
    herders = [np.zeros((2, 2, 2))]
    # Herder 0 moves (3, 4) per step (length 5), herder 1 stays; episode 1 herders move 1 along x.
    for k in range(1, 6):
        h = herders[-1].copy()
        h[0, 0] += [3.0, 4.0]
        h[1] += [1.0, 0.0]
        herders.append(h)
    tracker.start(targets[0])
    assert tracker.chi.tolist() == [0.5, 0.0] and not tracker.gathered.any()
    for k in range(1, 6):
        tracker.update(herders[k - 1], herders[k], targets[k])
    s0, s1 = tracker.summary(0, seed=7), tracker.summary(1, seed=8)
    assert s0.seed == 7 and s0.success and s0.gathering_step == 3
    assert s0.gathering_time == pytest.approx(3 * params.dt)
    # d(t) = (1/N) sum_j path_j: herder 0 has 5 per step, herder 1 none.
    assert s0.path_length_at_gathering == pytest.approx(3 * 5.0 / 2)
    assert s0.mean_path_length == pytest.approx(5 * 5.0 / 2)
    assert s0.steps == 5 and s0.final_chi == 1.0
    assert not s1.success and s1.gathering_step == -1
    assert math.isnan(s1.gathering_time) and math.isnan(s1.path_length_at_gathering)
    assert s1.mean_path_length == pytest.approx(5.0) and s1.final_chi == 0.5
    assert set(s0.as_dict()) == {
        "seed",
        "success",
        "gathering_time",
        "gathering_step",
        "mean_path_length",
        "path_length_at_gathering",
        "steps",
        "final_chi",
        *CONTACT_KEYS,
    }


def test_tracker_first_step_counts_and_inactive_episodes_freeze(params):
    tracker = MetricsTracker(2, 1, params)
    out = np.full((2, 1, 2), 10.0)
    tracker.start(out)
    h0, h1 = np.zeros((2, 1, 2)), np.ones((2, 1, 2))
    # Episode 0 gathers at step 1; later it leaves the goal again but t_g stays the first time.
    tracker.update(h0, h1, np.zeros((2, 1, 2)) + [[[0.0, 0.0]], [[10.0, 10.0]]])
    tracker.update(h1, h0, out)
    assert tracker.gathering_step.tolist() == [1, -1]
    # Inactive episodes add no steps and no path.
    tracker.update(h0, h1, out, active=np.array([False, True]))
    assert tracker.steps.tolist() == [2, 3]
    np.testing.assert_allclose(tracker.path[:, 0], [2 * np.sqrt(2), 3 * np.sqrt(2)])


def test_gathered_at_start_is_step_zero(params):
    tracker = MetricsTracker(1, 1, params)
    tracker.start(np.zeros((1, 3, 2)))
    s = tracker.summary(0, 0)
    assert s.success and s.gathering_step == 0 and s.gathering_time == 0.0 and s.path_length_at_gathering == 0.0


def test_chi_star_below_one(params):
    tracker = MetricsTracker(1, 1, params.replace(chi_star=0.5))
    tracker.start(np.array([[[0.0, 0.0], [10.0, 0.0], [10.0, 1.0]]]))
    assert not tracker.gathered[0]
    tracker.update(np.zeros((1, 1, 2)), np.zeros((1, 1, 2)), np.array([[[0.0, 0.0], [1.0, 0.0], [10.0, 1.0]]]))
    assert tracker.gathering_step[0] == 1


# --- target selection ----------------------------------------------------------


def test_selection_excludes_targets_closer_to_another_herder(params):
    herders = np.array([[[10.0, 0.0], [-10.0, 0.0]]])
    targets = np.array(
        [
            [
                [12.0, 0.0],  # 0: closest to H0
                [16.0, 0.0],  # 1: closest to H0, farthest from the goal among H0's
                [-11.0, 0.0],  # 2: closest to H1
                [-20.0, 2.0],  # 3: closest to H1, farthest from the goal overall
                [0.0, 12.0],  # 4: equidistant from both: admissible for neither
                [2.0, 0.0],  # 5: in the goal: never admissible
            ]
        ]
    )
    mask = admissible_targets(herders, targets, params)
    assert mask[0, 0].tolist() == [True, True, False, False, False, False]
    assert mask[0, 1].tolist() == [False, False, True, True, False, False]
    chosen, has = select_targets(herders, targets, params)
    # H0 takes 1 (not 3: farther from the goal but closer to H1).
    assert chosen.tolist() == [[1, 3]] and has.tolist() == [[True, True]]


def test_single_herder_takes_farthest_outside_goal(params):
    herders = np.array([[[0.0, 0.0]], [[0.0, 0.0]]])
    targets = np.array([[[6.0, 0.0], [0.0, -9.0], [3.0, 0.0]], [[1.0, 0.0], [0.0, 2.0], [3.0, 0.0]]])
    chosen, has = select_targets(herders, targets, params)
    assert chosen.tolist() == [[1], [-1]] and has.tolist() == [[True], [False]]


def test_no_admissible_target_gives_idle_command_toward_goal_boundary(params):
    v = params.herder_speed
    # Every target is in the goal, or closer to the other herder.
    herders = np.array([[[10.0, 0.0], [0.0, -20.0], [5.02, 0.0], [1.0, 0.0]]])
    targets = np.array([[[0.0, 0.0], [0.0, -21.0]]])
    chosen, has = select_targets(herders, targets, params)
    assert chosen.tolist() == [[-1, 1, -1, -1]]
    calls = []

    def controller(obs):
        calls.append(obs.copy())
        return np.full((len(obs), 2), 1.5)

    obstacles = Obstacles(np.array([[[0.0, 15.0]]]), np.array([[0.0]]))
    commands = herder_commands(controller, herders, targets, obstacles, params)
    # Only H1 has a target: one controller call with its observation [H, T*, P].
    assert len(calls) == 1
    np.testing.assert_array_equal(calls[0], [[0.0, -20.0, 0.0, -21.0, 0.0, 15.0]])
    np.testing.assert_allclose(commands[0, 1], [1.5, 1.5])
    # Idle: toward the nearest point of the goal circle at v_H, slowing to land on it.
    np.testing.assert_allclose(commands[0, 0], [-v, 0.0], atol=1e-12)
    np.testing.assert_allclose(commands[0, 2], [-0.02 / params.dt, 0.0], atol=1e-9)
    np.testing.assert_allclose(commands[0, 3], [v, 0.0], atol=1e-12)  # inside: out to (5, 0)
    np.testing.assert_array_equal(idle_command(herders, params)[0, [0, 2, 3]], commands[0, [0, 2, 3]])
    # Diagonal: speed v_H along the radial line (not per-axis saturated to (v_H, v_H)).
    diag = idle_command(np.array([[[10.0, 10.0]]]), params)
    np.testing.assert_allclose(diag, [[[-v / np.sqrt(2), -v / np.sqrt(2)]]], atol=1e-12)


def test_sensing_radius_variant(params):
    herders = np.array([[[10.0, 0.0], [16.0, 0.0]]])
    targets = np.array([[[14.0, 0.0], [22.0, 0.0]]])
    # Full visibility: both targets are closer to H1, so H0 is idle.
    chosen, has = select_targets(herders, targets, params)
    assert chosen.tolist() == [[-1, 1]]
    # xi = 5: H0 cannot see H1 (6 away) and sees target 0 (4 away): it takes target 0.
    chosen, _ = select_targets(herders, targets, params, sensing_radius=5.0)
    assert chosen.tolist() == [[0, 0]]
    # xi = 7: H0 sees H1, which is closer to target 0: H0 is idle again; H1 sees both and takes the farther.
    chosen, _ = select_targets(herders, targets, params, sensing_radius=7.0)
    assert chosen.tolist() == [[-1, 1]]
    # xi = 3: H0 sees nothing; H1 sees only target 0.
    chosen, _ = select_targets(herders, targets, params, sensing_radius=3.0)
    assert chosen.tolist() == [[-1, 0]]


def test_driving_observations(params):
    herders = np.array([[[10.0, 1.0], [-10.0, 0.0]]])
    targets = np.array([[[12.0, 1.0], [3.0, 3.0]]])
    obstacles = Obstacles(np.array([[[15.0, 0.0], [-15.0, 0.0]]]), np.array([[np.pi / 2, np.pi / 2]]))
    obs = driving_observations(herders, targets, np.array([[0, -1]]), obstacles, params)
    np.testing.assert_array_equal(obs, [[[10.0, 1.0, 12.0, 1.0, 15.0, 0.0], [-10.0, 0.0, -10.0, 0.0, -15.0, 0.0]]])
