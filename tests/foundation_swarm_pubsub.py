"""Publisher / subscriber processes for the cross-process SwarmState test.

    python foundation_swarm_pubsub.py pub --herders 10 --targets 100 --seed 7 [--timeout 30]
    python foundation_swarm_pubsub.py sub --out FILE [--timeout 30]

`pub` publishes the same deterministic SwarmState on /swarm/state every 50 ms until a subscriber
has matched and gone again, or the timeout. `sub` writes the first SwarmState it receives to FILE
as JSON (every field, arrays as lists) and exits 0; exit 2 on timeout.
"""

import argparse
import json
import math
import random
import sys
import time


def make_state(n_herders, n_targets, seed):
    """A SwarmState with full-precision pseudo-random values (same for the same arguments)."""
    from shepherd_msgs.msg import SwarmState

    rng = random.Random(seed)
    msg = SwarmState()
    msg.header.stamp.sec = 1234
    msg.header.stamp.nanosec = 567_890_123
    msg.header.frame_id = "world"
    msg.episode = 4_000_000_000
    msg.step = 2**40 + 12345
    msg.t = 1234.567890123
    msg.herder_ids = [rng.randrange(2**32) for _ in range(n_herders)]
    msg.herder_active = [rng.random() < 0.5 for _ in range(n_herders)]
    msg.herder_x = [rng.uniform(-60.0, 60.0) for _ in range(n_herders)]
    msg.herder_y = [rng.uniform(-60.0, 60.0) for _ in range(n_herders)]
    msg.target_x = [rng.uniform(-60.0, 60.0) for _ in range(n_targets)]
    msg.target_y = [rng.uniform(-60.0, 60.0) for _ in range(n_targets)]
    msg.chi = math.pi / 10
    return msg


def to_plain(msg):
    """Message -> nested dict of plain Python values (arrays as lists)."""
    if hasattr(msg, "get_fields_and_field_types"):
        return {name: to_plain(getattr(msg, name)) for name in msg.get_fields_and_field_types()}
    if isinstance(msg, (list, tuple)) or type(msg).__name__ in ("array", "ndarray"):
        return [to_plain(v) for v in msg]
    if hasattr(msg, "item"):  # numpy scalar
        return msg.item()
    return msg


def _qos():
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=10, history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE)


def run_pub(args):
    import rclpy

    msg = make_state(args.herders, args.targets, args.seed)
    rclpy.init()
    try:
        node = rclpy.create_node("foundation_swarm_pub")
        pub = node.create_publisher(type(msg), "/swarm/state", _qos())
        seen = False
        deadline = time.monotonic() + args.timeout
        while time.monotonic() < deadline:
            n = pub.get_subscription_count()
            if n > 0:
                seen = True
                pub.publish(msg)
            elif seen:
                return 0
            time.sleep(0.05)
        return 0 if seen else 2
    finally:
        rclpy.try_shutdown()


def run_sub(args):
    import rclpy
    from shepherd_msgs.msg import SwarmState

    received = []
    rclpy.init()
    try:
        node = rclpy.create_node("foundation_swarm_sub")
        node.create_subscription(SwarmState, "/swarm/state", received.append, _qos())
        deadline = time.monotonic() + args.timeout
        while not received and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)
        if not received:
            print("no SwarmState received before the timeout", file=sys.stderr)
            return 2
        with open(args.out, "w") as f:
            json.dump(to_plain(received[0]), f)
        return 0
    finally:
        rclpy.try_shutdown()


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="mode", required=True)
    p = sub.add_parser("pub")
    p.add_argument("--herders", type=int, default=10)
    p.add_argument("--targets", type=int, default=100)
    p.add_argument("--seed", type=int, default=7)
    p.add_argument("--timeout", type=float, default=30.0)
    s = sub.add_parser("sub")
    s.add_argument("--out", required=True)
    s.add_argument("--timeout", type=float, default=30.0)
    args = parser.parse_args(argv)
    return run_pub(args) if args.mode == "pub" else run_sub(args)


if __name__ == "__main__":
    sys.exit(main())
