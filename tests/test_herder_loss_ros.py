"""Herder loss over ROS: a herder process killed mid-episode (SIGKILL) becomes inactive in the
world's state, the others stop treating it as a competitor and the episode still gathers; a
herder restarted under the same id rejoins (active again) and the episode gathers."""

from __future__ import annotations

import json
import os
import signal

import numpy as np
import pytest

from ros_nodes_helpers import Listener, ros2_run, stop

pytestmark = pytest.mark.ros

# 3 policy herders (the committed model), one obstacle; herder 1 is lost at step KILL_STEP. The
# evaluator on seed 1 with 10 targets: t_g 2672 steps with 3 herders, 4506 when one of them stops at
# 3 s (scripts/evaluate --herders 3 --targets 10 --obstacles 1 --seed 1 --episodes 1 --kill 1 --kill-at 3).
# The restart test uses 30 targets (t_g ~11000 steps with 3 herders): the episode must outlast the
# seconds a new herder process needs to start and be discovered.
N, C, SEED, MAX_STEPS, KILL_STEP, VICTIM = 3, 1, 1, 30000, 300, 1


def world_yaml(tmp_path, M: int) -> tuple:
    metrics = tmp_path / "metrics.jsonl"
    path = tmp_path / "world.yaml"
    path.write_text(
        "/world:\n  ros__parameters:\n"
        f"    num_herders: {N}\n    num_targets: {M}\n    num_obstacles: {C}\n    seed: {SEED}\n"
        f"    max_steps: {MAX_STEPS}\n    episodes: 1\n    startup_timeout_s: 120.0\n    herder_timeout_s: 1.0\n"
        f"    extra_state_subscribers: 1\n    metrics_path: {metrics}\n"
    )
    return path, metrics


def start_herder(i: int, env: dict, tmp_path, tag: str = ""):
    return ros2_run("shepherd_herder", "herder", ["--id", str(i)], env, tmp_path / f"herder_{i}{tag}.log")


def active_flags(listener: Listener) -> np.ndarray:
    """(K, N) herder_active of every state received so far."""
    from shepherd_sim.conversions import swarm_arrays

    from shepherd_sim import topics

    return np.array([swarm_arrays(m).herder_active for m in listener.messages[topics.STATE]])


def run_with_loss(tmp_path, env, M: int, restart: bool) -> tuple[dict, np.ndarray]:
    from shepherd_msgs.msg import SwarmState

    from shepherd_sim import topics

    yaml_path, metrics = world_yaml(tmp_path, M)
    listener = Listener(int(env["ROS_DOMAIN_ID"]))
    listener.subscribe(topics.STATE, SwarmState, topics.stream_qos())
    states = listener.messages[topics.STATE]
    herders = [start_herder(i, env, tmp_path) for i in range(N)]
    procs = list(herders)
    try:
        assert listener.spin_until(
            lambda: all(listener.node.count_publishers(topics.herder_cmd_topic(i)) >= 1 for i in range(N)), 120
        ), "herders never advertised cmd_vel"
        world = ros2_run(
            "shepherd_sim", "world", ["--ros-args", "--params-file", str(yaml_path)], env, tmp_path / "world.log"
        )
        procs.append(world)
        assert listener.spin_until(lambda: len(states) >= KILL_STEP or world.poll() is not None, 180), (
            "the episode never reached the kill step"
        )
        assert world.poll() is None, "the episode ended before the herder was lost"
        os.killpg(herders[VICTIM].pid, signal.SIGKILL)
        herders[VICTIM].wait()
        assert listener.spin_until(lambda: len(states) and not active_flags(listener)[-1][VICTIM], 60), (
            "the world never marked the killed herder inactive"
        )
        if restart:
            procs.append(start_herder(VICTIM, env, tmp_path, "_restarted"))
            assert listener.spin_until(lambda: world.poll() is not None or active_flags(listener)[-1][VICTIM], 120), (
                "the restarted herder never rejoined"
            )
        assert listener.spin_until(lambda: world.poll() is not None, 600), "world did not finish"
        listener.spin_until(lambda: False, 1.0)
        assert world.returncode == 0, (tmp_path / "world.log").read_text()[-2000:]
        return json.loads(metrics.read_text().splitlines()[-1]), active_flags(listener)
    finally:
        stop(procs)
        listener.close()


def test_episode_gathers_after_a_herder_is_killed(tmp_path, ros_env):
    record, active = run_with_loss(tmp_path, ros_env, 10, restart=False)
    assert record["success"], record
    lost = np.flatnonzero(~active[:, VICTIM])
    assert lost.size and active[lost[0] :, VICTIM].sum() == 0, "the killed herder came back"
    assert active[:, [i for i in range(N) if i != VICTIM]].all(), "a live herder was marked inactive"


def test_a_restarted_herder_rejoins_and_the_episode_gathers(tmp_path, ros_env):
    record, active = run_with_loss(tmp_path, ros_env, 30, restart=True)
    assert record["success"], record
    lost = np.flatnonzero(~active[:, VICTIM])
    assert lost.size, "the herder was never marked inactive"
    assert active[lost[-1] + 1 :, VICTIM].all() and lost[-1] + 1 < len(active), (
        "the restarted herder did not rejoin for the rest of the episode"
    )
