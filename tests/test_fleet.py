"""The ROS fleet: discovery past 32 participants, truthful exit codes, duplicate herder ids,
a herder whose parameters disagree with the world, and herders noticing world loss and restart.

Every process runs with the launcher's DDS settings (``launcher.dds_env``: the fleet profile,
SYSTEM_DEFAULT range) on its own reserved domain. The 100-herder figures are measurements in
results/reliability.md (section "Fleet"); here a 34-herder run proves discovery past 32.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ros_nodes_helpers import log_text, ros2_run, stop

pytestmark = pytest.mark.ros


@pytest.fixture
def fleet_env(domain_id):
    """Environment of this test's ROS processes: the launcher's DDS settings on the test's domain."""
    from shepherd_bringup.launcher import dds_env
    from shepherd_core.paths import repo_root

    env = {**os.environ, **dds_env(repo_root()), "ROS_DOMAIN_ID": str(domain_id)}
    env.pop("ROS_LOCALHOST_ONLY", None)
    return env


def world_args(metrics: Path, herders: int, steps: int, **extra) -> list[str]:
    kv = {
        "num_herders": herders,
        "num_targets": 10,
        "num_obstacles": 3,
        "seed": 3,
        "max_steps": steps,
        "metrics_path": metrics,
        "startup_timeout_s": 60.0,
        **extra,
    }
    return ["--ros-args", *[a for k, v in kv.items() for a in ("-p", f"{k}:={v}")]]


def herder(i: int, env: dict, log: Path, *ros_args: str) -> subprocess.Popen:
    return ros2_run(
        "shepherd_herder",
        "herder",
        ["--id", str(i), "--controller", "vortex", "--ros-args", "-p", "world_timeout_s:=1.0", *ros_args],
        env,
        log,
    )


def wait_for(predicate, timeout: float, period: float = 0.1) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(period)
    return predicate()


def launcher(args: list[str], domain: int, timeout: float = 240) -> subprocess.CompletedProcess:
    cmd = [
        sys.executable,
        "-m",
        "shepherd_bringup.launcher",
        "--domain-id",
        str(domain),
        "--progress-every",
        "0.5",
        *args,
    ]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


@pytest.mark.slow
def test_34_herder_processes_all_join(tmp_path, domain_id):
    """34 herder processes + world + launcher = 36 DDS participants: with LOCALHOST discovery the
    ones past index 31 were never found; with the fleet profile every herder joins."""
    out = tmp_path / "run"
    proc = launcher(
        [
            "--herders",
            "34",
            "--targets",
            "40",
            "--max-steps",
            "30",
            "--controller",
            "vortex",
            "--herders-per-process",
            "1",
            "--no-record",
            "--out",
            str(out),
            "--startup-timeout",
            "150",
        ],
        domain_id,
        timeout=400,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    record = json.loads((out / "metrics.jsonl").read_text().splitlines()[0])
    assert record["never_joined"] == [] and record["inactive_events"] == 0 and record["steps"] == 30
    assert len(list((out / "logs").glob("herder_*.log"))) == 34


def test_composed_herders_one_process(tmp_path, domain_id):
    """--herders-per-process 3: one `shepherd_herder.herders` process answers for herders 0..2 on /swarm/commands."""
    out = tmp_path / "run"
    proc = launcher(
        [
            "--herders",
            "3",
            "--targets",
            "10",
            "--max-steps",
            "100",
            "--controller",
            "vortex",
            "--herders-per-process",
            "3",
            "--no-record",
            "--out",
            str(out),
        ],
        domain_id,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert [p.name for p in (out / "logs").glob("herder*.log")] == ["herders_0-2.log"]
    text = log_text(out / "logs" / "herders_0-2.log")
    assert "3 herders 0..2 in one process with vortex heuristic" in text and "answering on /swarm/commands" in text
    record = json.loads((out / "metrics.jsonl").read_text().splitlines()[0])
    assert record["steps"] == 100 and record["never_joined"] == [] and record["inactive_events"] == 0


def test_herder_killed_fails_the_launcher(tmp_path, domain_id):
    """SIGKILL of a herder mid-episode: the world goes on without it, the launcher exits 1 naming it."""
    out = tmp_path / "run"
    cmd = [
        sys.executable,
        "-m",
        "shepherd_bringup.launcher",
        "--domain-id",
        str(domain_id),
        "--herders",
        "2",
        "--targets",
        "10",
        "--max-steps",
        "4000",
        "--controller",
        "vortex",
        "--herders-per-process",
        "1",
        "--no-record",
        "--out",
        str(out),
        "--progress-every",
        "0.2",
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        for line in proc.stdout:
            if "step " in line and "chi =" in line:
                break
        victim = next(pid for pid in herder_pids(domain_id) if "--id 1" in " ".join(cmdline(pid)))
        os.kill(victim, signal.SIGKILL)
        stdout, stderr = proc.communicate(timeout=200)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 1, stderr[-3000:]
    assert (
        "herder_1 exited with code" in stderr
        and "herder processes exited before the world was done: herder_1" in stderr
    )


def cmdline(pid: int) -> list[str]:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace").split("\0")
    except OSError:
        return []


def herder_pids(domain: int) -> list[int]:
    """Pids of the `herder` processes (not the ros2 wrappers) on ``domain``."""
    pids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        args = cmdline(int(entry.name))
        if not any(a.endswith("shepherd_herder/herder") for a in args):
            continue
        try:
            env = (entry / "environ").read_bytes().split(b"\0")
        except OSError:
            continue
        if f"ROS_DOMAIN_ID={domain}".encode() in env:
            pids.append(int(entry.name))
    return pids


def test_herder_that_never_joins_is_named_and_counted(tmp_path, fleet_env):
    metrics = tmp_path / "metrics.jsonl"
    h0 = herder(0, fleet_env, tmp_path / "h0.log")
    world = ros2_run(
        "shepherd_sim", "world", world_args(metrics, 2, 20, startup_timeout_s=8.0), fleet_env, tmp_path / "world.log"
    )
    try:
        world.wait(120)
    finally:
        stop([world, h0])
    record = json.loads(metrics.read_text().splitlines()[0])
    assert record["never_joined"] == [1]
    text = log_text(tmp_path / "world.log")
    assert "herders never joined within 8 s (inactive; the run fails): [1]" in text
    errors = [line for line in text.splitlines() if line.startswith("world: error:")]
    assert world.returncode == 1 and errors == ["world: error: herders never joined within 8 s: [1]"], text
    from shepherd_bringup.launcher import fleet_failures

    assert fleet_failures([record], "lockstep") == ["herders never joined the world: [1]"]


def test_duplicate_herder_id_fails_lockstep(tmp_path, fleet_env):
    """Two herders started with --id 1: the world names the id, records it and exits 1."""
    metrics = tmp_path / "metrics.jsonl"
    herders = [
        herder(0, fleet_env, tmp_path / "h0.log"),
        herder(1, fleet_env, tmp_path / "h1a.log"),
        herder(1, fleet_env, tmp_path / "h1b.log"),
    ]
    # Make sure both copies are up before the world starts, so the duplicate exists from step 0.
    assert wait_for(lambda: all("herder 1 in /herder_1" in log_text(tmp_path / f) for f in ("h1a.log", "h1b.log")), 60)
    world = ros2_run("shepherd_sim", "world", world_args(metrics, 2, 20000), fleet_env, tmp_path / "world.log")
    try:
        world.wait(120)
    finally:
        stop([world, *herders])
    text = log_text(tmp_path / "world.log")
    assert world.returncode == 1, text
    assert "duplicate herder id 1: 2 publishers on /herder_1/cmd_vel" in text
    record = json.loads(metrics.read_text().splitlines()[0])
    assert record["duplicate_ids"] == {"1": 2} and "duplicate herder ids [1]" in record["aborted"]
    assert record["steps"] < 20000


def herder_process(ids: str, env: dict, log: Path, *ros_args: str) -> subprocess.Popen:
    """``python -m shepherd_herder.herders --ids IDS --controller vortex`` with its output in ``log``."""
    cmd = [sys.executable, "-m", "shepherd_herder.herders", "--ids", ids, "--controller", "vortex"]
    with open(log, "wb") as f:
        return subprocess.Popen(
            [*cmd, "--ros-args", "-p", "world_timeout_s:=1.0", *ros_args], env=env, stdout=f, stderr=f
        )


def test_herder_processes_sharing_an_id_fail_lockstep(tmp_path, fleet_env):
    """Two herder processes both announcing herder 1: the world names both, records the id and exits 1."""
    metrics = tmp_path / "metrics.jsonl"
    procs = [herder_process("0-1", fleet_env, tmp_path / "a.log"), herder_process("1-2", fleet_env, tmp_path / "b.log")]
    world = ros2_run("shepherd_sim", "world", world_args(metrics, 3, 20000), fleet_env, tmp_path / "world.log")
    try:
        world.wait(120)
    finally:
        stop([world, *procs])
    text = log_text(tmp_path / "world.log")
    assert world.returncode == 1, text
    assert "duplicate herder id 1: announced by 2 herder processes ['/herders_" in text
    record = json.loads(metrics.read_text().splitlines()[0])
    assert record["duplicate_ids"] == {"1": 2} and "duplicate herder ids [1]" in record["aborted"]


def test_herder_process_on_per_herder_topics(tmp_path, fleet_env):
    """group_commands:=false: the process answers on each /herder_<id>/cmd_vel; the episode runs with every herder."""
    metrics = tmp_path / "metrics.jsonl"
    proc = herder_process("0-2", fleet_env, tmp_path / "h.log", "-p", "group_commands:=false")
    world = ros2_run("shepherd_sim", "world", world_args(metrics, 3, 80), fleet_env, tmp_path / "world.log")
    try:
        assert world.wait(120) == 0, log_text(tmp_path / "world.log")
    finally:
        stop([world, proc])
    assert "answering on each /herder_<id>/cmd_vel" in log_text(tmp_path / "h.log")
    record = json.loads(metrics.read_text().splitlines()[0])
    assert record["steps"] == 80 and record["never_joined"] == [] and record["inactive_events"] == 0


def test_herder_with_other_obstacle_sizes_exits_2(tmp_path, fleet_env):
    from shepherd_core.paths import repo_root

    other = tmp_path / "other.yaml"
    other.write_text(
        (repo_root() / "config" / "shepherd.yaml").read_text().replace("obstacle_length: 10.0", "obstacle_length: 4.0")
    )
    metrics = tmp_path / "metrics.jsonl"
    h0 = herder(0, fleet_env, tmp_path / "h0.log", "-p", f"params_file:={other}")
    world = ros2_run(
        "shepherd_sim", "world", world_args(metrics, 1, 20000, herder_timeout_s=1.0), fleet_env, tmp_path / "world.log"
    )
    try:
        h0.wait(120)
    finally:
        stop([world, h0])
    text = log_text(tmp_path / "h0.log")
    errors = [line for line in text.splitlines() if "error" in line]
    assert h0.returncode == 2, text
    assert errors == [
        "herder: error: this herder's parameters disagree with the world's obstacles: obstacle_length 4 (world "
        "10): use the world's params_file"
    ]


def test_herder_logs_world_silence_and_a_new_world(tmp_path, fleet_env):
    log = tmp_path / "h0.log"
    h0 = herder(0, fleet_env, log)
    try:
        for n in (1, 2):
            world = ros2_run(
                "shepherd_sim",
                "world",
                world_args(tmp_path / f"m{n}.jsonl", 1, 30),
                fleet_env,
                tmp_path / f"world{n}.log",
            )
            assert world.wait(120) == 0, log_text(tmp_path / f"world{n}.log")
            assert wait_for(lambda: log_text(log).count("the world went silent") == n, 20), log_text(log)
        text = log_text(log)
        assert text.count("a new world: state stamps restarted at t = 0.000 s (world #2 seen by this herder)") == 1, (
            text
        )
        assert text.index("the world went silent") < text.index("a new world")
    finally:
        stop([h0])
    assert h0.returncode == 0


@pytest.mark.parametrize(
    "bad, says",
    [
        (["--obstacles", "50"], "C=50 obstacles cannot be placed"),
        (["--domain-id", "150"], "--domain-id must be in 0..101"),
        (["--herders-per-process", "-1"], "--herders-per-process must be >= 0"),
    ],
)
def test_launcher_rejects_bad_arguments_before_starting_anything(tmp_path, bad, says):
    out = tmp_path / "run"
    t0 = time.monotonic()
    proc = subprocess.run(
        [sys.executable, "-m", "shepherd_bringup.launcher", "--out", str(out), *bad],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2 and says in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
    assert not (out / "logs").exists() and time.monotonic() - t0 < 20  # nothing was started
