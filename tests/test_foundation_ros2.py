"""The `ros2` command on the venv's PATH: the minimal stand-in for ros2cli's `ros2 run`."""

import json
import os
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros


def _ros2():
    path = shutil.which("ros2")
    assert path, "no ros2 on PATH: scripts/setup installs .venv/bin/ros2"
    return path


@pytest.fixture
def env():
    e = dict(os.environ)
    e["SHEPHERD_ROS2_STANDIN_ONLY"] = "1"  # test the stand-in even where a real ros2 exists
    return e


def run(args, env, timeout=60):
    return subprocess.run([_ros2()] + args, env=env, capture_output=True, text=True, timeout=timeout)


@pytest.fixture
def fake_prefix(tmp_path, env):
    """An extra ament prefix with package 'fakepkg' (two executables) and 'fakeempty' (none)."""
    prefix = tmp_path / "prefix"
    index = prefix / "share" / "ament_index" / "resource_index" / "packages"
    index.mkdir(parents=True)
    (index / "fakepkg").touch()
    (index / "fakeempty").touch()
    bindir = prefix / "lib" / "fakepkg"
    bindir.mkdir(parents=True)
    trapper = bindir / "trapper"
    trapper.write_text(
        "#!/bin/bash\n"
        'out="$1"\n'
        "sleep 60 >/dev/null 2>&1 </dev/null &\n"
        "pid=$!\n"
        "trap 'echo INT >> \"$out\"; kill $pid; exit 42' INT\n"
        "trap 'echo TERM >> \"$out\"; kill $pid; exit 43' TERM\n"
        'echo "ready $$" >> "$out"\n'
        "wait $pid\n"
    )
    trapper.chmod(0o755)
    (bindir / "plain").write_text('#!/bin/sh\necho "plain $*"\n')
    (bindir / "plain").chmod(0o755)
    (bindir / "not_executable").write_text("data\n")
    env["AMENT_PREFIX_PATH"] = f"{prefix}:{env.get('AMENT_PREFIX_PATH', '')}"
    return prefix


def test_help_says_minimal_stand_in(env):
    res = run(["--help"], env)
    assert res.returncode == 0
    assert "minimal stand-in" in res.stdout and "ros2 run" in res.stdout


def test_runs_installed_executable_with_args_and_exit_code(env):
    res = run(
        [
            "run",
            "shepherd_sim",
            "info",
            "--json",
            "--exit-code",
            "3",
            "--ros-args",
            "-p",
            "use_sim_time:=true",
            "-r",
            "__node:=x",
        ],
        env,
    )
    assert res.returncode == 3, res.stderr
    report = json.loads(res.stdout)
    assert report["package"] == "shepherd_sim"
    assert report["version"] == "0.2.0"
    assert report["ros_args"] == ["-p", "use_sim_time:=true", "-r", "__node:=x"]
    assert report["prefix"] and Path(report["prefix"], "lib", "shepherd_sim", "info").exists()
    assert "[ros2run]: Process exited with failure 3" in res.stderr

    ok = run(["run", "shepherd_sim", "info", "--json"], env)
    assert ok.returncode == 0 and ok.stderr == ""


def test_prefix_option(env, fake_prefix):
    res = run(["run", "--prefix", "env FOO=bar", "fakepkg", "plain", "a", "b c"], env)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "plain a b c"


def test_unknown_package(env):
    res = run(["run", "no_such_package_xyz", "info"], env)
    assert res.returncode != 0
    assert "Package 'no_such_package_xyz' not found" in res.stderr


def test_unknown_executable_lists_executables(env, fake_prefix):
    res = run(["run", "shepherd_sim", "no_such_exe"], env)
    assert res.returncode != 0
    assert "No executable found" in res.stderr
    assert "info" in res.stderr.splitlines()[-1]

    res = run(["run", "fakepkg", "not_executable"], env)
    assert res.returncode != 0 and "No executable found" in res.stderr
    assert res.stderr.splitlines()[-1].split(":", 1)[1].split() == ["plain", "trapper"]

    res = run(["run", "fakeempty", "anything"], env)
    assert res.returncode != 0 and "No executable found" in res.stderr


def test_missing_arguments(env):
    res = run(["run", "shepherd_sim"], env)
    assert res.returncode == 2 and "required" in res.stderr


@pytest.mark.parametrize("verb", ["topic", "bag", "launch"])
def test_other_verbs_say_full_install_needed(env, verb):
    res = run([verb, "list"], env)
    assert res.returncode != 0
    lines = (res.stdout + res.stderr).strip().splitlines()
    assert len(lines) == 1 and "full ROS 2" in lines[0]


@pytest.mark.parametrize("sig,word,code", [(signal.SIGINT, "INT", 42), (signal.SIGTERM, "TERM", 43)])
def test_signals_are_forwarded_once(env, fake_prefix, tmp_path, sig, word, code):
    out = tmp_path / "trap.log"
    # A shell's background job starts with SIGINT ignored, and bash cannot trap a signal that
    # was ignored at entry: give the stand-in (and so the trapper) the default disposition.
    proc = subprocess.Popen(
        [_ros2(), "run", "fakepkg", "trapper", str(out)],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        deadline = time.monotonic() + 30
        while not (out.exists() and out.read_text().startswith("ready")):
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "child never started"
            time.sleep(0.05)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)  # generous: CI machines can be loaded
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == code, err
    assert out.read_text().splitlines()[1:] == [word]


def test_real_ros2cli_is_used_untouched(tmp_path):
    real = tmp_path / "realbin"
    real.mkdir()
    (real / "ros2").write_text('#!/bin/sh\necho "real ros2cli: $*"\nexit 7\n')
    (real / "ros2").chmod(0o755)
    e = dict(os.environ)
    e.pop("SHEPHERD_ROS2_STANDIN_ONLY", None)
    e["PATH"] = f"{Path(_ros2()).parent}:{real}:{e['PATH']}"
    res = subprocess.run([_ros2(), "topic", "list"], env=e, capture_output=True, text=True, timeout=60)
    assert res.returncode == 7 and res.stdout.strip() == "real ros2cli: topic list"
