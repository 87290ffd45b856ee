"""Helpers for the ROS node tests: child processes, a synthetic policy, an in-process listener.

Not a test module (no test_ prefix). Each test passes its own ROS_DOMAIN_ID (conftest's
domain_id / ros_env fixtures); the listener uses its own rclpy context on that domain.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np


def ros2_run(package: str, executable: str, args: list[str], env: dict, log: Path) -> subprocess.Popen:
    """`ros2 run package executable args...` in its own session, stdout+stderr to ``log``."""
    with open(log, "wb") as f:
        return subprocess.Popen(
            ["ros2", "run", package, executable, *args],
            env=env,
            stdout=f,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            start_new_session=True,
        )


def stop(procs: list[subprocess.Popen], grace: float = 10.0) -> None:
    """SIGINT, then SIGKILL of the process group after ``grace`` s."""
    for p in procs:
        if p.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                p.send_signal(signal.SIGINT)
    end = time.monotonic() + grace
    for p in procs:
        try:
            p.wait(max(0.1, end - time.monotonic()))
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(p.pid, signal.SIGKILL)
            p.wait()


def synthetic_policy(path: Path) -> Path:
    """Export a seeded, randomly initialised actor (actions of order v_H) as a TorchScript policy."""
    import torch

    from shepherd_core.controllers.policy import export_policy
    from shepherd_core.learn.networks import ActorCritic
    from shepherd_core.params import load_params

    torch.manual_seed(0)
    agent = ActorCritic(load_params())
    with torch.no_grad():
        last = [m for m in agent.actor.modules() if isinstance(m, torch.nn.Linear)][-1]
        last.weight.mul_(100.0)  # the trainer's 0.01 output gain would make the herders crawl
    export_policy(agent.actor, agent.action_scale, path, {"source": "tests: seeded random actor"})
    return path


def log_text(path: Path) -> str:
    return "\n".join(line for line in path.read_text(errors="replace").splitlines() if "RTPS_TRANSPORT_SHM" not in line)


class Listener:
    """An rclpy node in its own context on ``domain``: records decoded messages per topic."""

    def __init__(self, domain: int, name: str = "test_listener") -> None:
        import rclpy
        from rclpy.context import Context

        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node(name, context=self.context)
        from rclpy.executors import SingleThreadedExecutor

        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.messages: dict[str, list] = {}

    def subscribe(self, topic: str, msg_type, qos, callback=None) -> None:
        self.messages.setdefault(topic, [])

        def on_message(msg) -> None:
            self.messages[topic].append(msg)
            if callback is not None:
                callback(msg)

        self.node.create_subscription(msg_type, topic, on_message, qos)

    def spin_until(self, predicate, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.05)
        return predicate()

    def close(self) -> None:
        self.node.destroy_node()
        self.context.try_shutdown()


def state_arrays(states: list) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(steps (K,), herders (K, N, 2), targets (K, M, 2)) from decoded SwarmState messages."""
    from shepherd_sim.conversions import swarm_arrays

    arrays = [swarm_arrays(m) for m in states]
    return (
        np.array([a.step for a in arrays]),
        np.stack([a.herders for a in arrays]),
        np.stack([a.targets for a in arrays]),
    )
