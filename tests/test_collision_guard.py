"""The collision guard (shepherd_core.guard, kernels.guard): barrier certificates on the herders' commands.

Two herders driven head-on keep r_1 + r_2 apart at every step and pass each other; a herder driven
into a static target keeps r_H + r_T; the guard is the identity with nothing in range and with
``none``; the per-axis box holds; unicycles keep their axles apart; the registry refuses unknown
names in one line and ``auto`` is ``none`` without bodies.
"""

import numpy as np
import pytest

from shepherd_core import registry
from shepherd_core.guard import guard_commands, guard_settings
from shepherd_core.kernels.guard import guard_body, qp2
from shepherd_core.kernels.records import GuardSettings
from shepherd_core.params import ParamsError, load_herding, load_params, load_tracking

V_H = 8.0
DT = 0.01


def _body_step(p, u_nom, others, radii, resp, radius, settings):
    return guard_body(
        p, u_nom, others, radii, resp, np.zeros((len(others), 2)), np.zeros(len(others)), radius, settings
    )


@pytest.mark.parametrize("lateral", [0.0, 0.02])
def test_two_herders_head_on_keep_their_radii_apart_and_pass(lateral):
    """r1 = 0.2, r2 = 0.5, each guarding its own command with half of the pair's certificate."""
    r1, r2 = 0.2, 0.5
    settings = GuardSettings(0.05, 20.0, 3.0, V_H)
    p1, p2 = np.array([-3.0, 0.0]), np.array([3.0, lateral])
    closest = np.inf
    for _ in range(1500):
        u1 = _body_step(p1, np.array([V_H, 0.0]), p2[None], np.array([r2]), np.array([0.5]), r1, settings)
        u2 = _body_step(p2, np.array([-V_H, 0.0]), p1[None], np.array([r1]), np.array([0.5]), r2, settings)
        assert np.abs(u1).max() <= V_H + 1e-9 and np.abs(u2).max() <= V_H + 1e-9
        p1, p2 = p1 + u1 * DT, p2 + u2 * DT
        closest = min(closest, float(np.linalg.norm(p1 - p2)))
    assert closest >= r1 + r2
    if lateral:  # any asymmetry lets them slide past each other: no deadlock
        assert p1[0] > 3.0 and p2[0] < -3.0
    else:  # exactly symmetric: they stop at the barrier (the certificate's known deadlock), still apart
        assert closest < r1 + r2 + 0.1


def test_core_head_on_through_the_core_dynamics():
    """Two holonomic herders of one episode, commanded at each other, stepped by the core's dynamics."""
    from shepherd_core.dynamics import step
    from shepherd_core.geometry import Obstacles

    params = load_params(herder_radius=0.4, target_radius=0.3)
    herding = load_herding()
    herders = np.array([[[-4.0, 0.0], [4.0, 0.05]]])
    targets = np.array([[[30.0, 30.0]]])
    obstacles = Obstacles(np.zeros((1, 0, 2)), np.zeros((1, 0)))
    closest = np.inf
    for _ in range(800):
        u = np.array([[[V_H, 0.0], [-V_H, 0.0]]])
        guard_commands(u, herders, np.zeros((1, 2)), targets, params, herding)
        herders, targets = step(herders, targets, u, obstacles, np.zeros((1, 1, 2)), params)
        closest = min(closest, float(np.linalg.norm(herders[0, 0] - herders[0, 1])))
    assert closest >= 2 * 0.4
    assert herders[0, 0, 0] > 4.0 and herders[0, 1, 0] < -4.0


def test_herder_driven_into_a_static_target_keeps_the_two_radii():
    rh, rt = 0.3, 0.6
    settings = GuardSettings(0.0, 50.0, 3.0, V_H)
    p, target = np.array([-2.0, 0.0]), np.array([[0.0, 0.0]])
    for _ in range(500):
        u = _body_step(p, np.array([V_H, 0.3]), target, np.array([rt]), np.array([1.0]), rh, settings)
        p = p + u * DT
        assert np.linalg.norm(p - target[0]) >= rh + rt


def test_identity_without_bodies_in_range_and_with_none():
    params = load_params(herder_radius=0.3, target_radius=0.3)
    rng = np.random.default_rng(1)
    herders = rng.uniform(-20, 20, (3, 4, 2)) * np.array([1.0, 1.0]) + np.arange(4)[None, :, None] * 10.0
    targets = herders[:, :2] + 5.0  # every target >= 5 a.u. from every herder: beyond guard_range 3
    targets = np.ascontiguousarray(np.concatenate((targets, herders[:, 2:] - 4.0), axis=1))
    u = rng.uniform(-V_H, V_H, herders.shape)
    gaps = np.linalg.norm(herders[:, :, None] - np.concatenate((herders, targets), 1)[:, None], axis=-1)
    gaps[:, np.arange(4), np.arange(4)] = np.inf
    assert gaps.min() > 3.0
    guarded = guard_commands(u.copy(), herders, np.zeros((3, 4)), targets, params, load_herding())
    assert np.array_equal(guarded, u)
    # none: untouched (the same array) even with bodies in contact
    close = np.array([[[0.0, 0.0], [0.1, 0.0]]])
    v = np.array([[[V_H, 0.0], [-V_H, 0.0]]])
    out = guard_commands(v, close, np.zeros((1, 2)), close + 0.05, params, load_herding(collision_guard="none"))
    assert out is v and np.array_equal(v, [[[V_H, 0.0], [-V_H, 0.0]]])
    # auto without bodies is none: the paper's points, every record as before
    assert registry.resolve_guard("auto", load_params()) == "none"
    assert registry.resolve_guard("auto", params) == "barrier"
    pts = load_params()
    w = v.copy()
    assert guard_commands(w, close, np.zeros((1, 2)), close, pts, load_herding()) is w and np.array_equal(w, v)


def test_box_limit_and_exact_qp():
    """The guarded command stays within |u_x|, |u_y| <= v_H and is the QP's optimum."""
    settings = GuardSettings(0.1, 20.0, 3.0, V_H)
    out = _body_step(np.zeros(2), np.array([20.0, -30.0]), np.zeros((0, 2)), np.zeros(0), np.zeros(0), 0.3, settings)
    assert np.array_equal(out, [V_H, -V_H])
    rng = np.random.default_rng(3)
    for _ in range(200):
        others = rng.uniform(-1.5, 1.5, (5, 2))
        others = others[np.linalg.norm(others, axis=1) > 0.9]
        u0 = rng.uniform(-12, 12, 2)
        u = _body_step(np.zeros(2), u0, others, np.full(len(others), 0.3), np.ones(len(others)), 0.3, settings)
        assert np.abs(u).max() <= V_H + 1e-9
        d = -others
        h = (d * d).sum(1) - 0.7**2
        assert np.all(-2 * (d @ u) <= settings.gain * h + 1e-7)
        # no feasible point on a fine grid near u is closer to u0
        gx, gy = np.meshgrid(np.linspace(-V_H, V_H, 81), np.linspace(-V_H, V_H, 81))
        grid = np.stack((gx.ravel(), gy.ravel()), 1)
        ok = np.all(-2 * grid @ d.T <= settings.gain * h + 1e-9, axis=1)
        assert np.linalg.norm(u - u0) <= np.linalg.norm(grid[ok] - u0, axis=1).min() + 1e-9


def test_qp_infeasible_takes_the_least_violation():
    ax, ay, b = np.array([1.0, -1.0]), np.array([0.0, 0.0]), np.array([-1.0, -1.0])  # x <= -1 and x >= 1
    ux, uy = qp2(0.0, 5.0, ax, ay, b, 2)
    assert abs(ux) < 1e-12 and uy == 5.0


def test_unicycles_head_on_keep_their_axles_apart():
    from shepherd_core.kernels import unicycle_step
    from shepherd_core.kernels.records import drive_of
    from shepherd_core.unicycle import drive_commands, driving_points

    params = load_params(herder_model="unicycle", herder_radius=0.3, target_radius=0.3, omega_max=8.0)
    tracking = load_tracking(slow_on_turn=True)
    herding = load_herding()
    poses = np.array([[-4.0, 0.0, 0.0], [4.0, 0.1, np.pi]])
    targets = np.array([[[40.0, 40.0]]])
    direction = np.ones((1, 2))
    closest = np.inf
    for _ in range(1500):
        herders, yaw = poses[None, :, :2].copy(), poses[None, :, 2].copy()
        goal = np.array([[[6.0, 0.0], [-6.0, 0.0]]])
        point = driving_points(herders, yaw, tracking.replace(observe="offset"), direction)
        u = np.clip(3.0 * (goal - point), -V_H, V_H)
        guard_commands(u, herders, yaw, targets, params, herding, None, None, None, tracking, direction)
        vw = drive_commands(u, yaw, params, tracking, direction)
        poses = unicycle_step(poses, vw[0], drive_of(params))
        closest = min(closest, float(np.linalg.norm(poses[0, :2] - poses[1, :2])))
    assert closest >= 2 * 0.3


def test_settings_registry_and_one_line_refusals():
    herding = load_herding()
    assert herding.collision_guard == "auto" and herding.guard_margin == 0.25
    assert guard_settings(load_params(), herding).speed == V_H
    with pytest.raises(ParamsError, match="collision_guard") as err:
        load_herding(collision_guard="wall")
    assert "\n" not in str(err.value)
    with pytest.raises(ParamsError, match="guard_gain"):
        load_herding(guard_gain=0.0)
    with pytest.raises(ValueError, match="unknown collision guard 'wall'"):
        registry.resolve_guard("wall", load_params())
    # a herding file written before the guard reads the defaults
    raw = {k: v for k, v in herding.as_dict().items() if not k.startswith("guard_") and k != "collision_guard"}
    from shepherd_core.params import HerdingConfig

    assert HerdingConfig.from_mapping(raw) == herding


def test_body_observation_moves_the_target_toward_the_herder_only_with_barrier():
    from shepherd_core.guard import body_observation

    obs = np.array([[[0.0, 0.0, 3.0, 4.0, 9.0, 9.0], [1.0, 1.0, 1.0, 1.0, 9.0, 9.0], [0.0, 0.0, 0.3, 0.4, 9.0, 9.0]]])
    bodies = load_params(herder_radius=0.3, target_radius=0.3)
    same = obs.copy()
    body_observation(same, bodies, load_herding(collision_guard="none"))
    assert np.array_equal(same, obs)
    body_observation(same, load_params(), load_herding())  # auto without bodies: none
    assert np.array_equal(same, obs)
    moved = obs.copy()
    body_observation(moved, bodies, load_herding())
    shift = 0.3 + 0.3 + 0.25
    assert np.allclose(moved[0, 0, 2:4], np.array([3.0, 4.0]) * (1 - shift / 5.0))
    assert np.array_equal(moved[0, 1], obs[0, 1])  # no target (T* = H): unchanged
    assert np.allclose(moved[0, 2, 2:4], 0.0)  # never past the herder
    assert np.array_equal(moved[..., 4:], obs[..., 4:])


@pytest.mark.ros
def test_herder_node_and_run_main_pass_the_guard():
    """run_main's --collision-guard reaches the herders as a herding-file override (collision_guard)."""
    from shepherd_bringup.launcher import parse_args
    from shepherd_herder.herder_node import HerderConfig, load_herding_config

    assert parse_args(["--collision-guard", "barrier"]).collision_guard == "barrier"
    cfg = HerderConfig("policy", "", "", 0.0, "", "", "events", 3.0, collision_guard="none")
    assert load_herding_config(cfg).collision_guard == "none"
    assert load_herding_config(HerderConfig("policy", "", "", 0.0, "", "", "events", 3.0)).collision_guard == "auto"
    with pytest.raises(ParamsError, match="collision_guard"):
        load_herding_config(HerderConfig("policy", "", "", 0.0, "", "", "events", 3.0, collision_guard="wall"))


def test_target_drift_includes_the_obstacle_force():
    """A target on an obstacle's face is pushed off it (F_o) toward a herder coming at it from
    outside: with the obstacles, the guard credits that motion and the herder backs off;
    without obstacles (None, or none in the episode) the command is the one of before."""
    from shepherd_core.geometry import Obstacles

    params = load_params(herder_radius=0.3, target_radius=0.3)
    herding = load_herding()
    obstacles = Obstacles(np.zeros((1, 1, 2)), np.zeros((1, 1)))  # long side along x, face at y = 0.5
    targets = np.array([[[0.0, 0.5 + 0.3 + 0.2]]])
    herders = np.array([[[0.0, 1.95]]])  # 0.1 a.u. beyond r_H + r_T + margin
    u = np.array([[[0.0, -V_H]]])
    plain = guard_commands(u.copy(), herders, np.zeros((1, 1)), targets, params, herding)
    seen = guard_commands(u.copy(), herders, np.zeros((1, 1)), targets, params, herding, obstacles=obstacles)
    assert plain[0, 0, 1] == -V_H  # credited: the target flees the herder at beta (lambda - d)
    assert seen[0, 0, 1] > 0.0  # F_o(T) turns that into v_T toward the herder: it backs off
    empty = Obstacles(np.zeros((1, 0, 2)), np.zeros((1, 0)))
    same = guard_commands(u.copy(), herders, np.zeros((1, 1)), targets, params, herding, obstacles=empty)
    assert np.array_equal(same, plain)


def test_herder_driven_into_an_obstacle_keeps_its_radius_and_margin():
    """A herder commanded straight at an obstacle's face, with no target in range, stops r_H + margin
    short of the bare surface (a static-surface certificate) and slides along the face when the
    command has a tangential part; without obstacles the command is untouched."""
    from shepherd_core.geometry import Obstacles, signed_distance

    params = load_params(herder_radius=0.3, target_radius=0.3)
    herding = load_herding()
    margin = guard_settings(params, herding).margin
    bare = load_params()
    obstacles = Obstacles(np.zeros((1, 1, 2)), np.zeros((1, 1)))  # long side along x, face at y = 0.5
    far = np.array([[[100.0, 100.0]]])  # the one target, out of range
    h = np.array([[[0.0, 3.0]]])
    closest = np.inf
    for _ in range(400):
        u = np.array([[[2.0, -V_H]]])
        guard_commands(u, h, np.zeros((1, 1)), far, params, herding, obstacles=obstacles)
        h = h + u * DT
        gap = float(signed_distance(h, obstacles, bare)[0][0, 0, 0])  # to the bare surface
        assert gap >= 0.3 + margin - 1e-9
        closest = min(closest, gap) if h[0, 0, 0] < 4.0 else closest
    assert closest < 0.3 + margin + 0.01  # it closed in to the kept distance on the face
    assert h[0, 0, 0] > 5.0  # and slid along the face, round the end
    u = np.array([[[2.0, -V_H]]])
    plain = guard_commands(u.copy(), h, np.zeros((1, 1)), far, params, herding)
    assert np.array_equal(plain, u)


def test_loop_delay_caps_both_guards_gains():
    """shepherd.yaml's loop_delay_s tau caps the herders' and the robot targets' barrier gains at
    k / (e tau) per policy second; 0 leaves them (the evaluator's records)."""
    from shepherd_core.kernels.records import robots_of

    herding = load_herding()
    assert guard_settings(load_params(), herding).gain == 50.0
    lab = load_params(time_scale=2.0, loop_delay_s=0.14)
    assert guard_settings(lab, herding).gain == pytest.approx(2.0 / (np.e * 0.14))
    robots = load_params(time_scale=2.0, loop_delay_s=0.14, target_model="unicycle_robots", target_radius=0.3)
    assert robots_of(robots, load_tracking()).guard_settings.gain == pytest.approx(2.0 / (np.e * 0.14))
    with pytest.raises(ParamsError, match="loop_delay_s"):
        load_params(loop_delay_s=-1.0)
