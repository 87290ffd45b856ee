"""The ``search`` idle rule over ROS: herder processes keep each herder's coverage map across the
lockstep steps, so the ROS stack equals the batch evaluator with limited sensing (xi = 2.5).

3H-6T, C=1, seed 3, with a herding file that lets the map act within the 300 steps (cells stale
after 0.5 s instead of 120 s, no bearing preference): the three herders see no target at first
and search; a map that did not survive from one state to the next would send them elsewhere (the
evaluator's trajectory with a fresh map every step differs). Each herder's memory is its own
row, written by the process that runs it.
"""

import json
from types import SimpleNamespace

import numpy as np
import pytest

from shepherd_bringup import agreement
from shepherd_core.params import load_herding, load_params

pytestmark = [pytest.mark.ros]


QUICK = {"search_stale": 0.5, "search_sector_weight": 0.0}


def test_ros_lockstep_with_search_memory_agrees_bit_for_bit(tmp_path, ros_env, monkeypatch):
    for key, value in ros_env.items():
        monkeypatch.setenv(key, value)
    monkeypatch.chdir(tmp_path)
    herding = load_herding(idle_behavior="search").replace(**QUICK)
    (tmp_path / "herding.yaml").write_text("".join(f"{k}: {v}\n" for k, v in herding.as_dict().items()))
    argv = "--herders 3 --targets 6 --obstacles 1 --episodes 1 --seed 3 --max-steps 300 --sensing-radius 2.5"
    rc = agreement.main([*argv.split(), "--herding-file", "herding.yaml", "--out", "agreement"])
    report = (tmp_path / "agreement" / "agreement.md").read_text()
    assert rc == 0, report
    [row] = json.loads((tmp_path / "agreement" / "agreement.json").read_text())
    assert row["ros_final_chi"] == row["batch_final_chi"] and row["path_rel_diff"] == 0.0, row
    assert "sensing radius 2.5" in report
    setup = json.loads((tmp_path / "agreement" / "batch" / "results.json").read_text())["setup"]
    assert setup["herding"]["idle_behavior"] == "search" and setup["herding"]["search_stale"] == 0.5


def test_a_herder_process_keeps_its_memory_within_an_episode_and_starts_a_new_one_at_step_0():
    from shepherd_herder.answering import Herders

    me = SimpleNamespace(memory=None, direction=np.ones(0), memory_step=-1)
    me.herding = load_herding(idle_behavior="search")
    me.params, me.sensing_radius = load_params(), 2.5

    def memory(step, n):
        return Herders._episode_state(me, step, n)[0]

    first = memory(0, 3)
    first.last_seen[np.isfinite(first.last_seen)] = 1.0
    me.direction[1] = -1.0  # herder 1 is reversing
    assert memory(1, 3) is first and memory(2, 3) is first  # carried across steps
    assert memory(2, 3) is first and me.direction[1] == -1.0  # the same state answered twice: the same map
    assert memory(0, 3) is not first and (me.direction == 1.0).all()  # a new episode: an empty map, forwards
    assert memory(5, 4).shape == (1, 4) and me.direction.shape == (4,)  # another herder count: a new map
    me.memory, me.sensing_radius = None, None
    assert memory(6, 4) is None  # unlimited sensing: nothing to remember
