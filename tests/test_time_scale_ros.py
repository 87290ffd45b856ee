"""The time scale k over ROS: a lockstep world and a herder process (2H-3T C=1, vortex herders) at
k = 2 run the k = 1 episode, step for step and bit for bit, at stamps, /clock and reported times
k times apart; the herders' commands are per lab second (k times smaller), and the gathering step
is the batch evaluator's. In realtime mode the world's period is k dt of wall time.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from ros_nodes_helpers import Listener, log_text, ros2_run, state_arrays, stop

pytestmark = pytest.mark.ros

SEED, N, M, C, MAX_STEPS = 0, 2, 3, 1, 3000


def run_episode(tmp_path, domain_id, ros_env, k: float, mode: str = "lockstep", max_steps: int = MAX_STEPS) -> dict:
    """One seeded episode through world + herders at time scale ``k``: what a listener saw, and the record."""
    from rosgraph_msgs.msg import Clock
    from shepherd_msgs.msg import EpisodeStatus, HerderCommands, SwarmState

    from shepherd_core.params import load_params, write_params
    from shepherd_sim import topics
    from shepherd_sim.conversions import stamp_to_ns

    out = tmp_path / f"{mode}_k{k:g}"
    out.mkdir()
    params_file = write_params(load_params(time_scale=k), out / "params.yaml")
    metrics = out / "metrics.jsonl"
    (out / "world.yaml").write_text(
        "/world:\n  ros__parameters:\n"
        f"    params_file: {params_file}\n    num_herders: {N}\n    num_targets: {M}\n    num_obstacles: {C}\n"
        f"    seed: {SEED}\n    max_steps: {max_steps}\n    episodes: 1\n    startup_timeout_s: 120.0\n"
        f"    mode: {mode}\n    herder_timeout_s: 20.0\n    extra_state_subscribers: 1\n    metrics_path: {metrics}\n"
    )
    listener = Listener(domain_id, f"listener_k{k:g}".replace(".", "_"))
    stream = topics.stream_qos()
    for topic, msg_type in ((topics.STATE, SwarmState), (topics.STATUS, EpisodeStatus), (topics.CLOCK, Clock)):
        listener.subscribe(topic, msg_type, stream)
    listener.subscribe(topics.COMMANDS, HerderCommands, stream)
    procs = []
    try:
        args = ["--ids", f"0-{N - 1}", "--controller", "vortex", "--ros-args", "-p", f"params_file:={params_file}"]
        args += ["-p", "realtime:=true"] if mode == "realtime" else []
        procs.append(ros2_run("shepherd_herder", "herders", args, ros_env, out / "herders.log"))
        assert listener.spin_until(lambda: listener.node.count_publishers(topics.COMMANDS) >= 1, 60), log_text(
            out / "herders.log"
        )
        world = ros2_run(
            "shepherd_sim",
            "world",
            ["--ros-args", "--params-file", str(out / "world.yaml")],
            ros_env,
            out / "world.log",
        )
        procs.append(world)
        assert listener.spin_until(lambda: world.poll() is not None, 120), "world did not finish"
        assert world.returncode == 0, log_text(out / "world.log")
        statuses = listener.messages[topics.STATUS]
        listener.spin_until(lambda: statuses and statuses[-1].done, 20.0)
    finally:
        stop(procs)
        listener.close()
    states = listener.messages[topics.STATE]
    steps, herders, targets = state_arrays(states)
    commands = {
        stamp_to_ns(m.header.stamp): np.array([m.linear_x, m.linear_y]).T for m in listener.messages[topics.COMMANDS]
    }
    return {
        "steps": steps,
        "herders": herders,
        "targets": targets,
        "stamps": np.array([stamp_to_ns(m.header.stamp) for m in states]),
        "t": np.array([m.t for m in states]),
        "clock": np.array([stamp_to_ns(m.clock) for m in listener.messages[topics.CLOCK]]),
        "status": listener.messages[topics.STATUS][-1],
        "commands": commands,
        "record": json.loads(metrics.read_text().splitlines()[0]),
    }


def test_world_and_herders_at_time_scale_2_run_the_same_episode(tmp_path, domain_id, ros_env):
    one = run_episode(tmp_path, domain_id, ros_env, 1.0)
    two = run_episode(tmp_path, domain_id, ros_env, 2.0)

    r1, r2 = one["record"], two["record"]
    assert r1["success"] and r1["gathering_step"] > 100 and r1["time_scale"] == 1.0 and r2["time_scale"] == 2.0
    for key in ("success", "gathering_step", "steps", "final_chi", "mean_path_length", "path_length_at_gathering"):
        assert r1[key] == r2[key], key
    assert r2["gathering_time"] == 2.0 * r1["gathering_time"] and r1["dt"] == r2["dt"] == 0.01
    assert r1["clamped_commands"] == r2["clamped_commands"] == [0] * N

    n = r1["steps"] + 1
    assert one["steps"].tolist() == two["steps"].tolist() == list(range(n))
    assert np.array_equal(one["herders"], two["herders"]) and np.array_equal(one["targets"], two["targets"])
    assert np.array_equal(two["stamps"], 2 * one["stamps"]) and one["stamps"][1] == 10_000_000
    assert np.array_equal(two["t"], 2.0 * one["t"])
    assert np.array_equal(one["clock"], one["stamps"]) and np.array_equal(two["clock"], two["stamps"])
    s1, s2 = one["status"], two["status"]
    assert s1.done and s2.done and s1.step == s2.step and s2.t == 2.0 * s1.t
    assert s2.gathering_time == 2.0 * s1.gathering_time
    # the herders' answers: per lab second, half the k = 1 speeds (exact: k is a power of two)
    answers = set(one["stamps"].tolist())  # the watchdog's zeros after the end carry other stamps
    for ns, u1 in ((ns, u) for ns, u in one["commands"].items() if ns in answers):
        np.testing.assert_array_equal(two["commands"][2 * ns], u1 / 2.0)
    assert max(np.abs(u).max() for u in one["commands"].values()) > 1.0

    from shepherd_core.evaluation.evaluate import EvalConfig, run_evaluation

    cfg = EvalConfig(N, M, C, 1, seed=SEED, controllers=("vortex",), workers=1, max_steps=MAX_STEPS)
    batch = run_evaluation(cfg, progress=False)["controllers"]["vortex"]["episodes"][0]
    assert batch["gathering_step"] == r1["gathering_step"] and batch["steps"] == r1["steps"]


def test_realtime_world_steps_every_k_dt_of_wall_time(tmp_path, domain_id, ros_env):
    run = run_episode(tmp_path, domain_id, ros_env, 2.0, mode="realtime", max_steps=100)
    rec = run["record"]
    assert rec["mode"] == "realtime" and rec["steps"] == 100 and rec["time_scale"] == 2.0
    assert np.all(np.diff(run["stamps"]) == 20_000_000)  # a lab step of k dt = 0.02 s
    assert rec["wall_s"] >= 0.9 * rec["steps"] * 0.02  # a timer at 0.02 s: no faster than 50 steps/s
    assert rec["realtime_factor"] <= 1.1
