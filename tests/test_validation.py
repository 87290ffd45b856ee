"""1H-1T validation tooling: identical episodes for both controllers, the CLI outputs, the sidecar update."""

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from shepherd_core.evaluation import snapshots, validation
from shepherd_core.evaluation.evaluate import episode_record
from shepherd_core.controllers.policy import export_policy, load_policy
from shepherd_core.learn.networks import ActorCritic
from shepherd_core.learn.ppo import PPOConfig, train
from shepherd_core.controllers.vortex import VortexController


@pytest.fixture(scope="module")
def model(tmp_path_factory, params):
    path = tmp_path_factory.mktemp("model") / "policy.pt"
    torch.manual_seed(0)
    export_policy(ActorCritic(params).actor, params.herder_speed, path, {"env_steps": 0, "training_command": "test"})
    return path


def test_batched_episodes_equal_single_runs(params, training):
    vortex = VortexController(params)
    seeds = [3, 4, 5, 6]
    batched = validation.run_episodes(vortex, params, training, seeds, max_steps=300, chunk=3, progress=False)
    for s, b in zip(seeds, batched):
        single = validation.run_episodes(vortex, params, training, [s], max_steps=300, progress=False)[0]
        assert episode_record(single) == episode_record(b)  # NaN-free form: failed episodes compare too


def test_trajectory_replays_the_batched_episode(params, training):
    vortex = VortexController(params)
    batched = validation.run_episodes(vortex, params, training, [0, 1, 2], max_steps=300, progress=False)[1]
    traj = validation.record_trajectory(vortex, params, training, 1, max_steps=300)
    assert episode_record(traj["summary"]) == episode_record(batched)
    assert len(traj["herder"]) == batched.steps + 1


def test_wilson_interval():
    lo, hi = validation.wilson_interval(993, 1000)
    assert lo < 0.993 < hi and 0.985 < lo and hi < 0.997
    assert validation.wilson_interval(0, 10)[0] == 0.0


def test_validate_cli_writes_results_and_updates_the_sidecar(tmp_path, model):
    out = tmp_path / "out"
    before = load_policy(model).sha256
    assert (
        validation.main(
            [
                "validate",
                "--model",
                str(model),
                "--episodes",
                "6",
                "--max-steps",
                "150",
                "--chunk",
                "4",
                "--out",
                str(out),
                "--update-sidecar",
                "--no-progress",
            ]
        )
        == 0
    )
    report = json.loads((out / "episodes.json").read_text())
    assert [e["seed"] for e in report["controllers"]["policy"]["episodes"]] == list(range(6))
    assert [e["seed"] for e in report["controllers"]["vortex"]["episodes"]] == list(range(6))
    rows = {
        line.split("|")[1].strip(): [c.strip() for c in line.split("|")[2:-1]]
        for line in (out / "summary.md").read_text().splitlines()
        if line.startswith("| learned policy |") or line.startswith("| vortex heuristic |")
    }
    for name, label, paper in (("policy", "learned policy", "99.3%"), ("vortex", "vortex heuristic", "96.5%")):
        eps = report["controllers"][name]["episodes"]
        wins = sum(e["success"] for e in eps)
        assert report["controllers"][name]["summary"]["successes"] == wins
        rate, paper_rate = rows[label][0], rows[label][1]
        assert rate.startswith(f"{100 * wins / 6:.1f}% ({wins}/6; 95% CI") and paper_rate == paper
        assert all(e["steps"] <= 150 for e in eps)
    assert (out / "fig3ab_metrics.png").is_file()
    policy = load_policy(model)  # the sidecar is still valid for the unchanged .pt
    assert policy.sha256 == before
    side = policy.sidecar
    assert side["validation"]["episodes"] == 6 and set(side["validation"]) >= {"policy", "vortex", "command"}
    reg = side["regression_50"]
    assert reg["seeds"] == list(range(50)) and 0 <= reg["successes"] <= 50 and reg["max_steps"] == 150


def test_validate_cli_bad_model_is_one_line(tmp_path, capsys):
    assert validation.main(["validate", "--model", str(tmp_path / "missing.pt"), "--episodes", "2"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("validate_1h1t: error:") and "\n" not in err


def test_snapshot_controller_equals_the_exported_policy(tmp_path, params, training):
    cfg = PPOConfig(
        num_envs=2,
        num_steps=16,
        num_minibatches=1,
        update_epochs=1,
        total_steps=32,
        seed=2,
        checkpoint_every=1,
        polish_steps=0,
    )
    run = tmp_path / "run"
    agent = train(cfg, run, params, training.replace(episode_steps_1h1t=50), progress=False)
    snap = snapshots.snapshot_controller(run, run / "agent_00000000032.pt", params)
    exported = tmp_path / "p.pt"
    export_policy(agent.actor, agent.action_scale, exported, {})
    obs = np.random.default_rng(0).uniform(-25, 25, (32, 6))
    assert snap(obs) == pytest.approx(load_policy(exported)(obs), abs=1e-6)


def test_select_scores_the_last_snapshots_on_their_own_seeds(tmp_path, params, training):
    cfg = PPOConfig(
        num_envs=2,
        num_steps=16,
        num_minibatches=1,
        update_epochs=1,
        total_steps=96,
        seed=2,
        checkpoint_every=1,
        polish_steps=0,
    )
    run = tmp_path / "run"
    train(cfg, run, params, training, progress=False)
    out = tmp_path / "sel"
    assert (
        validation.main(
            ["select", "--run-dir", str(run), "--last", "2", "--episodes", "3", "--out", str(out), "--no-progress"]
        )
        == 0
    )
    result = json.loads((out / "selection.json").read_text())
    assert [r["snapshot"] for r in result["snapshots"]] == ["agent_00000000064.pt", "agent_00000000096.pt"]
    assert result["seeds"] == [snapshots.SELECTION_SEED_BASE, snapshots.SELECTION_SEED_BASE + 2]
    assert result["best"] in result["snapshots"]
    for row in result["snapshots"]:  # the counts are those of the snapshot's own episodes
        ctrl = snapshots.snapshot_controller(run, run / row["snapshot"], params)
        wins = validation.run_episodes(
            ctrl,
            params,
            training,
            range(snapshots.SELECTION_SEED_BASE, snapshots.SELECTION_SEED_BASE + 3),
            progress=False,
        )
        assert row["successes"] == sum(s.success for s in wins)
        assert row["successes_by_1200"] == sum(s.success and s.gathering_step < 1200 for s in wins)


def test_default_outputs_stay_out_of_the_committed_results(tmp_path, capsys):
    """Without --out, validate writes under runs/, time-to-99 and select into the run; a run under
    results/ or models/ needs --out (one line, exit 2)."""
    from shepherd_core.paths import RUNS_DIR, repo_root

    assert validation.parse_args(["validate"]).out == RUNS_DIR / "1h1t"
    assert validation.parse_args(["time-to-99", "--run-dir", str(tmp_path)]).out == tmp_path
    assert validation.parse_args(["select", "--run-dir", str(tmp_path), "--out", "x"]).out == Path("x")
    with pytest.raises(SystemExit) as exit_:
        validation.parse_args(["time-to-99", "--run-dir", str(repo_root() / "results" / "training" / "recipe2")])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and "--out" in err and len(err.strip().splitlines()) == 1
