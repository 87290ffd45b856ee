"""``scripts/recover BAG [--out DIR]``: rewrite a bag the recorder never closed as a well-formed bag.

A recorder killed with SIGKILL leaves an MCAP file without summary or footer and no
metadata.yaml. This reads it front to back up to its last complete chunk and writes every message
found there, with its channels, schemas, QoS and the run's metadata records, plus a
``shepherd_recovery`` record (messages, readable bytes, where the read stopped), into a finished
MCAP file and metadata.yaml (:func:`shepherd_bag.bag.recover`). In place by default (the original
is kept as ``<file>.mcap.truncated``), or into a new bag directory ``--out``.
Exit 0 (also when there is nothing to recover), 2 on unreadable input.
"""

from __future__ import annotations

import argparse
import sys

from shepherd_bag.bag import BagError, recover

PROG = "recover"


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
