"""The safety stops over ROS, as real processes on an isolated domain.

- The e-stop (`ros2 run shepherd_sim estop serve|on|off|status`): ``on`` -> a running herder answers
  zero from its first zero on; a herder started during the stop (after the requesting process
  exited, with ``require_estop``) never moves; ``status`` prints the latched state; ``off`` -> both
  move again. A herder with ``require_estop`` stays stopped until an owner says off.
- The watchdog: states stop -> the herder publishes zeros at 10 Hz within state_timeout_s (+ slack),
  logs it once, and answers again when states come back.
- The pose bridge's clock-skew warning: poses stamped 2 s in the past or the future give one warning
  naming the offset and exit 1 with one line at SIGINT; ``stamp_source:=arrival`` runs on arrival time.

The states come from this test (:class:`FakeWorld`: one sampled episode, the same state again at
20 Hz), so the herders' commands are the same nonzero vortex command until the e-stop or the watchdog
zeroes them. Times are measured and printed; the asserts are on behaviour, with generous bounds.
"""

from __future__ import annotations

import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from ros_nodes_helpers import Listener, log_text, ros2_run, stop
from shepherd_sim import conversions, topics

pytestmark = pytest.mark.ros

TESTS = Path(__file__).resolve().parent
N = 2


class FakeWorld:
    """Publishes one episode's obstacles (latched) and its first state again and again on ``listener``'s node."""

    def __init__(self, listener: Listener, num_herders: int = N) -> None:
        from shepherd_msgs.msg import ObstacleSet, SwarmState

        from shepherd_core.params import load_params
        from shepherd_core.sim import BatchSim

        self.params = load_params()
        self.sim = BatchSim.sample(self.params, num_herders, 10, 1, [3])
        node = listener.node
        self.pub_state = node.create_publisher(SwarmState, topics.STATE, topics.stream_qos())
        self.pub_obstacles = node.create_publisher(ObstacleSet, topics.OBSTACLES, topics.latched_qos())
        c, y = self.sim.obstacles.centers[0], self.sim.obstacles.yaw[0]
        self.pub_obstacles.publish(conversions.obstacle_set_msg(0, c, y, self.params))
        self.step = 0
        self.running = True
        node.create_timer(0.05, self.tick)

    def tick(self) -> None:
        if not self.running:
            return
        n = self.sim.herders.shape[1]
        state = conversions.SwarmArrays(
            self.step * 10_000_000,
            0,
            self.step,
            self.step * self.params.dt,
            np.arange(n),
            np.ones(n, bool),
            self.sim.herders[0],
            self.sim.targets[0],
            0.0,
            herder_yaw=self.sim.yaw[0],
        )
        self.pub_state.publish(conversions.swarm_state_cdr(state))
        self.step += 1


class Commands:
    """Every TwistStamped on herder ``i``'s cmd_vel, with its arrival time (monotonic s)."""

    def __init__(self, listener: Listener, i: int) -> None:
        from geometry_msgs.msg import TwistStamped

        self.got: list[tuple[float, bool]] = []  # (arrival, nonzero)

        def on_msg(msg) -> None:
            self.got.append((time.monotonic(), bool(msg.twist.linear.x or msg.twist.linear.y or msg.twist.angular.z)))

        listener.node.create_subscription(TwistStamped, topics.herder_cmd_topic(i), on_msg, topics.stream_qos())

    def since(self, t: float) -> list[bool]:
        return [nonzero for arrival, nonzero in self.got if arrival >= t]

    def first_zero_after(self, t: float) -> float | None:
        return next((arrival for arrival, nonzero in self.got if arrival >= t and not nonzero), None)


def herder(i: int, env: dict, log: Path, *params: str) -> subprocess.Popen:
    args = ["--id", str(i), "--controller", "vortex", "--ros-args", "-p", "world_timeout_s:=30.0"]
    for p in params:
        args += ["-p", p]
    return ros2_run("shepherd_herder", "herder", args, env, log)


def estop(env: dict, *args: str, listener: Listener | None = None, timeout: float = 60) -> subprocess.CompletedProcess:
    """`ros2 run shepherd_sim estop ARGS`; with ``listener``, spun meanwhile (its FakeWorld keeps publishing)."""
    cmd = ["ros2", "run", "shepherd_sim", "estop", *args]
    if listener is None:
        return subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout)
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    listener.spin_until(lambda: proc.poll() is not None, timeout)
    out, err = proc.communicate(timeout=10)
    return subprocess.CompletedProcess(cmd, proc.returncode, out, err)


def test_estop_holds_stops_running_and_late_herders_and_releases(tmp_path, domain_id, ros_env):
    listener = Listener(domain_id)
    world = FakeWorld(listener)
    cmds = [Commands(listener, i) for i in range(N)]
    procs = [ros2_run("shepherd_sim", "estop", ["serve", "--state", "off"], ros_env, tmp_path / "serve.log")]
    try:
        res = estop(ros_env, "status", "--timeout", "30")
        assert (res.returncode, res.stdout.strip()) == (0, "off"), res.stderr
        procs.append(herder(0, ros_env, tmp_path / "h0.log"))
        assert listener.spin_until(lambda: sum(cmds[0].since(0)) >= 5, 90), log_text(tmp_path / "h0.log")

        requested = time.monotonic()
        res = estop(ros_env, "on", "--timeout", "30", listener=listener)  # returns once the latched state is on
        acked = time.monotonic()
        assert (res.returncode, res.stdout.strip()) == (0, "on"), res.stderr
        assert listener.spin_until(lambda: cmds[0].first_zero_after(acked) is not None, 20)
        stopped = cmds[0].first_zero_after(acked)
        began = cmds[0].first_zero_after(requested)
        print(
            f"e-stop: the running herder's first zero {1e3 * (began - requested):.0f} ms after `estop on` started "
            f"(the command took {1e3 * (acked - requested):.0f} ms); {1e3 * (stopped - acked):.0f} ms after it returned"
        )
        listener.spin_until(lambda: False, 1.5)
        after = cmds[0].since(stopped)
        assert len(after) >= 10 and not any(after), f"{sum(after)} of {len(after)} commands nonzero after the stop"
        assert "e-stop on: every command is zero" in log_text(tmp_path / "h0.log")

        # The requester has exited; the stop holds for a herder that starts now (require_estop, the robots'
        # default: stopped until the owner's latched state says off, whichever DDS discovers first).
        late_start = time.monotonic()
        procs.append(herder(1, ros_env, tmp_path / "h1.log", "require_estop:=true"))
        saw_stop = lambda: "e-stop on: every command is zero" in log_text(tmp_path / "h1.log")  # noqa: E731
        assert listener.spin_until(lambda: len(cmds[1].since(late_start)) >= 30 and saw_stop(), 90), log_text(
            tmp_path / "h1.log"
        )
        listener.spin_until(lambda: False, 1.0)  # answers after it read the latched state too
        late = cmds[1].since(late_start)
        assert not any(late), f"the late herder sent {sum(late)} nonzero commands of {len(late)} during the stop"
        assert "no state for" not in log_text(tmp_path / "h0.log")  # the zeros were the e-stop's
        res = estop(ros_env, "status", listener=listener)
        assert (res.returncode, res.stdout.strip()) == (1, "on"), res.stderr

        res = estop(ros_env, "off", "--timeout", "30", listener=listener)
        released = time.monotonic()
        assert (res.returncode, res.stdout.strip()) == (0, "off"), res.stderr
        assert listener.spin_until(lambda: all(sum(c.since(released)) >= 5 for c in cmds), 30), "no motion after off"
        assert world.step > 0
    finally:
        stop(procs)
        listener.close()
    assert "e-stop off (commands go out)" in log_text(tmp_path / "serve.log")


def test_estop_console_stops_at_once(tmp_path, domain_id, ros_env):
    """`estop serve --stdin`: Enter in the owner's terminal stops a running herder (no process start), off releases."""
    listener = Listener(domain_id)
    FakeWorld(listener, 1)
    cmds = Commands(listener, 0)
    with open(tmp_path / "serve.log", "wb") as log:
        owner = subprocess.Popen(
            ["ros2", "run", "shepherd_sim", "estop", "serve", "--state", "off", "--stdin"],
            env=ros_env,
            stdin=subprocess.PIPE,
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
    procs = [owner, herder(0, ros_env, tmp_path / "h0.log")]
    try:
        assert listener.spin_until(lambda: sum(cmds.since(0)) >= 5, 90), log_text(tmp_path / "h0.log")
        assert listener.spin_until(lambda: "e-stop console" in log_text(tmp_path / "serve.log"), 30)
        pressed = time.monotonic()
        owner.stdin.write(b"\n")
        owner.stdin.flush()
        assert listener.spin_until(lambda: cmds.first_zero_after(pressed) is not None, 20)
        stopped = cmds.first_zero_after(pressed)
        print(f"e-stop console: the running herder's first zero {1e3 * (stopped - pressed):.0f} ms after Enter")
        listener.spin_until(lambda: False, 1.0)
        after = cmds.since(stopped)
        assert len(after) >= 10 and not any(after), f"{sum(after)} of {len(after)} nonzero after the stop"
        owner.stdin.write(b"off\n")
        owner.stdin.flush()
        released = time.monotonic()
        assert listener.spin_until(lambda: sum(cmds.since(released)) >= 5, 30), "no motion after off"
    finally:
        stop(procs)
        listener.close()


def test_require_estop_waits_for_an_owner_and_estop_without_owner_fails(tmp_path, domain_id, ros_env):
    res = estop(ros_env, "on", "--timeout", "1")
    assert res.returncode == 2 and "no e-stop owner confirmed the request within 1 s" in res.stderr, res.stderr
    assert "Traceback" not in res.stderr
    listener = Listener(domain_id)
    FakeWorld(listener, 1)
    cmds = Commands(listener, 0)
    procs = [herder(0, ros_env, tmp_path / "h0.log", "require_estop:=true")]
    try:
        assert listener.spin_until(lambda: len(cmds.since(0)) >= 20, 90), log_text(tmp_path / "h0.log")
        assert not any(cmds.since(0)), "a herder with require_estop moved without an e-stop owner"
        procs.append(ros2_run("shepherd_sim", "estop", ["serve"], ros_env, tmp_path / "serve.log"))  # starts on
        res = estop(ros_env, "off", "--timeout", "30", listener=listener)
        assert res.returncode == 0, res.stderr
        released = time.monotonic()
        assert listener.spin_until(lambda: sum(cmds.since(released)) >= 5, 30), log_text(tmp_path / "h0.log")
    finally:
        stop(procs)
        listener.close()


def test_watchdog_publishes_zero_while_states_stop_and_resumes(tmp_path, domain_id, ros_env):
    listener = Listener(domain_id)
    world = FakeWorld(listener, 1)
    cmds = Commands(listener, 0)
    procs = [herder(0, ros_env, tmp_path / "h0.log", "state_timeout_s:=0.5")]
    try:
        assert listener.spin_until(lambda: sum(cmds.since(0)) >= 5, 90), log_text(tmp_path / "h0.log")
        world.running = False
        silent = time.monotonic()
        listener.spin_until(lambda: False, 3.0)
        first = cmds.first_zero_after(silent)
        assert first is not None, "no zero command after the states stopped"
        print(f"watchdog: first zero {1e3 * (first - silent):.0f} ms after the last state (state_timeout_s 0.5)")
        # within state_timeout_s + 1 s of slack every command is zero, about 10 a second
        late = [nonzero for arrival, nonzero in cmds.got if silent + 1.5 <= arrival <= silent + 3.0]
        assert len(late) >= 5 and not any(late), late
        world.running = True
        back = time.monotonic()
        assert listener.spin_until(lambda: sum(cmds.since(back)) >= 5, 30), "no answer after the states came back"
    finally:
        stop(procs)
        listener.close()
    text = log_text(tmp_path / "h0.log")
    assert text.count("no state for") == 1 and "publishing zero commands at 10 Hz" in text, text
    assert "states again after" in text


def _skewed_poses(listener: Listener, layout_file: Path, offset_s: float) -> None:
    """Publish every agent's PoseStamped of ``layout_file`` at 20 Hz, stamped ``offset_s`` off the clock."""
    from geometry_msgs.msg import PoseStamped

    from shepherd_core.params import load_params
    from shepherd_sim.lab_layout import load_lab_layout
    from shepherd_sim.pose_bridge import pose_qos
    from shepherd_sim.pose_messages import pose_stamped_cdr

    layout = load_lab_layout(str(layout_file), load_params())
    pubs = [
        listener.node.create_publisher(PoseStamped, f"/{kind}_{i}/pose", pose_qos())
        for kind, ids in (("herder", layout.herder_ids), ("target", layout.target_ids))
        for i in ids
    ]

    def tick() -> None:
        ns = time.time_ns() + round(offset_s * 1e9)
        for k, pub in enumerate(pubs):
            pub.publish(pose_stamped_cdr(ns, layout.frame, 1.4 + 0.01 * k, 1.0, 0.0))

    listener.node.create_timer(0.05, tick)


@pytest.mark.parametrize("offset_s, source", [(-2.0, "header"), (2.0, "header"), (-2.0, "arrival")])
def test_pose_bridge_clock_skew(tmp_path, domain_id, ros_env, offset_s, source):
    from shepherd_msgs.msg import SwarmState

    layout = TESTS.parent / "config" / "lab_example.yaml"
    listener = Listener(domain_id)
    listener.subscribe(topics.STATE, SwarmState, topics.stream_qos())
    _skewed_poses(listener, layout, offset_s)
    args = ["--ros-args", "-p", f"layout_file:={layout}", "-p", "rate_hz:=20.0", "-p", f"stamp_source:={source}"]
    bridge = ros2_run("shepherd_sim", "pose_bridge", args, ros_env, tmp_path / "bridge.log")
    states = listener.messages[topics.STATE]
    try:
        assert listener.spin_until(lambda: len(states) >= 40, 90), log_text(tmp_path / "bridge.log")
    finally:
        bridge.send_signal(signal.SIGINT)
        try:
            bridge.wait(30)
        finally:
            stop([bridge])
            listener.close()
    text = log_text(tmp_path / "bridge.log")
    active = np.array([m.herder_active for m in states[-10:]])
    if source == "arrival":
        assert "clock skew" not in text and active.all() and bridge.returncode == 0, text
        return
    warnings = [line for line in text.splitlines() if "clock skew: poses arrive" in line]
    assert len(warnings) == 1, text
    measured = float(warnings[0].split("poses arrive ")[1].split(" s")[0])
    assert measured == pytest.approx(-offset_s, abs=0.2), warnings[0]
    # in the past: every pose arrives stale; in the future: stamps count as the arrival time
    assert (not active.any()) if offset_s < 0 else active.all(), text
    errors = [line for line in text.splitlines() if line.startswith("pose_bridge: error:")]
    assert bridge.returncode == 1 and len(errors) == 1 and "clock skew" in errors[0], text
    assert "Traceback" not in text
