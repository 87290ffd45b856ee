"""The ``search`` idle rule: each herder's own coverage map (shepherd_core/search_memory.py)."""

from __future__ import annotations

import numpy as np
import pytest

from shepherd_core import registry
from shepherd_core.controllers.vortex import VortexController
from shepherd_core.contain import fence
from shepherd_core.kernels.records import sensing_of
from shepherd_core.kernels.search import box_speed
from shepherd_core.params import load_herding
from shepherd_core.rollout import run_batch
from shepherd_core.search_memory import SearchMemory
from shepherd_core.selection import apply_idle_rule, herder_commands
from shepherd_core.sim import BatchSim

XI = 2.5
NO_TARGETS = np.zeros((1, 0, 2))


@pytest.fixture(scope="module")
def herding():
    return load_herding(idle_behavior="search")


def cell_centres(memory: SearchMemory) -> tuple[np.ndarray, np.ndarray]:
    g = memory.grid
    c = g.x0 + (np.arange(g.n) + 0.5) * g.cell
    return np.meshgrid(c, c)  # [iy, ix]


def test_a_herder_stamps_the_cells_it_sees_whole_and_nothing_else(params, herding):
    memory = SearchMemory((1, 2), params, herding, XI)
    cx, cy = cell_centres(memory)
    r = np.hypot(cx, cy)
    before = memory.last_seen.copy()
    assert np.all(before[np.isfinite(before)] == -herding.search_stale)  # never seen: stale from the start
    assert np.all(np.isinf(before[0, 0][r < params.goal_radius + XI / 2]))  # the goal and its rim: not searched
    assert np.all(np.isinf(before[0, 0][r > params.domain_radius + herding.search_margin]))
    herders = np.array([[[12.0, 3.0], [-15.0, 0.0]]])
    memory.see(herders, np.array([[True, False]]), np.array([3.5]), NO_TARGETS)
    near = np.hypot(cx - 12.0, cy - 3.0) <= XI - memory.grid.cell / np.sqrt(2.0)
    assert near.sum() >= 4
    np.testing.assert_array_equal(memory.last_seen[0, 0][near], 3.5)
    np.testing.assert_array_equal(memory.last_seen[0, 0][~near], before[0, 0][~near])
    np.testing.assert_array_equal(memory.last_seen[0, 1], before[0, 1])  # herder 1 did not look
    memory.see(herders, np.array([[True, False]]), np.array([3.5]), NO_TARGETS)  # the same state again: no change
    np.testing.assert_array_equal(memory.last_seen[0, 0][near], 3.5)


def test_a_target_seen_and_left_beyond_contain_radius_marks_its_cell_never_seen(params, herding):
    # herder 0 sees a target at r = 13.4 (beyond contain_radius 8), herder 1 one at r = 7.5 (inside it)
    herders = np.array([[[12.0, 3.0], [-9.5, 0.0]]])
    targets = np.array([[[13.0, 3.4], [-7.5, 0.0]]])
    seeing = np.array([[True, True]])
    recall = SearchMemory((1, 2), params, herding.replace(search_recall=1.0), XI)
    plain = SearchMemory((1, 2), params, herding.replace(search_recall=0.0), XI)
    for memory in (recall, plain):
        memory.see(herders, seeing, np.array([3.5]), targets)
    g = recall.grid
    iy, ix = int((3.4 - g.x0) // g.cell), int((13.0 - g.x0) // g.cell)
    assert plain.last_seen[0, 0, iy, ix] == 3.5  # seen whole: stamped
    assert recall.last_seen[0, 0, iy, ix] == recall.recalled < -herding.search_stale  # left there: older than unseen
    others = np.ones(recall.last_seen.shape[2:], bool)
    others[iy, ix] = False
    np.testing.assert_array_equal(recall.last_seen[0, 0][others], plain.last_seen[0, 0][others])
    np.testing.assert_array_equal(recall.last_seen[0, 1], plain.last_seen[0, 1])  # near the goal: the fence's
    recall.see(herders, seeing, np.array([4.0]), targets[:, 1:])  # the far one has gone: its cell seen empty
    assert recall.last_seen[0, 0, iy, ix] == 4.0


def test_a_herder_that_sees_nothing_heads_for_what_it_saw_longest_ago(params, herding):
    herding = herding.replace(search_stale=5.0, search_sector_weight=0.0)  # age alone, and distance
    herders = np.array([[[15.0, 0.0]]])
    targets = np.array([[[0.0, -20.0]]])  # out of sight
    memory = SearchMemory((1, 1), params, herding, XI)
    memory.last_seen[np.isfinite(memory.last_seen)] = 10.0  # everything seen at 10 s ...
    cx, cy = cell_centres(memory)
    stale = (np.abs(cx - 15.0) < 3) & (np.abs(cy - 8.0) < 1)
    memory.last_seen[0, 0][stale] = 0.0  # ... except a patch above it, seen at 0 s
    cmd = np.zeros_like(herders)
    apply_idle_rule(cmd, herders, targets, np.ones((1, 1), bool), 11.0, params, herding, XI, memory)
    assert cmd[0, 0, 1] > 0.9 * params.herder_speed  # toward the patch, at full speed
    np.testing.assert_allclose(np.abs(cmd[0, 0]).max(), params.herder_speed)  # the per-axis limit


def test_a_blind_herder_fences_until_a_cell_is_stale_and_in_its_cycles_inner_half(params, herding):
    rng = np.random.default_rng(4)
    herders = rng.uniform(-20, 20, (2, 5, 2))
    targets = np.full((2, 3, 2), 40.0)  # no one sees them
    idle = np.ones((2, 5), bool)
    memory = registry.idle_memory(herding, (2, 5), params, XI)
    memory.last_seen[np.isfinite(memory.last_seen)] = 0.0  # everything seen at 0 s
    fenced = np.zeros_like(herders)
    fence(fenced, herders, targets, idle, params, herding, sensing_of(params, XI))
    for t in (1.0, 0.5 * herding.search_stale):  # nothing stale yet: all at the fence
        cmd = np.zeros_like(herders)
        apply_idle_rule(cmd, herders, targets, idle, t, params, herding, XI, memory)
        np.testing.assert_array_equal(cmd, fenced)
    late_t = 2 * herding.search_stale
    late = np.zeros_like(herders)
    apply_idle_rule(late, herders, targets, idle, late_t, params, herding, XI, memory)
    # everything is stale now: it searches in the outer half of its sweep cycle, and keeps to the
    # fence in the inner half
    f = (np.arange(5) * 0.6180339887498949) % 1.0
    outer = np.cos(2 * np.pi * (late_t / herding.sweep_period + f)) < 0
    assert outer.any() and not outer.all()
    assert (memory.waypoint[:, outer, 0] >= 0).all() and (memory.waypoint[:, ~outer, 0] < 0).all()
    np.testing.assert_array_equal(late[:, ~outer], fenced[:, ~outer])


def test_a_herder_goes_back_for_a_target_it_left_in_either_half_of_its_cycle(params, herding):
    rng = np.random.default_rng(4)
    herders = rng.uniform(-20, 20, (2, 5, 2))
    targets = np.full((2, 3, 2), 40.0)  # no one sees them now
    idle = np.ones((2, 5), bool)
    fenced = np.zeros_like(herders)
    fence(fenced, herders, targets, idle, params, herding, sensing_of(params, XI))
    for recall, expect_fence in ((1.0, False), (0.0, True)):
        rule = herding.replace(search_recall=recall)
        memory = registry.idle_memory(rule, (2, 5), params, XI)
        memory.last_seen[np.isfinite(memory.last_seen)] = 0.0  # everything seen at 0 s: nothing stale at 1 s
        cx, cy = cell_centres(memory)
        left = np.unravel_index(np.argmin(np.hypot(cx - 12.0, cy + 9.0)), cx.shape)
        memory.last_seen[:, :, left[0], left[1]] = memory.recalled if recall else 0.0  # a target left there
        cmd = np.zeros_like(herders)
        apply_idle_rule(cmd, herders, targets, idle, 1.0, params, rule, XI, memory)
        if expect_fence:
            np.testing.assert_array_equal(cmd, fenced)
        else:  # every herder, in the inner half of its cycle or not, heads for that cell
            assert (memory.waypoint[..., 0] == left[0]).all() and (memory.waypoint[..., 1] == left[1]).all()
            np.testing.assert_allclose(np.abs(cmd).max(axis=-1), params.herder_speed)  # at the per-axis limit


def test_a_blind_herder_first_explores_its_own_sector_in_either_half_of_its_cycle(params, herding):
    herders = np.array([[[-15.0, 0.0], [0.0, 15.0], [15.0, 0.0], [0.0, -15.0]]])
    targets = np.full((1, 1, 2), 60.0)  # no one sees it
    memory = registry.idle_memory(herding, (1, 4), params, XI)
    cmd = np.zeros_like(herders)
    apply_idle_rule(cmd, herders, targets, np.ones((1, 4), bool), 0.0, params, herding, XI, memory)
    # at t = 0 herder 0 is in the inner half of its cycle (it would fence), but its sector, bearings
    # within pi/4 of its slot at 0 rad, has never been seen: it heads there, into +x, at the
    # per-axis limit (search_box_speed: its larger velocity component at v_H)
    iy, ix = memory.waypoint[0, 0]
    assert iy >= 0 and abs(memory.angle[iy, ix]) <= np.pi / 4
    assert cmd[0, 0, 0] == pytest.approx(params.herder_speed) and abs(cmd[0, 0, 1]) <= cmd[0, 0, 0]
    explored = herding.replace(search_explore=0.0)  # without exploration: the fence
    other = registry.idle_memory(explored, (1, 4), params, XI)
    fenced = np.zeros_like(herders)
    apply_idle_rule(fenced, herders, targets, np.ones((1, 4), bool), 0.0, params, explored, XI, other)
    assert other.waypoint[0, 0, 0] < 0
    expected = np.zeros_like(herders)
    fence(expected, herders, targets, np.array([[True, False, False, False]]), params, explored, sensing_of(params, XI))
    np.testing.assert_array_equal(fenced[0, 0], expected[0, 0])


def test_search_box_speed_stretches_a_full_speed_way_to_the_per_axis_limit(params, herding):
    v = params.herder_speed
    assert box_speed(v, 0.0, v) == (v, 0.0)
    np.testing.assert_allclose(box_speed(v / np.sqrt(2), -v / np.sqrt(2), v), (v, -v))
    np.testing.assert_allclose(box_speed(0.6 * v, 0.8 * v, v), (0.75 * v, v))  # the direction kept
    assert box_speed(1.0, 1.0, v) == (1.0, 1.0)  # arriving: slower than v_H, unchanged
    herders = np.array([[[-15.0, 0.0], [0.0, 15.0], [15.0, 0.0], [0.0, -15.0]]])
    targets = np.full((1, 1, 2), 60.0)
    for flag, norm in ((1.0, None), (0.0, v)):
        rule = herding.replace(search_box_speed=flag)
        cmd = np.zeros_like(herders)
        memory = registry.idle_memory(rule, (1, 4), params, XI)
        apply_idle_rule(cmd, herders, targets, np.ones((1, 4), bool), 0.0, params, rule, XI, memory)
        if norm is None:
            np.testing.assert_allclose(np.abs(cmd).max(axis=-1), v)
        else:
            np.testing.assert_allclose(np.hypot(cmd[..., 0], cmd[..., 1]), norm)


def test_search_outward_sends_an_exploring_herder_to_the_far_end_of_its_sector_first(params, herding):
    # herder 0 at (8, 0) on its own slot's bearing: the nearest never-seen cell of its sector is next
    # to it; with search_outward w it ranks cells by distance - w * (cell's radius), so w = 3 sends
    # it out to the sector's far end (R + 2 xi), while w = 0 keeps the nearest cell
    herders = np.array([[[8.0, 0.0], [0.0, 15.0], [-15.0, 0.0], [0.0, -15.0]]])
    targets = np.full((1, 1, 2), 60.0)  # no one sees it
    reach = params.domain_radius + 2 * XI
    radius = {}
    for w in (0.0, 3.0):
        rule = herding.replace(search_outward=w)
        memory = registry.idle_memory(rule, (1, 4), params, XI)
        cmd = np.zeros_like(herders)
        apply_idle_rule(cmd, herders, targets, np.ones((1, 4), bool), 0.0, params, rule, XI, memory)
        iy, ix = memory.waypoint[0, 0]
        cx, cy = cell_centres(memory)
        radius[w] = np.hypot(cx[iy, ix], cy[iy, ix])
        assert abs(memory.angle[iy, ix]) <= np.pi / 4  # its own sector either way
    assert radius[0.0] < 8.0 + XI
    assert reach - memory.grid.cell < radius[3.0] <= reach
    assert cmd[0, 0, 0] > 0  # heading out, along +x


def test_a_herder_never_reads_another_herders_map(params, herding):
    rng = np.random.default_rng(3)
    herders = rng.uniform(-20, 20, (1, 4, 2))
    targets = np.array([[[40.0, 40.0]]])  # no one sees it
    memory = SearchMemory((1, 4), params, herding, XI)
    memory.see(herders, np.ones((1, 4), bool), np.zeros(1), NO_TARGETS)
    cmd = np.zeros_like(herders)
    apply_idle_rule(cmd, herders, targets, np.ones((1, 4), bool), 1.0, params, herding, XI, memory)
    finite = np.isfinite(memory.last_seen)
    for j in range(4):
        scrambled = SearchMemory((1, 4), params, herding, XI)
        scrambled.last_seen[finite] = rng.uniform(-100, 100, finite.sum())
        scrambled.last_seen[0, j] = memory.last_seen[0, j]  # only herder j's own map kept
        other = np.zeros_like(herders)
        apply_idle_rule(other, herders, targets, np.ones((1, 4), bool), 1.0, params, herding, XI, scrambled)
        np.testing.assert_array_equal(other[0, j], cmd[0, j])


def test_where_a_target_far_out_is_visible_search_is_follow(params, herding):
    rng = np.random.default_rng(5)
    herders, targets = rng.uniform(-20, 20, (3, 6, 2)), rng.uniform(-22, 22, (3, 30, 2))
    idle = np.ones((3, 6), bool)
    memory = registry.idle_memory(herding, (3, 6), params, XI)
    for xi in (XI, 5.0):
        a, b = np.zeros_like(herders), np.zeros_like(herders)
        apply_idle_rule(a, herders, targets, idle, 2.0, params, load_herding(idle_behavior="follow"), xi)
        apply_idle_rule(b, herders, targets, idle, 2.0, params, herding, xi, memory)
        d = np.hypot(*(herders[:, :, None] - targets[:, None]).transpose(3, 0, 1, 2))
        far = np.hypot(*targets.transpose(2, 0, 1)) > herding.contain_radius
        sees = ((d <= xi) & far[:, None]).any(axis=2)
        assert sees.any() and not sees.all()
        np.testing.assert_array_equal(a[sees], b[sees])


def test_search_keeps_its_memory_per_episode_whatever_the_batch(params, herding):
    """The rows of each episode are the same bits alone or batched with others (kernel and closed loop)."""
    seeds = [11, 12, 13]

    def sim(s):
        return BatchSim.sample(params, 3, 8, 1, s, max_steps=400)

    batched = sim(seeds)
    run_batch(batched, VortexController(params), sensing_radius=XI, herding=herding)
    for b, seed in enumerate(seeds):
        alone = sim([seed])
        run_batch(alone, VortexController(params), sensing_radius=XI, herding=herding)
        np.testing.assert_array_equal(alone.herders[0], batched.herders[b])
        np.testing.assert_array_equal(alone.targets[0], batched.targets[b])


def test_without_a_sensing_radius_search_is_contain_bit_for_bit(params, herding):
    assert registry.idle_memory(herding, (2, 3), params, None) is None
    runs = []
    for h in (load_herding(idle_behavior="contain"), herding):
        s = BatchSim.sample(params, 3, 8, 1, [21, 22], max_steps=300)
        run_batch(s, VortexController(params), herding=h)
        runs.append((s.herders.copy(), s.targets.copy()))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(runs[0][1], runs[1][1])


def test_with_a_sensing_radius_the_rule_needs_its_memory(params, herding):
    herders, targets = np.array([[[15.0, 0.0]]]), np.array([[[0.0, -20.0]]])
    with pytest.raises(ValueError, match="needs its memory"):
        apply_idle_rule(np.zeros_like(herders), herders, targets, np.ones((1, 1), bool), 0.0, params, herding, XI)


def test_herder_commands_record_only_the_active_herders_views(params, herding):
    herders = np.array([[[12.0, 0.0], [-12.0, 0.0]]])
    targets = np.array([[[0.0, 24.0]]])
    memory = registry.idle_memory(herding, (1, 2), params, XI)
    before = memory.last_seen.copy()
    herder_commands(
        VortexController(params),
        herders,
        targets,
        BatchSim.sample(params, 2, 1, 1, [0], max_steps=1).obstacles,
        params,
        sensing_radius=XI,
        active=np.array([[True, False]]),
        herding=herding,
        t=0.5,
        memory=memory,
    )
    assert (memory.last_seen[0, 0] == 0.5).any()
    np.testing.assert_array_equal(memory.last_seen[0, 1], before[0, 1])
