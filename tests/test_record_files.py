"""Records stored plain or gzip-compressed, and pieces bundled for release, read the same."""

from __future__ import annotations

import gzip
import json
from pathlib import Path

import pytest

from shepherd_core.evaluation import pack
from shepherd_core.evaluation.evaluate import read_results
from shepherd_core.evaluation.record_files import read_json, relative_paths, stored_path, write_json


def report(seeds: range, name: str = "policy") -> dict:
    return {
        "command": f"scripts/evaluate --seed {seeds.start}",
        "setup": {"herders": 2, "targets": 5, "obstacles": 0, "seeds": [seeds.start, seeds.stop - 1]},
        "controllers": {name: {"episodes": [{"seed": s, "success": True, "t_g_steps": 100 + s} for s in seeds]}},
    }


def test_a_gz_record_reads_under_either_name(tmp_path: Path) -> None:
    doc = report(range(3))
    write_json(tmp_path / "results.json.gz", doc)
    assert gzip.decompress((tmp_path / "results.json.gz").read_bytes()).decode() == json.dumps(doc, indent=1) + "\n"
    assert read_json(tmp_path / "results.json") == doc
    assert read_json(tmp_path / "results.json.gz") == doc
    assert stored_path(tmp_path / "results.json") == tmp_path / "results.json.gz"


def test_same_record_gives_the_same_bytes(tmp_path: Path) -> None:
    a = write_json(tmp_path / "a.json.gz", report(range(4))).read_bytes()
    b = write_json(tmp_path / "b.json.gz", report(range(4))).read_bytes()
    assert a == b


def test_a_missing_record_names_itself(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="results.json"):
        read_json(tmp_path / "results.json")


def test_repository_paths_are_written_relative(tmp_path: Path) -> None:
    root = tmp_path / "repo"
    doc = {"model": f"{root}/models/driving_policy.pt", "cmd": [f"--out {root}/results/x"], "n": 3}
    assert relative_paths(doc, root) == {"model": "models/driving_policy.pt", "cmd": ["--out results/x"], "n": 3}


def test_controller_names_of_old_files_read_as_today(tmp_path: Path) -> None:
    write_json(tmp_path / "results.json.gz", report(range(2), name="ppo"))
    assert list(read_results(tmp_path / "results.json")["controllers"]) == ["policy"]


def test_bundled_pieces_read_as_the_pieces_did(tmp_path: Path) -> None:
    for first in (0, 5, 10):
        write_json(tmp_path / f"s{first}" / "results.json", report(range(first, first + 5)))
        (tmp_path / f"s{first}" / "summary.md").write_text("table\n")
    before = list(pack.iter_reports(tmp_path))
    pack.bundle(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == [pack.BUNDLE]
    assert list(pack.iter_reports(tmp_path)) == before
    pack.unbundle(tmp_path)
    assert list(pack.iter_reports(tmp_path)) == before


def test_a_piece_on_disk_replaces_its_bundled_copy(tmp_path: Path) -> None:
    write_json(tmp_path / "s0" / "results.json", report(range(5)))
    pack.bundle(tmp_path)
    fresh = report(range(5))
    fresh["command"] = "rerun"
    write_json(tmp_path / "s0" / "results.json", fresh)
    pack.bundle(tmp_path)
    assert [r["command"] for _, r in pack.iter_reports(tmp_path)] == ["rerun"]


def test_the_cli_refuses_a_missing_folder_in_one_line(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert pack.main(["bundle", str(tmp_path / "nope")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not a folder" in err
