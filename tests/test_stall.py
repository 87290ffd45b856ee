"""The stall diagnostic counts herders near the last targets outside the goal."""

import json

import pytest

from shepherd_core.studies import stall
from shepherd_core.controllers.vortex import VortexController
from shepherd_core.params import load_herding, load_params
from shepherd_core.provenance import source_sha256
from shepherd_core.rollout import run_batch
from shepherd_core.sim import BatchSim


@pytest.fixture(scope="module")
def params():
    return load_params()


def test_counts_idle_herders_on_the_goal_boundary(params):
    episode = (3, 6, 1, [5], 3000)  # vortex gathers it at step 1513
    gathered = run_batch(BatchSim.sample(params, *episode), VortexController(params))[0]
    everything = stall.stall_stats(BatchSim.sample(params, *episode), VortexController(params), last=6)
    assert everything["success"] and gathered.gathering_step == 1513
    # With last = M every step after step 0 with a target outside counts: steps 1..t_g-1.
    assert everything["steps_with_few_outside"] == gathered.gathering_step - 1
    last = stall.stall_stats(BatchSim.sample(params, *episode), VortexController(params), last=1)
    assert 0 < last["steps_with_few_outside"] < everything["steps_with_few_outside"]
    assert 0 <= last["idle_herders_within_lambda"] <= last["herders_within_lambda"] <= 3
    # Herders without an admissible target wait on the goal boundary (radius rho_G).
    assert abs(last["idle_herder_radius"] - params.goal_radius) < 1.0


def test_cli_prints_the_stats_of_the_episode(params, capsys):
    argv = [
        "--herders",
        "3",
        "--targets",
        "6",
        "--obstacles",
        "1",
        "--seed",
        "5",
        "--steps",
        "3000",
        "--last",
        "1",
        "--controller",
        "vortex",
        "--idle-behavior",
        "goal_rim",
    ]
    assert stall.main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    direct = stall.stall_stats(BatchSim.sample(params, 3, 6, 1, [5], 3000), VortexController(params), last=1)
    assert {k: out[k] for k in direct} == direct
    assert out["provenance"]["source_sha256"] == source_sha256()


def test_counts_targets_no_herder_sees(params):
    episode = (3, 6, 1, [5], 3000)
    herding = load_herding(idle_behavior="follow")
    blind = stall.stall_stats(
        BatchSim.sample(params, *episode), VortexController(params), last=6, sensing_radius=2.0, herding=herding
    )
    full = stall.stall_stats(BatchSim.sample(params, *episode), VortexController(params), last=6, herding=herding)
    assert full["unseen_fraction"] == 0.0 and full["herders_seeing_it"] == 3.0
    assert 0.0 < blind["unseen_fraction"] <= 1.0 and blind["herders_seeing_it"] < 3.0


def test_cli_bad_model_is_one_line(capsys, tmp_path):
    assert stall.main(["--model", str(tmp_path / "missing.pt")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("stall: error:") and "missing.pt" in err


@pytest.mark.parametrize(
    "bad, says",
    [
        (["--herders", "0"], "herders N must be >= 1"),
        (["--obstacles", "50"], "C=50 obstacles cannot be placed"),
        (["--steps", "0"], "--steps"),
    ],
)
def test_cli_bad_scenario_is_one_line(bad, says, capsys):
    assert stall.main([*bad, "--controller", "vortex"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("stall: error:") and says in err
