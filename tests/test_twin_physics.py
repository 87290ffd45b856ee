"""The lab twin's physics (shepherd_sim.twin_physics) and its episodes (twin_scenario), without ROS:
limits, acceleration, arcs, the contact count and its resolution, the evaluator's initial poses."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shepherd_core.params import load_params
from shepherd_core.scenario import sample_scenario
from shepherd_core.sim import initial_headings
from shepherd_sim.lab_layout import parse_lab_layout
from shepherd_sim.twin_physics import Limits, TwinPhysics
from shepherd_sim.twin_scenario import episode_layout_dict, twin_episode

PARAMS = load_params()
FAST = Limits(v_max=1.0, omega_max=2.0, accel_max=100.0, alpha_max=100.0, radius=0.1)


def physics(
    kinematics: str, pos, yaw=None, limits=FAST, herders=None, centers=None, obstacle_yaw=0.0, scale=0.3
) -> TwinPhysics:
    pos = np.asarray(pos, dtype=float)
    yaw = np.zeros(len(pos)) if yaw is None else yaw
    centers = np.zeros((0, 2)) if centers is None else np.asarray(centers, dtype=float)
    return TwinPhysics(
        kinematics,
        (limits, limits),
        pos,
        yaw,
        len(pos) if herders is None else herders,
        PARAMS,
        np.zeros(2),
        scale,
        centers,
        np.full(len(centers), obstacle_yaw),
    )


def run(p: TwinPhysics, seconds: float, dt: float = 0.005) -> None:
    for _ in range(round(seconds / dt)):
        p.step(dt)


def test_omni_per_axis_limit_and_acceleration():
    slow = Limits(v_max=1.0, omega_max=1.0, accel_max=2.0, alpha_max=1.0, radius=0.0)
    p = physics("omni", [[0.0, 0.0]], limits=slow)
    assert p.command(0, 3.0, -0.5)  # clamped on x
    run(p, 0.25)
    assert p.vel[0] == pytest.approx([0.5, -0.5])  # 2 m/s^2 for 0.25 s on x; y reached -0.5
    run(p, 1.0)
    assert p.vel[0] == pytest.approx([1.0, -0.5])
    assert p.yaw[0] == 0.0  # no turn


def test_unicycle_drives_an_arc_and_stops_at_the_accel_limit():
    p = physics("unicycle", [[0.0, 0.0]])
    p.command(0, 0.5, 1.0)  # radius 0.5 m
    run(p, math.pi)  # half a turn (plus the short ramp)
    assert np.hypot(*p.pos[0]) == pytest.approx(1.0, abs=0.02)
    assert abs(p.yaw[0]) == pytest.approx(math.pi, abs=0.05)
    p.stop(0)
    run(p, 0.1)
    assert p.vel[0] == pytest.approx([0.0, 0.0])


def test_robots_stop_against_each_other_and_count_the_contact():
    p = physics("omni", [[0.0, 0.0], [0.5, 0.0]], herders=1)
    p.command(0, 1.0, 0.0)  # head on into the target
    run(p, 1.0)
    gap = np.hypot(*(p.pos[1] - p.pos[0])) - 0.2
    assert gap > -0.01  # stopped at contact (within one substep's motion)
    assert p.contact_steps["herder_target"] > 0 and p.contacts() == p.contact_steps["herder_target"]
    assert p.report()["min_gap_m"]["herder_target"] < 0.01


def test_sliding_along_a_body_keeps_the_tangential_motion():
    p = physics("omni", [[0.0, 0.0], [0.0, 0.19]])
    p.command(0, 1.0, 1.0)
    run(p, 0.5)
    assert p.pos[0, 0] > 0.4  # slid along x


def test_obstacle_contact_is_counted_and_blocks():
    # one obstacle at (10, 0) a.u. = (3, 0) m, long side along y: its face toward the robot is at x = 2.85 m
    lim = Limits(1.0, 1.0, 100.0, 1.0, 0.09)
    p = physics("omni", [[2.0, 0.0]], centers=[[10.0, 0.0]], obstacle_yaw=math.pi / 2, limits=lim)
    p.command(0, 1.0, 0.0)
    run(p, 2.0)
    assert p.contact_steps["herder_obstacle"] > 0
    face = 3.0 - 0.3 * 0.5 * PARAMS.obstacle_width
    assert face - 0.09 - 0.01 < p.pos[0, 0] <= face - 0.09 + 1e-3  # stopped with its body at the face


def test_far_apart_robots_have_no_contact():
    p = physics("unicycle", [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], herders=1)
    for r in range(3):
        p.command(r, 0.2, 0.0)
    run(p, 1.0)
    assert p.contacts() == 0
    assert p.report()["min_gap_m"]["target_target"] > 1.0


def test_episode_is_the_evaluators():
    seed, n, m, c = 3, 3, 6, 1
    layout = parse_lab_layout(episode_layout_dict(seed, n, m, c, PARAMS, 0.3, (1.0, 2.0)), PARAMS)
    ep = twin_episode(seed, layout, PARAMS)
    truth = sample_scenario(np.random.default_rng(seed), n, m, c, PARAMS)
    assert np.allclose(ep.herders_m, np.array([1.0, 2.0]) + 0.3 * truth.herders)
    assert np.allclose(ep.targets_m, np.array([1.0, 2.0]) + 0.3 * truth.targets)
    assert np.array_equal(ep.herder_yaw, initial_headings([seed], n)[0])
    with pytest.raises(ValueError, match="not those of seed 4"):
        twin_episode(4, layout, PARAMS)


def test_omni_herders_and_unicycle_targets_together():
    p = TwinPhysics(
        ("omni", "unicycle"),
        (FAST, FAST),
        np.array([[0.0, 0.0], [0.0, 1.0]]),
        np.array([0.0, math.pi / 2]),
        1,
        PARAMS,
        np.zeros(2),
        0.3,
        np.zeros((0, 2)),
        np.zeros(0),
    )
    p.command(0, 0.0, 0.5)  # omni: v_y
    p.command(1, 0.5, 0.0)  # unicycle: v along its heading (+y)
    run(p, 1.0)
    assert p.pos[0] == pytest.approx([0.0, 0.5], abs=0.01) and p.yaw[0] == 0.0
    assert p.pos[1] == pytest.approx([0.0, 1.5], abs=0.01)


def test_bodies_that_overlap_at_the_start_are_placed_clear():
    p = physics("omni", [[0.0, 0.0], [0.05, 0.0], [2.9, 0.0]], centers=[[10.0, 0.0]], obstacle_yaw=math.pi / 2)
    assert np.hypot(*(p.pos[1] - p.pos[0])) >= 0.2  # the two robots apart (radius 0.1 m each)
    assert p.pos[2, 0] <= 2.85 - 0.1  # robot 2 out of the obstacle's face at x = 2.85 m
    moved = p.report()["start_moved_m"]
    assert moved[0] == pytest.approx(0.075, abs=1e-3) and moved[2] == pytest.approx(0.15, abs=1e-3)
    assert p.contacts() == 0
