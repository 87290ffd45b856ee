"""Run the manifest's commands (results/MANIFEST.yaml) to regenerate the release records.

    scripts/reproduce_results                       # every record and figure entry, in order
    scripts/reproduce_results --only hold,fig4      # some entries
    scripts/reproduce_results --kind benchmark      # the benchmarks (timings of this CPU)
    scripts/reproduce_results --list                # what would run, without running it

Each command runs from the repository root in the shepherd environment and writes the files its
entry lists. Afterwards `git diff --stat results/` shows what changed; `python -m
shepherd_core.evaluation.compare HEAD` compares the new records with the committed ones.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time

from manifest import KINDS, ROOT, Entry, load


def chosen(entries: list[Entry], only: str | None, kinds: list[str]) -> list[Entry]:
    """The entries to run: by id (``only``, comma-separated), else by kind. Raises ValueError on an unknown id."""
    if only:
        ids = only.split(",")
        unknown = sorted(set(ids) - {e.id for e in entries})
        if unknown:
            raise ValueError(f"unknown entry {', '.join(unknown)} (see --list)")
        return [e for e in entries if e.id in ids]
    return [e for e in entries if e.kind in kinds]


def run(entry: Entry, index: int, total: int) -> int:
    """Run one entry's command in bash from the repository root; its exit code."""
    print(f"[{index}/{total}] {entry.id} ({entry.kind}): {entry.command}", flush=True)
    start = time.monotonic()
    code = subprocess.run(["bash", "-c", "set -euo pipefail; " + entry.command], cwd=ROOT).returncode
    print(f"[{index}/{total}] {entry.id}: exit {code} after {time.monotonic() - start:.0f} s", flush=True)
    return code


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="scripts/reproduce_results", description=__doc__.splitlines()[0])
    ap.add_argument("--only", help="comma-separated entry ids (see --list)")
    ap.add_argument("--kind", action="append", choices=KINDS, help="entries of this kind (default: record and figure)")
    ap.add_argument("--list", action="store_true", help="print the entries that would run and exit")
    args = ap.parse_args(argv)
    try:
        entries = chosen(load(), args.only, args.kind or ["record", "figure"])
    except (OSError, ValueError) as exc:
        print(f"reproduce_results: {exc}", file=sys.stderr)
        return 2
    if args.list:
        for e in entries:
            print(f"{e.id} [{e.kind}]: {e.command}")
        return 0
    failed = [e.id for i, e in enumerate(entries, 1) if run(e, i, len(entries)) != 0]
    if failed:
        print(f"reproduce_results: FAILED: {', '.join(failed)}", file=sys.stderr)
        return 1
    print(f"reproduce_results: {len(entries)} entries regenerated; see git diff --stat results/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
