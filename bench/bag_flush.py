"""Cost of the recorder's periodic flush: write throughput and file size when a chunk ends every
K messages (a 1 s flush interval at a stream of K messages/s) against chunks ended by size alone.

Payload: bench/bag_writer.py's serialized 10H-100T SwarmStates (1.9 kB). zstd, 1 MiB chunks,
median of ``--repeats`` runs of ``--count`` messages including close().
Usage: nice -n 10 python bench/bag_flush.py [--count 20000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from bag_writer import state_pool
from shepherd_bag.bag import BagWriter
from shepherd_bag.schemas import qos_profile


def run(pool: list[bytes], count: int, every: int | None) -> tuple[float, int]:
    """(messages/s, file bytes) for one bag of ``count`` messages, flushed every ``every`` (None: by size only)."""
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        w = BagWriter(Path(tmp) / "b", flush_interval_s=0)
        cid = w.add_topic("/swarm/state", "shepherd_msgs/msg/SwarmState", [qos_profile(depth=1000)])
        for k in range(count):
            w.write(cid, k, pool[k % len(pool)])
            if every and k % every == every - 1:
                w.flush()
        w.close()
        return count / (time.perf_counter() - t0), w.path.stat().st_size


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--count", type=int, default=20000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    pool = state_pool()
    print("flush every | msg/s (median) | file MB")
    for every in (None, 1000, 300, 100, 30):
        runs = [run(pool, args.count, every) for _ in range(args.repeats)]
        rate = statistics.median(r for r, _ in runs)
        print(f"{every or 'size only (1 MiB)'} | {rate:,.0f} | {runs[0][1] / 1e6:.2f}")


if __name__ == "__main__":
    main()
