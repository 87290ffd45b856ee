"""`ros2 run shepherd_bag replay <bag> [--rate X] [--timing log|sim]`: republish a recorded bag.

For live viewers (Foxglove bridge, RViz on a full ROS install): every recorded message is
published again, raw (the recorded CDR bytes, no decode/re-encode), on its topic with its
recorded QoS (reliability and durability as offered when recorded; the obstacles stay latched,
transient local). Pacing: ``--timing log`` (default) keeps the recorded receive times,
``--timing sim`` follows the recorded /clock (one simulated second per wall second at rate 1),
both divided by ``--rate`` (2 = twice as fast). ``--wait-subscribers S`` first waits up to S
seconds until every topic has a subscriber (e.g. a recorder). Exit 0 when done, 130 on Ctrl-C, 2 on a bad bag.
"""

from __future__ import annotations

import argparse
import signal
import sys
import time

import rclpy
import yaml
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args
from rosgraph_msgs.msg import Clock

from shepherd_bag.bag import BagError, channels, iter_raw
from shepherd_bag.recorder_node import message_class
from shepherd_sim import conversions, topics
from shepherd_sim.ros_common import fail, shutdown, wait_for_all_acked

PROG = "replay"
DEFAULT_DEPTH = 1000  # when the recorded offer has no history depth (DDS does not advertise it)
ACK_TIMEOUT_S = 5.0  # at the end, wait this long at most for reliable readers to acknowledge everything


def qos_from_recorded(metadata: dict[str, str], latched_default: bool):
    """An rclpy QoSProfile from a channel's offered_qos_profiles (first profile), or the contract's."""
    profiles = yaml.safe_load(metadata.get("offered_qos_profiles") or "[]") or []
    if not profiles:
        return topics.latched_qos() if latched_default else topics.stream_qos()
    p = profiles[0]
    reliable = p.get("reliability") != "best_effort"
    latched = p.get("durability") == "transient_local"
    depth = int(p.get("depth") or 0) or (1 if latched else DEFAULT_DEPTH)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def parse_args(argv: list[str]) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog=PROG, description="Republish a recorded shepherd bag on its topics.")
    ap.add_argument("bag", help="bag directory (with metadata.yaml) or .mcap file")
    ap.add_argument("--rate", type=float, default=1.0, help="speed factor (default 1: as recorded)")
    ap.add_argument(
        "--timing", choices=("log", "sim"), default="log", help="pace by the recorded receive time or by /clock"
    )
    ap.add_argument(
        "--wait-subscribers",
        type=float,
        default=0.0,
        metavar="S",
        help="first wait up to S s until every topic has a subscriber",
    )
    args = ap.parse_args(argv)
    if not args.rate > 0:
        ap.error("--rate must be > 0")
    return args


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv if argv is None else argv
    args = parse_args(remove_ros_args(argv)[1:])
    stop: list[int] = []
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, _frame: stop.append(signum))
    node = None
    try:
        chans = channels(args.bag)
        node = rclpy.create_node(PROG)
        pubs = {
            c["topic"]: node.create_publisher(
                message_class(c["type"]), c["topic"], qos_from_recorded(c["metadata"], c["topic"] == topics.OBSTACLES)
            )
            for c in chans
        }
        deadline = time.monotonic() + args.wait_subscribers
        while any(p.get_subscription_count() < 1 for p in pubs.values()) and time.monotonic() < deadline and not stop:
            time.sleep(0.05)
        node.get_logger().info(
            f"replaying {sum(c['count'] for c in chans)} messages on {len(pubs)} topics from {args.bag} "
            f"(timing {args.timing}, rate {args.rate:g})"
        )
        t0_wall = time.monotonic()
        t0_bag = sim_ns = None
        count = 0
        for _, channel, message in iter_raw(args.bag):
            if stop:
                break
            if args.timing == "sim" and channel.topic == topics.CLOCK:
                sim_ns = conversions.stamp_to_ns(deserialize_message(message.data, Clock).clock)
            now_bag = message.log_time if args.timing == "log" else sim_ns
            if now_bag is not None:
                if t0_bag is None:  # the clock starts at the first paced message, not before the bag is opened
                    t0_bag, t0_wall = now_bag, time.monotonic()
                wait = t0_wall + (now_bag - t0_bag) / 1e9 / args.rate - time.monotonic()
                while wait > 0 and not stop:
                    time.sleep(min(wait, 0.1))
                    wait = t0_wall + (now_bag - t0_bag) / 1e9 / args.rate - time.monotonic()
            pubs[channel.topic].publish(bytes(message.data))
            count += 1
        unacked = wait_for_all_acked(pubs.values(), ACK_TIMEOUT_S)
        if unacked is not None:
            node.get_logger().warning(
                f"a reader of {unacked} did not acknowledge every message within {ACK_TIMEOUT_S:g} s"
            )
        print(f"{PROG}: published {count} messages", flush=True)
        return 128 + stop[0] if stop else 0
    except BagError as exc:
        return fail(PROG, str(exc))
    finally:
        shutdown(node)


if __name__ == "__main__":
    sys.exit(main())
