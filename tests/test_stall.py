"""The stall diagnostic counts herders near the last targets outside the goal."""
import json

from shepherd_core.evaluation import stall
from shepherd_core.controllers.vortex import VortexController
from shepherd_core.params import load_params
from shepherd_core.sim import BatchSim


def test_counts_idle_herders_on_the_goal_boundary():
    params = load_params()
    sim = BatchSim.sample(params, 3, 6, 1, [4], 3000)
    out = stall.stall_stats(sim, VortexController(params), last=6)
    assert out["steps_with_few_outside"] > 0
    assert 0 <= out["idle_herders_within_lambda"] <= out["herders_within_lambda"] <= 3
    if out["idle_herder_radius"] is not None:
        assert abs(out["idle_herder_radius"] - params.goal_radius) < 2.0


def test_cli_prints_json(capsys):
    assert stall.main(["--herders", "2", "--targets", "4", "--steps", "200", "--controller", "vortex"]) == 0
    assert json.loads(capsys.readouterr().out)["setup"]["herders"] == 2


def test_cli_bad_model_is_one_line(capsys, tmp_path):
    assert stall.main(["--model", str(tmp_path / "missing.pt")]) == 2
    assert capsys.readouterr().err.count("\n") == 1
