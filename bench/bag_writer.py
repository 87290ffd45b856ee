"""Bag writer throughput: raw state-sized CDR messages written per second.

Compares shepherd_bag.bag.BagWriter (the plain ``mcap`` Writer; chunk compression zstd, lz4 or
none) with the ``rosbags`` rosbag2 Writer (MCAP storage), if ``rosbags`` is importable (it is not a
project dependency: ``pip install --target DIR rosbags==0.11.9`` and put DIR on PYTHONPATH).
Payload: real serialized 10H-100T shepherd_msgs/SwarmStates (a pool of 256 along a random walk). Each figure is the
median over ``--repeats`` runs of ``--count`` messages, including close(). Needs the shepherd
environment (rclpy for serialization, the ament index for the schemas).

Usage: nice -n 10 python bench/bag_writer.py [--count 20000] [--repeats 3] [--out results/bag_writer]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from shepherd_bag.bag import BagWriter
from shepherd_bag.schemas import qos_profile
from shepherd_core.machine import machine_info


def state_pool(size: int = 256, herders: int = 10, targets: int = 100) -> list[bytes]:
    """``size`` serialized SwarmStates of the main job's size along a random walk (so compression
    sees step-to-step changes, as in a recording)."""
    from rclpy.serialization import serialize_message
    from shepherd_msgs.msg import SwarmState

    rng = np.random.default_rng(0)
    pos = rng.normal(size=(herders + targets, 2)) * 20.0
    pool = []
    for k in range(size):
        pos += 0.01 * rng.normal(size=pos.shape)
        msg = SwarmState(episode=0, step=k, t=0.01 * k, chi=0.5)
        msg.header.frame_id = "world"
        msg.herder_ids = list(range(herders))
        msg.herder_active = [True] * herders
        msg.herder_x, msg.herder_y = pos[:herders].T.tolist()
        msg.target_x, msg.target_y = pos[herders:].T.tolist()
        pool.append(serialize_message(msg))
    return pool


def time_bag_writer(data: list[bytes], count: int, compression: str, root: Path) -> float:
    t0 = time.perf_counter()
    with BagWriter(root / f"bw_{compression}", compression=compression) as bag:
        cid = bag.add_topic("/swarm/state", "shepherd_msgs/msg/SwarmState", [qos_profile(depth=1000)])
        for i in range(count):
            bag.write(cid, 10_000_000 * i, data[i % len(data)])
    return time.perf_counter() - t0


def time_rosbags(data: list[bytes], count: int, root: Path) -> float:
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    from shepherd_bag.schemas import message_definition

    store = get_typestore(Stores.ROS2_JAZZY)
    store.register(
        get_types_from_msg(
            message_definition("shepherd_msgs/msg/SwarmState").split("\n" + "=" * 80)[0], "shepherd_msgs/msg/SwarmState"
        )
    )
    t0 = time.perf_counter()
    with Writer(root / "rosbags", version=9, storage_plugin=StoragePlugin.MCAP) as bag:
        conn = bag.add_connection("/swarm/state", "shepherd_msgs/msg/SwarmState", typestore=store)
        for i in range(count):
            bag.write(conn, 10_000_000 * i, data[i % len(data)])
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--count", type=int, default=20000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default="results/bag_writer")
    args = ap.parse_args()
    machine = machine_info()
    data = state_pool()
    cases = {
        f"mcap_{c}": (lambda root, c=c: time_bag_writer(data, args.count, c, root)) for c in ("zstd", "lz4", "none")
    }
    try:
        import rosbags  # noqa: F401

        cases["rosbags_mcap"] = lambda root: time_rosbags(data, args.count, root)
    except ImportError:
        print("rosbags not importable: skipping it")
    results = {}
    for name, run in cases.items():
        secs = []
        for _ in range(args.repeats):
            with tempfile.TemporaryDirectory() as tmp:
                secs.append(run(Path(tmp)))
                size = sum(p.stat().st_size for p in Path(tmp).rglob("*.mcap"))
        results[name] = {"msgs_per_s": args.count / statistics.median(secs), "mcap_bytes": size}
        print(f"{name:14s} {results[name]['msgs_per_s']:9.0f} msg/s  {size / 1e6:7.2f} MB for {args.count} msgs")
    out = {
        "message_bytes": len(data[0]),
        "count": args.count,
        "repeats": args.repeats,
        "machine": machine,
        "loadavg_1min_after": os.getloadavg()[0],
        "results": results,
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out + ".json").write_text(json.dumps(out, indent=2) + "\n")
    print(f"message size {len(data[0])} B; wrote {args.out}.json")


if __name__ == "__main__":
    main()
