"""shepherd_msgs: the interface package builds, imports, and carries a SwarmState across processes."""

import json
import math
import subprocess
import sys
from pathlib import Path

import foundation_swarm_pubsub as pubsub
import pytest

pytestmark = pytest.mark.ros

HELPER = str(Path(pubsub.__file__).resolve())


def test_messages_import_with_documented_fields():
    from shepherd_msgs.msg import EpisodeStatus, HerderCommands, ObstacleSet, SwarmState

    assert SwarmState.get_fields_and_field_types() == {
        "header": "std_msgs/Header",
        "episode": "uint32",
        "step": "uint64",
        "t": "double",
        "herder_ids": "sequence<uint32>",
        "herder_active": "sequence<boolean>",
        "herder_x": "sequence<double>",
        "herder_y": "sequence<double>",
        "herder_yaw": "sequence<double>",
        "target_x": "sequence<double>",
        "target_y": "sequence<double>",
        "chi": "double",
        "target_yaw": "sequence<double>",
        "target_ids": "sequence<uint32>",
        "target_active": "sequence<boolean>",
    }
    assert ObstacleSet.get_fields_and_field_types() == {
        "header": "std_msgs/Header",
        "center_x": "sequence<double>",
        "center_y": "sequence<double>",
        "length": "double",
        "width": "double",
        "corner_radius": "double",
        "yaw": "sequence<double>",
    }
    assert EpisodeStatus.get_fields_and_field_types() == {
        "header": "std_msgs/Header",
        "episode": "uint32",
        "seed": "uint64",
        "step": "uint64",
        "t": "double",
        "chi": "double",
        "done": "boolean",
        "success": "boolean",
        "gathering_time": "double",
        "mean_path_length": "double",
    }
    assert HerderCommands.get_fields_and_field_types() == {
        "header": "std_msgs/Header",
        "herder_ids": "sequence<uint32>",
        "linear_x": "sequence<double>",
        "linear_y": "sequence<double>",
        "angular_z": "sequence<double>",
    }


def test_messages_serialize_round_trip():
    from rclpy.serialization import deserialize_message, serialize_message
    from shepherd_msgs.msg import EpisodeStatus, ObstacleSet

    obstacles = ObstacleSet(
        center_x=[1.5, -2.25], center_y=[0.1, 3.0], length=4.0, width=1.0, corner_radius=0.25, yaw=[0.0, math.pi / 3]
    )
    obstacles.header.frame_id = "world"
    status = EpisodeStatus(
        episode=3,
        seed=2**63 + 5,
        step=17,
        t=1.7,
        chi=0.42,
        done=True,
        success=False,
        gathering_time=float("nan"),
        mean_path_length=12.5,
    )
    for msg in (obstacles, status, pubsub.make_state(10, 100, seed=1)):
        back = deserialize_message(serialize_message(msg), type(msg))
        a, b = pubsub.to_plain(msg), pubsub.to_plain(back)
        if isinstance(msg, EpisodeStatus):
            assert math.isnan(b.pop("gathering_time")) and math.isnan(a.pop("gathering_time"))
        assert a == b


def test_swarm_state_crosses_processes_field_for_field(ros_env, tmp_path):
    out = tmp_path / "received.json"
    sub = subprocess.Popen(
        [sys.executable, HELPER, "sub", "--out", str(out), "--timeout", "40"],
        env=ros_env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    pub = subprocess.Popen(
        [sys.executable, HELPER, "pub", "--herders", "10", "--targets", "100", "--seed", "7", "--timeout", "45"],
        env=ros_env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        sub_out, _ = sub.communicate(timeout=60)
        pub_out, _ = pub.communicate(timeout=20)
    finally:
        for p in (sub, pub):
            if p.poll() is None:
                p.kill()
                p.wait()
    assert sub.returncode == 0, f"subscriber failed:\n{sub_out}\npublisher:\n{pub_out}"
    assert pub.returncode == 0, f"publisher failed:\n{pub_out}"

    received = json.loads(out.read_text())
    expected = pubsub.to_plain(pubsub.make_state(10, 100, seed=7))
    assert len(received["herder_ids"]) == 10 and len(received["target_x"]) == 100
    assert received.keys() == expected.keys()
    for field in expected:
        assert received[field] == expected[field], field
