"""Bodies (kernels/bodies.py): the kernels with radii equal the numpy oracle bit for bit, the
inflated obstacles keep a body outside, the targets' contact repulsion separates them, and the
contact metrics on hand-built states. Radii 0 are held bit-identical by tests/test_kernels.py and
the golden episode (tests/test_policy_kernel.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import numpy_oracle as O
from shepherd_core import dynamics, geometry, kernels, selection
from shepherd_core.controllers.policy import load_policy
from shepherd_core.geometry import Obstacles
from shepherd_core.kernels.bodies import inflated
from shepherd_core.kernels.records import Shape, shape_of
from shepherd_core.metrics import MetricsTracker
from shepherd_core.paths import default_model_path
from shepherd_core.sim import BatchSim
from test_kernels import random_state, same

RADII = [(0.3, 0.3), (0.9, 0.9), (0.5, 0.0), (0.0, 0.4), (0.3, 1.2)]
METRIC_KEYS = ("steps", "path", "chi", "gathering_step", "path_at_gathering", "min_d2", "contact_steps")


def crowded(rng, params, nb, n, m, c):
    """random_state with the targets in clumps (pairs within ~1 a.u.) and herders among them."""
    h, t, obs = random_state(rng, params, nb, n, m, c)
    k = m // 2
    t[:, 1 : 2 * k : 2] = t[:, 0 : 2 * k - 1 : 2] + rng.uniform(-1.2, 1.2, (nb, k, 2))
    if m >= 6:
        t[:, 2:6] = t[:, :1] + rng.uniform(-0.8, 0.8, (nb, 4, 2))  # a clump of five
    if m >= 20:
        t[:, 8:20] = t[:, 8:9] + rng.uniform(-0.6, 0.6, (nb, 12, 2))  # a crowd: several contacts each
    j = min(n, m)
    h[:, :j] = t[:, :j] + rng.uniform(-1.5, 1.5, (nb, j, 2))
    if m >= 2:
        t[0, -1] = t[0, -2]  # coincident targets: no direction, no push
    return h, t, obs


@pytest.mark.parametrize("radii", RADII)
def test_step_with_bodies_equals_oracle(params, radii):
    p = params.replace(herder_radius=radii[0], target_radius=radii[1])
    rng = np.random.default_rng(21)
    touched = 0
    for nb, n, m, c in [(6, 10, 100, 3), (4, 5, 10, 1), (3, 1, 2, 2), (5, 3, 40, 0), (2, 4, 1, 1)]:
        h, t, obs = crowded(rng, p, nb, n, m, c)
        u = rng.uniform(-15, 15, (nb, n, 2))
        xi = rng.standard_normal((nb, m, 2)) * rng.choice([1.0, 30.0], (nb, m, 1))
        hk, tk = dynamics.step(h, t, u, obs, xi, p)
        hn, tn = O.step(h, t, u, obs, xi, p)
        same(hk, hn, f"herders {radii} {nb, n, m, c}")
        same(tk, tn, f"targets {radii} {nb, n, m, c}")
        free = O.obstacle_force(t, obs, p, p.target_radius)
        touched += int((O.add_contacts(free, h, t, p) != free).any(-1).sum())
    assert touched > 20, f"contact repulsion barely exercised ({touched} targets)"


def test_step_with_bodies_and_walls_equals_oracle(params):
    p = params.replace(herder_radius=0.6, target_radius=0.4, arena_half_width=26.0)
    rng = np.random.default_rng(22)
    h, t, obs = crowded(rng, p, 4, 6, 30, 2)
    h[:, 0], t[:, 0] = 25.9, -25.8
    u = rng.uniform(-15, 15, (4, 6, 2))
    xi = rng.standard_normal((4, 30, 2)) * 30.0
    hk, tk = dynamics.step(h, t, u, obs, xi, p)
    hn, tn = O.step(h, t, u, obs, xi, p)
    same(hk, hn, "walled herders")
    same(tk, tn, "walled targets")
    assert np.abs(hk).max() <= 26.0 - 0.6 and np.abs(tk).max() <= 26.0 - 0.4


def test_inflated_shape_keeps_a_body_outside(params):
    """Projection with the inflated Shape puts a body's centre at >= r from the real obstacle, and
    the step does it for each kind with its own radius; r = 0 gives the very Shape."""
    shape = shape_of(params)
    assert inflated(shape, 0.0) is shape or inflated(shape, 0.0) == shape
    assert inflated(shape, 0.7) == Shape(shape.half_l, shape.half_s, shape.radius + 0.7)
    rng = np.random.default_rng(23)
    centers = np.array([[[0.0, 0.0], [9.0, 3.0]]])
    obs = Obstacles(centers, np.array([[0.3, -1.1]]))
    pts = np.concatenate((rng.uniform(-4, 4, (1, 400, 2)), centers[:, 1:] + rng.uniform(-4, 4, (1, 400, 2))), 1)
    for r in (0.3, 0.9):
        out = kernels.project_outside(pts, *obs.arrays, inflated(shape, r))
        sd = geometry.surface_distance(out, obs, params).min(-1)
        moved = (geometry.surface_distance(pts, obs, params).min(-1) < r).sum()
        assert moved > 50 and sd.min() >= r - 1e-9, (r, sd.min())
    p = params.replace(herder_radius=0.5, target_radius=0.8)
    h, t = pts[:, :200].copy(), pts[:, 200:].copy()
    hk, tk = dynamics.step(h, t, np.zeros_like(h), obs, np.zeros_like(t), p)
    assert geometry.surface_distance(hk, obs, p).min() >= 0.5 - 1e-9
    assert geometry.surface_distance(tk, obs, p).min() >= 0.8 - 1e-9


def test_contact_repulsion_separates_targets(params):
    """Two overlapping targets (no noise, no herder in lambda) move apart along their axis at
    k_c (2 r_T + m - d) (clipped to v_T); a target touching a herder is pushed off it, the contact
    saturated apart from the herders' repulsion."""
    p = params.replace(target_radius=0.3, herder_radius=0.3, diffusion=0.0)
    t = np.array([[[10.0, 10.0], [10.4, 10.0], [-10.0, 0.0]]])
    h = np.array([[[30.0, 30.0], [-10.0, 0.55]]])
    obs = Obstacles(np.zeros((1, 0, 2)), np.zeros((1, 0)))
    _, tk = dynamics.step(h, t, np.zeros_like(h), obs, np.zeros_like(t), p)
    push = min(p.contact_gain * (0.6 + p.contact_margin - 0.4), p.target_speed) * p.dt
    assert tk[0, 0] == pytest.approx([10.0 - push, 10.0]) and tk[0, 1] == pytest.approx([10.4 + push, 10.0])
    # the herder at 0.55 (< lambda): repulsion beta (lambda - d) and contact k_c (r_H + r_T + m - d), each
    # clipped to v_T on its own: the contact still acts on a target the herders push at full speed
    drift = min(p.beta * (p.interaction_radius - 0.55), p.target_speed)
    contact = min(p.contact_gain * (0.6 + p.contact_margin - 0.55), p.target_speed)
    assert tk[0, 2, 0] == pytest.approx(-10.0) and tk[0, 2, 1] == pytest.approx(-(drift + contact) * p.dt)
    _, t0 = dynamics.step(h, t, np.zeros_like(h), obs, np.zeros_like(t), params.replace(diffusion=0.0))
    same(t0[0, :2], t[0, :2], "points: no contact repulsion")


def test_contact_metrics_on_hand_built_states(params):
    p = params.replace(herder_radius=0.3, target_radius=0.2)
    tracker = MetricsTracker(3, 2, p)
    t = np.array([[[5.0, 0.0], [5.3, 0.4], [-8.0, 0.0]], [[20.0, 0.0], [0.0, 20.0], [-20.0, 0.0]]] * 2)[:3]
    h = np.array([[[0.0, 0.0], [1.0, 0.0]], [[0.0, 0.0], [0.0, 0.5]], [[9.0, 9.0], [9.0, 9.0]]])
    tracker.start(t)
    tracker.update(h, h, t)
    s0, s1, s2 = (tracker.summary(b, b) for b in range(3))
    assert s0.min_distance_hh == pytest.approx(1.0 - 0.6)
    assert s0.min_distance_tt == pytest.approx(0.5 - 0.4)
    assert s0.min_distance_ht == pytest.approx(4.0 - 0.5)
    assert (s0.contact_steps, s0.contact_steps_hh, s0.contact_steps_ht, s0.contact_steps_tt) == (0, 0, 0, 0)
    assert s1.min_distance_hh == pytest.approx(0.5 - 0.6) and s1.contact_steps_hh == 1 and s1.contact_steps == 1
    assert s2.min_distance_hh == -0.6 and s2.contact_steps_hh == 1  # coincident herders
    # a second step: herder 1 onto target 1 of episode 0, the minimum and counts accumulate
    h2 = h.copy()
    h2[0, 1] = [5.3, 0.6]
    tracker.update(h, h2, t)
    s0 = tracker.summary(0, 0)
    assert s0.min_distance_ht == pytest.approx(0.2 - 0.5) and s0.contact_steps_ht == 1 and s0.contact_steps == 1
    assert s0.min_distance_hh == pytest.approx(1.0 - 0.6) and s0.steps == 2
    rec = s0.as_dict()
    assert {"min_distance_hh", "min_distance_ht", "min_distance_tt", "contact_steps", "contact_steps_tt"} <= set(rec)
    # one herder, one target: no pair of the same kind (NaN); points: nothing ever in contact
    one = MetricsTracker(1, 1, params)
    one.start(t[:1, :1])
    one.update(h[:1, :1], h[:1, :1], t[:1, :1])
    s = one.summary(0, 0)
    assert math.isnan(s.min_distance_hh) and math.isnan(s.min_distance_tt) and s.min_distance_ht == 5.0
    assert s.contact_steps == 0
    none = MetricsTracker(1, 2, params)
    none.start(t[:1])
    assert all(math.isnan(x) for x in none.min_distances(0))


def test_contact_metrics_equal_oracle(params):
    """The sorted sweep's minima and counts equal the oracle's all-pairs numpy, over moving states
    (the x order changes between steps), NaN positions and episode masks included."""
    rng = np.random.default_rng(24)
    for radii, (nb, n, m) in zip(RADII, [(6, 10, 100), (4, 1, 3), (5, 5, 10), (3, 2, 1), (4, 30, 300)]):
        p = params.replace(herder_radius=radii[0], target_radius=radii[1])
        mine, oracle = MetricsTracker(nb, n, p), O.MetricsTracker(nb, n, p)
        h, t, _ = crowded(rng, p, nb, n, m, 0)
        mine.start(t)
        oracle.start(t)
        for k in range(30):
            new = h + rng.standard_normal(h.shape) * 0.5
            t = t + rng.standard_normal(t.shape) * rng.choice([0.05, 3.0], (nb, m, 1))
            if k == 10:
                t[0, 0] = np.nan
                new[-1, 0, 1] = np.nan
            active = rng.random(nb) < 0.8
            mine.update(h, new, t, active)
            oracle.update(h, new, t, active)
            h = new
            for key in ("min_d2", "contact_steps"):
                same(getattr(mine, key), getattr(oracle, key), f"{key} {radii} {nb, n, m} step {k}")
        assert radii[1] == 0 or mine.contact_steps[:, 3].sum() > 0 or m < 10


@pytest.mark.parametrize("radii", [(0.3, 0.3), (0.9, 0.9)])
def test_closed_loop_with_bodies_equals_oracle(params, radii):
    """The policy's closed loop with bodies: states and every metric (contacts included) equal the
    oracle after every step."""
    # a soft contact repulsion, so that the policy (no guard here) does touch targets within 300 steps
    p = params.replace(herder_radius=radii[0], target_radius=radii[1], contact_gain=5.0, contact_margin=0.05)
    policy = load_policy(default_model_path())
    seeds = [0, 1, 2]
    sim = BatchSim.sample(p, 5, 10, 1, seeds, max_steps=300)
    oracle = O.OracleSim(BatchSim.sample(p, 5, 10, 1, seeds, max_steps=300))
    k = 0
    while oracle.step_closed_loop(policy):
        sim.step(selection.herder_commands(policy, sim.herders, sim.targets, sim.obstacles, p, episodes=~sim.done))
        k += 1
        same(sim.herders, oracle.herders, f"herders step {k}")
        same(sim.targets, oracle.targets, f"targets step {k}")
        for key in METRIC_KEYS:
            same(getattr(sim.metrics, key), getattr(oracle.metrics, key), f"{key} step {k}")
    assert k == 300 and sim.metrics.contact_steps[:, 2].sum() > 0  # the herders do touch targets


def test_report_contacts_and_old_records(params):
    """The evaluator's summary carries the contacts (pooled step fractions, episodes with one, the
    closest approach) and skips them for records made before them; summary.md shows them."""
    from shepherd_core.evaluation.report import contact_summary, summarize

    old = {"seed": 0, "success": True, "gathering_step": 10, "gathering_time": 0.1, "steps": 10}
    old |= {"path_length_at_gathering": 1.0, "mean_path_length": 1.0, "final_chi": 1.0}
    new = [
        old
        | {"min_distance_hh": None, "min_distance_ht": -0.2, "min_distance_tt": 0.5}
        | {"contact_steps": 4, "contact_steps_hh": 0, "contact_steps_ht": 4, "contact_steps_tt": 0},
        old
        | {"seed": 1, "steps": 30, "min_distance_hh": None, "min_distance_ht": 0.1, "min_distance_tt": -0.1}
        | {"contact_steps": 2, "contact_steps_hh": 0, "contact_steps_ht": 0, "contact_steps_tt": 2},
    ]
    assert contact_summary([old]) is None and "contacts" not in summarize([old, new[0]], 0, params)
    x = summarize(new, 0, params)["contacts"]
    assert x["steps_fraction_any"] == 6 / 40 and x["steps_fraction_ht"] == 4 / 40 and x["episodes_tt"] == 1
    assert x["min_distance_ht"]["min"] == -0.2 and x["min_distance_hh"] == {
        "min": None,
        "mean": None,
        "std": None,
        "n": 0,
    }
