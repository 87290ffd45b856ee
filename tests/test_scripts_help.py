"""The scripts that set up first (scripts/setup) print their help without setting up."""

import shutil
import subprocess

import pytest

from conftest import REPO_ROOT


@pytest.mark.parametrize("script", ["run_main", "test", "lint"])
@pytest.mark.parametrize("flag", ["--help", "-h"])
def test_help_does_not_run_setup(tmp_path, script, flag):
    scripts = tmp_path / "scripts"  # a checkout without .venv whose setup would fail loudly
    scripts.mkdir()
    shutil.copy(REPO_ROOT / "scripts" / script, scripts / script)
    (scripts / "setup").write_text("#!/usr/bin/env bash\necho 'setup ran' >&2\nexit 99\n")
    (scripts / "setup").chmod(0o755)
    run = subprocess.run([str(scripts / script), flag], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0 and "setup ran" not in run.stderr
    assert run.stdout.strip() and run.stderr == ""
