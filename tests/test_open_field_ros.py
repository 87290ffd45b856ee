"""Open fields (C = 0) over ROS 2: the main job with --obstacles 0 in lockstep. The world publishes an
empty latched ObstacleSet, the herder processes answer every state (the virtual obstacle of
shepherd_core.open_field), the bag analysis matches the world's metrics, and the episode equals
the batch evaluator's record to the last bit over 400 steps (the agreement check)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from shepherd_bag import analyze
from shepherd_bringup import agreement

pytestmark = pytest.mark.ros

# 2H-5T, C = 0, seed 0: the committed policy gathers it in ~2600 steps (scripts/evaluate --herders 2
# --targets 5 --obstacles 0 --seed 0 --episodes 1 --controller policy).
ARGS = ["--herders", "2", "--targets", "5", "--obstacles", "0", "--seed", "0", "--controller", "policy"]


def test_open_field_main_job_publishes_an_empty_obstacle_set(tmp_path, domain_id):
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "shepherd_bringup.launcher", *ARGS, "--max-steps", "300", "--no-animate"]
    cmd += ["--out", str(out), "--domain-id", str(domain_id)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=170)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    record = json.loads((out / "metrics.jsonl").read_text().splitlines()[0])
    assert record["steps"] == 300 and record["num_obstacles"] == 0
    [episode] = analyze.load_episodes(out / "bag")
    assert episode.obstacles is not None and len(episode.obstacles.center_x) == 0
    assert json.loads((out / "analysis.json").read_text())["match"]


def test_open_field_lockstep_agrees_with_the_evaluator(tmp_path, ros_env, monkeypatch):
    for key, value in ros_env.items():
        monkeypatch.setenv(key, value)
    monkeypatch.chdir(tmp_path)
    assert agreement.main([*ARGS, "--episodes", "1", "--max-steps", "400", "--out", "agreement"]) == 0
    [row] = json.loads((tmp_path / "agreement" / "agreement.json").read_text())
    assert row["ros_final_chi"] == row["batch_final_chi"] and row["path_rel_diff"] == 0.0, row
