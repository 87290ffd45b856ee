"""Cost of one rclpy publish on this host: no reader vs a reader in another process.

The floor under the ROS lockstep rate: every lockstep step sends one SwarmState to each herder
process and one TwistStamped per herder to the world, each a publish to a reader in another
process. Measures the wall time of ``publisher.publish(msg)`` (median and p90 over --count
publishes, 1 ms apart) for a TwistStamped and a 10H-100T SwarmState, reliable (the lockstep QoS)
and best effort, with no reader and with one reader process, under the fleet DDS profile the
launcher uses. Runs on its own ROS_DOMAIN_ID (default 77).

Usage (repository root, after source scripts/env.sh):
  nice -n 10 python bench/dds_publish.py [--count 3000] [--out results/dds_publish]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "ros2_ws/src/shepherd_bringup"))

TOPIC = "/bench_dds_publish"


def message(kind: str):
    """A TwistStamped, or a SwarmState of 10 herders and 100 targets."""
    if kind == "TwistStamped":
        from geometry_msgs.msg import TwistStamped

        return TwistStamped()
    from shepherd_sim import conversions

    rng = np.random.default_rng(0)
    return conversions.swarm_state_msg(
        conversions.SwarmArrays(
            0, 0, 0, 0.0, np.arange(10), np.ones(10, bool), rng.normal(size=(10, 2)), rng.normal(size=(100, 2)), 0.5
        )
    )


def msg_type(kind: str):
    if kind == "TwistStamped":
        from geometry_msgs.msg import TwistStamped

        return TwistStamped
    from shepherd_msgs.msg import SwarmState

    return SwarmState


def qos(reliability: str):
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=getattr(ReliabilityPolicy, reliability))


def subscriber(kind: str, reliability: str, seconds: float) -> int:
    """The reader process: count messages until ``seconds`` pass."""
    import rclpy
    from rclpy.executors import ExternalShutdownException

    rclpy.init()
    node = rclpy.create_node("bench_dds_reader")
    node.create_subscription(msg_type(kind), TOPIC, lambda m: None, qos(reliability))
    end = time.monotonic() + seconds
    try:
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):  # SIGTERM from the writer: done
        pass
    rclpy.try_shutdown()
    return 0


def publish_times(kind: str, reliability: str, readers: int, count: int) -> dict:
    """Median and p90 wall time [us] of one publish with ``readers`` (0 or 1) reader processes."""
    import rclpy

    proc = None
    if readers:
        proc = subprocess.Popen([sys.executable, __file__, "--reader", kind, reliability, str(count * 0.002 + 20)])
    node = rclpy.create_node("bench_dds_writer")
    pub = node.create_publisher(msg_type(kind), TOPIC, qos(reliability))
    end = time.monotonic() + 20
    while pub.get_subscription_count() < readers and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    time.sleep(1.0)  # discovery settles
    msg, times = message(kind), []
    for _ in range(count):
        t0 = time.perf_counter()
        pub.publish(msg)
        times.append(time.perf_counter() - t0)
        time.sleep(0.001)
    node.destroy_node()
    if proc is not None:
        proc.terminate()
        proc.wait()
    return {
        "message": kind,
        "reliability": reliability,
        "readers": readers,
        "median_us": float(np.median(times) * 1e6),
        "p90_us": float(np.percentile(times, 90) * 1e6),
    }


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] == "--reader":
        return subscriber(argv[1], argv[2], float(argv[3]))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=3000)
    ap.add_argument("--domain", type=int, default=77)
    ap.add_argument("--out", default="results/dds_publish")
    args = ap.parse_args(argv)
    from shepherd_bringup.launcher import dds_env

    os.environ.update({**dds_env(ROOT), "ROS_DOMAIN_ID": str(args.domain)})
    import rclpy

    from shepherd_core.machine import machine_info

    machine = machine_info()
    rclpy.init()
    rows = []
    for kind in ("TwistStamped", "SwarmState"):
        for reliability in ("RELIABLE", "BEST_EFFORT"):
            for readers in (0, 1):
                rows.append(publish_times(kind, reliability, readers, args.count))
                print(rows[-1], flush=True)
    rclpy.try_shutdown()
    out = Path(args.out)
    out.with_suffix(".json").write_text(
        json.dumps(
            {"command": "python bench/dds_publish.py " + " ".join(argv), "machine": machine, "rows": rows}, indent=1
        )
        + "\n"
    )
    lines = [
        "# One rclpy publish: no reader vs a reader in another process",
        "",
        f"Command: `nice -n 10 python bench/dds_publish.py {' '.join(argv)}`  ",
        f"Machine: {machine['cpu']}, {machine['usable_cores']} cores, load average at start "
        f"{machine['load_avg_at_start']}; fleet DDS profile (UDPv4 loopback).",
        "",
        "| message | reliability | reader processes | publish median [us] | p90 [us] |",
        "|---|---|---:|---:|---:|",
    ]
    lines += [
        f"| {r['message']} | {r['reliability'].lower()} | {r['readers']} | {r['median_us']:.0f} | {r['p90_us']:.0f} |"
        for r in rows
    ]
    out.with_suffix(".md").write_text("\n".join(lines) + "\n")
    print(f"wrote {out.with_suffix('.md')} and .json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
