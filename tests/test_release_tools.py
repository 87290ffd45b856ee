"""The release tools (scripts/release): generated blocks are rewritten and nothing else, an unknown
block is an error, manifest patterns match what they say, and a dead link is found."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts" / "release"))

import manifest  # noqa: E402
import render  # noqa: E402


@pytest.fixture
def one_table(monkeypatch):
    monkeypatch.setattr(render, "TABLES", {"demo": lambda base: f"| a |\n| --- |\n| {base}x |\n"})


def test_a_block_is_rendered_and_the_text_around_it_kept(one_table):
    page = "intro 3974 typed\n<!-- render: demo -->\nstale 1\n<!-- end render -->\nafter\n"
    out = render.render_page(page, "../")
    assert out == "intro 3974 typed\n<!-- render: demo -->\n| a |\n| --- |\n| ../x |\n<!-- end render -->\nafter\n"
    assert render.render_page(out, "../") == out  # rendering twice changes nothing


def test_an_unknown_block_is_an_error(one_table):
    with pytest.raises(KeyError, match="nope"):
        render.render_page("<!-- render: nope -->\n<!-- end render -->\n", "")


@pytest.mark.parametrize(
    ("pattern", "path", "expected"),
    [
        ("results/a/b.json", "results/a/b.json", True),
        ("results/a/*/r.json.gz", "results/a/c1/r.json.gz", True),
        ("results/a/*/r.json.gz", "results/a/c1/d/r.json.gz", False),  # one folder level only
        ("results/a/**/r.json.gz", "results/a/c1/d/r.json.gz", True),
        ("results/a/b.json", "results/a/b.json.gz", False),
    ],
)
def test_manifest_patterns(pattern, path, expected):
    assert manifest.matches(pattern, path) is expected


def test_a_path_is_cited_through_a_folder_above_it():
    text = "see [cells](../results/robust/) and results/hold/hold.md"
    assert manifest.is_cited("results/robust/loss/k1/results.json.gz", text)
    assert manifest.is_cited("results/hold/hold.md", text)
    assert not manifest.is_cited("results/hold/hold.json", text)


def test_dead_links_and_named_paths_are_found(tmp_path, monkeypatch):
    (tmp_path / "docs").mkdir()
    (tmp_path / "results").mkdir()
    (tmp_path / "results" / "here.md").write_text("x")
    (tmp_path / "README.md").write_text("[ok](results/here.md) [gone](results/gone.md) `experiments/none/x.py`\n")
    monkeypatch.setattr(manifest, "ROOT", tmp_path)
    problems = manifest.dead_links()
    assert any("results/gone.md" in p for p in problems) and any("experiments/none/x.py" in p for p in problems)
    assert not any("here.md" in p for p in problems)
