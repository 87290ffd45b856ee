"""Unicycle herders: the exact arc step, the tracking law, BatchSim's headings, the evaluator.

Issue 22 (herders that drive real robots), the core half: kinematics in the kernels
(``kernels/unicycle.py``), the holonomic command -> (v, omega) conversion
(``shepherd_core/unicycle.py``) and ``scripts/evaluate --herder-model unicycle``.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from shepherd_core import dynamics, kernels
from shepherd_core.evaluation.evaluate import EvalConfig, main as evaluate_main, run_evaluation
from shepherd_core.geometry import Obstacles, facing_yaw, signed_distance
from shepherd_core.kernels.records import Drive, drive_of
from shepherd_core.params import ParamsError, load_params, load_tracking
from shepherd_core.sim import BatchSim, initial_headings
from shepherd_core.unicycle import (
    command_limit,
    drive_commands,
    driving_direction,
    driving_points,
    observed_positions,
    reversing_points,
    track,
)

DT = 0.01


def textbook_arc(pose: np.ndarray, v: float, w: float, dt: float) -> np.ndarray:
    """The closed form x += v/w (sin(theta + w dt) - sin theta), y -= v/w (cos(...) - cos theta)."""
    x, y, th = pose
    if w == 0.0:
        return np.array([x + v * dt * math.cos(th), y + v * dt * math.sin(th), th])
    r = v / w
    x1, y1 = x + r * (math.sin(th + w * dt) - math.sin(th)), y - r * (math.cos(th + w * dt) - math.cos(th))
    return np.array([x1, y1, th + w * dt])


def wrapped(a: np.ndarray) -> np.ndarray:
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


@pytest.mark.parametrize("dt", [0.01, 0.5, 2.0])
def test_arc_step_equals_the_closed_form(dt):
    rng = np.random.default_rng(0)
    poses = np.column_stack([rng.uniform(-20, 20, (50, 2)), rng.uniform(-np.pi, np.pi, 50)])
    cmd = np.column_stack([rng.uniform(-8, 8, 50), rng.uniform(-2.84, 2.84, 50)])
    cmd[:5, 1] = 0.0  # straight lines
    got = kernels.unicycle_step(poses, cmd, Drive(True, 8.0, 2.84, dt))
    want = np.array([textbook_arc(p, v, w, dt) for p, (v, w) in zip(poses, cmd)])
    np.testing.assert_allclose(got[:, :2], want[:, :2], rtol=0, atol=1e-9 * max(1.0, dt))
    np.testing.assert_allclose(np.cos(got[:, 2] - want[:, 2]), 1.0, atol=1e-12)


def test_arc_step_is_the_limit_of_small_steps():
    """One exact step of 1 s equals 10^5 small exact steps, and Euler steps converge to it (first order)."""
    pose = np.array([[1.0, -2.0, 0.3]])
    cmd = np.array([[6.0, 2.0]])
    one = kernels.unicycle_step(pose, cmd, Drive(True, 8.0, 2.84, 1.0))
    many = pose.copy()
    small = Drive(True, 8.0, 2.84, 1e-3)
    for _ in range(1000):
        many = kernels.unicycle_step(many, cmd, small)
    np.testing.assert_allclose(many[0, :2], one[0, :2], atol=1e-9)
    errors = []
    for n in (100, 1000):
        x, y, th = pose[0]
        for _ in range(n):
            x, y, th = x + 6.0 * math.cos(th) / n, y + 6.0 * math.sin(th) / n, th + 2.0 / n
        errors.append(math.hypot(x - one[0, 0], y - one[0, 1]))
    assert errors[1] < errors[0] / 8  # Euler: first order in the step


def test_saturation_and_heading_wrap():
    drive = Drive(True, 8.0, 2.84, 0.01)
    pose = np.array([[0.0, 0.0, 3.1], [0.0, 0.0, -3.1], [0.0, 0.0, 0.0]])
    cmd = np.array([[100.0, 100.0], [-100.0, -100.0], [0.0, 0.0]])
    out = kernels.unicycle_step(pose, cmd, drive)
    moved = np.hypot(out[:, 0], out[:, 1])
    np.testing.assert_allclose(moved[:2], 8.0 * 0.01, rtol=1e-4)  # |v| clipped to 8 (a chord of an arc)
    assert moved[2] == 0.0 and out[2, 2] == 0.0
    np.testing.assert_allclose(out[0, 2], wrapped(3.1 + 0.0284), atol=1e-15)  # crossed +pi: wrapped to -pi..
    np.testing.assert_allclose(out[1, 2], wrapped(-3.1 - 0.0284), atol=1e-15)
    assert np.all((out[:, 2] >= -np.pi) & (out[:, 2] <= np.pi))


def test_holonomic_default_and_headings_of_their_own_stream():
    holo = load_params()
    assert holo.herder_model == "holonomic" and not holo.unicycle and holo.omega_max == 2.84
    uni = holo.replace(herder_model="unicycle")
    assert uni.unicycle_v_max == holo.herder_speed
    a = BatchSim.sample(holo, 5, 20, 2, [3, 4])
    b = BatchSim.sample(uni, 5, 20, 2, [3, 4])
    assert np.all(a.yaw == 0.0)
    np.testing.assert_array_equal(a.herders, b.herders)
    np.testing.assert_array_equal(a.targets, b.targets)
    assert [r.bit_generator.state for r in a.rngs] == [r.bit_generator.state for r in b.rngs]
    np.testing.assert_array_equal(b.yaw, initial_headings([3, 4], 5))
    assert np.all((b.yaw >= -np.pi) & (b.yaw < np.pi)) and len(np.unique(b.yaw)) == 10


def test_params_reject_bad_kinematics():
    with pytest.raises(ParamsError, match="herder_model"):
        load_params(herder_model="tank")
    with pytest.raises(ParamsError, match="omega_max"):
        load_params(omega_max=0.0)
    with pytest.raises(ParamsError, match="law"):
        load_tracking(law="pure_pursuit")
    with pytest.raises(ParamsError, match="reverse"):
        load_tracking(reverse=1)


def test_unicycle_world_step_turns_drives_and_stays_outside_obstacles():
    params = load_params(herder_model="unicycle")
    centers = np.array([[[0.0, 3.0]]])
    obstacles = Obstacles(centers, facing_yaw(centers))
    herders = np.array([[[0.0, 0.0], [10.0, 10.0]]])
    yaw = np.array([[np.pi / 2, 0.0]])  # herder 0 drives straight into the obstacle
    commands = np.array([[[8.0, 0.0], [0.0, 2.0]]])
    targets = np.full((1, 1, 2), 40.0)
    for _ in range(100):
        herders, targets, yaw = dynamics.step_unicycle(
            herders, targets, commands, obstacles, np.zeros((1, 1, 2)), params, yaw
        )
    dist = signed_distance(herders, obstacles, params)[0]
    assert dist[0, 0, 0] >= -1e-9 and herders[0, 0, 1] > 2.0  # reached the obstacle, held at its surface
    np.testing.assert_array_equal(herders[0, 1], [10.0, 10.0])  # turning in place
    np.testing.assert_allclose(yaw[0, 1], wrapped(100 * 2.0 * 0.01), atol=1e-12)
    assert drive_of(params).unicycle


def test_point_offset_tracks_the_offset_point_exactly_below_the_limits():
    rng = np.random.default_rng(1)
    heading = rng.uniform(-np.pi, np.pi, 40)
    u = rng.normal(0, 0.3, (40, 2))  # small: no limit reached at l = 0.5
    tr = load_tracking(law="point_offset", offset=0.5, reverse=False, slow_on_turn=False)
    vw = track(u, heading, tr, 8.0, 2.84)
    e = np.column_stack([np.cos(heading), np.sin(heading)])
    n = np.column_stack([-np.sin(heading), np.cos(heading)])
    np.testing.assert_allclose(vw[:, :1] * e + 0.5 * vw[:, 1:] * n, u, atol=1e-14)


def test_tracking_limits_reverse_and_row_independence():
    rng = np.random.default_rng(2)
    heading = rng.uniform(-10, 10, 300)  # unwrapped headings are fine
    u = rng.uniform(-8, 8, (300, 2))
    for law in ("point_offset", "heading"):
        for reverse in (False, True):
            for slow in (False, True):
                tr = load_tracking(law=law, reverse=reverse, slow_on_turn=slow)
                vw = track(u, heading, tr, 8.0, 2.84)
                assert vw.shape == (300, 2)
                assert np.all(np.abs(vw[:, 0]) <= 8.0) and np.all(np.abs(vw[:, 1]) <= 2.84)
                rows = np.array([track(u[k : k + 1], heading[k : k + 1], tr, 8.0, 2.84)[0] for k in range(300)])
                np.testing.assert_array_equal(vw, rows)
                np.testing.assert_array_equal(track(np.zeros((3, 2)), heading[:3], tr, 8.0, 2.84), 0.0)
                if reverse:  # backwards exactly where u points behind the axle
                    along = u[:, 0] * np.cos(heading) + u[:, 1] * np.sin(heading)
                    assert np.all(np.sign(vw[:, 0]) == np.sign(along))
    behind_left = np.array([[-3.0, 1.0]])
    for law in ("point_offset", "heading"):
        forward = track(behind_left, np.zeros(1), load_tracking(law=law, reverse=False), 8.0, 2.84)[0]
        backward = track(behind_left, np.zeros(1), load_tracking(law=law, reverse=True), 8.0, 2.84)[0]
        assert forward[1] > 0  # turns its front towards u (160 deg away)
        assert backward[0] < 0 and backward[1] < 0  # backs up, turning its rear towards u (18 deg away)


def test_reverse_hysteresis_keeps_each_robots_driving_direction():
    tr = load_tracking(law="point_offset", offset=0.5, reverse=True, reverse_hysteresis=0.5)
    direction = np.ones(1)

    def command_at(deg: float) -> np.ndarray:  # |u| = 8 at deg from the heading (0)
        a = math.radians(deg)
        return track(np.array([[8 * math.cos(a), 8 * math.sin(a)]]), np.zeros(1), tr, 8.0, 2.84, direction)[0]

    vw = command_at(100.0)
    assert direction[0] == 1.0 and vw[1] > 0  # 100 deg off: still forwards, turning its front left
    vw = command_at(150.0)
    assert direction[0] == -1.0 and vw[0] < 0  # beyond 120 deg (acos(-0.5)): backwards
    vw = command_at(80.0)
    assert direction[0] == -1.0 and vw[1] < 0  # 100 deg off its rear: still backwards, rear turning left
    command_at(30.0)
    assert direction[0] == 1.0
    # h = 0: the stateless flip at 90 deg, whatever the previous direction
    rng = np.random.default_rng(4)
    u, heading = rng.uniform(-8, 8, (200, 2)), rng.uniform(-4, 4, 200)
    stateless = tr.replace(reverse_hysteresis=0.0)
    kept = -np.ones(200)
    np.testing.assert_array_equal(
        track(u, heading, stateless, 8.0, 2.84, kept), track(u, heading, stateless, 8.0, 2.84)
    )
    along = u[:, 0] * np.cos(heading) + u[:, 1] * np.sin(heading)
    np.testing.assert_array_equal(kept, np.where(along < 0, -1.0, 1.0))
    np.testing.assert_array_equal(
        driving_direction(np.array([-1.0, 1.0]), np.array([4.0, 4.0]), stateless), [-1.0, 1.0]
    )


def test_a_reversing_herder_drives_the_point_behind_it_and_others_see_the_point_ahead():
    tr = load_tracking(observe="offset", offset=0.5, reverse=True)
    herders, yaw = np.zeros((1, 2, 2)), np.array([[0.0, np.pi / 2]])
    direction = np.array([[1.0, -1.0]])
    np.testing.assert_allclose(driving_points(herders, yaw, tr, direction)[0], [[0.5, 0.0], [0.0, -0.5]], atol=1e-15)
    np.testing.assert_array_equal(driving_points(herders, yaw, tr, None), observed_positions(herders, yaw, tr))
    np.testing.assert_array_equal(
        driving_points(herders, yaw, tr, np.ones((1, 2))), observed_positions(herders, yaw, tr)
    )
    assert driving_points(herders, yaw, tr.replace(observe="axle"), direction) is herders
    # the herder_commands ``own`` positions: only where a herder may reverse and sees an offset point
    np.testing.assert_array_equal(
        reversing_points(herders, yaw, tr, direction), driving_points(herders, yaw, tr, direction)
    )
    assert reversing_points(herders, yaw, tr.replace(reverse=False), direction) is None
    assert reversing_points(herders, yaw, tr.replace(observe="axle"), direction) is None
    assert command_limit(load_params(herder_model="unicycle"), tr.replace(command_limit="disc")) == "disc"
    assert command_limit(load_params(), tr.replace(command_limit="disc")) == "box"  # holonomic: the paper's


def test_disc_limit_of_the_vortex_the_training_env_and_a_toy_controller():
    from shepherd_core import registry

    params = load_params(herder_model="unicycle")
    v = np.array([[20.0, 0.0], [8.0, 8.0], [1.0, -2.0]])
    np.testing.assert_allclose(dynamics.limit_command(v, 8.0, "disc"), [[8.0, 0.0], [8 / 2**0.5] * 2, [1.0, -2.0]])
    np.testing.assert_array_equal(dynamics.limit_command(v, 8.0, "box"), dynamics.saturate(v, 8.0))
    vortex, _ = registry.make_controller("vortex", params, None, "disc")
    assert vortex.command_limit == "disc"
    with pytest.raises(ValueError, match="no command limit 'disc'"):
        registry.register_controller(registry.ControllerSpec("toy_box", "toy", f"{__name__}:toy", False))
        try:
            registry.make_controller("toy_box", params, None, "disc")
        finally:
            registry.CONTROLLERS.pop("toy_box")


def toy(params, model_path=None):
    return (lambda obs: np.zeros((len(obs), 2))), None


def test_slow_on_turn_keeps_the_curvature():
    tr = load_tracking(law="point_offset", offset=0.5, reverse=False, slow_on_turn=True)
    vw = track(np.array([[4.0, 4.0]]), np.zeros(1), tr, 8.0, 2.84)[0]  # omega wanted 8 rad/s
    assert vw[1] == 2.84
    np.testing.assert_allclose(vw[1] / vw[0], (4.0 / 0.5) / 4.0)


def test_batch_helpers_and_offset_observation():
    params = load_params(herder_model="unicycle")
    tr = load_tracking(observe="offset", offset=0.5)
    herders = np.zeros((2, 3, 2))
    yaw = np.array([[0.0, np.pi / 2, np.pi], [0.1, 0.2, 0.3]])
    seen = observed_positions(herders, yaw, tr)
    np.testing.assert_allclose(seen[0], [[0.5, 0.0], [0.0, 0.5], [-0.5, 0.0]], atol=1e-15)
    assert observed_positions(herders, yaw, tr.replace(observe="axle")) is herders
    cmds = np.ones((2, 3, 2))
    out = drive_commands(cmds, yaw, params, tr)
    np.testing.assert_array_equal(out.reshape(-1, 2), track(cmds.reshape(-1, 2), yaw.reshape(-1), tr, 8.0, 2.84))


def test_evaluator_runs_unicycle_herders(tmp_path):
    cfg = EvalConfig(
        herders=2,
        targets=3,
        obstacles=1,
        episodes=2,
        controllers=("vortex",),
        workers=1,
        max_steps=300,
        herder_model="unicycle",
        omega_max=1.0,
        tracking=(("law", "heading"), ("reverse", True)),
    )
    report = run_evaluation(cfg, progress=False)
    assert report["setup"]["herder_model"] == "unicycle" and report["params"]["omega_max"] == 1.0
    assert report["setup"]["tracking"]["law"] == "heading" and report["setup"]["tracking"]["reverse"] is True
    assert len(report["controllers"]["vortex"]["episodes"]) == 2
    code = evaluate_main(
        ["--herders", "2", "--targets", "3", "--obstacles", "1", "--episodes", "1", "--controller", "vortex"]
        + ["--max-steps", "100", "--workers", "1", "--no-progress", "--herder-model", "unicycle"]
        + ["--omega-max", "2.0", "--law", "point_offset", "--offset", "0.8", "--no-reverse", "--observe", "offset"]
        + ["--out", str(tmp_path)]
    )
    assert code == 0
    written = json.loads((tmp_path / "results.json").read_text())
    assert written["setup"]["tracking"] == {**load_tracking().as_dict(), "offset": 0.8, "observe": "offset"} | {
        "law": "point_offset",
        "reverse": False,
    }
    assert "unicycle, omega_max 2 rad/s" in (tmp_path / "summary.md").read_text()
    holonomic = run_evaluation(EvalConfig(2, 3, 1, 1, controllers=("vortex",), workers=1, max_steps=50), progress=False)
    assert holonomic["setup"]["herder_model"] == "holonomic" and holonomic["setup"]["tracking"] is None


def test_training_env_takes_the_herder_model():
    from shepherd_core.driving_env import DrivingBatch
    from shepherd_core.params import load_training

    training = load_training()
    holo = DrivingBatch(4, load_params(), training, np.random.default_rng(5))
    holo.reset()
    uni = DrivingBatch(4, load_params(herder_model="unicycle"), training, np.random.default_rng(5))
    uni.reset()
    assert np.all(holo.yaw == 0.0) and np.all(uni.yaw != 0.0)
    np.testing.assert_array_equal(holo.herder[0], uni.herder[0])  # the first episode's draws come first
    tr = uni.tracking
    np.testing.assert_allclose(uni.observations()[:, :2], observed_positions(uni.herder, uni.yaw, tr))
    yaw0, herder0 = uni.yaw.copy(), uni.herder.copy()
    action = np.tile([[0.0, 8.0]], (4, 1))
    reward, terminated, truncated = uni.step(action, noise=np.zeros((4, 1, 2)))
    vw = track(action, yaw0, tr, 8.0, 2.84)
    moved = np.hypot(*(uni.herder - herder0).T)
    np.testing.assert_allclose(moved, np.abs(vw[:, 0]) * 0.01, rtol=1e-3)
    assert reward.shape == (4,) and not terminated.any() and not truncated.any()
    # the disc limit and the driving direction (the packaged unicycle.yaml: disc, reversing)
    assert uni.command_limit == tr.command_limit == "disc" and tr.reverse
    uni.yaw[:] = 0.0
    uni.step(np.tile([[-16.0, 0.0]], (4, 1)), noise=np.zeros((4, 1, 2)))  # straight behind, twice v_H
    assert np.all(uni.direction == -1.0)
    np.testing.assert_allclose(uni.observations()[:, :2], driving_points(uni.herder, uni.yaw, tr, uni.direction))
    uni.reset(np.array([1]))
    assert uni.direction[1] == 1.0 and uni.direction[0] == -1.0
