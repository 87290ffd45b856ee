"""Open fields (C = 0): the virtual obstacle of the driving observation, a gathered C = 0 closed loop
with the committed policy and the vortex heuristic, the evaluator CLI at C = 0, and the herdability
map's search (smallest N per sqrt(M), resumable file)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from shepherd_core import registry
from shepherd_core.controllers.vortex import VortexController
from shepherd_core.studies import herdability
from shepherd_core.evaluation.evaluate import main as evaluate_main
from shepherd_core.geometry import Obstacles
from shepherd_core.open_field import virtual_obstacle
from shepherd_core.params import load_herding
from shepherd_core.paths import default_model_path
from shepherd_core.rollout import run_batch
from shepherd_core.scenario import check_scenario_args
from shepherd_core.selection import driving_observations, herder_commands, observe, select_targets
from shepherd_core.sim import BatchSim

NO_OBSTACLES = Obstacles(np.zeros((1, 0, 2)), np.zeros((1, 0)))


def test_virtual_obstacle_is_behind_the_goal_at_the_domain_radius(params):
    r = params.domain_radius
    t_star = np.array([[3.0, 4.0], [0.0, -12.0], [0.0, 0.0], [0.0, 0.0]])
    herders = np.array([[9.0, 9.0], [1.0, 1.0], [0.0, 2.0], [0.0, 0.0]])
    p = virtual_obstacle(herders, t_star, params)
    np.testing.assert_allclose(p[0], [-0.6 * r, -0.8 * r])
    np.testing.assert_allclose(p[1], [0.0, r])
    np.testing.assert_allclose(p[2], [0.0, -r])  # no target at the centre: the herder's own bearing
    np.testing.assert_allclose(p[3], [r, 0.0])  # both at the centre: still finite
    assert np.isfinite(p).all()


def test_observation_with_no_obstacle(params):
    rng = np.random.default_rng(3)
    herders, targets = rng.uniform(-20, 20, (1, 4, 2)), rng.uniform(-20, 20, (1, 30, 2))
    obs, has, _ = observe(herders, targets, NO_OBSTACLES, params)
    assert has.any()
    t_star = obs[..., 2:4]
    np.testing.assert_array_equal(obs[..., 4:6], virtual_obstacle(herders, t_star, params))
    chosen, _ = select_targets(herders, targets, params)
    np.testing.assert_array_equal(driving_observations(herders, targets, chosen, NO_OBSTACLES, params), obs)
    # The vortex heuristic sees no shadow: it pushes every target straight at the goal.
    rows = obs[has]
    push = VortexController(params).push_direction(rows[:, 2:4], rows[:, 4:6])
    np.testing.assert_allclose(push, -rows[:, 2:4] / np.linalg.norm(rows[:, 2:4], axis=1, keepdims=True))
    # Every herder gets a finite command; the rng path (closest-obstacle ties) needs no obstacle.
    for name in registry.controller_names():
        controller, _ = registry.make_controller(name, params, str(default_model_path()))
        u = herder_commands(controller, herders, targets, NO_OBSTACLES, params, np.random.default_rng(0))
        assert np.isfinite(u).all() and (np.abs(u) <= params.herder_speed).all()


@pytest.mark.parametrize("name", ["policy", "vortex"])
def test_open_field_episodes_gather(params, name):
    """2H-5T, C = 0, seeds 0..3 with the committed model and the vortex heuristic: every episode gathers."""
    check_scenario_args(2, 5, 0, params)
    controller, _ = registry.make_controller(name, params, str(default_model_path()))
    sim = BatchSim.sample(params, 2, 5, 0, [0, 1, 2, 3], max_steps=8000)
    assert sim.obstacles.count == 0
    summaries = run_batch(sim, controller, None, None, None, load_herding())
    assert all(s.success for s in summaries), [s.final_chi for s in summaries]


def test_evaluator_cli_accepts_no_obstacles(tmp_path):
    out = tmp_path / "c0"
    argv = "--herders 2 --targets 5 --obstacles 0 --episodes 2 --max-steps 200 --workers 1 --no-progress"
    assert evaluate_main([*argv.split(), "--controller", "vortex", "--out", str(out)]) == 0
    report = json.loads((out / "results.json").read_text())
    assert report["setup"]["obstacles"] == 0 and len(report["controllers"]["vortex"]["episodes"]) == 2


def test_smallest_team_steps_from_the_previous_answer():
    """A threshold N >= ceil(sqrt(M) / 2): the search finds it from any start, and the cap decides "none"."""
    cells: dict = {}
    probed = []

    def runner(root):
        def run(n):
            probed.append((n, root))
            cells[(n, root * root)] = {"gathered": n >= -(-root // 2)}

        return run

    answers, start = {}, 1
    for root in (2, 5, 9):
        answers[root] = start = herdability.smallest_team(cells, runner(root), root, start, 1, 25)
    assert answers == {2: 1, 5: 3, 9: 5}
    assert probed == [
        (1, 2),  # sqrt(M) = 2: 1 gathers, the least allowed
        *[(1, 5), (2, 5), (25, 5), (13, 5), (7, 5), (4, 5), (3, 5)],  # two up fail: the cap, then bisection
        *[(3, 9), (4, 9), (25, 9), (14, 9), (9, 9), (6, 9), (5, 9)],
    ]
    probed.clear()
    assert herdability.smallest_team(cells, runner(30), 30, 5, 1, 12) is None  # needs 15 > herders_max
    assert probed == [(5, 30), (6, 30), (12, 30)]  # one step up, then the cap decides
    probed.clear()
    assert herdability.smallest_team(cells, runner(21), 21, 3, 1, 25) == 11  # bisected in (4, 25]
    assert probed == [(3, 21), (4, 21), (25, 21), (14, 21), (9, 21), (11, 21), (10, 21)]


def test_map_is_resumable_and_refuses_another_setup(tmp_path, capsys):
    argv = "--controller vortex --roots 1 --episodes 1 --max-steps 50 --herders-max 2 --out".split() + [str(tmp_path)]
    assert herdability.main(argv) == 0
    path = tmp_path / "herdability_vortex.json"
    first = json.loads(path.read_text())
    assert first["probes"] and set(first["smallest_team"]) == {"1"}
    assert herdability.main(argv) == 0  # every cell is reused
    assert json.loads(path.read_text())["probes"] == first["probes"]
    assert first["setup"]["idle_behavior"] == "search"  # herding.yaml's
    assert herdability.main([*argv, "--batch", "2"]) == 2
    assert "another setup" in capsys.readouterr().err
    assert herdability.main([*argv, "--idle-behavior", "contain"]) == 2  # another idle rule: another map


def test_map_runs_with_another_idle_rule(tmp_path):
    argv = "--controller vortex --roots 1 --episodes 1 --max-steps 50 --herders-max 1 --idle-behavior contain --out"
    assert herdability.main([*argv.split(), str(tmp_path)]) == 0
    assert json.loads((tmp_path / "herdability_vortex.json").read_text())["setup"]["idle_behavior"] == "contain"


def test_map_takes_a_herding_file(tmp_path, capsys):
    argv = "--controller vortex --roots 1 --episodes 1 --max-steps 50 --herders-max 1 --herding".split()
    assert herdability.main([*argv, "config/sincro_herding.yaml", "--out", str(tmp_path)]) == 0
    setup = json.loads((tmp_path / "herdability_vortex.json").read_text())["setup"]
    assert setup["herding_file"] == "config/sincro_herding.yaml" and setup["idle_behavior"] == "press"
    assert herdability.main([*argv, str(tmp_path / "missing.yaml"), "--out", str(tmp_path / "b")]) == 2
    assert "missing.yaml" in capsys.readouterr().err


def test_sincro_criterion_averages_the_peak_chi_and_stops_when_out_of_reach():
    """--criterion sincro: a cell gathers when the mean over its E episodes of max_t chi is >= 0.99
    (their herdability_plot.py's contour), even with episodes that never reach chi = 1; it stops
    early once the shortfall sum(1 - peak) exceeds 0.01 E. ``all`` needs every episode to gather."""
    from types import SimpleNamespace

    def setup(criterion, episodes=10):
        return herdability.MapSetup("vortex", "", {}, episodes, 0, 50, 4, 1, 25, "", "follow", "", criterion)

    ok, missed = SimpleNamespace(success=True), SimpleNamespace(success=False)
    sincro, strict = setup("sincro"), setup("all")
    records, peaks = [ok] * 9 + [missed], [1.0] * 9 + [0.95]
    assert herdability._gathers(sincro, records, peaks)  # mean peak 0.995
    assert not herdability._gathers(strict, records, peaks)
    assert not herdability._gathers(sincro, records[:4], peaks[:4])  # not every episode run yet
    assert herdability._may_gather(sincro, [missed] * 4, [0.98] * 4)  # shortfall 0.08 <= 0.1
    assert not herdability._may_gather(sincro, [missed] * 4, [0.97] * 4)  # 0.12 > 0.1: stop
    assert not herdability._may_gather(strict, [ok, missed], [1.0, 0.999])


def test_map_records_the_peak_chi_and_its_criterion(tmp_path):
    argv = "--controller vortex --roots 2 --episodes 2 --max-steps 80 --herders-max 1 --criterion sincro --out"
    assert herdability.main([*argv.split(), str(tmp_path)]) == 0
    report = json.loads((tmp_path / "herdability_vortex.json").read_text())
    assert report["setup"]["criterion"] == "sincro"
    (cell,) = report["probes"]
    assert len(cell["peak_chi"]) == cell["episodes"] and cell["mean_peak_chi"] >= cell["mean_final_chi"]
    assert cell["gathered"] == (cell["mean_peak_chi"] >= 0.99 and cell["episodes"] == 2)


def test_herdability_table_and_heatmap_compare_with_their_digitized_boundary(tmp_path):
    """The table puts our smallest N beside theirs (digitized from their figure) and their legend's
    fits moved out of index coordinates (N - 2 = a (sqrt(M) - 2) + b); the heatmap is written."""
    from shepherd_core.studies import herdability_plot as hp

    a, b_index = 0.70, -0.46  # their legend, PPO
    assert hp.SINCRO_FITS["SINCRO PPO"] == pytest.approx((a, b_index + 2 - 2 * a))
    assert [hp.sincro_smallest("SINCRO PPO", r) for r in (1, 2, 10, 25, 26)] == [None, 2, 8, 18, None]
    probes = [
        {"herders": n, "targets": 100, "gathered": n >= 7, "mean_peak_chi": 1.0 if n >= 7 else 0.6, "wall_s": 1.0}
        for n in (6, 7)
    ]
    setup = {"criterion": "sincro", "herders_max": 25, "episodes": 20, "max_steps": 100000, "model": "m.pt"}
    report = {"command": "python -m shepherd_core.studies.herdability ...", "setup": setup, "probes": probes}
    maps = {"policy": {**report, "smallest_team": {"10": 7}}}
    text = hp.table(maps, "title")
    assert "| 10 | 100 | 7 | 9 (8.5) | 8 (7.1) |" in text
    hp.plot_map(maps, "title", tmp_path / "map.png")
    assert (tmp_path / "map.png").stat().st_size > 0


def test_herdability_plot_loads_their_digitized_boundaries_from_the_package_data(tmp_path):
    """Their smallest N per sqrt(M) = 2..25 comes from the packaged their_map.json; a map whose
    roots are not consecutive from 2 is refused."""
    from shepherd_core.studies import herdability_plot as hp

    assert hp.THEIR_MAP.is_file()
    smallest = hp.sincro_smallest_n()
    assert set(smallest) == set(hp.SINCRO_FITS)
    assert all(len(values) == 24 for values in smallest.values())  # sqrt(M) = 2..25
    assert (
        smallest["SINCRO rule"][:3] == (2, 3, 3)
        and hp.sincro_smallest("SINCRO rule", 25) == smallest["SINCRO rule"][-1]
    )
    gap = tmp_path / "their_map.json"
    gap.write_text(json.dumps({key: {"smallest_n": {"2": 2, "4": 3}} for key in hp.SINCRO_KEYS.values()}))
    with pytest.raises(ValueError, match="consecutive"):
        hp.sincro_smallest_n(gap)
