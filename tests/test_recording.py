"""Recording and analysis: the recorder as a real process, the bag it leaves, analyze and replay.

A synthetic publisher (tests/recording_publisher.py: BatchSim trajectory, vortex herders) stands
in for the world and herder nodes on an isolated domain.
"""

import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from shepherd_bag import analyze, bag, schemas

from shepherd_sim import topics
from shepherd_bag.recorder_node import RECORDING_METADATA, contract_topics, run_info_arg

pytestmark = pytest.mark.ros

HERE = Path(__file__).resolve().parent
PUBLISHER = HERE / "recording_publisher.py"
RUN_INFO = {"seed": 11, "model_sha256": "f" * 64, "num_herders": 2, "num_targets": 6, "mode": "synthetic"}


def start_recorder(out_dir, env, episodes, num_herders=2):
    cmd = [
        "ros2",
        "run",
        "shepherd_bag",
        "recorder",
        "--ros-args",
        "-p",
        f"output_dir:={out_dir}",
        "-p",
        f"num_herders:={num_herders}",
        "-p",
        f"episodes:={episodes}",
        "-p",
        run_info_arg(RUN_INFO),
    ]
    return subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def start_publisher(env, metrics, *extra):
    cmd = [sys.executable, str(PUBLISHER), "--metrics", str(metrics), "--seed", str(RUN_INFO["seed"]), *extra]
    return subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def finish(proc, timeout=60):
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, _ = proc.communicate()
        pytest.fail(f"process did not finish: {proc.args}\n{out}")
    return proc.returncode, out


def read_jsonl(path):
    return [json.loads(line) for line in Path(path).read_text().splitlines() if line.strip()]


@pytest.fixture(scope="module")
def recorded(tmp_path_factory, request):
    """Two quickly gathered episodes (``--near``), recorded by the recorder until it stops by itself."""
    from domain_coordinator import domain_id as reserve
    import os

    tmp = tmp_path_factory.mktemp("rec")
    with reserve() as did:
        env = dict(
            os.environ,
            ROS_DOMAIN_ID=str(did),
            ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
            FASTDDS_BUILTIN_TRANSPORTS="UDPv4",
            PYTHONUNBUFFERED="1",
        )
        rec = start_recorder(tmp / "bag", env, episodes=2)
        pub = start_publisher(env, tmp / "metrics.jsonl", "--near", "--episodes", "2", "--steps", "400")
        pub_rc, pub_out = finish(pub)
        rec_rc, rec_out = finish(rec)
    assert pub_rc == 0, pub_out
    assert rec_rc == 0, rec_out
    return {"bag": tmp / "bag", "metrics": read_jsonl(tmp / "metrics.jsonl"), "tmp": tmp, "log": rec_out}


def test_message_definition_is_rosbag2_style():
    text = schemas.message_definition("shepherd_msgs/msg/SwarmState")
    deps = [line for line in text.splitlines() if line.startswith("MSG: ")]
    assert deps == ["MSG: std_msgs/Header", "MSG: builtin_interfaces/Time"]
    assert text.count("=" * 80 + "\n") == 2
    assert "float64[] target_x" in text.split("=" * 80)[0]


def test_writer_roundtrip_without_ros(tmp_path):
    from rclpy.serialization import serialize_message
    from shepherd_msgs.msg import EpisodeStatus

    with bag.BagWriter(tmp_path / "b") as w:
        cid = w.add_topic(topics.STATUS, "shepherd_msgs/EpisodeStatus", [schemas.qos_profile(depth=1000)])
        for k in range(5):
            w.write(cid, 1000 + k, serialize_message(EpisodeStatus(step=k, done=k == 4, gathering_time=math.nan)))
        w.add_metadata("shepherd_run", {"seed": 5})
    w.close()  # idempotent
    msgs = [m for _, _, m in bag.iter_decoded(tmp_path / "b")]
    assert [m.step for m in msgs] == list(range(5)) and math.isnan(msgs[0].gathering_time)
    info = bag.load_bag_metadata(tmp_path / "b")
    assert info["message_count"] == 5 and info["storage_identifier"] == "mcap"
    assert bag.read_metadata(tmp_path / "b", "shepherd_run") == {"seed": "5"}
    with pytest.raises(bag.BagError, match="not empty"):
        bag.BagWriter(tmp_path / "b")


def test_every_topic_recorded_with_rosbag2_layout(recorded):
    chans = {c["topic"]: c for c in bag.channels(recorded["bag"])}
    expected = {topic: type_name for topic, type_name, _ in contract_topics(2)}
    assert set(chans) == set(expected)
    for topic, c in chans.items():
        assert c["type"] == expected[topic] and c["schema_encoding"] == "ros2msg" and c["message_encoding"] == "cdr"
        assert c["count"] > 0, topic
        qos = yaml.safe_load(c["metadata"]["offered_qos_profiles"])
        assert qos[0]["reliability"] == "reliable"
        latched = topic in (topics.OBSTACLES, topics.HERDER_GROUPS)
        assert qos[0]["durability"] == ("transient_local" if latched else "volatile")
    decoded = {}
    for topic, _, msg in bag.iter_decoded(recorded["bag"]):
        decoded.setdefault(topic, msg)
    assert set(decoded) == set(expected)  # every message type decodes from the embedded schemas

    info = bag.load_bag_metadata(recorded["bag"])
    assert info["version"] == 9 and info["storage_identifier"] == "mcap"
    assert (recorded["bag"] / info["relative_file_paths"][0]) == bag.mcap_path(recorded["bag"])
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]}
    assert counts == {t: c["count"] for t, c in chans.items()}
    assert info["message_count"] == sum(counts.values())
    for t in info["topics_with_message_count"]:
        assert t["topic_metadata"]["serialization_format"] == "cdr" and t["topic_metadata"]["offered_qos_profiles"]


def test_no_step_missing_and_run_metadata(recorded):
    published_states = sum(m["steps"] + 1 for m in recorded["metrics"])
    assert (
        bag.channels(recorded["bag"])
        and {c["topic"]: c["count"] for c in bag.channels(recorded["bag"])}[topics.STATE] == published_states
    )
    meta = bag.read_metadata(recorded["bag"], "shepherd_run")
    assert meta["seed"] == "11" and meta["model_sha256"] == "f" * 64
    assert json.loads(meta["run_info_json"])["mode"] == "synthetic"
    assert json.loads(meta["params_json"])["goal_radius"] == 5.0
    rec = bag.read_metadata(recorded["bag"], RECORDING_METADATA)
    assert rec["states"] == rec["expected_states"] == str(published_states) and rec["interrupted"] == ""


def test_analyze_reproduces_the_metrics(recorded):
    report = analyze.analyze(recorded["bag"], {m["episode"]: m for m in recorded["metrics"]})
    assert report["match"]
    assert len(report["episodes"]) == 2
    for (ep, _, _), truth in zip(report["episodes"], recorded["metrics"]):
        s = ep["summary"]
        assert truth["success"] and s["success"]  # --near episodes are gathered: t_g is compared
        assert s["gathering_time"] == truth["gathering_time"] and s["gathering_step"] == truth["gathering_step"]
        assert s["mean_path_length"] == truth["mean_path_length"]
        assert s["path_length_at_gathering"] == truth["path_length_at_gathering"]
        assert not ep["missing_steps"] and ep["chi_matches_recorded"]
    out = recorded["tmp"] / "analysis"
    res = subprocess.run(
        [
            str(HERE.parent / "scripts" / "analyze"),
            str(recorded["bag"]),
            "--out",
            str(out),
            "--metrics",
            str(recorded["tmp"] / "metrics.jsonl"),
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert res.returncode == 0, res.stdout + res.stderr
    assert "all numbers match" in res.stdout
    for e in (0, 1):
        assert (out / f"episode_{e}_radial.png").stat().st_size > 0
        assert (out / f"episode_{e}_trajectories.png").stat().st_size > 0


def test_analyze_bad_input_is_one_line(tmp_path):
    (tmp_path / "x.mcap").write_bytes(b"not an mcap")
    res = subprocess.run(
        [sys.executable, "-m", "shepherd_bag.analyze", str(tmp_path / "x.mcap")],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "analyze: error" in res.stderr


def test_sigint_mid_stream_leaves_a_readable_bag(tmp_path, domain_id, ros_env):
    from shepherd_msgs.msg import SwarmState

    from ros_nodes_helpers import Listener

    listener = Listener(domain_id)
    listener.subscribe(topics.STATE, SwarmState, topics.stream_qos())
    rec = start_recorder(tmp_path / "bag", ros_env, episodes=1)
    # The publisher starts once it has one state reader: wait until the recorder is one of them.
    assert listener.spin_until(
        lambda: listener.node.count_subscribers(topics.STATE) >= 2 or rec.poll() is not None, 60
    ), "recorder did not start"
    pub = start_publisher(ros_env, tmp_path / "m.jsonl", "--steps", "5000", "--period", "0.002")
    try:
        # Mid-stream: a few hundred of the 5000 steps (one per 2 ms) are out.
        assert listener.spin_until(lambda: len(listener.messages[topics.STATE]) >= 300 or pub.poll() is not None, 60)
        assert pub.poll() is None, pub.communicate()[0]
        rec.send_signal(signal.SIGINT)
        rc, out = finish(rec, timeout=20)
    finally:
        pub.terminate()
        finish(pub)
        listener.close()
    assert rc == 130, out
    chans = {c["topic"]: c["count"] for c in bag.channels(tmp_path / "bag")}
    states = sum(1 for _ in bag.iter_decoded(tmp_path / "bag", [topics.STATE]))
    assert 0 < states == chans[topics.STATE] < 5001
    assert bag.load_bag_metadata(tmp_path / "bag")["message_count"] == sum(chans.values())
    assert bag.read_metadata(tmp_path / "bag", RECORDING_METADATA)["interrupted"] == "SIGINT"


def test_replay_republishes_the_recording(recorded, tmp_path, ros_env):
    rec = start_recorder(tmp_path / "again", ros_env, episodes=2)
    rep = subprocess.Popen(
        ["ros2", "run", "shepherd_bag", "replay", str(recorded["bag"]), "--rate", "10", "--wait-subscribers", "20"],
        env=ros_env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    rep_rc, rep_out = finish(rep)
    rec_rc, rec_out = finish(rec)
    assert rep_rc == 0 and rec_rc == 0, rep_out + rec_out
    original = [m.data for _, _, m in bag.iter_raw(recorded["bag"], [topics.STATE])]
    again = [m.data for _, _, m in bag.iter_raw(tmp_path / "again", [topics.STATE])]
    assert again == original
    counts_again = {c["topic"]: c["count"] for c in bag.channels(tmp_path / "again")}
    counts = {c["topic"]: c["count"] for c in bag.channels(recorded["bag"])}
    # Obstacles are latched with depth 1: a slow reader may only get the newest of two
    # publications in quick succession, which is what transient-local depth 1 promises.
    assert 1 <= counts_again.pop(topics.OBSTACLES) <= counts.pop(topics.OBSTACLES)
    assert counts_again == counts


def test_replay_sim_timing_follows_the_recorded_clock(recorded, domain_id, ros_env):

    from ros_nodes_helpers import Listener
    from shepherd_bag.recorder_node import message_class
    from shepherd_sim.conversions import stamp_to_ns

    recorded_clock = [(stamp_to_ns(msg.clock), t) for _, t, msg in bag.iter_decoded(recorded["bag"], [topics.CLOCK])]
    sim_span = (recorded_clock[-1][0] - recorded_clock[0][0]) / 1e9
    log_span = (recorded_clock[-1][1] - recorded_clock[0][1]) / 1e9
    assert 0.9 * sim_span > log_span, (
        sim_span,
        log_span,
    )  # paced by log time, the replay would end sooner than checked below

    listener = Listener(domain_id)
    received = []
    for c in bag.channels(recorded["bag"]):
        qos = topics.latched_qos() if c["topic"] == topics.OBSTACLES else topics.stream_qos()
        callback = (
            (lambda msg: received.append((stamp_to_ns(msg.clock), time.monotonic())))
            if c["topic"] == topics.CLOCK
            else None
        )
        listener.subscribe(c["topic"], message_class(c["type"]), qos, callback)
    rep = subprocess.Popen(
        ["ros2", "run", "shepherd_bag", "replay", str(recorded["bag"]), "--timing", "sim", "--wait-subscribers", "30"],
        env=ros_env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        listener.spin_until(lambda: len(received) == len(recorded_clock) or rep.poll() is not None, 60 + 3 * sim_span)
        listener.spin_until(lambda: len(received) == len(recorded_clock), 5.0)
    finally:
        rep_rc, rep_out = finish(rep)
        listener.close()
    assert rep_rc == 0, rep_out
    assert [ns for ns, _ in received] == [ns for ns, _ in recorded_clock]
    wall_span = received[-1][1] - received[0][1]
    assert 0.9 * sim_span <= wall_span <= 1.5 * sim_span + 2.0, (wall_span, sim_span)


def test_compare_treats_json_null_as_nan():
    # The world's metrics JSONL writes NaN (not gathered) as null.
    cmp = analyze.compare(
        {"gathering_time": math.nan, "steps": 3}, {"gathering_time": None, "steps": 3}, ("gathering_time", "steps")
    )
    assert cmp["gathering_time"]["match"] and cmp["steps"]["match"]
    assert not analyze.compare({"steps": 3}, {"steps": 4}, ("steps",))["steps"]["match"]
