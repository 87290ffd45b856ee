"""The documented behaviour on bad input, with real processes on an isolated domain.

- A herder command with NaN/inf is rejected (counts as zero, never integrated) and counted; an
  out-of-range one is clamped and counted (a test publisher poses as herder 0).
- A missing or corrupt model file, a malformed parameter file, a bad parameter value and an
  infeasible layout: one clear line on stderr, non-zero exit, no traceback.
"""

from __future__ import annotations

import json
import math
import subprocess

import numpy as np

from ros_nodes_helpers import Listener, log_text, ros2_run, state_arrays, stop

import pytest

pytestmark = pytest.mark.ros

STEPS = 60


def test_nan_command_rejected_and_counted(tmp_path, domain_id, ros_env):
    from geometry_msgs.msg import TwistStamped
    from shepherd_msgs.msg import SwarmState

    from shepherd_sim import conversions, topics

    metrics = tmp_path / "metrics.jsonl"
    listener = Listener(domain_id, "fake_herder")
    pub = listener.node.create_publisher(TwistStamped, topics.herder_cmd_topic(0), topics.stream_qos())

    def answer(state) -> None:  # steps 0-19 NaN, 20-39 inf, then far beyond v_H (clamped)
        value = math.nan if state.step < 20 else (math.inf if state.step < 40 else 100.0)
        pub.publish(conversions.command_msg(state.header.stamp, [value, 0.0]))

    listener.subscribe(topics.STATE, SwarmState, topics.stream_qos(), answer)
    args = [
        "--ros-args",
        "-p",
        "num_herders:=1",
        "-p",
        "num_targets:=5",
        "-p",
        f"max_steps:={STEPS}",
        "-p",
        "seed:=2",
        "-p",
        "extra_state_subscribers:=0",
        "-p",
        f"metrics_path:={metrics}",
        "-p",
        "startup_timeout_s:=60.0",
        "-p",
        "herder_timeout_s:=20.0",
    ]
    world = ros2_run("shepherd_sim", "world", args, ros_env, tmp_path / "world.log")
    try:
        assert listener.spin_until(lambda: world.poll() is not None, 120), "world did not finish"
        listener.spin_until(lambda: len(listener.messages[topics.STATE]) > STEPS, 30.0)  # drain what is queued here
    finally:
        stop([world])
        listener.close()
    text = log_text(tmp_path / "world.log")
    assert world.returncode == 0, text
    record = json.loads(metrics.read_text().splitlines()[0])
    assert record["rejected_commands"] == [40] and record["clamped_commands"] == [STEPS - 40]
    assert text.count("rejected") == 1 and text.count("clamped") == 1  # logged once per herder
    steps, herders, targets = state_arrays(listener.messages[topics.STATE])
    assert steps.tolist() == list(range(STEPS + 1))
    assert np.isfinite(herders).all() and np.isfinite(targets).all()
    assert np.array_equal(herders[:41], np.broadcast_to(herders[0], herders[:41].shape))  # never integrated
    assert herders[-1, 0, 0] > herders[40, 0, 0]  # the clamped +x command moved it


def run_fail(cmd: list[str], env: dict, timeout: float = 90) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout)


def assert_clear_error(proc: subprocess.CompletedProcess, needle: str) -> None:
    assert proc.returncode != 0
    assert "Traceback" not in proc.stderr + proc.stdout, proc.stderr
    errors = [line for line in proc.stderr.splitlines() if ": error: " in line]
    assert len(errors) == 1 and needle in errors[0], proc.stderr


def test_missing_and_corrupt_model(tmp_path, ros_env):
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a torchscript file")
    bad.with_suffix(".json").write_text(json.dumps({"sha256": "0" * 64}))
    cmds = {
        "not found": [
            "ros2",
            "run",
            "shepherd_herder",
            "herder",
            "--id",
            "0",
            "--ros-args",
            "-p",
            f"model_path:={tmp_path / 'missing.pt'}",
        ],
        "sha256": ["ros2", "run", "shepherd_herder", "herder", "--id", "1", "--ros-args", "-p", f"model_path:={bad}"],
    }
    procs = {
        k: subprocess.Popen(c, env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for k, c in cmds.items()
    }
    for needle, p in procs.items():
        out, err = p.communicate(timeout=90)
        assert_clear_error(subprocess.CompletedProcess(p.args, p.returncode, out, err), needle)


def test_malformed_parameter_files_and_values(tmp_path, ros_env):
    broken = tmp_path / "broken.yaml"
    broken.write_text("world: [unclosed\n")
    wrong_type = tmp_path / "wrong.yaml"
    wrong_type.write_text("/world:\n  ros__parameters:\n    dt: fast\n")
    world = ["ros2", "run", "shepherd_sim", "world", "--ros-args"]
    cases = {
        "params file": world + ["--params-file", str(broken)],
        "'dt' must be a number": world + ["--params-file", str(wrong_type)],
        "not valid YAML": world + ["-p", f"params_file:={broken}"],
        "'herder_speed'": world + ["-p", "herder_speed:=-1.0"],
        "obstacles": world + ["-p", "num_obstacles:=40"],
        "'mode'": world + ["-p", "mode:=fast"],
    }
    procs = {
        k: subprocess.Popen(c, env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for k, c in cases.items()
    }
    herder = run_fail(
        ["ros2", "run", "shepherd_herder", "herder", "--id", "0", "--ros-args", "--params-file", str(broken)], ros_env
    )
    assert_clear_error(herder, "params file")
    for needle, p in procs.items():
        out, err = p.communicate(timeout=90)
        proc = subprocess.CompletedProcess(p.args, p.returncode, out, err)
        assert proc.returncode == 2, (needle, proc.stderr)
        assert_clear_error(proc, needle)
