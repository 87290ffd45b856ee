"""The hold phase (shepherd_core.hold) and the contain idle rule (shepherd_core.contain)."""

from __future__ import annotations

import numpy as np
import pytest

from shepherd_core.controllers.vortex import VortexController
from shepherd_core.evaluation.evaluate import main
from shepherd_core.hold import HoldTracker, hold_steps_of, hold_summary
from shepherd_core.kernels.contain import fence_mask
from shepherd_core.kernels.records import sensing_of
from shepherd_core.metrics import MetricsTracker
from shepherd_core.params import load_herding
from shepherd_core.rollout import HerderLoss, Record, run_batch
from shepherd_core.scenario import Scenario
from shepherd_core.selection import apply_idle_rule
from shepherd_core.sim import BatchSim


def vortex(params):
    return VortexController(params)


def test_hold_zero_keeps_the_record_and_a_hold_only_extends_it(params):
    """3H-6T C=1 seed 3 under the vortex heuristic: with a 2 s hold the episode is the same up to
    t_g (same t_g, same path at t_g), then runs 200 more steps; the hold metrics are those of the
    recorded chi over steps t_g+1..t_g+200; without a hold the record has no hold keys."""
    herding = load_herding()
    plain = BatchSim.sample(params, 3, 6, 1, [3])
    [a] = run_batch(plain, vortex(params), herding=herding)
    held = BatchSim.sample(params, 3, 6, 1, [3], hold_steps=hold_steps_of(2.0, params.dt))
    chi = Record(lambda s: float(s.chi[0]))
    [b] = run_batch(held, vortex(params), on_step=chi, herding=herding)
    assert a.success and "hold_min_chi" not in a.as_dict()
    assert (b.gathering_step, b.path_length_at_gathering) == (a.gathering_step, a.path_length_at_gathering)
    assert b.steps == a.gathering_step + 200
    window = np.array(chi.values[a.gathering_step + 1 :])
    rec = b.as_dict()
    assert rec["hold_steps"] == window.size == 200 and rec["hold_s"] == pytest.approx(2.0)
    assert rec["hold_min_chi"] == window.min()
    assert rec["hold_mean_chi"] == pytest.approx(window.mean(), rel=1e-12)
    assert rec["hold_fraction_ge_0_99"] == np.mean(window >= 0.99)
    assert rec["escaped"] == round(6 * (1 - rec["final_chi"]))  # chi* = 1: every target was in at t_g


def test_escaped_counts_targets_in_at_t_g_and_out_at_the_end(params):
    """Target 0 leaves and comes back, target 1 leaves for good, target 2 was never in."""
    metrics = MetricsTracker(1, 1, params.replace(chi_star=0.6))
    tracker = HoldTracker(1, 3, 3, params.goal_radius)
    path = [
        [[0.0, 0.0], [1.0, 0.0], [9.0, 0.0]],  # t_g: 2 of 3 in
        [[6.0, 0.0], [1.0, 0.0], [9.0, 0.0]],
        [[1.0, 0.0], [6.0, 0.0], [9.0, 0.0]],
        [[1.0, 0.0], [6.0, 0.0], [9.0, 0.0]],
    ]
    h = np.zeros((1, 1, 2))
    metrics.start(np.array([path[0]]))
    tracker.start(np.array([path[0]]), metrics)
    for step in path[1:]:
        metrics.update(h, h, np.array([step]))
        tracker.update(np.array([step]), metrics, np.ones(1, dtype=bool))
    assert tracker.done(metrics).tolist() == [True]
    rec = tracker.record(0, np.array(path[-1]), params.dt, True)
    assert rec["escaped"] == 1 and rec["hold_steps"] == 3
    assert rec["hold_min_chi"] == pytest.approx(1 / 3) and rec["hold_fraction_ge_0_99"] == 0.0


def test_hold_summary_counts_held_episodes_of_all():
    base = {"success": True, "hold_s": 60.0, "hold_steps": 6000, "hold_min_chi": 0.99, "hold_mean_chi": 1.0}
    recs = [
        {**base, "hold_fraction_ge_0_99": 1.0, "escaped": 0},
        {**base, "hold_fraction_ge_0_99": 0.98, "escaped": 1},
        {"success": False, "hold_s": 60.0, "hold_steps": 0, "hold_min_chi": None, "hold_mean_chi": None,
         "hold_fraction_ge_0_99": None, "escaped": -1},
    ]  # fmt: skip
    s = hold_summary(recs)
    assert s["episodes_held"] == 1 and s["held_rate"] == pytest.approx(1 / 3)
    assert s["escaped"]["n"] == 2 and s["escaped"]["mean"] == 0.5
    assert hold_summary([{"success": True}]) is None


@pytest.mark.parametrize("bad", ["-1", "nan", "inf"])
def test_bad_hold_is_one_line(bad, tmp_path, capsys):
    argv = ["--herders", "2", "--targets", "2", "--obstacles", "1", "--episodes", "1", "--hold-s", bad]
    assert main([*argv, "--out", str(tmp_path), "--controller", "vortex", "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "--hold-s" in err


def _fence_walk(params, herders, targets, steps):
    """Idle herders under ``contain`` (targets frozen); returns every herder position (steps+1, N, 2)."""
    herding = load_herding(idle_behavior="contain")
    out = [herders.copy()]
    for _ in range(steps):
        cmd = np.zeros_like(herders)
        apply_idle_rule(cmd, herders, targets, np.ones(herders.shape[:2], bool), 0.0, params, herding)
        herders = herders + cmd * params.dt
        out.append(herders.copy())
    return np.array(out)[:, 0]


def test_fence_herders_reach_their_slots_along_the_circle_never_across_the_goal(params):
    herding = load_herding(idle_behavior="contain")
    n = 4
    start = np.array([[[-9.0, 0.5], [-8.0, -3.0], [0.0, -12.0], [-7.0, 6.0]]])  # all far from their slots
    targets = np.array([[[0.5, 0.0], [-1.0, 2.0], [2.0, -1.0]]])  # gathered
    path = _fence_walk(params, start, targets, 1500)
    r_f = params.goal_radius + herding.fence_gap
    slots = r_f * np.stack([np.cos(2 * np.pi * np.arange(n) / n), np.sin(2 * np.pi * np.arange(n) / n)], axis=1)
    np.testing.assert_allclose(path[-1], slots, atol=1e-9)
    assert np.hypot(path[..., 0], path[..., 1]).min() > params.goal_radius  # never inside the goal


def test_a_target_beyond_the_fence_opens_a_gate(params):
    """A target at radius 8 in front of slot 0: herder 0 parks on the fence circle at lambda +
    gate_clearance from it, not in front of it (where it would push the target outward)."""
    herding = load_herding(idle_behavior="contain")
    herders = np.array([[[6.0, 0.0], [0.0, 6.0], [-6.0, 0.0], [0.0, -6.0]]])
    targets = np.array([[[8.0, 0.0], [0.0, 0.0]]])
    path = _fence_walk(params, herders, targets, 600)
    gate = params.interaction_radius + herding.gate_clearance
    assert np.hypot(*(path[-1, 0] - targets[0, 0])) == pytest.approx(gate, abs=1e-6)
    assert np.hypot(*path[-1, 0]) == pytest.approx(params.goal_radius + herding.fence_gap, abs=1e-6)


def test_fence_mask_follows_far_targets_and_sweeps_when_blind(params):
    herders = np.array([[[6.0, 0.0], [30.0, 30.0]]])
    idle = np.ones((1, 2), bool)
    near = np.array([[[0.0, 0.0], [7.0, 0.0]]])  # outside, but within contain_radius 10
    far = np.array([[[0.0, 0.0], [12.0, 0.0]]])
    full, xi = sensing_of(params, None), sensing_of(params, 5.0)
    assert fence_mask(herders, near, idle, full, 10.0).tolist() == [[True, True]]
    assert fence_mask(herders, far, idle, full, 10.0).tolist() == [[False, False]]
    assert fence_mask(herders, near, idle, xi, 10.0).tolist() == [[True, False]]  # herder 1 sees nothing


def test_the_fence_holds_a_gathered_swarm(params):
    """10 herders fencing 100 targets spread over the goal disc (r <= 4.5): no target leaves in
    20 s, while with the herders standing far away the diffusion takes some out."""
    rng = np.random.default_rng(1)
    r, a = 4.5 * np.sqrt(rng.uniform(size=100)), rng.uniform(0, 2 * np.pi, 100)
    targets = np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
    herders = 6.0 * np.stack([np.cos(2 * np.pi * np.arange(10) / 10), np.sin(2 * np.pi * np.arange(10) / 10)], 1)

    def min_chi(h, loss):
        scenario = Scenario(np.array([[-40.0, -40.0]]), h, targets)
        sim = BatchSim(params, [scenario], [np.random.default_rng(5)], [5], 10, hold_steps=2000)
        chi = Record(lambda s: float(s.chi[0]))
        run_batch(sim, vortex(params), on_step=chi, herding=load_herding(idle_behavior="contain"), loss=loss)
        assert sim.metrics.steps[0] == 2000  # gathered at step 0, then held 20 s
        return min(chi.values)

    assert min_chi(herders, None) == 1.0
    assert min_chi(herders * 5, HerderLoss(10, 0.0)) < 1.0  # herders standing far away: diffusion wins
