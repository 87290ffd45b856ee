"""Batch evaluator (shepherd_core.evaluation.evaluate), its studies and the Fig. 4 episode plot, on tiny episodes.

The policy controller is a tiny untrained ActorCritic exported to a temp path, so these tests never
depend on training.
"""
import json

import pytest

from shepherd_core.evaluation.evaluate import EvalConfig, main, run_evaluation
from shepherd_core.controllers.policy import export_policy
from shepherd_core.learn.ppo import ActorCritic
from shepherd_core.params import load_params

TINY = ["--herders", "3", "--targets", "10", "--obstacles", "1", "--max-steps", "300", "--no-progress"]


@pytest.fixture(scope="module")
def params():
    return load_params()


@pytest.fixture(scope="module")
def policy(tmp_path_factory, params):
    import torch

    torch.manual_seed(0)
    agent = ActorCritic(params, layers=2, units=16)
    path = tmp_path_factory.mktemp("policy") / "tiny.pt"
    export_policy(agent.actor, agent.action_scale, path, {"note": "untrained, for tests"})
    return str(path)


def tiny_config(policy, **kw):
    base = dict(herders=3, targets=10, obstacles=1, episodes=3, seed=11, model=policy, max_steps=150, chunk=16)
    base.update(kw)
    return EvalConfig(**base)


def records(report, name):
    return json.dumps(report["controllers"][name]["episodes"], sort_keys=True)


def test_cli_writes_json_and_summary(tmp_path, policy):
    out = tmp_path / "run"
    assert main([*TINY, "--episodes", "2", "--seed", "5", "--controller", "both", "--model", policy, "--out", str(out)]) == 0
    report = json.loads((out / "results.json").read_text())
    for key in ("command", "machine", "setup", "params", "git_commit", "controllers"):
        assert key in report
    assert report["setup"]["max_steps"] == 300 and report["setup"]["seeds"] == [5, 6]
    assert set(report["controllers"]) == {"policy", "vortex"}
    assert report["controllers"]["policy"]["model"]["sha256"] and report["controllers"]["vortex"]["model"] is None
    for res in report["controllers"].values():
        assert [r["seed"] for r in res["episodes"]] == [5, 6]
        for rec in res["episodes"]:
            assert {"seed", "success", "gathering_time", "t_g_steps", "mean_path_length", "steps", "final_chi"} <= set(rec)
            assert rec["steps"] <= 300 and 0.0 <= rec["final_chi"] <= 1.0
        s = res["summary"]
        assert s["episodes"] == 2 and 0.0 <= s["success_rate"] <= 1.0 and res["wall_s"] > 0
    md = (out / "summary.md").read_text()
    assert "success rate" in md and "| policy | vortex |" in md and "300 steps" in md


def test_deterministic_per_seed(policy, params):
    a = run_evaluation(tiny_config(policy), params, progress=False)
    b = run_evaluation(tiny_config(policy), params, progress=False)
    for name in ("policy", "vortex"):
        assert records(a, name) == records(b, name)
    # Different seeds give different episodes.
    c = run_evaluation(tiny_config(policy, seed=12, controllers=("vortex",)), params, progress=False)
    assert c["controllers"]["vortex"]["episodes"][0] != a["controllers"]["vortex"]["episodes"][0]


def test_batched_equals_one_at_a_time(policy, params):
    batched = run_evaluation(tiny_config(policy, chunk=3), params, progress=False)
    single = run_evaluation(tiny_config(policy, chunk=1), params, progress=False)
    for name in ("policy", "vortex"):
        assert records(batched, name) == records(single, name)


def test_limited_sensing_runs(policy, params):
    report = run_evaluation(tiny_config(policy, sensing_radius=2.5, controllers=("vortex",)), params, progress=False)
    assert report["setup"]["sensing_radius"] == 2.5
    assert len(report["controllers"]["vortex"]["episodes"]) == 3


@pytest.mark.parametrize(
    "bad, says",
    [
        (["--episodes", "0"], "episodes must be >= 1"),
        (["--episodes", "1", "--obstacles", "0"], "obstacles C must be >= 1"),
        (["--episodes", "1", "--obstacles", "50"], "C=50 obstacles cannot be placed"),
        (["--episodes", "1", "--seed", "-1"], "seed must be >= 0"),
        (["--episodes", "1", "--model", "/nonexistent/p.pt"], "/nonexistent/p.pt"),
    ],
)
def test_bad_input_is_one_line(bad, says, tmp_path, capsys):
    assert main([*TINY, *bad, "--controller", "policy", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("evaluate: error:") and "\n" not in err and says in err
    assert not (tmp_path / "x").exists()


def test_scaling_study_and_reuse(tmp_path, policy, capsys):
    from shepherd_core.evaluation.studies import main as study

    argv = ["scaling", "--cells", "3x10:1", "--obstacle-counts", "1", "--episodes", "5", "--max-steps", "100", "--model", policy, "--controller", "both", "--out", str(tmp_path), "--no-progress"]
    assert study(argv) == 0
    for name in ("scaling.md", "scaling.json", "scaling_success.png", "scaling_tg.png", "scaling/3h10t_c1/results.json"):
        assert (tmp_path / name).is_file(), name
    assert "| 3 | 10 | 1 | 1 |" in (tmp_path / "scaling.md").read_text()
    capsys.readouterr()
    assert study(argv) == 0
    assert "reusing" in capsys.readouterr().err


def test_sensing_study(tmp_path, policy):
    from shepherd_core.evaluation.studies import main as study

    argv = ["sensing", "--radii", "2.5,inf", "--herders", "3", "--targets", "10", "--obstacles", "1", "--episodes", "1", "--max-steps", "100", "--controller", "vortex", "--out", str(tmp_path), "--no-progress"]
    assert study(argv) == 0
    text = (tmp_path / "sensing.md").read_text()
    assert "| 2.5 |" in text and "| inf |" in text and (tmp_path / "sensing.png").is_file()


def test_episode_figure(tmp_path, policy):
    from shepherd_core.evaluation.episode_figure import main as plot

    out = tmp_path / "fig4.png"
    assert plot(["--herders", "3", "--targets", "10", "--obstacles", "1", "--seed", "4", "--max-steps", "120", "--model", policy, "--out", str(out)]) == 0
    meta = json.loads(out.with_suffix(".json").read_text())
    assert out.stat().st_size > 0 and meta["seed"] == 4 and meta["episode"]["steps"] <= 120


def test_representative_episode_is_median_success(tmp_path):
    from shepherd_core.evaluation.episode_figure import representative

    eps = [{"seed": s, "success": ok, "gathering_step": g} for s, ok, g in ((0, True, 100), (1, False, -1), (2, True, 300), (3, True, 210))]
    path = tmp_path / "results.json"
    path.write_text(json.dumps({"setup": {"herders": 3}, "controllers": {"policy": {"episodes": eps}}}))
    setup, seed = representative(path, "policy")
    assert seed == 3 and setup["herders"] == 3
    with pytest.raises(ValueError):
        representative(path, "vortex")
    # A results file written before the controller was renamed from "ppo" reads the same.
    path.write_text(json.dumps({"setup": {"herders": 3, "controllers": ["ppo"]}, "controllers": {"ppo": {"episodes": eps}}}))
    assert representative(path, "policy") == ({"herders": 3, "controllers": ["policy"]}, 3)
