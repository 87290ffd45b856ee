"""Recorder hot path: raw SwarmState messages received per second, by executor and callback kind.

A child process publishes ``--count`` serialized 10H-100T SwarmStates on /swarm/state (stream QoS,
reliable, depth 1000) as fast as it can; this process receives them with a raw subscription and
writes them to a BagWriter, with
  single+info  SingleThreadedExecutor, callback(data, message_info) (receive/source timestamps)
  single       SingleThreadedExecutor, callback(data)
  events       rclpy.experimental.EventsExecutor, callback(data)
(EventsExecutor with a message-info callback fails in rclpy 7.1.6: "SystemError: null argument
to internal routine".) Reports received/s over the stream and the fraction received. Needs the
shepherd environment; run on its own ROS_DOMAIN_ID.

Usage: nice -n 10 python bench/recorder_executor.py [--count 20000] [--out results/recorder_executor]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from shepherd_core.machine import machine_info

PUBLISHER = r"""
import sys, time, rclpy
from rclpy.serialization import serialize_message
sys.path.insert(0, sys.argv[2])
from bag_writer import state_pool
from shepherd_msgs.msg import SwarmState
from shepherd_sim import topics
rclpy.init()
node = rclpy.create_node('bench_pub')
pub = node.create_publisher(SwarmState, topics.STATE, topics.stream_qos())
from rclpy.serialization import deserialize_message
pool = [deserialize_message(b, SwarmState) for b in state_pool(16)]
while pub.get_subscription_count() < 1:
    rclpy.spin_once(node, timeout_sec=0.05)
time.sleep(0.5)
for i in range(int(sys.argv[1])):
    pub.publish(pool[i % len(pool)])
time.sleep(2.0)
"""


def run_case(kind: str, count: int) -> dict:
    import rclpy
    from shepherd_msgs.msg import SwarmState
    from shepherd_sim import topics
    from shepherd_bag.bag import BagWriter
    from shepherd_bag.schemas import qos_profile

    rclpy.init()
    node = rclpy.create_node("bench_recorder")
    times: list[float] = []
    with tempfile.TemporaryDirectory() as tmp:
        bag = BagWriter(Path(tmp) / "bag")
        cid = bag.add_topic(topics.STATE, "shepherd_msgs/msg/SwarmState", [qos_profile(depth=1000)])
        if kind == "single+info":

            def cb(data, info):
                bag.write(cid, info["received_timestamp"], data, info["source_timestamp"])
                times.append(time.perf_counter())
        else:

            def cb(data):
                bag.write(cid, time.time_ns(), data)
                times.append(time.perf_counter())

        node.create_subscription(SwarmState, topics.STATE, cb, topics.stream_qos(), raw=True)
        if kind == "events":
            from rclpy.experimental import EventsExecutor

            ex = EventsExecutor()
        else:
            from rclpy.executors import SingleThreadedExecutor

            ex = SingleThreadedExecutor()
        ex.add_node(node)
        child = subprocess.Popen([sys.executable, "-c", PUBLISHER, str(count), str(Path(__file__).parent)])
        deadline = time.monotonic() + 60
        while child.poll() is None and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
        child.wait()
        bag.close()
    node.destroy_node()
    rclpy.try_shutdown()
    rate = (len(times) - 1) / (times[-1] - times[0]) if len(times) > 1 else 0.0
    return {"received": len(times), "fraction": len(times) / count, "msgs_per_s": rate}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--count", type=int, default=20000)
    ap.add_argument("--cases", default="single+info,single,events")
    ap.add_argument("--out", default="results/recorder_executor")
    args = ap.parse_args()
    machine = machine_info()
    results = {}
    for kind in args.cases.split(","):
        results[kind] = run_case(kind, args.count)
        r = results[kind]
        print(
            f"{kind:12s} {r['msgs_per_s']:8.0f} msg/s received, "
            f"{r['received']}/{args.count} ({100 * r['fraction']:.1f} %)"
        )
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out + ".json").write_text(
        json.dumps(
            {"count": args.count, "machine": machine, "loadavg_1min_after": os.getloadavg()[0], "results": results},
            indent=2,
        )
        + "\n"
    )


if __name__ == "__main__":
    main()
