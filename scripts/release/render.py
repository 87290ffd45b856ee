"""Render the results tables in the README and docs/ from the release records.

    scripts/render_docs           # rewrite every generated block in README.md and docs/*.md
    scripts/render_docs --check   # exit 1 with a diff where a committed page differs (CI)
    scripts/render_docs --list    # the block names and where they stand

A generated block is the text between ``<!-- render: NAME -->`` and ``<!-- end render -->``; NAME
is a function of the table modules (TABLES below). Nothing outside a block is touched. The tables
read only results/ (never rerun anything), so rendering takes seconds.
"""

from __future__ import annotations

import argparse
import difflib
import re
import sys
from collections.abc import Callable
from pathlib import Path

import tables_bench
import tables_front
import tables_lab
import tables_marl
import tables_models
import tables_paper
import tables_study
import tables_twin
from manifest import ROOT

BLOCK = re.compile(r"(<!-- render: ([a-z0-9_]+) -->\n)(.*?)(<!-- end render -->)", re.S)
TABLES: dict[str, Callable[[str], str]] = {
    **tables_paper.TABLES,
    **tables_study.TABLES,
    **tables_bench.TABLES,
    **tables_models.TABLES,
    **tables_front.TABLES,
    **tables_lab.TABLES,
    **tables_marl.TABLES,
    **tables_twin.TABLES,
}


def pages() -> list[Path]:
    """The pages that may hold generated blocks: README.md and docs/*.md."""
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def render_page(text: str, base: str) -> str:
    """``text`` with every generated block rendered anew (links relative to ``base``)."""

    def fill(m: re.Match[str]) -> str:
        name = m.group(2)
        if name not in TABLES:
            raise KeyError(f"unknown block {name!r} (known: {', '.join(sorted(TABLES))})")
        return m.group(1) + TABLES[name](base).rstrip("\n") + "\n" + m.group(4)

    return BLOCK.sub(fill, text)


def base_of(page: Path) -> str:
    """The link prefix from ``page`` to the repository root."""
    depth = len(page.relative_to(ROOT).parts) - 1
    return "../" * depth


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="scripts/render_docs", description=__doc__.splitlines()[0])
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--check", action="store_true", help="change nothing; exit 1 where a page differs")
    mode.add_argument("--list", action="store_true", help="print each page's blocks")
    args = ap.parse_args(argv)
    stale = []
    for page in pages():
        old = page.read_text()
        rel = page.relative_to(ROOT)
        if args.list:
            for m in BLOCK.finditer(old):
                print(f"{rel}: {m.group(2)}")
            continue
        try:
            new = render_page(old, base_of(page))
        except (KeyError, OSError, ValueError) as exc:
            print(f"render_docs: {rel}: {exc}", file=sys.stderr)
            return 2
        if new == old:
            continue
        stale.append(str(rel))
        if args.check:
            sys.stdout.writelines(
                difflib.unified_diff(old.splitlines(True), new.splitlines(True), f"a/{rel}", f"b/{rel}")
            )
        else:
            page.write_text(new)
    if args.check and stale:
        print(
            f"render_docs: FAILED: {', '.join(stale)} differ from the records; run scripts/render_docs", file=sys.stderr
        )
        return 1
    if not args.list:
        print(
            f"render_docs: {'checked' if args.check else 'rendered'}; "
            f"{len(stale)} page(s) {'stale' if args.check else 'rewritten'}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
