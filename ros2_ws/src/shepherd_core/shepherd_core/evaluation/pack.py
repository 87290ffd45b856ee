"""Pack evaluator records for release: bundle pieces, compress large records.

Studies run the evaluator in pieces (blocks of seeds, one ``results.json`` each) so that a run can
resume. For release the pieces of one folder are kept as one file, ``DIR/pieces.json.gz``: every
piece's report unchanged, under its path relative to DIR. :func:`iter_reports` reads plain pieces
and bundles alike, so a study's report reads the same records either way.

    python -m shepherd_core.evaluation.pack bundle DIR    # DIR/**/results.json -> DIR/pieces.json.gz
    python -m shepherd_core.evaluation.pack unbundle DIR  # back to the pieces' folders
    python -m shepherd_core.evaluation.pack gzip DIR      # DIR/**/{results,episodes}.json -> .json.gz
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from shepherd_core.evaluation.evaluate import normalize_names, read_results
from shepherd_core.evaluation.record_files import GZ, read_json, write_json

BUNDLE = "pieces.json.gz"
FORMAT = "shepherd-pieces/1"
RECORD_NAMES = ("results.json", "episodes.json")


def piece_files(root: Path) -> list[Path]:
    """Every plain ``results.json`` in a sub-folder of ``root``, sorted by path."""
    return sorted(p for p in root.rglob("results.json") if p.parent != root)


def bundle(root: Path) -> Path:
    """Move every piece under ``root`` (with its ``summary.md``) into ``root/pieces.json.gz``.

    Pieces already in the bundle are kept, except those that are on disk again (a rerun): the
    file on disk replaces its bundled copy.
    """
    pieces = dict(_read_bundle(root / BUNDLE)) if (root / BUNDLE).is_file() else {}
    files = piece_files(root)
    if not files and not pieces:
        raise ValueError(f"{root}: no results.json below it to bundle")
    for path in files:
        pieces[str(path.parent.relative_to(root))] = read_json(path)
    write_json(root / BUNDLE, {"format": FORMAT, "pieces": [{"path": k, "report": pieces[k]} for k in sorted(pieces)]})
    for path in files:
        path.unlink()
        (path.parent / "summary.md").unlink(missing_ok=True)
        _remove_empty_dirs(path.parent, root)
    return root / BUNDLE


def unbundle(root: Path) -> list[Path]:
    """Write each bundled piece back to ``root/<path>/results.json``; remove the bundle."""
    written = []
    for key, report in _read_bundle(root / BUNDLE):
        written.append(write_json(root / key / "results.json", report))
    (root / BUNDLE).unlink()
    return written


def iter_reports(root: Path) -> Iterator[tuple[str, dict[str, Any]]]:
    """(piece path relative to ``root``, report) of every piece under ``root``: plain files and bundles."""
    for path in sorted(root.rglob("results.json")) + sorted(root.rglob("results.json" + GZ)):
        yield str(path.parent.relative_to(root)), read_results(path)
    for path in sorted(root.rglob(BUNDLE)):
        base = path.parent.relative_to(root)
        for key, report in _read_bundle(path):
            yield str(base / key), normalize_names(report)


def gzip_records(root: Path) -> list[Path]:
    """Replace every plain results/episodes record under ``root`` by its ``.gz`` form."""
    out = []
    for name in RECORD_NAMES:
        for path in sorted(root.rglob(name)):
            out.append(write_json(path.with_name(name + GZ), read_json(path)))
            path.unlink()
    return out


def _read_bundle(path: Path) -> list[tuple[str, dict[str, Any]]]:
    doc = read_json(path)
    if doc.get("format") != FORMAT:
        raise ValueError(f"{path}: not a {FORMAT} bundle")
    return [(p["path"], p["report"]) for p in doc["pieces"]]


def _remove_empty_dirs(path: Path, root: Path) -> None:
    while path != root and path.is_dir() and not any(path.iterdir()):
        path.rmdir()
        path = path.parent


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m shepherd_core.evaluation.pack", description=__doc__.split("\n")[0])
    parser.add_argument("action", choices=("bundle", "unbundle", "gzip"))
    parser.add_argument("dirs", nargs="+", type=Path)
    args = parser.parse_args(argv)
    try:
        for root in args.dirs:
            if not root.is_dir():
                raise ValueError(f"{root}: not a folder")
            if args.action == "bundle":
                print(bundle(root))
            elif args.action == "unbundle":
                print(f"{root}: {len(unbundle(root))} pieces")
            else:
                print(f"{root}: {len(gzip_records(root))} records compressed")
    except (OSError, ValueError) as exc:
        print(f"pack: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
