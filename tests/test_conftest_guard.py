"""The suite's guard: no test opens a file under results/ or experiments/ (tests/conftest.py)."""

import pytest

from conftest import REPO_ROOT


@pytest.mark.parametrize("folder", ["results", "experiments"])
def test_opening_the_committed_results_fails(folder):
    with pytest.raises(PermissionError, match="tests never open"):
        open(REPO_ROOT / folder / "README.md")
    with pytest.raises(PermissionError, match="tests never open"):
        (REPO_ROOT / folder / "new.json").write_text("{}")
    assert (REPO_ROOT / "README.md").read_text()  # elsewhere files open as usual
