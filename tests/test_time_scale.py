"""The time scale k (shepherd_core/time_scale.py): lab time = k x the policy's, at the boundary only.

- The helper's conversions, their round trip (exact for powers of two, within 1 ulp otherwise) and
  the episode record's lab times.
- Holonomic herders: 10H-100T C=3 under the committed policy at k = 3 is the k = 1 episode, bit for
  bit, step for step; the evaluator's records are the same but for t_g_lab_s = 3 t_g, and
  summary.md states k.
- Unicycles: omega_max is rad per lab second, so at k the core limits omega to k omega_max (the
  kernels' Drive, the tracking law); an episode at (omega_max w, k) is the one at (k w, 1).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from shepherd_core import registry
from shepherd_core.evaluation.eval_args import DEFAULT_MODEL
from shepherd_core.evaluation.evaluate import EvalConfig, episode_record, run_evaluation
from shepherd_core.kernels.records import drive_of
from shepherd_core.params import ParamsError, load_params, load_tracking
from shepherd_core.rollout import Record, run_batch
from shepherd_core.sim import BatchSim
from shepherd_core.time_scale import (
    lab_record,
    lab_step_ns,
    lab_time,
    policy_time,
    to_lab_speed,
    to_policy_speed,
)
from shepherd_core.unicycle import drive_commands


def test_conversions_are_multiplications_by_k():
    assert lab_time(2.5, 4.0) == 10.0 and policy_time(10.0, 4.0) == 2.5
    assert to_lab_speed(8.0, 4.0) == 2.0 and to_policy_speed(2.0, 4.0) == 8.0
    u = np.array([8.0, -3.3, 0.0])
    np.testing.assert_array_equal(to_lab_speed(u, 2.0), u / 2.0)
    assert lab_step_ns(0.01, 1.0) == 10_000_000 and lab_step_ns(0.01, 3.0) == 30_000_000
    for bad in (0.5, math.nan, math.inf):  # k >= 1 and finite, checked with the other keys
        with pytest.raises(ParamsError, match="time_scale"):
            load_params(time_scale=bad)


def test_round_trip_is_exact_for_powers_of_two_and_within_one_ulp_otherwise():
    u = np.random.default_rng(0).uniform(-20.0, 20.0, 100_000)
    for k in (1.0, 2.0, 4.0, 1024.0):
        np.testing.assert_array_equal(to_policy_speed(to_lab_speed(u, k), k), u)
    for k in (3.0, 1.5, 7.0, 10.0):
        back = to_policy_speed(to_lab_speed(u, k), k)
        assert (np.abs(back - u) <= np.spacing(np.abs(u))).all()
        # the world's check in lab units: a command at the limit is within the limit / k
        limit = 8.0
        assert (to_lab_speed(np.minimum(np.abs(u), limit), k) <= to_lab_speed(limit, k)).all()


def test_lab_record_scales_the_times_only():
    rec = {"gathering_time": 12.5, "gathering_step": 1250, "hold_s": 2.0, "steps": 1450, "final_chi": 1.0}
    assert lab_record(rec, 2.0) == {**rec, "gathering_time": 25.0, "hold_s": 4.0}
    assert lab_record({"gathering_time": None, "steps": 3}, 2.0) == {"gathering_time": None, "steps": 3}
    assert lab_record(rec, 1.0) == rec


def test_params_take_the_time_scale_and_convert_omega_max():
    assert load_params().time_scale == 1.0
    p = load_params(time_scale=3.0, omega_max=2.84)
    assert p.policy_omega_max == 2.84 * 3.0 and load_params().policy_omega_max == load_params().omega_max
    with pytest.raises(ParamsError, match="time_scale"):
        load_params(time_scale=0.5)


def _trajectory(params, seeds, steps, controller):
    sim = BatchSim.sample(params, 10, 100, 3, seeds, max_steps=steps)
    record = Record(lambda s: (s.herders.copy(), s.targets.copy()))
    summaries = run_batch(sim, controller, None, None, record)
    return record.values, summaries


def test_holonomic_episode_is_the_same_bits_at_every_time_scale():
    params = load_params()
    controller, _ = registry.make_controller("policy", params, str(DEFAULT_MODEL), "box")
    base, base_sum = _trajectory(params, [0, 1], 200, controller)
    slow, slow_sum = _trajectory(params.replace(time_scale=3.0), [0, 1], 200, controller)
    assert len(base) == len(slow) == 201
    for k, ((h1, t1), (h3, t3)) in enumerate(zip(base, slow)):
        assert np.array_equal(h1, h3) and np.array_equal(t1, t3), f"step {k} differs"
    assert np.abs(base[-1][0] - base[0][0]).max() > 1.0  # the herders moved
    assert [episode_record(s) for s in base_sum] == [episode_record(s) for s in slow_sum]  # NaN-free form


def test_evaluator_records_lab_seconds_beside_the_policys(tmp_path):
    def run(k):
        cfg = EvalConfig(
            2, 5, 1, 3, seed=3, controllers=("vortex",), workers=1, max_steps=4000, lab=(("time_scale", k),)
        )
        return run_evaluation(cfg, progress=False)

    one, three = run(1.0), run(3.0)
    eps1, eps3 = one["controllers"]["vortex"]["episodes"], three["controllers"]["vortex"]["episodes"]
    assert any(r["success"] for r in eps1)
    for r1, r3 in zip(eps1, eps3):
        assert {k: v for k, v in r1.items() if k != "t_g_lab_s"} == {k: v for k, v in r3.items() if k != "t_g_lab_s"}
        if r1["success"]:
            assert r1["t_g_lab_s"] == r1["gathering_time"] and r3["t_g_lab_s"] == 3.0 * r3["gathering_time"]
        else:
            assert r1["t_g_lab_s"] is None and r3["t_g_lab_s"] is None
    s1, s3 = one["controllers"]["vortex"]["summary"], three["controllers"]["vortex"]["summary"]
    assert s1["t_g_steps"] == s3["t_g_steps"] and s3["t_g_lab_s"]["mean"] == pytest.approx(3 * s1["t_g_s"]["mean"])
    assert three["params"]["time_scale"] == 3.0
    from shepherd_core.evaluation.report import write_report

    write_report(three, tmp_path)
    summary = (tmp_path / "summary.md").read_text()
    assert "time scale k = 3" in summary and "t_g [lab s]" in summary
    assert json.loads((tmp_path / "results.json").read_text())["params"]["time_scale"] == 3.0


def test_unicycle_omega_max_is_k_times_faster_in_the_policys_time():
    tracking = load_tracking()
    lab = load_params(herder_model="unicycle", omega_max=2.84, time_scale=4.0)
    policy = load_params(herder_model="unicycle", omega_max=2.84 * 4.0)
    assert drive_of(lab) == drive_of(policy) and drive_of(lab).omega_max == 2.84 * 4.0
    rng = np.random.default_rng(1)
    commands, yaw = rng.uniform(-8.0, 8.0, (3, 10, 2)), rng.uniform(-np.pi, np.pi, (3, 10))
    vw = drive_commands(commands, yaw, lab, tracking)
    assert np.abs(vw[..., 1]).max() > 2.84  # beyond the lab's rad/s: turn rates are per policy second
    assert np.abs(vw[..., 1]).max() <= 2.84 * 4.0
    np.testing.assert_array_equal(vw, drive_commands(commands, yaw, policy, tracking))
    # an episode at (omega_max 2.84, k = 4) is the one at (omega_max 11.36, k = 1)
    controller, _ = registry.make_controller("vortex", lab, str(DEFAULT_MODEL), "box")
    runs = []
    for p in (lab, policy):
        sim = BatchSim.sample(p, 3, 10, 1, [5], max_steps=150)
        record = Record(lambda s: (s.herders.copy(), s.yaw.copy()))
        run_batch(sim, controller, None, None, record, None, None, tracking)
        runs.append(record.values)
    for (h1, y1), (h2, y2) in zip(*runs):
        assert np.array_equal(h1, h2) and np.array_equal(y1, y2)


def test_lab_plan_arithmetic_of_the_docs_table():
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts" / "release"))
    import tables_lab

    robot = tables_lab.Robot("GRITSbot", 0.2, 0.055, (3.2, 2.0), "test")
    plan = tables_lab.lab_plan(robot, 8.0, half_side_au=30.0)
    assert plan.scale == pytest.approx(2.0 / 60.0) and plan.arena_au == pytest.approx((96.0, 60.0))
    assert plan.k == 2 and plan.k_diagonal == 2  # 8 s / 0.2 = 1.33, 8 sqrt(2) s / 0.2 = 1.89
    assert plan.radius_au == pytest.approx(1.65)
    assert plan.side_for_body_m == pytest.approx(60.0 * 0.055 / 0.3) and plan.k_for_body == 8  # 8 (0.055/0.3) / 0.2
    exact = tables_lab.lab_plan(tables_lab.Robot("r", 0.4, 0.1, (6.0, 6.0), "test"), 8.0, half_side_au=30.0)
    assert exact.k == 2  # v_H s / k = 8 x 0.1 / 2 = 0.4: exactly the top speed


def test_lab_layout_natural_scale_maps_the_top_speed_to_v_h_at_k():
    try:
        from shepherd_sim.lab_layout import natural_scale
    except ImportError:  # a plain venv without the ROS packages: lab_layout is pure Python
        import sys
        from pathlib import Path

        sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "ros2_ws" / "src" / "shepherd_sim"))
        from shepherd_sim.lab_layout import natural_scale

    assert natural_scale(0.22, load_params()) == 0.22 / 8.0
    params = load_params(time_scale=2.0)
    scale = natural_scale(0.22, params)
    assert scale == 2.0 * 0.22 / 8.0 and to_lab_speed(params.herder_speed * scale, 2.0) == pytest.approx(0.22)
