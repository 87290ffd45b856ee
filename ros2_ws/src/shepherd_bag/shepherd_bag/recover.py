"""``scripts/recover BAG [--out DIR]``: rewrite a bag the recorder never closed as a well-formed bag.

A recorder killed with SIGKILL leaves an MCAP file without summary or footer and no
metadata.yaml. This reads it front to back up to its last complete chunk and writes every message
found there, with its channels, schemas, QoS and the run's metadata records, plus a
``shepherd_recovery`` record (messages, readable bytes, where the read stopped), into a finished
MCAP file and metadata.yaml (:func:`recover`). In place by default (the original
is kept as ``<file>.mcap.truncated``), or into a new bag directory ``--out``.
Exit 0 (also when there is nothing to recover), 2 on unreadable input.
"""

from __future__ import annotations

import argparse
import os
import pathlib
import sys

import yaml

from shepherd_bag.bag import (
    RECOVERY_METADATA,
    BagWriter,
    SequentialRead,
    Truncation,
    mcap_path,
    read_sequential,
    truncation,
)
from shepherd_bag.errors import BagError

PROG = "recover"


def _copy_records(seq: SequentialRead, writer: BagWriter, source: Truncation | None, source_name: str) -> None:
    """Channels (with their schemas and QoS), metadata records and messages of ``seq`` into ``writer``."""
    new_id = {}
    for cid, ch in sorted(seq.channels.items()):
        schema = seq.schemas.get(ch.schema_id)
        if schema is None:
            raise BagError(f"{source_name}: channel {ch.topic} has no schema record")
        qos = yaml.safe_load(ch.metadata.get("offered_qos_profiles") or "[]") or []
        new_id[cid] = writer.add_topic(
            ch.topic, schema.name, qos, ch.metadata.get("topic_type_hash", ""), schema_text=schema.data
        )
    for name, data in seq.metadata:
        if name not in ("rosbag2", RECOVERY_METADATA):  # rosbag2's record is rewritten at close
            writer.add_metadata(name, data)
    if source is not None:
        writer.add_metadata(
            RECOVERY_METADATA,
            {
                "source": source_name,
                "messages": source.messages,
                "readable_bytes": source.readable_bytes,
                "file_bytes": source.file_bytes,
                "last_log_time_ns": source.last_log_time_ns if source.last_log_time_ns is not None else "",
                "reason": source.reason,
            },
        )
    for m in seq.messages:
        writer.write(new_id[m.channel_id], m.log_time, m.data, m.publish_time)


def recover(
    bag: str | os.PathLike, out: str | os.PathLike | None = None
) -> tuple[pathlib.Path, Truncation | None] | None:
    """Rewrite a bag whose MCAP file was not closed (or that lacks metadata.yaml) as a well-formed bag.

    Every message of the complete chunks is kept, in file order, with its channel, schema and QoS,
    the run's metadata records and a ``shepherd_recovery`` record saying what was recovered.
    ``out`` None: in place (the unreadable original is kept as ``<file>.mcap.truncated``); else a
    new bag directory. Returns (bag directory, what the read recovered), or None when the bag is
    already complete (MCAP footer and metadata.yaml present).
    """
    src = mcap_path(bag)
    bag_dir = src.parent
    trunc = truncation(src)
    if trunc is None and (bag_dir / "metadata.yaml").is_file():
        return None
    seq = read_sequential(src)
    if out is not None:
        with BagWriter(out, flush_interval_s=0) as writer:
            _copy_records(seq, writer, trunc, src.name)
        return writer.bag_dir, trunc
    tmp = bag_dir / ".recovering"
    if tmp.exists():
        for leftover in tmp.iterdir():  # a recovery that was itself interrupted
            leftover.unlink()
    with BagWriter(tmp, flush_interval_s=0, file_name=src.name) as writer:
        _copy_records(seq, writer, trunc, src.name)
    kept = src.with_name(src.name + ".truncated")
    src.replace(kept)
    (tmp / src.name).replace(src)
    (tmp / "metadata.yaml").replace(bag_dir / "metadata.yaml")
    tmp.rmdir()
    if trunc is None:
        kept.unlink()  # the MCAP file was complete: only metadata.yaml was missing
    return bag_dir, trunc


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog=PROG, description="Rewrite a truncated shepherd bag (recorder killed) as a well-formed bag."
    )
    ap.add_argument("bag", help="bag directory or .mcap file")
    ap.add_argument("--out", help="write the recovered bag into this new directory instead of in place")
    args = ap.parse_args(argv)
    try:
        result = recover(args.bag, args.out)
    except (BagError, OSError) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    if result is None:
        print(f"{PROG}: {args.bag} is complete (MCAP summary and metadata.yaml present): nothing to recover")
        return 0
    bag_dir, trunc = result
    what = trunc.describe() if trunc is not None else "the MCAP file was complete; metadata.yaml was missing"
    print(f"{PROG}: {what}")
    print(f"{PROG}: wrote {bag_dir} (well-formed MCAP and metadata.yaml)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
