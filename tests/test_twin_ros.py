"""The lab twin, end to end (`scripts/twin`): robot_sim -> pose_bridge -> herders and target_driver ->
cmd_vel -> robot_sim, no world node. One short episode: 3H-6T C=1, omni herders at 1.2 m/s per axis
(0.3 m/a.u., k = 2), robot targets, bodies of 0.3 a.u. (0.09 m), 10 ms pose latency, 1% drops; it
gathers with 0 contacts and exits 0. Then the launcher's bad arguments: one line, exit 2."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

SEED = 0  # gathers in 1100 to 1500 policy steps (22 to 30 lab s at k = 2), with no contact in the evaluator
TWIN = [sys.executable, "-m", "shepherd_bringup.twin"]


@pytest.mark.ros
@pytest.mark.slow
def test_twin_episode_gathers_with_no_contacts(tmp_path, ros_env, domain_id):
    out = tmp_path / "twin"
    cmd = TWIN + [
        "--herders", "3", "--targets", "6", "--obstacles", "1", "--seed", str(SEED),
        "--scale", "0.3", "--time-scale", "2", "--kinematics", "omni", "--radius-au", "0.3",
        "--latency-ms", "10", "--drop-rate", "0.01", "--timeout-s", "90",
        "--domain-id", str(domain_id), "--out", str(out), "--log-every-s", "10",
    ]  # fmt: skip
    res = subprocess.run(cmd, env=ros_env, capture_output=True, text=True, timeout=400)
    logs = "\n".join(p.read_text(errors="replace")[-2000:] for p in sorted(out.glob("ep0/logs/*.log")))
    assert res.returncode == 0, res.stdout + res.stderr + logs
    (record,) = [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()]
    assert record["gathered"] and record["contacts"] == 0 and record["faults"] == [], record
    assert 0 < record["t_g_steps"] < 3300, record  # the evaluator's seed 0: 1103 steps
    assert all(rc == 0 for rc in record["exit_codes"].values()), record
    sim = json.loads((out / "ep0" / "robot_sim.json").read_text())
    assert all(n > 0 for n in sim["commands"].values()), sim["commands"]  # every robot was driven over cmd_vel
    assert all(p > 0 for p in sim["path_m"].values()), sim["path_m"]
    assert sum(sim["poses_dropped"].values()) > 0 and sum(sim["timeouts"].values()) == 0
    assert f"seed {SEED}: t_g" in res.stdout and "1/1 gathered" in res.stdout


@pytest.mark.ros
@pytest.mark.parametrize(
    "args, text",
    [
        (["--scale", "0"], "--scale must be > 0"),
        (["--drop-rate", "1.5"], "--drop-rate must be in [0, 1)"),
        (["--kinematics", "tank"], "invalid choice: 'tank'"),
        (["--episodes", "0"], "--episodes must be >= 1"),
    ],
)
def test_twin_bad_arguments_exit_2_with_one_line(args, text):
    res = subprocess.run(TWIN + args, capture_output=True, text=True, timeout=60)
    assert res.returncode == 2, res.stdout + res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("twin: error:") and text in lines[0], res.stderr
