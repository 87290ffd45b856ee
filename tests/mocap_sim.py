"""A simulated motion-capture system for the pose-bridge tests and bench: the world's true state in,
per-agent ``geometry_msgs/PoseStamped`` in metres out, with noise, latency and dropped poses.

Run as a node (not a test module)::

    python tests/mocap_sim.py --ros-args -p layout_file:=lab.yaml -p noise_m:=0.002 -p latency_s:=0.02 \\
        -p drop_rate:=0.01 -p seed:=1

It reads the true SwarmState on ``truth_topic`` (a world started with ``-r /swarm/state:=/truth/state``;
keep last 1, so a slow capture skips states rather than lagging), and for each state and each agent of
the lab layout publishes ``layout.to_m(position)`` plus Gaussian noise (``noise_m``, m, per axis;
``noise_yaw``, rad) in the layout's frame on ``/herder_<i>/pose`` / ``/target_<j>/pose``, stamped with
the ROS clock when the state arrived (the capture time) and sent ``latency_s`` later; each pose is
dropped with probability ``drop_rate`` (seeded by ``seed``). The poses of ``stop_herders`` /
``stop_targets`` stop ``stop_after_s`` after the first state (a robot that left the capture volume).
QoS: best effort, keep last 5 (the sensor-data profile mocap drivers use). At exit (SIGINT) it writes
``summary_path``: published and dropped poses per agent, and the (stamp, true step) of every capture, so
that a test can pair each pose with the truth it shows; with ``record_poses`` also every pose it sent
((stamp, x, y) per agent; small runs only).

:func:`write_world_layout` writes the lab layout of a simulated episode (the world's obstacles for
its seed, in metres), so that the bridge's obstacles are the world's.
"""

from __future__ import annotations

import collections
import json
import sys
import time
from pathlib import Path

import numpy as np
import yaml

SRC = Path(__file__).resolve().parent.parent / "ros2_ws" / "src"


def write_world_layout(
    path: Path,
    num_herders: int,
    num_targets: int,
    num_obstacles: int,
    seed: int,
    goal_m: tuple[float, float] = (1.5, 1.0),
    scale: float | None = None,
    frame: str = "mocap",
) -> Path:
    """Write the lab layout YAML of the world's episode ``seed`` (N, M, C as the world's): its
    obstacles in metres about ``goal_m``, herders 0..N-1, targets 0..M-1; scale default v_max / v_H."""
    from shepherd_core.params import load_params
    from shepherd_core.scenario import sample_scenario
    from shepherd_sim.lab_layout import TURTLEBOT3_BURGER_MAX_SPEED, lab_layout_dict, natural_scale

    params = load_params()
    obstacles = sample_scenario(np.random.default_rng(seed), num_herders, num_targets, num_obstacles, params).obstacles
    scale = natural_scale(TURTLEBOT3_BURGER_MAX_SPEED, params) if scale is None else scale
    layout = lab_layout_dict(
        frame,
        scale,
        goal_m,
        obstacles.centers[0],
        obstacles.yaw[0],
        list(range(num_herders)),
        list(range(num_targets)),
        params,
    )
    Path(path).write_text(yaml.safe_dump(layout, sort_keys=False))
    return Path(path)


def main(argv: list[str] | None = None) -> int:
    import rclpy
    from geometry_msgs.msg import PoseStamped
    from rclpy.executors import ExternalShutdownException
    from shepherd_msgs.msg import SwarmState

    from shepherd_core.params import load_params
    from shepherd_sim import conversions, topics
    from shepherd_sim.lab_layout import load_lab_layout
    from shepherd_sim.pose_bridge import pose_qos
    from shepherd_sim.pose_messages import pose_stamped_cdr
    from shepherd_sim.ros_common import declare, fail, shutdown, spin_while, steady_clock

    rclpy.init(args=sys.argv if argv is None else argv)
    node = rclpy.create_node("mocap_sim")
    try:
        p = {
            name: declare(node, name, default, read_only=True)
            for name, default in (
                ("layout_file", ""),
                ("truth_topic", "/truth/state"),
                ("herder_topic", "/herder_{id}/pose"),
                ("target_topic", "/target_{id}/pose"),
                ("noise_m", 0.0),
                ("noise_yaw", 0.0),
                ("latency_s", 0.0),
                ("drop_rate", 0.0),
                ("seed", 0),
                ("stop_after_s", -1.0),
                ("stop_herders", [-1]),
                ("stop_targets", [-1]),
                ("summary_path", ""),
                ("record_poses", False),
            )
        }
        layout = load_lab_layout(p["layout_file"], load_params())
    except Exception as exc:
        shutdown(node)
        return fail("mocap_sim", str(exc))
    rng = np.random.default_rng(p["seed"])
    qos = pose_qos()
    agents = [("herder", p["herder_topic"], layout.herder_ids), ("target", p["target_topic"], layout.target_ids)]
    pubs = {
        kind: [node.create_publisher(PoseStamped, t.format(id=int(i)), qos) for i in ids] for kind, t, ids in agents
    }
    stopped = {
        "herder": np.isin(layout.herder_ids, p["stop_herders"]),
        "target": np.isin(layout.target_ids, p["stop_targets"]),
    }
    published = {kind: np.zeros(len(ids), dtype=np.int64) for kind, _, ids in agents}
    dropped = {kind: np.zeros(len(ids), dtype=np.int64) for kind, _, ids in agents}
    queue: collections.deque = collections.deque()  # (due monotonic s, publisher, bytes, kind, index)
    state = {"first": None, "truth": 0}
    captures: list[tuple[int, int]] = []  # (stamp ns of the poses, step of the true state they show)
    sent: dict = {kind: [[] for _ in ids] for kind, _, ids in agents}  # record_poses: [stamp ns, x m, y m] per pose

    def send(item) -> None:
        _, pub, data, kind, k = item
        pub.publish(data)
        published[kind][k] += 1

    def release() -> None:
        now = time.monotonic()
        while queue and queue[0][0] <= now:
            send(queue.popleft())

    def on_truth(data: bytes) -> None:
        truth = conversions.swarm_arrays_cdr(data)
        # the stamp first: a pose is then never sent less than latency_s after its stamp, even where
        # the process is preempted between the two clock reads (a loaded host: 19.78 ms in one CI run)
        stamp = node.get_clock().now().nanoseconds
        now = time.monotonic()
        state["first"] = now if state["first"] is None else state["first"]
        state["truth"] += 1
        captures.append((stamp, truth.step))
        stopping = p["stop_after_s"] >= 0 and now - state["first"] >= p["stop_after_s"]
        for kind, points, yaw in (("herder", truth.herders, truth.yaw()), ("target", truth.targets, None)):
            n = len(pubs[kind])
            xy = layout.to_m(points[:n]) + rng.normal(0.0, 1.0, (n, 2)) * p["noise_m"]
            heading = (np.zeros(n) if yaw is None else yaw[:n]) + rng.normal(0.0, 1.0, n) * p["noise_yaw"]
            drop = rng.random(n) < p["drop_rate"]
            for k in range(n):
                if stopping and stopped[kind][k]:
                    continue
                if drop[k]:
                    dropped[kind][k] += 1
                    continue
                if p["record_poses"]:
                    sent[kind][k].append((stamp, float(xy[k, 0]), float(xy[k, 1])))
                item = (
                    now + p["latency_s"],
                    pubs[kind][k],
                    pose_stamped_cdr(stamp, layout.frame, *xy[k], heading[k]),
                    kind,
                    k,
                )
                if p["latency_s"] > 0:
                    queue.append(item)
                else:
                    send(item)

    # A camera captures the newest state: keep last 1, so a mocap sim that falls behind (25+ agents, Python,
    # a loaded host) skips frames instead of replaying a backlog (a deep queue once held poses 10 s old).
    node.create_subscription(SwarmState, p["truth_topic"], on_truth, topics.fresh_qos(), raw=True)
    if p["latency_s"] > 0:
        node.create_timer(0.001, release, clock=steady_clock())
    node.get_logger().info(
        f"mocap sim: {p['truth_topic']} -> {len(layout.herder_ids)} herder and {len(layout.target_ids)} target poses "
        f"in frame '{layout.frame}', noise {p['noise_m']:g} m, latency {p['latency_s']:g} s, drops {p['drop_rate']:g}"
    )
    executor = rclpy.executors.SingleThreadedExecutor()
    executor.add_node(node)
    try:
        spin_while(executor, period_s=0.001 if p["latency_s"] > 0 else 0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if p["summary_path"]:
            summary = {
                "truth_states": state["truth"],
                "captures": captures,
                **({"poses": sent} if p["record_poses"] else {}),
                **{f"{kind}s_published": published[kind].tolist() for kind in pubs},
                **{f"{kind}s_dropped": dropped[kind].tolist() for kind in pubs},
            }
            Path(p["summary_path"]).write_text(json.dumps(summary))
        shutdown(node)
    return 0


if __name__ == "__main__":
    sys.exit(main())
