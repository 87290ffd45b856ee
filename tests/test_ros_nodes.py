"""The ROS 2 stack as real processes on an isolated domain: world + herders + recorder, the main job.

- A short seeded lockstep episode (2 herders, 10 targets, 3 obstacles, 250 steps) with the
  world configured through ``--ros-args --params-file``: every message type appears, the
  herders subscribe to no other herder's topic, and the trajectory equals the in-process core
  (BatchSim + single_herder_command per herder, in id order) for every step.
- The herder's identity: ``-p id:=3``, ``-r __ns:=...`` with a shared params file (``/**:`` and
  a per-robot block), ``--id``.
- The herder's sensing radius: with ``sensing_radius`` below the distance to the target it
  would otherwise chase, it answers the same state with another command (the core's).
- The main job (launcher) end to end: exit 0, metrics, bag, analysis; and Ctrl-C mid-episode:
  world and herders stop first, the recorder last, and the bag is readable.
"""

from __future__ import annotations

import json
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from ros_nodes_helpers import Listener, log_text, ros2_run, state_arrays, stop, synthetic_policy

pytestmark = pytest.mark.ros

SEED, N, M, C, STEPS = 7, 2, 10, 3, 250


@pytest.fixture(scope="module")
def policy(tmp_path_factory):
    return synthetic_policy(tmp_path_factory.mktemp("policy") / "policy.pt")


def core_trajectory(policy_path, steps: int):
    """The same episode in-process: herders (K, N, 2), targets (K, M, 2) for steps 0..K-1."""
    import torch

    from shepherd_core.controllers.policy import load_policy
    from shepherd_core.params import load_herding, load_params
    from shepherd_core.selection import single_herder_command
    from shepherd_core.sim import BatchSim

    torch.set_num_threads(1)
    params = load_params()
    controller = load_policy(policy_path)
    sim = BatchSim.sample(params, N, M, C, [SEED], max_steps=STEPS)
    herding = load_herding()  # the herder node's default idle rule
    herders, targets = [sim.herders[0].copy()], [sim.targets[0].copy()]
    for _ in range(steps - 1):
        t_s = int(sim.metrics.steps[0]) * params.dt  # the state's t, as the herder node reads it
        u = np.stack(
            [
                single_herder_command(
                    j, controller, sim.herders, sim.targets, sim.obstacles, params, herding=herding, t=t_s
                )
                for j in range(N)
            ]
        )
        sim.step(u[None])
        herders.append(sim.herders[0].copy())
        targets.append(sim.targets[0].copy())
    return np.stack(herders), np.stack(targets), sim.summaries()[0]


def test_world_and_herders_episode(tmp_path, domain_id, ros_env, policy):
    from geometry_msgs.msg import PoseArray, TwistStamped
    from rosgraph_msgs.msg import Clock
    from shepherd_msgs.msg import EpisodeStatus, ObstacleSet, SwarmState
    from visualization_msgs.msg import MarkerArray

    from shepherd_sim import topics

    metrics = tmp_path / "metrics.jsonl"
    world_yaml = tmp_path / "world.yaml"
    world_yaml.write_text(
        "/world:\n  ros__parameters:\n"
        f"    num_herders: {N}\n    num_targets: {M}\n    num_obstacles: {C}\n    seed: {SEED}\n"
        f"    max_steps: {STEPS}\n    episodes: 1\n    startup_timeout_s: 120.0\n    herder_timeout_s: 20.0\n"
        f"    extra_state_subscribers: 2\n    metrics_path: {metrics}\n"  # this listener and the recorder
    )
    listener = Listener(domain_id)
    stream, latched = topics.stream_qos(), topics.latched_qos()
    types = {
        topics.STATE: SwarmState,
        topics.STATUS: EpisodeStatus,
        topics.HERDER_POSES: PoseArray,
        topics.TARGET_POSES: PoseArray,
        topics.MARKERS: MarkerArray,
        topics.CLOCK: Clock,
    }
    for topic, msg_type in types.items():
        listener.subscribe(topic, msg_type, stream)
    listener.subscribe(topics.OBSTACLES, ObstacleSet, latched)
    for i in range(N):
        listener.subscribe(topics.herder_cmd_topic(i), TwistStamped, stream)
    procs = []
    try:
        recorder = ros2_run(
            "shepherd_bag",
            "recorder",
            ["--ros-args", "-p", f"output_dir:={tmp_path / 'bag'}", "-p", f"num_herders:={N}", "-p", "episodes:=1"],
            ros_env,
            tmp_path / "recorder.log",
        )
        procs.append(recorder)
        herders = [
            ros2_run(
                "shepherd_herder",
                "herder",
                ["--id", str(i), "--ros-args", "-p", f"model_path:={policy}"],
                ros_env,
                tmp_path / f"herder_{i}.log",
            )
            for i in range(N)
        ]
        procs += herders
        # The world waits for the herders, not for this listener: let it discover every
        # herder's publisher first, or a loaded machine can run the short episode before.
        herder_topics = [topics.herder_cmd_topic(i) for i in range(N)]
        assert listener.spin_until(lambda: all(listener.node.count_publishers(t) >= 1 for t in herder_topics), 120), (
            "herders never advertised cmd_vel"
        )
        world = ros2_run(
            "shepherd_sim", "world", ["--ros-args", "--params-file", str(world_yaml)], ros_env, tmp_path / "world.log"
        )
        procs.append(world)
        states = listener.messages[topics.STATE]
        assert listener.spin_until(lambda: len(states) > 0 or world.poll() is not None, 150), "no state published"

        # Graph introspection while the herders run: each subscribes to the world's topics only.
        # The world has heard every herder, but this listener may still be discovering them.
        def herders_discovered() -> bool:
            names = set(listener.node.get_node_names_and_namespaces())
            return all(("herder", f"/herder_{i}") in names for i in range(N))

        assert listener.spin_until(herders_discovered, 30), "the listener never discovered every herder"
        graph = {}
        for i in range(N):
            graph[i] = {
                name for name, _ in listener.node.get_subscriber_names_and_types_by_node("herder", f"/herder_{i}")
            }
        assert listener.spin_until(lambda: world.poll() is not None, 150), "world did not finish"
        # The world waits for every reader's acknowledgement before it exits; take what is queued here.
        listener.spin_until(
            lambda: (
                len(states) > STEPS
                and all(len(listener.messages[topics.herder_cmd_topic(i)]) >= STEPS for i in range(N))
            ),
            30.0,
        )
        assert world.returncode == 0, log_text(tmp_path / "world.log")
        assert recorder.wait(30) == 0, log_text(tmp_path / "recorder.log")
    finally:
        stop(procs)
        listener.close()

    for i, subs in graph.items():
        assert {topics.STATE, topics.OBSTACLES} <= subs, subs
        assert not any(re.match(r"^/herder_\d+/", s) for s in subs), f"herder {i} subscribes to a herder topic: {subs}"
    for topic, msgs in listener.messages.items():
        assert msgs, f"no message on {topic}"
    assert listener.messages[topics.STATUS][-1].done
    steps, h_ros, t_ros = state_arrays(states)
    assert steps.tolist() == list(range(STEPS + 1))  # every step exactly once, in order

    h_core, t_core, summary = core_trajectory(policy, STEPS + 1)
    np.testing.assert_allclose(h_ros, h_core, rtol=0, atol=1e-9)
    np.testing.assert_allclose(t_ros, t_core, rtol=0, atol=1e-9)
    assert np.abs(np.diff(h_ros, axis=0)).max() > 0.01  # the herders did move
    logged = json.loads(metrics.read_text().splitlines()[0])
    assert logged["steps"] == summary.steps == STEPS
    assert logged["mean_path_length"] == pytest.approx(summary.mean_path_length, abs=1e-9)
    assert logged["final_chi"] == summary.final_chi
    assert logged["rejected_commands"] == [0] * N and logged["inactive_events"] == 0


def test_herder_identity_ros_way(tmp_path, ros_env):
    shared = tmp_path / "robots.yaml"
    shared.write_text(
        "/**:\n  ros__parameters:\n    controller: vortex\n/robot6/herder:\n  ros__parameters:\n    id: 6\n"
    )
    cases = {
        "param": (["--ros-args", "-p", "id:=3", "-p", "controller:=vortex"], "herder 3 in /herder_3 with vortex"),
        "cli": (["--id", "5", "--controller", "vortex"], "herder 5 in /herder_5 with vortex"),
        "ns_file": (
            ["--ros-args", "-r", "__ns:=/robot6", "--params-file", str(shared)],
            "herder 6 in /robot6 with vortex",
        ),
    }
    procs = {
        k: ros2_run("shepherd_herder", "herder", args, ros_env, tmp_path / f"{k}.log") for k, (args, _) in cases.items()
    }
    try:
        end = time.monotonic() + 90
        while time.monotonic() < end and not all(
            cases[k][1] in log_text(tmp_path / f"{k}.log") or p.poll() is not None for k, p in procs.items()
        ):
            time.sleep(0.2)
        for k, p in procs.items():
            assert cases[k][1] in log_text(tmp_path / f"{k}.log"), f"{k}: {log_text(tmp_path / f'{k}.log')}"
    finally:
        stop(list(procs.values()))
    assert all(p.returncode == 0 for p in procs.values()), {k: p.returncode for k, p in procs.items()}


def test_main_job_launcher(tmp_path, domain_id):
    out = tmp_path / "run"
    cmd = [
        sys.executable,
        "-m",
        "shepherd_bringup.launcher",
        "--herders",
        "2",
        "--targets",
        "10",
        "--obstacles",
        "3",
        "--seed",
        "3",
        "--max-steps",
        "200",
        "--controller",
        "vortex",
        "--out",
        str(out),
        "--domain-id",
        str(domain_id),
        "--progress-every",
        "0.5",
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=170)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert "chi =" in proc.stdout and "final metrics" in proc.stdout
    record = json.loads((out / "metrics.jsonl").read_text().splitlines()[0])
    assert record["seed"] == 3 and record["steps"] == 200
    assert (out / "bag" / "metadata.yaml").is_file()
    assert json.loads((out / "analysis.json").read_text())["match"] and list(out.glob("*.png"))
    assert (
        out / "episode_0.gif"
    ).stat().st_size > 0 and f"animation: {out / 'episode_0.gif'}" in proc.stdout  # written by default


def test_herder_sensing_radius_changes_its_command(tmp_path, domain_id, ros_env):
    """One herder at (20, 0), a target 5 a.u. from it and one 30 a.u. away (farther from the goal,
    so chosen without a sensing radius): with sensing_radius 10 only the near one is visible."""
    from geometry_msgs.msg import TwistStamped
    from shepherd_msgs.msg import ObstacleSet, SwarmState

    from shepherd_core.controllers.vortex import VortexController
    from shepherd_core.geometry import Obstacles
    from shepherd_core.params import load_herding, load_params
    from shepherd_core.selection import single_herder_command
    from shepherd_sim import conversions, topics

    params = load_params()
    herders, targets = np.array([[20.0, 0.0]]), np.array([[15.0, 0.0], [20.0, 30.0]])
    centers, yaw = np.array([[-30.0, -30.0]]), np.array([0.7])
    xi = 10.0
    state = conversions.swarm_state_msg(
        conversions.SwarmArrays(
            stamp_ns=0,
            episode=0,
            step=0,
            t=0.0,
            herder_ids=np.array([0]),
            herder_active=np.array([True]),
            herders=herders,
            targets=targets,
            chi=0.0,
        )
    )
    listener = Listener(domain_id)
    pub_state = listener.node.create_publisher(SwarmState, topics.STATE, topics.stream_qos())
    pub_obstacles = listener.node.create_publisher(ObstacleSet, topics.OBSTACLES, topics.latched_qos())
    pub_obstacles.publish(conversions.obstacle_set_msg(0, centers, yaw, params))
    for ns in ("/unlimited", "/sensing"):
        listener.subscribe(f"{ns}/{topics.CMD_VEL}", TwistStamped, topics.stream_qos())
    args = ["--controller", "vortex", "--ros-args", "-p", "id:=0"]
    procs = [
        ros2_run("shepherd_herder", "herder", args + ["-r", "__ns:=/unlimited"], ros_env, tmp_path / "unlimited.log"),
        ros2_run(
            "shepherd_herder",
            "herder",
            args + ["-r", "__ns:=/sensing", "-p", f"sensing_radius:={xi}"],
            ros_env,
            tmp_path / "sensing.log",
        ),
    ]
    answers = {ns: listener.messages[f"{ns}/{topics.CMD_VEL}"] for ns in ("/unlimited", "/sensing")}
    try:

        def answered() -> bool:
            if pub_state.get_subscription_count() >= 2:
                pub_state.publish(state)  # each herder answers every copy; latecomers get a later one
            return all(answers.values())

        assert listener.spin_until(answered, 90), {
            p.args[-1]: log_text(tmp_path / f"{n}.log") for p, n in zip(procs, ("unlimited", "sensing"))
        }
    finally:
        stop(procs)
        listener.close()
    got = {ns: conversions.command_of(msgs[0])[1] for ns, msgs in answers.items()}
    obstacles = Obstacles(centers[None], yaw[None])
    controller = VortexController(params)
    herding = load_herding()
    expected_unlimited = single_herder_command(
        0, controller, herders[None], targets[None], obstacles, params, herding=herding
    )
    expected_sensing = single_herder_command(
        0, controller, herders[None], targets[None], obstacles, params, sensing_radius=xi, herding=herding
    )
    np.testing.assert_array_equal(got["/unlimited"], expected_unlimited)
    np.testing.assert_array_equal(got["/sensing"], expected_sensing)
    assert np.abs(expected_sensing - expected_unlimited).max() > 0.1  # the radius does change the command


def test_main_job_ctrl_c_stops_world_and_herders_first_and_leaves_a_readable_bag(tmp_path, domain_id):
    from shepherd_bag import bag
    from shepherd_bag.recorder_node import RECORDING_METADATA
    from shepherd_sim import topics

    out = tmp_path / "run"
    stdout = tmp_path / "launcher.out"
    cmd = [
        sys.executable,
        "-m",
        "shepherd_bringup.launcher",
        "--herders",
        "2",
        "--targets",
        "10",
        "--obstacles",
        "3",
        "--seed",
        "3",
        "--max-steps",
        "100000",
        "--controller",
        "vortex",
        "--out",
        str(out),
        "--domain-id",
        str(domain_id),
        "--progress-every",
        "0.2",
    ]
    with open(stdout, "w") as f:
        proc = subprocess.Popen(cmd, stdout=f, stderr=subprocess.STDOUT, text=True)

    def steps_done() -> int:  # from the launcher's progress lines "[episode 0] step     40  t = ..."
        return max([int(m) for m in re.findall(r"\] step +(\d+) ", stdout.read_text())], default=-1)

    try:
        end = time.monotonic() + 150
        while steps_done() < 20 and proc.poll() is None and time.monotonic() < end:  # mid-episode
            time.sleep(0.1)
        assert steps_done() >= 20, stdout.read_text()
        proc.send_signal(signal.SIGINT)
        rc = proc.wait(90)
    finally:
        stop([proc])
    text = stdout.read_text()
    assert rc == 128 + signal.SIGINT, text
    world_line = next(i for i, line in enumerate(text.splitlines()) if "world and herders stopped" in line)
    recorder_line = next(i for i, line in enumerate(text.splitlines()) if "recorder stopped" in line)
    assert world_line < recorder_line, text
    assert "recorder stopped (exit code 130)" in text  # by SIGINT, not killed: it closed the bag itself
    steps = [msg.step for _, _, msg in bag.iter_decoded(out / "bag", [topics.STATE])]
    assert len(steps) >= 20 and steps == list(range(len(steps)))  # the states up to the interruption, none missing
    assert bag.load_bag_metadata(out / "bag")["message_count"] == sum(c["count"] for c in bag.channels(out / "bag"))
    assert bag.read_metadata(out / "bag", RECORDING_METADATA)["interrupted"] == "SIGINT"


def test_main_job_realtime_mode(tmp_path, domain_id):
    """Realtime: one step per dt of wall time with the herders' last commands; periods are counted."""
    out = tmp_path / "run"
    cmd = [
        sys.executable,
        "-m",
        "shepherd_bringup.launcher",
        "--herders",
        "2",
        "--targets",
        "10",
        "--obstacles",
        "1",
        "--seed",
        "3",
        "--max-steps",
        "150",
        "--mode",
        "realtime",
        "--controller",
        "vortex",
        "--no-record",
        "--out",
        str(out),
        "--domain-id",
        str(domain_id),
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=170)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    record = json.loads((out / "metrics.jsonl").read_text().splitlines()[0])
    assert record["mode"] == "realtime" and record["steps"] == 150
    assert record["wall_s"] >= 0.9 * 150 * record["dt"]  # paced by the timer, not as fast as possible
    assert record["missed_fraction"] is not None and 0 <= record["missed_periods"] < 150
    assert record["mean_path_length"] > 0  # the herders' commands were integrated
