"""The multi-agent example (shepherd_core.marl.ippo): independent PPO through the batched interface runs,
writes its curve with the rule's reference, and refuses bad arguments in one line."""

import json

from shepherd_core.marl import ippo


def test_a_short_run_writes_the_curve_and_the_rules_reference(tmp_path):
    out = tmp_path / "marl.json"
    out.write_text(json.dumps({"throughput": {"kept": True}}))
    argv = ["--envs", "4", "--num-steps", "16", "--updates", "2", "--eval-every", "1", "--eval-episodes", "2"]
    assert ippo.main([*argv, "--max-steps", "200", "--num-minibatches", "2", "--out", str(out)]) == 0
    record = json.loads(out.read_text())
    assert record["throughput"] == {"kept": True}  # the other tool's section stays
    report = record["ippo"]
    assert [p["update"] for p in report["curve"]] == [1, 2]
    assert report["curve"][-1]["env_steps"] == 2 * 16 * 4
    assert 0.0 <= report["rule"]["success"] <= 1.0 and report["config"]["herders"] == 2
    assert report["command"].startswith("python -m shepherd_core.marl.ippo --envs 4")


def test_bad_arguments_are_one_line_errors(tmp_path, capsys):
    assert ippo.main(["--updates", "0", "--out", str(tmp_path / "x.json")]) == 2
    assert ippo.main(["--max-steps", "-1", "--out", str(tmp_path / "x.json")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(line.startswith("ippo: error:") for line in err)
