"""The release manifest (results/MANIFEST.yaml): what each file under results/ is, and the checks on it.

    python scripts/release/manifest.py check     # every check below; exit 1 on the first list of failures
    python scripts/release/manifest.py list      # one line per entry: id, kind, files, command

Checks (run by .ci/run through scripts/check_results):
- every tracked file under results/ is listed by exactly one entry, and every listed file exists;
- every listed file is cited by the README or docs/ (its path, or a folder above it under results/),
  and every relative link and every path under results/ or experiments/ that the README
  and docs/ name leads to a file that exists;
- no code under results/ (experiment code lives in experiments/), and every program an entry's
  command runs (scripts/..., bench/..., python -m MODULE) exists;
- the size budget: results/ <= 8 MB and <= 250 files, experiments/ <= 4 MB, no tracked file over
  1 MB but the front page's animation, the tracked files <= 20 MB in all.
"""

from __future__ import annotations

import argparse
import fnmatch
import importlib.util
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[2]
MANIFEST = ROOT / "results" / "MANIFEST.yaml"
KINDS = ("record", "figure", "benchmark", "training")
UNLISTED = {"results/MANIFEST.yaml", "results/README.md"}
MB = 1024 * 1024
BUDGET = {
    "results_bytes": 8 * MB,
    "results_files": 250,
    "experiments_bytes": 4 * MB,
    "file_bytes": MB,
    "total_bytes": 20 * MB,
}
LARGE_ALLOWED = {"results/animation/10h100t_c3_seed0.gif"}  # the front page's animation
CODE_SUFFIXES = (".py", ".sh")


@dataclass(frozen=True)
class Entry:
    """One manifest entry: ``files`` are repository-relative paths or ``*``/``**`` patterns."""

    id: str
    kind: str
    command: str
    files: tuple[str, ...]
    backs: str


def load(path: Path = MANIFEST) -> list[Entry]:
    """The manifest's entries, in order. Raises ValueError naming the first malformed entry."""
    entries = []
    for i, raw in enumerate(yaml.safe_load(path.read_text()) or []):
        missing = [k for k in ("id", "kind", "command", "files", "backs") if k not in raw]
        if missing:
            raise ValueError(f"{path.name}: entry {i + 1} lacks {', '.join(missing)}")
        if raw["kind"] not in KINDS:
            raise ValueError(f"{path.name}: entry {raw['id']}: kind {raw['kind']!r} is not one of {', '.join(KINDS)}")
        entries.append(
            Entry(raw["id"], raw["kind"], " ".join(raw["command"].split()), tuple(raw["files"]), raw["backs"])
        )
    ids = [e.id for e in entries]
    if len(ids) != len(set(ids)):
        raise ValueError(f"{path.name}: an id appears twice")
    return entries


def tracked(prefix: str = "") -> list[str]:
    """The files git tracks (under ``prefix``), repository-relative."""
    out = subprocess.run(["git", "ls-files", "-z", "--", prefix or "."], cwd=ROOT, capture_output=True, check=True)
    return [p for p in out.stdout.decode().split("\0") if p]


def matches(pattern: str, path: str) -> bool:
    """``path`` matches a manifest pattern (``*`` within a folder name, ``**`` across folders)."""
    if "*" not in pattern:
        return pattern == path
    if "**" in pattern:
        return fnmatch.fnmatch(path, pattern)
    return fnmatch.fnmatch(path, pattern) and path.count("/") == pattern.count("/")


def owners(entries: list[Entry], files: list[str]) -> dict[str, list[str]]:
    """{file: ids of the entries that list it} for every file."""
    return {f: [e.id for e in entries if any(matches(p, f) for p in e.files)] for f in files}


def cited_text() -> str:
    """The README and every page under docs/, joined: where a results path must appear."""
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
    return "\n".join(p.read_text() for p in pages if p.is_file())


def is_cited(path: str, text: str) -> bool:
    """``path`` (results/...) appears in ``text``, or a folder above it under results/ does as a
    folder of its own (``results/robust/``, not as the start of another file's path)."""
    parts = path.split("/")
    if path in text:
        return True
    folders = ("/".join(parts[:k]) for k in range(2, len(parts)))
    return any(re.search(re.escape(f) + r"/?(?![\w./-])", text) for f in folders)


LINK = re.compile(r"\]\(([^)\s]+)\)")
NAMED = re.compile(r"(?<![\w./-])((?:results|experiments)/[\w./*-]+)")


def dead_links() -> list[str]:
    """Relative links in the README, docs/ and the experiments' READMEs whose target does not exist,
    and paths under results/ or experiments/ that the README and docs/ name but that do not exist."""
    out = []
    experiments = sorted((ROOT / "experiments").rglob("*.md"))
    for page in [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md")), *experiments]:
        for target in LINK.findall(page.read_text()):
            if target.startswith(("http://", "https://", "#", "mailto:")):
                continue
            path = (page.parent / target.split("#", 1)[0]).resolve()
            if not path.exists():
                out.append(f"{page.relative_to(ROOT)}: link to {target}, which does not exist")
        if page in experiments:
            continue  # an experiment's notes name the outputs of its runs, which stay out of git
        for named in NAMED.findall(page.read_text()):
            named = named.rstrip(".,:;")
            if "*" not in named and not (ROOT / named).exists() and not (ROOT / (named + ".gz")).exists():
                out.append(f"{page.relative_to(ROOT)}: names {named}, which does not exist")
    return out


STEP = re.compile(r"(?:^|&&|;|\bdo\b)\s*(?:nice -n -?\d+\s+)?(?:bash\s+)?(\S+)(?:\s+-m\s+(\S+))?")


def missing_programs(entries: list[Entry]) -> list[str]:
    """Each entry's programs (scripts/..., bench/..., python -m MODULE) that do not exist."""
    out = []
    for e in entries:
        for program, module in STEP.findall(e.command):
            if program.startswith(("scripts/", "bench/")) and not (ROOT / program).is_file():
                out.append(f"{e.id}: {program} does not exist")
            elif program in ("python", "python3") and module and importlib.util.find_spec(module.split(".")[0]):
                if importlib.util.find_spec(module) is None:
                    out.append(f"{e.id}: no module {module}")
    return out


def size(paths: list[str]) -> int:
    return sum((ROOT / p).stat().st_size for p in paths if (ROOT / p).is_file())


def check(entries: list[Entry]) -> list[str]:
    """Every failure of the checks above, one line each (empty: all pass)."""
    problems = []
    results = tracked("results")
    listed = owners(entries, [f for f in results if f not in UNLISTED])
    problems += [f"{f}: in no manifest entry" for f, ids in listed.items() if not ids]
    problems += [f"{f}: in several entries ({', '.join(ids)})" for f, ids in listed.items() if len(ids) > 1]
    present = set(results)
    for e in entries:
        for p in e.files:
            if not any(matches(p, f) for f in present):
                problems.append(f"{e.id}: {p} is listed but not tracked")
    text = cited_text()
    problems += [f"{f}: cited by neither README.md nor docs/" for f in listed if not is_cited(f, text)]
    problems += [
        f"{f}: code under results/ (experiment code goes to experiments/)" for f in results if f.endswith(CODE_SUFFIXES)
    ]
    problems += dead_links()
    problems += missing_programs(entries)
    problems += budget(results)
    return problems


def budget(results: list[str]) -> list[str]:
    """The size budget's failures."""
    out = []
    every = tracked()
    experiments = [f for f in every if f.startswith("experiments/")]
    if len(results) > BUDGET["results_files"]:
        out.append(f"results/: {len(results)} files (budget {BUDGET['results_files']})")
    for name, paths, key in (
        ("results/", results, "results_bytes"),
        ("experiments/", experiments, "experiments_bytes"),
        ("the tracked files", every, "total_bytes"),
    ):
        if size(paths) > BUDGET[key]:
            out.append(f"{name}: {size(paths) / MB:.2f} MB (budget {BUDGET[key] / MB:.0f} MB)")
    for f in every:
        if f not in LARGE_ALLOWED and size([f]) > BUDGET["file_bytes"]:
            out.append(f"{f}: {size([f]) / MB:.2f} MB, over 1 MB (compress it: record_files writes .json.gz)")
    return out


def report(entries: list[Entry]) -> str:
    """One line of sizes: what the budget check sees."""
    results, every = tracked("results"), tracked()
    experiments = [f for f in every if f.startswith("experiments/")]
    return (
        f"results/ {len(results)} files {size(results) / MB:.2f} MB; experiments/ {size(experiments) / MB:.2f} MB; "
        f"tracked {size(every) / MB:.2f} MB; {len(entries)} manifest entries"
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="scripts/check_results", description=__doc__.splitlines()[0])
    ap.add_argument("action", nargs="?", choices=("check", "list"), default="check")
    args = ap.parse_args(argv)
    try:
        entries = load()
    except (OSError, ValueError, yaml.YAMLError) as exc:
        print(f"check_results: {exc}", file=sys.stderr)
        return 2
    if args.action == "list":
        for e in entries:
            print(f"{e.id} [{e.kind}] {len(e.files)} files: {e.command}")
        return 0
    problems = check(entries)
    for line in problems:
        print(f"check_results: {line}", file=sys.stderr)
    print(
        f"check_results: {report(entries)}; " + (f"FAILED: {len(problems)} problems" if problems else "all checks pass")
    )
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
