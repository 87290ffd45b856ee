"""The ROS lockstep stack and the batch evaluator agree on seeded episodes (issue 6)."""
import sys

import pytest

from shepherd_bringup import agreement

pytestmark = pytest.mark.ros


@pytest.mark.parametrize("controller", ["policy"])
def test_ros_stack_and_batch_evaluator_agree(tmp_path, ros_env, monkeypatch, controller):
    for key, value in ros_env.items():
        monkeypatch.setenv(key, value)
    argv = ["--herders", "3", "--targets", "12", "--obstacles", "1", "--episodes", "2", "--seed", "5", "--max-steps", "400", "--controller", controller, "--out", str(tmp_path)]
    rc = agreement.main(argv)
    report = (tmp_path / "agreement.md").read_text()
    assert rc == 0, report
    assert "2/2 episodes agree" in report
