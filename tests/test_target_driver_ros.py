"""`ros2 run shepherd_sim target_driver` over ROS, as a real process on an isolated domain, and what
it reads from the pose bridge.

- The bridge's state carries the targets' headings (target_yaw), their layout ids (target_ids) and
  their freshness (target_active false for a stale pose).
- The driver: a herder behind a target -> that target's cmd_vel drives it away (v > 0 along its
  heading, omega turning it toward the push), equal to the core's law in m/s at metres_per_au and
  the time scale k; a stale target gets zero; e-stop on -> zeros, off -> it drives again; no state
  for state_timeout_s -> zeros at 10 Hz, logged once; SIGINT -> exit 0 with its counts.
- Bad parameters (point targets, a rate of 0): one line on stderr, exit 2, no traceback; a driver
  stopped without ever getting a state: exit 1, one line. Its parameters are read-only.

The states come from this test (the same state again at 20 Hz). The asserts are on behaviour,
with generous time bounds.
"""

from __future__ import annotations

import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from ros_nodes_helpers import Listener, log_text, ros2_run, stop
from shepherd_sim import conversions, topics

pytestmark = pytest.mark.ros

TESTS = Path(__file__).resolve().parent
K, METRES_PER_AU, TIMEOUT_S = 2.0, 0.05, 1.0
IDS = np.array([7, 9])
HERDERS = np.array([[-1.0, 0.0], [30.0, 30.0]])  # herder 0 1 a.u. behind target 7 (within lambda = 2.5)
TARGETS = np.array([[0.0, 0.0], [10.0, 10.0]])
TARGET_YAW = np.array([0.3, 1.0])
ACTIVE = np.array([True, False])  # target 9's pose is stale


def test_bridge_state_carries_target_headings_ids_and_freshness():
    from shepherd_core.params import load_params
    from shepherd_core.paths import repo_root
    from shepherd_sim.lab_layout import load_lab_layout
    from shepherd_sim.pose_messages import PlanarPose
    from shepherd_sim.pose_tracking import PoseTracker

    layout = load_lab_layout(repo_root() / "config" / "lab_example.yaml", load_params())
    tracker = PoseTracker(layout, 0.3)
    now = 10**12
    for j in range(len(layout.target_ids)):
        stamp = now - (10**9 if j == 2 else 0)  # target row 2's pose is 1 s old: stale
        tracker.on_pose("target", j, PlanarPose(stamp, layout.frame, 1.5 + 0.1 * j, 1.0, 0.2 * j), now)
    snap = tracker.snapshot(now)
    np.testing.assert_array_equal(snap.target_yaw, 0.2 * np.arange(len(layout.target_ids)))
    assert snap.target_active.tolist() == [True, True, False, True, True]
    state = conversions.SwarmArrays(
        now, 0, 0, 0.0, layout.herder_ids, snap.herder_active, snap.herders, snap.targets, 0.0,
        herder_yaw=snap.herder_yaw, target_yaw=snap.target_yaw, target_ids=layout.target_ids,
        target_active=snap.target_active,
    )  # fmt: skip
    got = conversions.swarm_arrays_cdr(conversions.swarm_state_cdr(state))
    np.testing.assert_array_equal(got.target_yaw, snap.target_yaw)
    np.testing.assert_array_equal(got.ids_of_targets(), layout.target_ids)
    np.testing.assert_array_equal(got.targets_active(), snap.target_active)


class FakeBridge:
    """Publishes empty obstacles (latched) and one state again and again at 20 Hz on ``listener``'s node."""

    def __init__(self, listener: Listener, params) -> None:
        from shepherd_msgs.msg import ObstacleSet, SwarmState

        node = listener.node
        self.pub_state = node.create_publisher(SwarmState, topics.STATE, topics.stream_qos())
        self.pub_obstacles = node.create_publisher(ObstacleSet, topics.OBSTACLES, topics.latched_qos())
        self.pub_obstacles.publish(conversions.obstacle_set_msg(1, np.zeros((0, 2)), np.zeros(0), params))
        self.step = 0
        self.running = True
        node.create_timer(0.05, self.tick)

    def tick(self) -> None:
        if not self.running:
            return
        self.step += 1
        state = conversions.SwarmArrays(
            self.step * 50_000_000, 0, self.step, self.step * 0.05, np.arange(2), np.ones(2, bool), HERDERS,
            TARGETS, 0.0, herder_yaw=np.zeros(2), target_yaw=TARGET_YAW, target_ids=IDS, target_active=ACTIVE,
        )  # fmt: skip
        self.pub_state.publish(conversions.swarm_state_cdr(state))


class Commands:
    """Every TwistStamped on ``/target_<id>/cmd_vel``: (arrival monotonic s, linear.x, angular.z, other fields)."""

    def __init__(self, listener: Listener, target_id: int) -> None:
        from geometry_msgs.msg import TwistStamped

        self.got: list[tuple[float, float, float, float]] = []

        def on_msg(msg) -> None:
            t = msg.twist
            rest = abs(t.linear.y) + abs(t.linear.z) + abs(t.angular.x) + abs(t.angular.y)
            self.got.append((time.monotonic(), t.linear.x, t.angular.z, rest))

        listener.node.create_subscription(TwistStamped, f"/target_{target_id}/cmd_vel", on_msg, topics.stream_qos())

    def since(self, t: float) -> list[tuple[float, float]]:
        return [(v, w) for arrival, v, w, _ in self.got if arrival >= t]

    def moving(self, t: float) -> int:
        return sum(1 for v, w in self.since(t) if v or w)


def expected_command(params, metres_per_au: float = METRES_PER_AU) -> np.ndarray:
    """The core's command of the test state (noise gain 0), per lab second, v in m/s at
    ``metres_per_au`` (1: a.u.): (M, 2)."""
    from shepherd_core.geometry import Obstacles
    from shepherd_core.target_robots import DriverState, target_commands

    vw = target_commands(
        HERDERS, TARGETS, TARGET_YAW, Obstacles(np.zeros((1, 0, 2)), np.zeros((1, 0))), params,
        DriverState.start(2), np.zeros((2, 2)),
    )  # fmt: skip
    return np.stack([vw[:, 0] / K * metres_per_au, vw[:, 1] / K], axis=1)


@pytest.fixture
def robot_params(tmp_path):
    from shepherd_core.params import load_params, write_params

    params = load_params(target_model="unicycle_robots", time_scale=K, target_noise_gain=0.0)
    return params, write_params(params, tmp_path / "params.yaml")


def test_driver_drives_away_stops_stale_targets_estop_and_watchdog(tmp_path, domain_id, ros_env, robot_params):
    from std_msgs.msg import Bool

    params, params_file = robot_params
    want = expected_command(params)  # before the states start: the listener spins only in spin_until
    listener = Listener(domain_id)
    bridge = FakeBridge(listener, params)
    cmds = {int(i): Commands(listener, int(i)) for i in IDS}
    args = [f"params_file:={params_file}", f"metres_per_au:={METRES_PER_AU}", "require_estop:=false"]
    args += [f"state_timeout_s:={TIMEOUT_S}", "rate_hz:=20.0", "seed:=3"]
    log = tmp_path / "driver.log"
    proc = ros2_run("shepherd_sim", "target_driver", ["--ros-args", *sum((["-p", a] for a in args), [])], ros_env, log)
    try:
        assert listener.spin_until(lambda: cmds[7].moving(0) >= 5, 90), log_text(log)
        v, w = cmds[7].since(0)[-1]
        print(f"target 7: v {v:.4f} m/s, omega {w:.4f} rad/s (core: {want[0, 0]:.4f}, {want[0, 1]:.4f})")
        assert v > 0 and w < 0  # pushed along +x: forwards, turning clockwise from its heading 0.3 rad
        assert (v, w) == (want[0, 0], want[0, 1])
        assert abs(v) <= params.unicycle_v_max / K * METRES_PER_AU and abs(w) <= params.omega_max
        assert all(rest == 0.0 for *_, rest in cmds[7].got)
        assert cmds[9].since(0) and cmds[9].moving(0) == 0  # stale pose: zero
        assert "driving every target of the state" in log_text(log)

        estop = listener.node.create_publisher(Bool, topics.ESTOP, topics.latched_qos())
        estop.publish(Bool(data=True))
        pressed = time.monotonic()
        assert listener.spin_until(lambda: any(v == w == 0 for v, w in cmds[7].since(pressed)), 20), log_text(log)
        listener.spin_until(lambda: False, 1.0)
        held = time.monotonic()
        listener.spin_until(lambda: False, 1.0)
        assert len(cmds[7].since(held)) >= 10 and cmds[7].moving(held) == 0
        assert "e-stop on: every command is zero" in log_text(log)
        estop.publish(Bool(data=False))
        released = time.monotonic()
        assert listener.spin_until(lambda: cmds[7].moving(released) >= 5, 20), "no motion after off"

        bridge.running = False
        silent, before = time.monotonic(), log_text(log).count("no state for")
        assert listener.spin_until(lambda: log_text(log).count("no state for") > before, TIMEOUT_S + 10), log_text(log)
        listener.spin_until(lambda: time.monotonic() > silent + TIMEOUT_S + 2.0, TIMEOUT_S + 10)
        late = [(a, v, w) for a, v, w, _ in cmds[7].got if a >= silent + TIMEOUT_S + 0.5]
        assert len(late) >= 5 and all(v == w == 0 for _, v, w in late), late[:5]
        assert log_text(log).count("no state for") == before + 1  # logged once per silence
    finally:
        stop([proc])
        listener.close()
    assert proc.returncode == 0, log_text(log)
    assert "stopped after" in log_text(log)


def _driver(env: dict, *params: str) -> subprocess.CompletedProcess:
    args = ["ros2", "run", "shepherd_sim", "target_driver", "--ros-args", *sum((["-p", p] for p in params), [])]
    return subprocess.run(args, env=env, capture_output=True, text=True, timeout=60)


def test_bad_parameters_exit_2_with_one_line(ros_env, robot_params):
    _, params_file = robot_params
    for params, text in (
        ((), "target_model 'points'"),
        ((f"params_file:={params_file}", "rate_hz:=0.0"), "'rate_hz' must be a positive"),
        ((f"params_file:={params_file}", "cmd_topic:=/target/cmd_vel"), "'cmd_topic' must be a topic with '{id}'"),
        ((f"params_file:={params_file}", "targets:=[1.5]"), "targets"),
    ):
        res = _driver(ros_env, *params)
        lines = [line for line in res.stderr.splitlines() if line.startswith("target_driver: error:")]
        assert res.returncode == 2 and len(lines) == 1 and text in lines[0], res.stdout + res.stderr
        assert "Traceback" not in res.stderr


def test_a_driver_that_never_got_a_state_exits_1_naming_it(tmp_path, ros_env, robot_params):
    _, params_file = robot_params
    log = tmp_path / "driver.log"
    proc = ros2_run("shepherd_sim", "target_driver", ["--ros-args", "-p", f"params_file:={params_file}"], ros_env, log)
    end = time.monotonic() + 60
    while "driving every target" not in log_text(log) and time.monotonic() < end and proc.poll() is None:
        time.sleep(0.2)
    stop([proc])
    lines = [line for line in log_text(log).splitlines() if line.startswith("target_driver: error:")]
    assert proc.returncode == 1 and len(lines) == 1 and "no state ever came on /swarm/state" in lines[0], log_text(log)


def test_parameters_are_read_only_with_defaults_from_the_physics(robot_params):
    import rclpy
    from rclpy.context import Context
    from rclpy.parameter import Parameter

    from shepherd_sim.target_driver import declare_driver_params

    params, params_file = robot_params
    context = Context()
    rclpy.init(context=context)
    overrides = [Parameter("params_file", value=str(params_file)), Parameter("targets", value=[3, 5])]
    node = rclpy.create_node("target_driver", context=context, parameter_overrides=overrides)
    try:
        got, tracking, cfg = declare_driver_params(node)
        assert got == params and tracking.law == "point_offset"
        assert cfg.rate_hz == params.target_command_rate and cfg.targets == (3, 5) and cfg.seed == 0
        assert cfg.metres_per_au == 0.0 and not cfg.safety.require_estop  # a.u.: no robot, no owner required
        names = [n for n in node._parameters if n != "use_sim_time"]
        assert {"params_file", "rate_hz", "seed", "targets", "state_timeout_s", "require_estop"} <= set(names)
        for name in names:
            assert node.describe_parameter(name).read_only, name
        result = node.set_parameters([Parameter("rate_hz", Parameter.Type.DOUBLE, 3.0)])[0]
        assert not result.successful and node.get_parameter("rate_hz").value == params.target_command_rate
    finally:
        node.destroy_node()
        context.try_shutdown()


def test_driver_rules_in_process(robot_params):
    """The driver's rules on an in-process node, its publishes recorded: listed ids (one the state
    lacks gets zero), a state without target_yaw gives zeros, the e-stop zeroes, a new episode (the
    step went back) restarts the drivers' state."""
    import rclpy
    from rclpy.context import Context
    from rclpy.parameter import Parameter
    from std_msgs.msg import Bool

    from shepherd_sim.target_driver import TargetDriver, declare_driver_params

    params, params_file = robot_params
    context = Context()
    rclpy.init(context=context)
    overrides = [Parameter("params_file", value=str(params_file)), Parameter("targets", value=[9, 7, 4])]
    node = rclpy.create_node("target_driver", context=context, parameter_overrides=overrides)
    try:
        _, tracking, cfg = declare_driver_params(node)
        driver = TargetDriver(node, params, tracking, cfg)
        sent: list[tuple[int, float, float]] = []
        driver._send = lambda i, ns, vw: sent.append((i, float(vw[0]), float(vw[1])))
        driver.safety.settled = True
        driver.on_obstacles(conversions.obstacle_set_msg(1, np.zeros((0, 2)), np.zeros(0), params))

        def state(step: int, yaw=TARGET_YAW) -> bytes:
            arrays = conversions.SwarmArrays(
                step, 0, step, 0.0, np.arange(2), np.ones(2, bool), HERDERS, TARGETS, 0.0,
                herder_yaw=np.zeros(2), target_yaw=yaw, target_ids=IDS, target_active=ACTIVE,
            )  # fmt: skip
            return conversions.swarm_state_cdr(arrays)

        driver.on_state(state(5))
        driver.tick()
        want = expected_command(params, 1.0)  # metres_per_au 0: a.u. per lab second
        assert sent == [(9, 0.0, 0.0), (7, want[0, 0], want[0, 1]), (4, 0.0, 0.0)]
        assert driver.driver.commands == 1
        driver.on_state(state(2))  # the step went back: a new episode
        assert driver.driver.commands == 0
        sent.clear()
        driver.on_state(state(3, yaw=None))
        driver.tick()
        assert [s[1:] for s in sent] == [(0.0, 0.0)] * 3 and "yaw" in driver.warned
        sent.clear()
        driver.safety.on_estop(Bool(data=True))
        driver.on_state(state(4))
        driver.tick()
        assert [s[1:] for s in sent] == [(0.0, 0.0)] * 3 and driver.driver.commands == 0
    finally:
        node.destroy_node()
        context.try_shutdown()
