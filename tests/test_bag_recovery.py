"""Durable recordings: a recorder killed with SIGKILL, stopped with SIGINT, or left running while
the world is restarted; what analyze and scripts/recover make of the bags it leaves.

The synthetic publisher (tests/recording_publisher.py) stands in for the world and the herders.
"""

import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from shepherd_bag import analyze, bag, recover, schemas
from shepherd_bag.recorder_node import run_info_arg, stamp_of, world_bag_dir
from shepherd_sim import topics

from test_recording import RUN_INFO, finish, read_jsonl, start_publisher

pytestmark = pytest.mark.ros

SCRIPTS = Path(__file__).resolve().parent.parent / "scripts"
FLUSH_INTERVAL_S = 1.0  # the recorder's default


def start_recorder_process(out_dir, env, episodes=1, num_herders=2):
    """The recorder as one process (no ``ros2 run`` wrapper in between, so a SIGKILL reaches it)."""
    cmd = [
        sys.executable,
        "-m",
        "shepherd_bag.recorder_node",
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


def state_steps(bag_dir):
    """(episode, step) of every recorded SwarmState, in log-time order."""
    return [(int(m.episode), int(m.step)) for _, _, m in bag.iter_decoded(bag_dir, [topics.STATE])]


def run_script(name, *args):
    return subprocess.run([str(SCRIPTS / name), *map(str, args)], capture_output=True, text=True, timeout=120)


def start_streaming(tmp_path, domain_id, ros_env, min_states):
    """Recorder (1 episode) + a long publisher (5000 steps, one per 2 ms); returns once the test's own
    listener has seen ``min_states`` states: (recorder, publisher, listener)."""
    from shepherd_msgs.msg import SwarmState

    from ros_nodes_helpers import Listener

    listener = Listener(domain_id)
    listener.subscribe(topics.STATE, SwarmState, topics.stream_qos())
    rec = start_recorder_process(tmp_path / "bag", ros_env)
    assert listener.spin_until(
        lambda: listener.node.count_subscribers(topics.STATE) >= 2 or rec.poll() is not None, 60
    ), "recorder did not start"
    pub = start_publisher(ros_env, tmp_path / "m.jsonl", "--steps", "5000", "--period", "0.002")
    assert listener.spin_until(lambda: len(listener.messages[topics.STATE]) >= min_states or pub.poll() is not None, 90)
    assert pub.poll() is None, pub.communicate()[0]
    return rec, pub, listener


def stop(pub, listener):
    pub.terminate()
    finish(pub)
    listener.close()


def test_stamp_of_reads_the_header_stamp_of_raw_cdr():
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock
    from shepherd_sim import conversions

    ns = 12 * 10**9 + 345
    state = conversions.swarm_state_msg(
        conversions.SwarmArrays(
            stamp_ns=ns,
            episode=0,
            step=3,
            t=0.03,
            herder_ids=np.arange(1),
            herder_active=np.ones(1, bool),
            herders=np.ones((1, 2)),
            targets=np.zeros((1, 2)),
            chi=0.5,
        )
    )
    assert stamp_of(serialize_message(state)) == ns
    assert stamp_of(serialize_message(conversions.clock_msg(ns))) == ns
    assert stamp_of(serialize_message(Clock())) == 0
    assert stamp_of(b"\x00\x01") is None


def test_truncated_file_reads_up_to_its_last_flushed_chunk(tmp_path):
    from rclpy.serialization import serialize_message
    from shepherd_msgs.msg import EpisodeStatus

    w = bag.BagWriter(tmp_path / "b", flush_interval_s=0)
    cid = w.add_topic(topics.STATUS, "shepherd_msgs/EpisodeStatus", [schemas.qos_profile()])
    w.add_metadata("shepherd_run", {"seed": 4})
    for k in range(3000):
        w.write(cid, 10**9 + k, serialize_message(EpisodeStatus(step=k)))
        if k == 1999:
            w.flush()  # messages 0..1999 are on disk, 2000..2999 only in the open chunk
    w._file.flush()
    # What a SIGKILL leaves: the file as written so far (plus a torn partial record), no metadata.yaml.
    with open(w.path, "ab") as f:
        f.write(b"\x06\xff\xff")
    trunc = bag.truncation(tmp_path / "b")
    assert trunc is not None and trunc.messages == 2000 and trunc.last_log_time_ns == 10**9 + 1999
    assert [m.step for _, _, m in bag.iter_decoded(tmp_path / "b")] == list(range(2000))
    assert bag.read_metadata(tmp_path / "b") == {"seed": "4"}
    assert bag.channels(tmp_path / "b")[0]["count"] == 2000
    out = recover.recover(tmp_path / "b", tmp_path / "fixed")
    assert out is not None and out[0] == tmp_path / "fixed"
    assert (
        bag.truncation(tmp_path / "fixed") is None
        and bag.load_bag_metadata(tmp_path / "fixed")["message_count"] == 2000
    )
    assert bag.read_metadata(tmp_path / "fixed", bag.RECOVERY_METADATA)["messages"] == "2000"
    assert recover.recover(tmp_path / "fixed") is None  # already complete


def test_sigkill_then_analyze_and_recover(tmp_path, domain_id, ros_env):
    rec, pub, listener = start_streaming(tmp_path, domain_id, ros_env, min_states=1500)
    try:
        rec.kill()
        killed_ns = time.time_ns()
        finish(rec, timeout=20)
    finally:
        stop(pub, listener)
    assert rec.returncode == -signal.SIGKILL
    bag_dir = tmp_path / "bag"
    assert not (bag_dir / "metadata.yaml").exists()
    trunc = bag.truncation(bag_dir)
    assert trunc is not None
    steps = state_steps(bag_dir)
    assert (
        steps == [(0, k) for k in range(len(steps))] and len(steps) >= 100
    )  # every recovered state, none missing in between
    # At most the last flush interval is lost (plus scheduling slack on a loaded machine).
    assert killed_ns - trunc.last_log_time_ns < (FLUSH_INTERVAL_S + 1.5) * 1e9

    res = run_script("analyze", bag_dir, "--no-plots", "--out", tmp_path / "a")
    assert res.returncode == 1 and "Traceback" not in res.stderr, res.stdout + res.stderr
    assert f"recording cut short (file never closed): {len(steps)} states recovered" in res.stdout
    assert f"the recording stops at episode 0 step {len(steps) - 1}" in res.stdout

    original = [m.data for _, _, m in bag.iter_raw(bag_dir)]
    res = run_script("recover", bag_dir)
    assert res.returncode == 0, res.stdout + res.stderr
    assert bag.truncation(bag_dir) is None and (bag_dir / "metadata.yaml").is_file()
    assert [m.data for _, _, m in bag.iter_raw(bag_dir)] == original  # the same messages, now indexed
    info = bag.load_bag_metadata(bag_dir)
    assert info["message_count"] == len(original)
    assert {c["topic"]: c["count"] for c in bag.channels(bag_dir)}[topics.STATE] == len(steps)
    assert bag.read_metadata(bag_dir, "shepherd_run")["seed"] == str(RUN_INFO["seed"])
    report = analyze.analyze(bag_dir)
    assert report["recording"]["cut_short"] and report["recording"]["stops_at"]["step"] == len(steps) - 1


def test_sigint_bag_says_it_was_cut_short(tmp_path, domain_id, ros_env):
    rec, pub, listener = start_streaming(tmp_path, domain_id, ros_env, min_states=300)
    try:
        rec.send_signal(signal.SIGINT)
        rc, out = finish(rec, timeout=20)
    finally:
        stop(pub, listener)
    assert rc == 130, out
    res = run_script("analyze", tmp_path / "bag", "--no-plots", "--out", tmp_path / "a")
    assert res.returncode == 1 and "Traceback" not in res.stderr, res.stdout + res.stderr
    n = len(state_steps(tmp_path / "bag"))
    assert (
        "recording cut short by SIGINT: 0 episode(s) finished of the 1 requested; the recording "
        f"stops at episode 0 step {n - 1}" in res.stdout
    )


def test_restarted_world_gets_its_own_bag(tmp_path, domain_id, ros_env):
    rec, first, listener = start_streaming(tmp_path, domain_id, ros_env, min_states=300)
    try:
        first.kill()  # the world dies mid-episode ...
        finish(first)
        # ... and a new one runs a whole (quickly gathered) episode, stamps from 0 again.
        second = start_publisher(ros_env, tmp_path / "m2.jsonl", "--near", "--episodes", "1", "--steps", "400")
        pub_rc, pub_out = finish(second)
        rec_rc, rec_out = finish(rec)
    finally:
        listener.close()
    assert pub_rc == 0, pub_out
    assert rec_rc == 1 and "a new world started" in rec_out and "world 1" in rec_out, rec_out
    first_bag, second_bag = tmp_path / "bag", Path(world_bag_dir(str(tmp_path / "bag"), 2))
    assert second_bag == tmp_path / "bag_world2"
    steps1 = state_steps(first_bag)
    assert steps1 == [(0, k) for k in range(len(steps1))] and len(steps1) >= 100  # world 1 only: no step twice
    truth = read_jsonl(tmp_path / "m2.jsonl")[0]
    assert state_steps(second_bag) == [(0, k) for k in range(truth["steps"] + 1)]  # the new world alone, every state
    assert bag.read_metadata(first_bag, "shepherd_recording")["ended_by"] == "new world"
    assert bag.read_metadata(second_bag, "shepherd_run")["world"] == "2"

    report = analyze.analyze(second_bag, {0: truth})
    assert report["match"] and not report["recording"]["cut_short"]
    assert report["episodes"][0][0]["summary"]["mean_path_length"] == truth["mean_path_length"]
    first_report = analyze.analyze(first_bag)
    assert not first_report["match"] and "replaced by a new world" in first_report["recording"]["why"]
    assert math.isclose(first_report["recording"]["stops_at"]["t"], (len(steps1) - 1) * 0.01)
