"""Realtime mode over ROS: QoS chosen for freshness, stale/unanswered commands counted, and the
herders' test-only command faults (world and herder processes, vortex herders, own domain)."""

import json
import subprocess

import pytest

from ros_nodes_helpers import Listener, log_text, ros2_run, stop
from shepherd_sim import topics

pytestmark = pytest.mark.ros

STEPS = 200


def herder(i, env, log, *params):
    args = [
        "--id",
        str(i),
        "--controller",
        "vortex",
        "--ros-args",
        "-p",
        "realtime:=true",
        *sum((["-p", p] for p in params), []),
    ]
    return ros2_run("shepherd_herder", "herder", args, env, log)


def test_realtime_qos_counts_and_dropped_commands(tmp_path, domain_id, ros_env):
    from rclpy.qos import ReliabilityPolicy

    metrics = tmp_path / "metrics.jsonl"
    herders = [
        herder(0, ros_env, tmp_path / "h0.log"),
        herder(1, ros_env, tmp_path / "h1.log", "fault_drop_rate:=0.5", "fault_seed:=3"),
    ]
    listener = Listener(domain_id)
    world = ros2_run(
        "shepherd_sim",
        "world",
        [
            "--ros-args",
            "-p",
            "mode:=realtime",
            "-p",
            "num_herders:=2",
            "-p",
            "num_targets:=10",
            "-p",
            "num_obstacles:=1",
            "-p",
            "episodes:=2",
            "-p",
            f"max_steps:={STEPS}",
            "-p",
            f"metrics_path:={metrics}",
        ],
        ros_env,
        tmp_path / "world.log",
    )
    try:
        # While it runs: the herders read states best effort, the world reads commands best effort,
        # the writers stay reliable (so a recorder could still ask for every message).
        def graph_ready():
            subs = listener.node.get_subscriptions_info_by_topic(topics.STATE)
            cmd_subs = listener.node.get_subscriptions_info_by_topic(topics.herder_cmd_topic(1))
            return len(subs) >= 2 and len(cmd_subs) >= 1

        assert listener.spin_until(graph_ready, 60), log_text(tmp_path / "world.log")
        state_readers = {i.qos_profile.reliability for i in listener.node.get_subscriptions_info_by_topic(topics.STATE)}
        cmd_readers = {
            i.qos_profile.reliability for i in listener.node.get_subscriptions_info_by_topic(topics.herder_cmd_topic(1))
        }
        writers = {
            i.qos_profile.reliability
            for t in (topics.STATE, topics.herder_cmd_topic(1))
            for i in listener.node.get_publishers_info_by_topic(t)
        }
        assert state_readers == cmd_readers == {ReliabilityPolicy.BEST_EFFORT}
        assert writers == {ReliabilityPolicy.RELIABLE}
        world.wait(120)
    finally:
        listener.close()
        stop([world, *herders])
    assert world.returncode == 0, log_text(tmp_path / "world.log")
    assert "TEST-ONLY fault injection: dropping 50% of the commands" in log_text(tmp_path / "h1.log")
    records = [json.loads(line) for line in metrics.read_text().splitlines()]
    assert len(records) == 2
    for r in records:
        assert r["published_states"] == r["steps"] + 1 and len(r["stale_commands"]) == len(r["unanswered_states"]) == 2
    # Episode 1 (no startup in it): the faulty herder answers about half as many states as the other
    # (on a loaded machine both also skip states for fresher ones, the same way for both).
    second = records[1]
    answered = [second["published_states"] - u for u in second["unanswered_states"]]
    assert answered[0] > 0.25 * STEPS and 0.3 < answered[1] / answered[0] < 0.7, second


def test_bad_fault_parameter_is_one_line_and_exit_2(ros_env):
    res = subprocess.run(
        [
            "ros2",
            "run",
            "shepherd_herder",
            "herder",
            "--id",
            "0",
            "--controller",
            "vortex",
            "--ros-args",
            "-p",
            "fault_drop_rate:=1.5",
        ],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert res.returncode == 2, res.stdout + res.stderr
    assert "fault_drop_rate must be in [0, 1], got 1.5" in res.stderr and "Traceback" not in res.stderr
