"""The herders' idle rule (config/herding.yaml) and herder loss in the closed loop."""

from __future__ import annotations

import numpy as np
import pytest

from shepherd_core.controllers.vortex import VortexController
from shepherd_core.geometry import Obstacles, facing_yaw
from shepherd_core.kernels.idle import nearest_visible, outside_targets
from shepherd_core.params import ParamsError, load_herding
from shepherd_core.rollout import HerderLoss, run_batch
from shepherd_core.selection import apply_idle_rule, herder_commands, idle_command, select_targets
from shepherd_core.sim import BatchSim


def far_obstacles(b: int = 1) -> Obstacles:
    centers = np.tile(np.array([[[-40.0, -40.0]]]), (b, 1, 1))
    return Obstacles(centers, facing_yaw(centers))


def test_goal_rim_is_the_papers_idle_command(params):
    herders = np.array([[[12.0, 3.0], [-7.0, -9.0]]])
    targets = np.array([[[20.0, 0.0]]])
    rim = idle_command(herders, params)
    out = rim.copy()
    apply_idle_rule(out, herders, targets, np.ones((1, 2), bool), 0.0, params, load_herding(idle_behavior="goal_rim"))
    np.testing.assert_array_equal(out, rim)


def test_an_idle_follower_circles_to_a_point_behind_the_target_without_pushing_it(params):
    """Herder 1 starts between the goal and the target (herder 0 drives it): following, it never
    comes within lambda of the target and ends behind it, farther from the goal than the target."""
    herding = load_herding(idle_behavior="follow")
    target = np.array([[[15.0, 0.0]]])
    herders = np.array([[[16.5, 0.0], [11.0, 0.5]]])  # herder 0 is the target's driver
    chosen, has = select_targets(herders, target, params)
    assert has[0].tolist() == [True, False]
    closest = np.inf
    for _ in range(400):
        cmd = np.zeros_like(herders)
        apply_idle_rule(cmd, herders, target, np.array([[False, True]]), 0.0, params, herding)
        herders = herders + cmd * params.dt
        closest = min(closest, float(np.hypot(*(herders[0, 1] - target[0, 0]))))
    assert closest > params.interaction_radius
    final = herders[0, 1]
    assert np.hypot(*final) > np.hypot(*target[0, 0]) + 1.0  # behind the target, seen from the goal
    assert herding.follow_standoff <= np.hypot(*(final - target[0, 0])) <= 1.25 * herding.follow_standoff + 1e-9


def test_followers_of_one_target_take_distinct_points(params):
    herding = load_herding(idle_behavior="follow")
    target = np.array([[[15.0, 0.0]]])
    herders = np.array([[[14.0, 0.0], [5.0, 5.0], [5.0, -5.0], [0.0, 8.0]]])
    for _ in range(800):
        cmd = np.zeros_like(herders)
        apply_idle_rule(cmd, herders, target, np.array([[False, True, True, True]]), 0.0, params, herding)
        herders = herders + cmd * params.dt
    d = np.hypot(*(herders[0, 1:, None] - herders[0, None, 1:]).transpose(2, 0, 1))
    assert d[np.triu_indices(3, 1)].min() > 0.1  # no two followers coincide
    dist = np.hypot(*(herders[0, 1:] - target[0, 0]).T)
    assert len(set(dist.round(6))) == 3  # and none tie for the target


def test_a_herder_that_sees_nothing_sweeps_around_the_goal(params):
    herding = load_herding(idle_behavior="follow")  # follow's sweep (search keeps a memory)
    herders = np.array([[[6.0, 0.0]]])
    targets = np.array([[[0.0, -20.0]]])  # outside its sensing radius
    cmd = np.zeros_like(herders)
    apply_idle_rule(cmd, herders, targets, np.ones((1, 1), bool), 0.0, params, herding, sensing_radius=2.5)
    assert cmd[0, 0, 1] > 0 and np.isclose(np.hypot(*cmd[0, 0]), params.herder_speed)  # counter-clockwise at v_H
    unlimited = np.zeros_like(herders)
    apply_idle_rule(unlimited, herders, targets, np.ones((1, 1), bool), 0.0, params, herding)
    assert unlimited[0, 0, 1] < 0  # without a radius it sees the target and goes for it


def test_inactive_herders_are_no_competitors_and_stand_still(params):
    herders = np.array([[[14.0, 0.0], [10.0, 0.0]]])
    targets = np.array([[[15.0, 0.0]]])
    _, has = select_targets(herders, targets, params)
    assert has[0].tolist() == [True, False]
    active = np.array([[False, True]])
    _, has = select_targets(herders, targets, params, active=active)
    assert has[0].tolist() == [False, True]
    cmd = herder_commands(
        VortexController(params), herders, targets, far_obstacles(), params, active=active, herding=load_herding()
    )
    assert np.all(cmd[0, 0] == 0) and np.hypot(*cmd[0, 1]) > 0


def test_herder_loss_is_seeded_and_stops_the_lost_herders(params):
    loss = HerderLoss(k=2, kill_at=0.5)
    np.testing.assert_array_equal(loss.victims(7, 10), HerderLoss(k=2, kill_at=3.0).victims(7, 10))
    assert len(set(loss.victims(7, 10))) == 2
    sim = BatchSim.sample(params, 4, 10, 1, [7], max_steps=120)
    run_batch(sim, VortexController(params), herding=load_herding(), loss=HerderLoss(k=2, kill_at=0.5))
    lost = HerderLoss(k=2, kill_at=0.5).victims(7, 4)
    before = BatchSim.sample(params, 4, 10, 1, [7], max_steps=50)
    run_batch(before, VortexController(params), herding=load_herding())
    np.testing.assert_array_equal(sim.herders[0, lost], before.herders[0, lost])  # frozen since t = 0.5 s
    assert not np.array_equal(sim.herders[0], before.herders[0])


def test_bad_idle_behavior_is_one_line(tmp_path):
    with pytest.raises(ParamsError, match="idle_behavior' must be one of follow, goal_rim"):
        load_herding(idle_behavior="wander")


def _nearest_reference(t, hx, hy, r_goal2, radius, limited):
    """numpy: the first index of the least distance among the targets outside the goal (and within the
    radius when limited); NaN distances excluded; -1 if none."""
    d = np.sqrt((t[:, 0] - hx) ** 2 + (t[:, 1] - hy) ** 2)
    ok = ((t**2).sum(axis=1) > r_goal2) & ~np.isnan(d) & ~(limited & (d > radius))
    return int(np.flatnonzero(ok)[np.argmin(d[ok])]) if ok.any() else -1


def test_the_follower_picks_the_first_nearest_visible_target_outside_the_goal():
    rng = np.random.default_rng(3)
    for trial in range(200):
        m = int(rng.integers(1, 40))
        t = rng.uniform(-12.0, 12.0, (1, m, 2))
        if trial % 4 == 0:
            t[0, rng.integers(m)] = np.nan
        if trial % 3 == 0 and m > 3:
            t[0, 3] = t[0, 1]  # an exact tie: the first index wins
        hx, hy = rng.uniform(-12.0, 12.0, 2)
        limited = bool(trial % 2)
        ox, oy, oi, d = np.empty(m), np.empty(m), np.empty(m, dtype=np.int64), np.empty(m)
        count = outside_targets(t, 0, 25.0, ox, oy, oi)
        got = nearest_visible(ox, oy, oi, count, hx, hy, 6.0, limited, d)
        assert got == _nearest_reference(t[0], hx, hy, 25.0, 6.0, limited)


def test_a_scalar_time_reaches_the_idle_kernel_as_the_warmed_writable_array(params, monkeypatch):
    """A read-only times array (a broadcast of the scalar) would be another numba signature: compiled in the
    herder node at its first idle command, a stall of the node, instead of loaded from the warmed cache."""
    from shepherd_core import kernels

    seen = []
    real = kernels.follow_idle
    monkeypatch.setattr(kernels, "follow_idle", lambda *args: (seen.append(args[3]), real(*args))[1])
    herders, target = np.array([[[16.5, 0.0], [11.0, 0.5]]]), np.array([[[15.0, 0.0]]])
    cmd = np.zeros_like(herders)
    apply_idle_rule(cmd, herders, target, np.array([[False, True]]), 2.5, params, load_herding(idle_behavior="follow"))
    (times,) = seen
    assert times.flags.writeable and times.flags.c_contiguous and times.tolist() == [2.5]
