"""`ros2 run shepherd_sim robot_sim` over ROS: a test publisher drives one robot through cmd_vel and
reads its mocap poses (metres, capture stamps, latency), the base timeout stops it, a NaN command is
a fault (exit 1, one line), a bad parameter exits 2 with one line. Own ROS_DOMAIN_ID per test."""

from __future__ import annotations

import json
import signal
import subprocess
import time

import numpy as np
import pytest
import yaml

from ros_nodes_helpers import Listener, log_text, ros2_run, stop

pytestmark = pytest.mark.ros

SEED, SCALE, LATENCY_S, TIMEOUT_S, SPEED = 0, 0.3, 0.03, 0.4, 0.5


def _layout(path, params, obstacles: int = 0) -> str:
    from shepherd_sim.twin_scenario import episode_layout_dict

    path.write_text(yaml.safe_dump(episode_layout_dict(SEED, 1, 2, obstacles, params, SCALE, (1.0, 2.0))))
    return str(path)


def test_cmd_vel_moves_the_robot_and_the_base_timeout_stops_it(tmp_path, ros_env, domain_id, params):
    from geometry_msgs.msg import PoseStamped, TwistStamped
    from rclpy.qos import qos_profile_sensor_data

    from shepherd_sim.twin_scenario import sample_episode

    layout = _layout(tmp_path / "lab.yaml", params)
    summary = tmp_path / "sim.json"
    args = ["--ros-args"]
    for p in (
        f"layout_file:={layout}",
        f"seed:={SEED}",
        "herder_kinematics:=omni",
        "herder_v_max:=1.0",
        "herder_accel_max:=50.0",
        f"command_timeout_s:={TIMEOUT_S}",
        f"latency_s:={LATENCY_S}",
        "require_commands:=herders",
        f"summary_path:={summary}",
        f"trace_path:={tmp_path / 'trace.csv'}",
    ):
        args += ["-p", p]
    listener = Listener(domain_id, "robot_sim_test")
    poses: list = []  # (arrival ns, PoseStamped)
    listener.subscribe(
        "/herder_0/pose", PoseStamped, qos_profile_sensor_data, lambda m: poses.append((time.time_ns(), m))
    )
    pub = listener.node.create_publisher(TwistStamped, "/herder_0/cmd_vel", 10)
    proc = ros2_run("shepherd_sim", "robot_sim", args, ros_env, tmp_path / "sim.log")
    try:
        assert listener.spin_until(lambda: len(poses) >= 20, 60), log_text(tmp_path / "sim.log")
        start = np.array([poses[-1][1].pose.position.x, poses[-1][1].pose.position.y])
        truth = sample_episode(SEED, 1, 2, 0, params)[0].herders[0]
        np.testing.assert_allclose(start, np.array([1.0, 2.0]) + SCALE * truth, atol=1e-9)  # the evaluator's, in m
        assert poses[-1][1].header.frame_id == "mocap"
        age = [arrival - (m.header.stamp.sec * 10**9 + m.header.stamp.nanosec) for arrival, m in poses]
        assert np.median(age) >= LATENCY_S * 1e9  # published latency_s after the capture stamp
        t_end = time.monotonic() + 1.0
        while time.monotonic() < t_end:  # 1 s of commands at 20 Hz
            msg = TwistStamped()
            msg.twist.linear.x = SPEED
            pub.publish(msg)
            listener.spin_until(lambda: False, 0.05)
        listener.spin_until(lambda: False, TIMEOUT_S + 1.0)  # the base keeps going, then times out
        n = len(poses)
        listener.spin_until(lambda: False, 0.5)
        still = np.array([[m.pose.position.x, m.pose.position.y] for _, m in poses[n:]])
        assert len(still) > 10 and np.ptp(still, axis=0).max() < 1e-9  # stopped
        moved = still[-1] - start
        # 1 s of commands plus the timeout at 0.5 m/s (a loaded host stretches both a little)
        assert SPEED * (1.0 + TIMEOUT_S) * 0.8 < moved[0] < SPEED * (1.0 + TIMEOUT_S) * 1.6, moved
        assert abs(moved[1]) < 1e-9
        bad = TwistStamped()
        bad.twist.linear.x = float("nan")
        for _ in range(5):
            pub.publish(bad)
            listener.spin_until(lambda: False, 0.05)
        proc.send_signal(signal.SIGINT)
        rc = proc.wait(30)
    finally:
        listener.close()
        stop([proc])
    text = log_text(tmp_path / "sim.log")
    assert rc == 1, text
    errors = [line for line in text.splitlines() if line.startswith("robot_sim: error:")]
    assert len(errors) == 1 and "non-finite commands from herder 0" in errors[0], text
    assert "herder 0: no command for 0.4 s: base timeout, stopping" in text
    s = json.loads(summary.read_text())
    assert s["timeouts"]["herder 0"] == 1 and s["commands"]["herder 0"] >= 10
    assert s["nonfinite_commands"]["herder 0"] == 5 and s["contacts"] == 0
    assert s["path_m"]["target 0"] == 0.0  # targets never commanded: they stand
    header = (tmp_path / "trace.csv").read_text().splitlines()[0].split(",")
    assert header == ["t_s"] + [f"{n}_{c}" for c in ("speed", "cmd") for n in ("herder_0", "target_0", "target_1")]
    trace = np.loadtxt(tmp_path / "trace.csv", delimiter=",", skiprows=1)
    assert np.all(np.diff(trace[:, 0]) > 0)  # one row per capture, steady clock
    assert trace[:, 1].max() == pytest.approx(SPEED) and trace[-1, 1] == 0.0  # driven, then stopped
    assert trace[:, 4].max() == pytest.approx(SPEED)  # its newest command


def test_bad_parameters_exit_2_with_one_line(tmp_path, ros_env, params):
    layout = _layout(tmp_path / "lab.yaml", params, obstacles=1)
    for extra, text in (
        ([], "parameter 'layout_file' is required"),
        (
            [f"layout_file:={layout}", "herder_kinematics:=tank"],
            "parameter 'herder_kinematics' must be one of omni, unicycle",
        ),
        ([f"layout_file:={layout}", "herder_v_max:=-1.0"], "herder_v_max must be a positive number"),
        ([f"layout_file:={layout}", "seed:=7"], "not those of seed 7"),
    ):
        cmd = ["ros2", "run", "shepherd_sim", "robot_sim", "--ros-args"] + sum((["-p", p] for p in extra), [])
        res = subprocess.run(cmd, env=ros_env, capture_output=True, text=True, timeout=60)
        assert res.returncode == 2, res.stdout + res.stderr
        lines = [line for line in res.stderr.splitlines() if line.startswith("robot_sim: error:")]
        assert len(lines) == 1 and text in lines[0], res.stderr
        assert "Traceback" not in res.stderr
