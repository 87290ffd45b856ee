"""The pose bridge over ROS: a realtime world (state remapped to /truth/state) -> simulated motion capture
(tests/mocap_sim.py: metres, noise, 20 ms latency, 1% dropped poses, one herder and one target that stop)
-> `ros2 run shepherd_sim pose_bridge` -> unchanged herder nodes -> the world's cmd_vel: one closed loop
(3 herders, 5 targets, 1 obstacle, 600 steps) shared by the noise, latency, drop, stale and loop tests;
then the bridge's one-line errors. Own ROS_DOMAIN_ID per module run and per test."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from ros_nodes_helpers import Listener, log_text, ros2_run, stop
from shepherd_sim import conversions, topics

pytestmark = pytest.mark.ros

TESTS = Path(__file__).resolve().parent
N, M, C, SEED, STEPS = 3, 5, 1, 0, 600
NOISE_M, LATENCY_S, DROP, STALE_S, STOP_AFTER_S = 0.005, 0.02, 0.01, 0.3, 3.0
STOPPED_HERDER, STOPPED_TARGET = 2, 4
WRONG_FRAME_POSES = 3


@dataclass
class Loop:
    """What the closed-loop run left: logs, summaries, and the messages the listener recorded with
    their arrival times (ns of the system clock)."""

    dir: Path
    layout: object
    world_rc: int | None
    states: list = field(default_factory=list)  # (arrival ns, SwarmArrays) of /swarm/state
    truth: list = field(default_factory=list)  # (arrival ns, SwarmArrays) of /truth/state
    poses: dict = field(default_factory=dict)  # topic -> [(arrival ns, PoseStamped)]
    obstacles: list = field(default_factory=list)
    truth_obstacles: list = field(default_factory=list)

    def json(self, name: str) -> dict:
        return json.loads((self.dir / name).read_text())

    def log(self, name: str) -> str:
        return log_text(self.dir / name)


def _env(domain: int) -> dict:
    import os

    from conftest import DDS_ENV

    env = dict(os.environ)
    env.update(DDS_ENV)
    env.pop("ROS_LOCALHOST_ONLY", None)
    env["ROS_DOMAIN_ID"] = str(domain)
    env["PYTHONUNBUFFERED"] = "1"
    return env


def _params(*pairs: str) -> list[str]:
    return sum((["-p", p] for p in pairs), [])


def _wait_for_logs(paths: list[Path], text: str, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if all(p.exists() and text in p.read_text(errors="replace") for p in paths):
            return True
        time.sleep(0.2)
    return False


@pytest.fixture(scope="module")
def loop(tmp_path_factory) -> Loop:
    from domain_coordinator import domain_id as reserve_domain_id
    from geometry_msgs.msg import PoseStamped
    from rclpy.qos import qos_profile_sensor_data
    from shepherd_msgs.msg import ObstacleSet, SwarmState

    from mocap_sim import write_world_layout
    from shepherd_core.params import load_params
    from shepherd_sim.lab_layout import load_lab_layout

    out = tmp_path_factory.mktemp("pose_bridge")
    lab = write_world_layout(out / "lab.yaml", N, M, C, SEED)
    layout = load_lab_layout(lab, load_params())
    with reserve_domain_id() as domain:
        env = _env(domain)
        procs = []
        listener = Listener(domain, "pose_bridge_test")
        result = Loop(out, layout, None)

        def record(into: list):
            return lambda msg: into.append((time.time_ns(), conversions.swarm_arrays(msg)))

        listener.subscribe(topics.STATE, SwarmState, topics.stream_qos(), record(result.states))
        listener.subscribe("/truth/state", SwarmState, topics.stream_qos(), record(result.truth))
        listener.subscribe(topics.OBSTACLES, ObstacleSet, topics.latched_qos(), result.obstacles.append)
        listener.subscribe("/truth/obstacles", ObstacleSet, topics.latched_qos(), result.truth_obstacles.append)
        for topic in ("/target_0/pose",):  # the pose latency as a reader sees it
            poses = result.poses.setdefault(topic, [])
            listener.subscribe(
                topic, PoseStamped, qos_profile_sensor_data, lambda m, p=poses: p.append((time.time_ns(), m))
            )
        wrong = listener.node.create_publisher(PoseStamped, "/target_0/pose", qos_profile_sensor_data)
        try:
            procs.append(
                ros2_run(
                    "shepherd_sim",
                    "pose_bridge",
                    [
                        "--ros-args",
                        *_params(
                            f"layout_file:={lab}",
                            f"stale_after_s:={STALE_S}",
                            "log_every_s:=1.0",
                            f"summary_path:={out / 'bridge.json'}",
                        ),
                    ],
                    env,
                    out / "bridge.log",
                )
            )
            with open(out / "mocap.log", "wb") as f:
                procs.append(
                    subprocess.Popen(
                        [sys.executable, str(TESTS / "mocap_sim.py"), "--ros-args"]
                        + _params(
                            f"layout_file:={lab}",
                            f"noise_m:={NOISE_M}",
                            f"latency_s:={LATENCY_S}",
                            f"drop_rate:={DROP}",
                            "seed:=1",
                            f"stop_after_s:={STOP_AFTER_S}",
                            f"stop_herders:=[{STOPPED_HERDER}]",
                            f"stop_targets:=[{STOPPED_TARGET}]",
                            f"summary_path:={out / 'mocap.json'}",
                            "record_poses:=true",
                        ),
                        env=env,
                        stdout=f,
                        stderr=subprocess.STDOUT,
                        stdin=subprocess.DEVNULL,
                        start_new_session=True,
                    )
                )
            # Unchanged herders: the learned policy (herder 0) and the vortex heuristic, reading the freshest state.
            for i in range(N):
                controller = [] if i == 0 else ["--controller", "vortex"]
                args = ["--id", str(i), *controller, "--ros-args", "-p", "realtime:=true"]
                procs.append(ros2_run("shepherd_herder", "herder", args, env, out / f"herder_{i}.log"))
            herder_logs = [out / f"herder_{i}.log" for i in range(N)]
            assert _wait_for_logs(herder_logs, "] [herder_", 120), "\n".join(log_text(p) for p in herder_logs)
            # The world's herder check counts readers of its (remapped) state topic, which the herders do not
            # read: it starts after startup_timeout_s, with every herder found by its cmd_vel publisher.
            world = ros2_run(
                "shepherd_sim",
                "world",
                [
                    "--ros-args",
                    "-r",
                    "/swarm/state:=/truth/state",
                    "-r",
                    "/swarm/obstacles:=/truth/obstacles",
                    *_params(
                        "mode:=realtime",
                        f"num_herders:={N}",
                        f"num_targets:={M}",
                        f"num_obstacles:={C}",
                        f"seed:={SEED}",
                        f"max_steps:={STEPS}",
                        "startup_timeout_s:=6.0",  # 3 s: one CI run saw the policy herder answer at 3.05 s
                        f"metrics_path:={out / 'metrics.jsonl'}",
                    ),
                ],
                env,
                out / "world.log",
            )
            procs.append(world)
            assert listener.spin_until(lambda: len(result.states) >= 100, 60), log_text(out / "bridge.log")
            for k in range(WRONG_FRAME_POSES):  # a pose in another frame: rejected and counted
                msg = PoseStamped()
                msg.header.frame_id = "odom"
                msg.header.stamp = conversions.ns_to_stamp(time.time_ns())
                msg.pose.position.x = 100.0 + k
                wrong.publish(msg)
                listener.spin_until(lambda: False, 0.05)
            listener.spin_until(lambda: world.poll() is not None, 120)
            listener.spin_until(lambda: False, 1.0)  # the bridge's states after the world stopped (all stale)
            result.world_rc = world.poll()
        finally:
            listener.close()
            stop(procs)
    return result


def test_loop_closes_herders_move_and_chi_is_reported(loop):
    from shepherd_core.metrics import chi

    assert loop.world_rc == 0, loop.log("world.log")
    record = json.loads((loop.dir / "metrics.jsonl").read_text().splitlines()[-1])
    assert record["steps"] == STEPS and record["never_joined"] == []
    assert record["mean_path_length"] > 5.0, record  # the world integrated the herders' commands
    first, last = loop.truth[0][1], loop.truth[-1][1]
    assert (np.linalg.norm(last.herders - first.herders, axis=1) > 1.0).all()
    # The bridge's states: what herders expect from a world (ids, step 0 obstacles with the same stamp) ...
    states = [s for _, s in loop.states]
    assert states[0].step == 0 and states[0].herder_ids.tolist() == list(range(N))
    assert [s.step for s in states] == list(range(len(states)))
    stamps = np.array([s.stamp_ns for s in states])
    assert (np.diff(stamps) > 0).all()
    assert conversions.stamp_to_ns(loop.obstacles[0].header.stamp) == stamps[0]
    centers, yaw = conversions.obstacle_arrays(loop.obstacles[0])
    true_centers, true_yaw = conversions.obstacle_arrays(loop.truth_obstacles[0])
    np.testing.assert_allclose(centers, true_centers, atol=1e-9)
    np.testing.assert_allclose(yaw, true_yaw)
    # ... chi of the core, for the record, in every state and in the summary
    for s in states[::25]:
        assert s.chi == chi(s.targets[None], 5.0)[0]
    summary = loop.json("bridge.json")
    assert 0.0 <= summary["chi"] <= 1.0 and summary["states"] >= len(states)
    assert "chi=" in loop.log("bridge.log")


def test_noise_positions_within_a_few_sigma_of_the_truth(loop):
    """Each target position the bridge published is one pose the mocap sent, converted to a.u.; paired through
    the pose's stamp with the true state it was captured from, it differs from the truth by the noise alone."""
    sigma = NOISE_M / loop.layout.scale  # a.u.
    mocap = loop.json("mocap.json")
    step_of = {stamp: step for stamp, step in mocap["captures"]}
    truth = {s.step: s for _, s in loop.truth}
    residuals, unmatched = [], 0
    for j in range(M):
        sent = mocap["poses"]["target"][j]  # [stamp ns (int: float64 would round it), x m, y m] per pose
        xy_au = loop.layout.to_au(np.array([[x, y] for _, x, y in sent]))
        stamp_of = {tuple(np.round(xy, 9)): t for xy, (t, _, _) in zip(xy_au, sent)}
        seen = set()
        for _, s in loop.states:
            key = tuple(np.round(s.targets[j], 9))
            if key not in stamp_of:
                unmatched += 1
            elif key not in seen:  # each pose once (a pose lasts several states)
                seen.add(key)
                residuals.append(s.targets[j] - truth[step_of[stamp_of[key]]].targets[j])
    assert unmatched == 0
    res = np.array(residuals)
    assert len(res) > 0.8 * M * STEPS * (1 - DROP) * 0.5, len(res)  # (the stopped target: half the run)
    assert np.abs(res.mean(axis=0)).max() < 0.1 * sigma, res.mean(axis=0) / sigma
    assert 0.9 * sigma < res.std() < 1.1 * sigma, res.std() / sigma
    assert np.abs(res).max() < 5.5 * sigma, np.abs(res).max() / sigma


def test_latency_pose_age_and_stamps(loop):
    age = loop.json("bridge.json")["pose_age_ms"]
    assert 1e3 * LATENCY_S <= age["p50"] < 1e3 * LATENCY_S + 200, age  # (28 ms measured on a quiet host)
    for arrival, pose in loop.poses["/target_0/pose"][:200]:
        if pose.header.frame_id == "mocap":
            assert arrival - conversions.stamp_to_ns(pose.header.stamp) >= LATENCY_S * 1e9
    # states are stamped with the bridge's clock when it publishes, and arrive after it
    lag = np.array([t - s.stamp_ns for t, s in loop.states])
    assert (lag >= 0).all() and np.median(lag) < 300e6


def test_dropped_poses_are_counted_and_break_nothing(loop):
    mocap, bridge = loop.json("mocap.json"), loop.json("bridge.json")
    published = np.array(mocap["herders_published"] + mocap["targets_published"])
    dropped = np.array(mocap["herders_dropped"] + mocap["targets_dropped"])
    total = published + dropped
    assert 0.3 * DROP * total.sum() < dropped.sum() < 2.0 * DROP * total.sum(), (dropped, total)
    received = np.array(list(bridge["herders"]["received"].values()) + list(bridge["targets"]["received"].values()))
    # beyond the deliberate drops, best effort loses only what a starved reader's 5-deep queue overflows:
    # about 1% on a quiet 2-core host, 5.4% on a loaded CI one; a bridge that lost whole topics would fail
    assert (received <= published).all() and (received >= 0.8 * published).all(), (received, published)
    # while the world ran, the herders with poses never went stale (drops of 1% are far below 0.3 s)
    live = [s for t, s in loop.states if t < loop.truth[-1][0] and s.step > 50]
    assert all(s.herder_active[:STOPPED_HERDER].all() for s in live)
    assert bridge["targets"]["rejected_frame"] == {"0": WRONG_FRAME_POSES, **{str(j): 0 for j in range(1, M)}}
    assert loop.log("bridge.log").count("pose in frame 'odom', expected 'mocap'") == 1


def test_stale_herder_inactive_and_stale_target_keeps_its_last_position(loop):
    sent = loop.json("mocap.json")["poses"]
    last_herder_pose = int(sent["herder"][STOPPED_HERDER][-1][0])
    states = [s for _, s in loop.states]
    before = [s for s in states if s.stamp_ns <= last_herder_pose + STALE_S * 1e9]
    after = [s for s in states if s.stamp_ns > last_herder_pose + STALE_S * 1e9]
    assert before[-1].herder_active[STOPPED_HERDER] and after
    assert not any(s.herder_active[STOPPED_HERDER] for s in after)
    went_inactive = after[0].stamp_ns - last_herder_pose
    # the first state past stale_after_s (one 10 ms period on a quiet host; a loaded one delays the timer)
    assert STALE_S * 1e9 < went_inactive < STALE_S * 1e9 + 150e6, went_inactive
    # the target whose poses stopped keeps its last known position (and still counts in chi)
    stamp, x, y = sent["target"][STOPPED_TARGET][-1]
    last_au = loop.layout.to_au([x, y])
    frozen = [s.targets[STOPPED_TARGET] for s in states if s.stamp_ns > stamp + 0.2e9]
    assert len(frozen) > 50
    np.testing.assert_allclose(np.array(frozen), np.broadcast_to(last_au, (len(frozen), 2)), atol=1e-12)
    # ... and is target_active false (its driver commands zero); every state carries the layout's
    # target ids and the poses' headings
    assert not any(s.target_active[STOPPED_TARGET] for s in states if s.stamp_ns > stamp + (STALE_S + 0.15) * 1e9)
    # (from step 50 on, as for the herders: on a starved host the simulated capture's first poses can pause
    # for more than stale_after_s, and the bridge rightly marks everyone stale until they resume)
    assert all(s.target_active[STOPPED_TARGET] for s in states if s.stamp_ns < stamp and s.step > 50)
    assert all(np.array_equal(s.ids_of_targets(), loop.layout.target_ids) for s in states)
    assert all(s.target_yaw is not None and s.target_yaw.shape == (M,) for s in states)
    bridge = loop.json("bridge.json")
    assert bridge["herders"]["stale_events"][str(STOPPED_HERDER)] >= 1
    assert f"herder {STOPPED_HERDER}: no pose for {STALE_S:g} s: stale, herder_active false" in loop.log("bridge.log")


# --- errors: one line, exit 2 ---------------------------------------------------------------


def _bridge(env: dict, *params: str, timeout: float = 60) -> subprocess.CompletedProcess:
    args = ["ros2", "run", "shepherd_sim", "pose_bridge", "--ros-args", *_params(*params)]
    return subprocess.run(args, env=env, capture_output=True, text=True, timeout=timeout)


def _one_line_error(res: subprocess.CompletedProcess, text: str) -> None:
    assert res.returncode == 2, res.stdout + res.stderr
    lines = [line for line in res.stderr.splitlines() if line.startswith("pose_bridge: error:")]
    assert len(lines) == 1 and text in lines[0], res.stderr
    assert "Traceback" not in res.stderr


def test_bad_lab_layout_and_parameters_exit_2_with_one_line(tmp_path, ros_env):
    bad = tmp_path / "bad.yaml"
    bad.write_text((TESTS.parent / "config" / "lab_example.yaml").read_text() + "\ncolour: red\n")
    _one_line_error(_bridge(ros_env, f"layout_file:={bad}"), f"{bad}: unknown key 'colour'")
    _one_line_error(_bridge(ros_env), "parameter 'layout_file' is required")
    _one_line_error(
        _bridge(ros_env, f"layout_file:={bad}", "pose_type:=twist"),
        "parameter 'pose_type' must be one of pose, odometry",
    )


def test_targets_never_seen_exit_2_naming_them(ros_env):
    example = TESTS.parent / "config" / "lab_example.yaml"
    res = _bridge(ros_env, f"layout_file:={example}", "startup_timeout_s:=1.5")
    _one_line_error(res, "no pose within 1.5 s from 5 of 5 targets [0, 1, 2, 3, 4] on /target_{id}/pose")


def test_pose_cdr_equals_rclpy_serialization():
    from geometry_msgs.msg import PoseStamped
    from rclpy.serialization import deserialize_message, serialize_message

    from shepherd_sim.pose_messages import pose_stamped_cdr, pose_stamped_of_cdr, quaternion_of_yaw

    msg = PoseStamped()
    msg.header.stamp = conversions.ns_to_stamp(1_797_000_000_123_456_789)
    msg.header.frame_id = "mocap"
    msg.pose.position.x, msg.pose.position.y = 1.25, -0.75
    q = quaternion_of_yaw(2.5)
    msg.pose.orientation.x, msg.pose.orientation.y, msg.pose.orientation.z, msg.pose.orientation.w = q
    data = pose_stamped_cdr(1_797_000_000_123_456_789, "mocap", 1.25, -0.75, 2.5)
    assert deserialize_message(data, PoseStamped) == msg  # (bytes may differ in the padding, which rclpy leaves unset)
    assert len(data) == len(serialize_message(msg))
    pose = pose_stamped_of_cdr(serialize_message(msg))
    assert (pose.stamp_ns, pose.frame_id, pose.x, pose.y) == (1_797_000_000_123_456_789, "mocap", 1.25, -0.75)
    assert math.isclose(pose.yaw, 2.5)


def test_parameters_are_read_only_with_defaults_from_the_physics():
    import rclpy
    from rclpy.context import Context
    from rclpy.parameter import Parameter
    from rclpy.qos import ReliabilityPolicy

    from shepherd_sim.pose_bridge import BridgeConfig, declare_bridge_params, pose_qos

    context = Context()
    rclpy.init(context=context)
    example = str(TESTS.parent / "config" / "lab_example.yaml")
    node = rclpy.create_node(
        "pose_bridge", context=context, parameter_overrides=[Parameter("layout_file", value=example)]
    )
    try:
        params, layout, cfg = declare_bridge_params(node)
        assert cfg.rate_hz == 1.0 / params.dt and cfg.pose_type == "pose" and layout.frame == "mocap"
        for name in [f.name for f in dataclasses.fields(BridgeConfig)]:
            assert node.describe_parameter(name).read_only, name
        result = node.set_parameters([Parameter("stale_after_s", Parameter.Type.DOUBLE, 1.0)])[0]
        assert not result.successful and node.get_parameter("stale_after_s").value == 0.3
    finally:
        node.destroy_node()
        context.try_shutdown()
    assert pose_qos().reliability == ReliabilityPolicy.BEST_EFFORT and pose_qos().depth == 5


def test_odometry_cdr_equals_rclpy_serialization():
    odometry = pytest.importorskip("nav_msgs.msg", reason="nav_msgs (ros-jazzy-nav-msgs) is not installed").Odometry
    from rclpy.serialization import deserialize_message, serialize_message

    from shepherd_sim.pose_messages import odometry_cdr, odometry_of_cdr, quaternion_of_yaw

    msg = odometry()
    msg.header.stamp, msg.header.frame_id, msg.child_frame_id = conversions.ns_to_stamp(5_000_000_123), "odom", "base"
    msg.pose.pose.position.x, msg.pose.pose.position.y = 0.5, -0.25
    o = msg.pose.pose.orientation
    o.x, o.y, o.z, o.w = quaternion_of_yaw(1.0)
    assert odometry_of_cdr(serialize_message(msg)) == pytest.approx((5_000_000_123, "odom", 0.5, -0.25, 1.0))
    assert deserialize_message(odometry_cdr(5_000_000_123, "odom", "base", 0.5, -0.25, 1.0), odometry) == msg
