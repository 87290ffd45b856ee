"""Batch evaluator (shepherd_core.evaluation.evaluate), its studies and the Fig. 4 episode plot, on tiny episodes.

The policy controller is a tiny untrained ActorCritic exported to a temp path, so these tests never
depend on training.
"""

import json

import pytest

from shepherd_core.evaluation.evaluate import EvalConfig, main, run_evaluation
from shepherd_core.controllers.policy import export_policy
from shepherd_core.learn.networks import ActorCritic
from shepherd_core.params import load_params
from shepherd_core.provenance import source_sha256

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
    assert (
        main([*TINY, "--episodes", "2", "--seed", "5", "--controller", "both", "--model", policy, "--out", str(out)])
        == 0
    )
    report = json.loads((out / "results.json").read_text())
    for key in ("command", "machine", "setup", "params", "controllers"):
        assert key in report
    prov = report["machine"]["provenance"]
    assert len(prov["git_commit"]) == 40 and isinstance(prov["git_dirty"], bool)
    assert prov["source_sha256"] == source_sha256() and len(prov["source_sha256"]) == 64
    assert report["setup"]["max_steps"] == 300 and report["setup"]["seeds"] == [5, 6]
    assert set(report["controllers"]) == {"policy", "vortex"}
    assert report["controllers"]["policy"]["model"]["sha256"] and report["controllers"]["vortex"]["model"] is None
    for res in report["controllers"].values():
        assert [r["seed"] for r in res["episodes"]] == [5, 6]
        for rec in res["episodes"]:
            assert {"seed", "success", "gathering_time", "t_g_steps", "mean_path_length", "steps", "final_chi"} <= set(
                rec
            )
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


def test_limited_sensing_changes_the_episodes(policy, params):
    limited = run_evaluation(tiny_config(policy, sensing_radius=2.5, controllers=("vortex",)), params, progress=False)
    unlimited = run_evaluation(tiny_config(policy, controllers=("vortex",)), params, progress=False)
    assert limited["setup"]["sensing_radius"] == 2.5 and unlimited["setup"]["sensing_radius"] is None
    a, b = limited["controllers"]["vortex"]["episodes"], unlimited["controllers"]["vortex"]["episodes"]
    assert [r["seed"] for r in a] == [r["seed"] for r in b] == [11, 12, 13]
    # Same initial conditions and noise; herders that see less steer differently.
    assert all(x["mean_path_length"] != y["mean_path_length"] for x, y in zip(a, b))


@pytest.mark.parametrize(
    "bad, says",
    [
        (["--episodes", "0"], "episodes must be >= 1"),
        (["--episodes", "1", "--obstacles", "-1"], "obstacles C must be >= 0"),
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


def test_scaling_study_tables_its_cells_and_reuses_them(tmp_path, policy, capsys, monkeypatch):
    from shepherd_core.studies import sweeps

    argv = [
        "scaling",
        "--cells",
        "3x10:2",
        "--obstacle-counts",
        "1,2",
        "--episodes",
        "5",
        "--max-steps",
        "100",
        "--model",
        policy,
        "--controller",
        "both",
        "--out",
        str(tmp_path),
        "--no-progress",
    ]
    assert sweeps.main(argv) == 0
    table = json.loads((tmp_path / "scaling.json").read_text())
    assert table["provenance"]["source_sha256"] == source_sha256()
    assert [
        (c["setup"]["herders"], c["setup"]["targets"], c["setup"]["obstacles"], c["setup"]["episodes"])
        for c in table["cells"]
    ] == [(3, 10, 1, 2), (3, 10, 2, 2)]
    md = (tmp_path / "scaling.md").read_text()
    for cell in table["cells"]:
        c = cell["setup"]["obstacles"]
        report = json.loads((tmp_path / f"scaling/3h10t_c{c}/results.json").read_text())
        for name in ("policy", "vortex"):
            assert cell["controllers"][name]["success_rate"] == report["controllers"][name]["summary"]["success_rate"]
            assert [r["seed"] for r in report["controllers"][name]["episodes"]] == [0, 1]
        vortex = report["controllers"]["vortex"]["summary"]
        assert (
            f"| 3 | 10 | {c} | 2 | " in md
            and md.count(f"{100 * vortex['success_rate']:.1f}% ({vortex['successes']}/2)") >= 1
        )
    for png in ("scaling_success.png", "scaling_tg.png"):
        assert (tmp_path / png).stat().st_size > 0
    capsys.readouterr()
    assert sweeps.main(argv) == 0  # same code and setup: every cell is reused, same table
    assert capsys.readouterr().err.count("reusing") == 2
    assert json.loads((tmp_path / "scaling.json").read_text())["cells"] == table["cells"]
    monkeypatch.setattr(sweeps, "source_sha256", lambda: "0" * 64)  # other code: nothing is reused
    assert sweeps.main(argv) == 0
    assert "reusing" not in capsys.readouterr().err


def test_sensing_study_rows_follow_xi(tmp_path, policy):
    from shepherd_core.studies.sweeps import main as study

    argv = [
        "sensing",
        "--radii",
        "2.5,inf",
        "--herders",
        "3",
        "--targets",
        "10",
        "--obstacles",
        "1",
        "--episodes",
        "2",
        "--max-steps",
        "100",
        "--controller",
        "vortex",
        "--out",
        str(tmp_path),
        "--no-progress",
    ]
    assert study(argv) == 0
    rows = json.loads((tmp_path / "sensing.json").read_text())["cells"]
    assert [r["setup"]["sensing_radius"] for r in rows] == [2.5, None]
    limited, unlimited = (r["controllers"]["vortex"] for r in rows)
    assert limited["path_length_all"]["mean"] != unlimited["path_length_all"]["mean"]  # xi changes the outcome
    text = (tmp_path / "sensing.md").read_text()
    assert "| 2.5 | 2 |" in text and "| inf | 2 |" in text and (tmp_path / "sensing.png").stat().st_size > 0


def test_episode_figure_replays_the_evaluated_episode(tmp_path, policy, params):
    from shepherd_core.evaluation.episode_figure import main as plot

    out = tmp_path / "fig4.png"
    assert (
        plot(
            [
                "--herders",
                "3",
                "--targets",
                "10",
                "--obstacles",
                "1",
                "--seed",
                "4",
                "--max-steps",
                "120",
                "--model",
                policy,
                "--out",
                str(out),
            ]
        )
        == 0
    )
    meta = json.loads(out.with_suffix(".json").read_text())
    assert out.stat().st_size > 0 and meta["seed"] == 4 and meta["controller"] == "policy"
    assert meta["provenance"]["source_sha256"] == source_sha256()
    evaluated = run_evaluation(
        tiny_config(policy, seed=4, episodes=1, max_steps=120, controllers=("policy",)), params, progress=False
    )
    assert meta["episode"] == evaluated["controllers"]["policy"]["episodes"][0]


@pytest.mark.parametrize(
    "bad, says",
    [
        (["--targets", "0"], "targets M must be >= 1"),
        (["--obstacles", "13"], "C=13 obstacles cannot be placed"),
        (["--max-steps", "0"], "--max-steps"),
    ],
)
def test_episode_figure_bad_input_is_one_line(bad, says, tmp_path, capsys):
    from shepherd_core.evaluation.episode_figure import main as plot

    assert plot([*bad, "--controller", "vortex", "--out", str(tmp_path / "f.png")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("plot_episode: error:") and says in err
    assert not (tmp_path / "f.png").exists()


def test_representative_episode_is_median_success(tmp_path):
    from shepherd_core.evaluation.episode_figure import representative

    eps = [
        {"seed": s, "success": ok, "gathering_step": g}
        for s, ok, g in ((0, True, 100), (1, False, -1), (2, True, 300), (3, True, 210))
    ]
    path = tmp_path / "results.json"
    path.write_text(json.dumps({"setup": {"herders": 3}, "controllers": {"policy": {"episodes": eps}}}))
    setup, seed = representative(path, "policy")
    assert seed == 3 and setup["herders"] == 3
    with pytest.raises(ValueError):
        representative(path, "vortex")
    # A results file written before the controller was renamed from "ppo" reads the same.
    path.write_text(
        json.dumps({"setup": {"herders": 3, "controllers": ["ppo"]}, "controllers": {"ppo": {"episodes": eps}}})
    )
    assert representative(path, "policy") == ({"herders": 3, "controllers": ["policy"]}, 3)


def test_robust_study_run_by_parts_keeps_the_other_parts(tmp_path):
    from shepherd_core.studies.sweeps import main as study

    common = [
        "--fraction",
        "0.001",
        "--max-steps",
        "40",
        "--controller",
        "vortex",
        "--out",
        str(tmp_path),
        "--no-progress",
    ]
    assert study(["robust", "--parts", "sensing", *common]) == 0
    assert study(["robust", "--parts", "loss", *common]) == 0
    report = json.loads((tmp_path / "robust.json").read_text())
    assert list(report["parts"]) == ["sensing", "loss"] and set(report["commands"]) == {"sensing", "loss"}
    md = (tmp_path / "robust.md").read_text()
    assert md.index("## Herder loss") < md.index("## Limited sensing")  # the report's order, not the run's
    assert "| 10-100 | 3 | 2.5 | 2 |" in md and "| 10-100 | 3 | 5 | 2 |" in md
