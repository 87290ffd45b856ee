"""The compiled core (shepherd_core.kernels behind geometry / selection / dynamics / metrics / sim)
equals the numpy oracle (tests/numpy_oracle.py, the pre-kernel core) bit for bit.

"Equal" means the same bits for every float (NaN == NaN, signed zeros distinguished), the same
ints and bools, and the same draws from every generator.
"""

from __future__ import annotations

import numpy as np
import pytest

import numpy_oracle as O
from shepherd_core import dynamics, geometry, selection
from shepherd_core.controllers.policy import load_policy
from shepherd_core.controllers.vortex import VortexController
from shepherd_core.geometry import Obstacles, facing_yaw
from shepherd_core.metrics import MetricsTracker
from shepherd_core.paths import default_model_path
from shepherd_core.rollout import run_batch
from shepherd_core.scenario import sample_layout
from shepherd_core.sim import BatchSim

# (episodes B, herders N, targets M, obstacles C)
CONFIGS = [(8, 10, 100, 3), (4, 50, 500, 5), (6, 1, 7, 1), (5, 2, 9, 2), (3, 12, 40, 0), (7, 3, 30, 4)]


def same(a, b, what: str = "") -> None:
    """Bitwise equality of two arrays (NaNs equal, -0.0 != +0.0)."""
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape, f"{what}: shape {a.shape} != {b.shape}"
    if a.dtype.kind == "f" or b.dtype.kind == "f":
        a, b = a.astype(np.float64), b.astype(np.float64)
        ok = (a.view(np.int64) == b.view(np.int64)) | (np.isnan(a) & np.isnan(b))
        assert ok.all(), f"{what}: {np.count_nonzero(~ok)} differing elements, first at {np.argwhere(~ok)[0].tolist()}"
    else:
        assert np.array_equal(a, b), f"{what}: {np.count_nonzero(a != b)} differing elements"


def random_state(rng, params, nb, n, m, c, spread=25.0, near=0.3):
    """Random episodes: layouts from the sampler, agents uniform, a fraction hugging or inside obstacles."""
    centers = np.zeros((nb, c, 2))
    for b in range(nb):
        if c:
            centers[b] = sample_layout(rng, c, params)
    obstacles = Obstacles(centers, facing_yaw(centers))

    def pts(k):
        p = rng.uniform(-spread, spread, (nb, k, 2))
        if c:
            sel = rng.random((nb, k)) < near
            which = rng.integers(0, c, (nb, k))
            off = rng.uniform(-6.0, 6.0, (nb, k, 2)) * np.array([1.0, 0.4])
            p = np.where(sel[..., None], np.take_along_axis(centers, which[..., None], axis=1) + off, p)
        return p

    return pts(n), pts(m), obstacles


def test_geometry_equals_oracle(params):
    rng = np.random.default_rng(1)
    n_inside = 0
    for nb, n, m, c in CONFIGS:
        h, t, obs = random_state(rng, params, nb, n, m, c)
        pts = np.concatenate((h, t), axis=1)
        if c:
            same(geometry.surface_distance(pts, obs, params), O.surface_distance(pts, obs, params), "surface_distance")
            for k, o in zip(geometry.signed_distance(pts, obs, params), O.signed_distance(pts, obs, params)):
                same(k, o, "signed_distance")
            same(geometry.closest_obstacle(pts, obs, params), O.closest_obstacle(pts, obs, params), "closest_obstacle")
            n_inside += int((O.surface_distance(pts, obs, params) < 0).any(-1).sum())
            # -0.0 coordinates: numpy turns them into +0.0 once any point of the batch is inside
            z = pts.copy()
            z[:, -3:] = -0.0
            same(geometry.project_outside(z, obs, params), O.project_outside(z, obs, params), "project_outside -0.0")
            same(
                geometry.project_outside(z[:, -3:], obs, params),
                O.project_outside(z[:, -3:], obs, params),
                "project_outside -0.0, none inside",
            )
        same(geometry.obstacle_force(pts, obs, params), O.obstacle_force(pts, obs, params), "obstacle_force")
        same(geometry.project_outside(pts, obs, params), O.project_outside(pts, obs, params), "project_outside")
    assert n_inside > 20, f"projection barely exercised ({n_inside} points inside)"
    h, t, obs = random_state(rng, params, 2, 6, 10, 3)
    pts = np.concatenate((h, t), axis=1)
    pts[0, 0] = np.nan
    pts[0, 1, 0] = np.inf
    pts[1, 2, 1] = -np.inf
    same(geometry.surface_distance(pts, obs, params), O.surface_distance(pts, obs, params), "surface_distance nan")
    same(geometry.closest_obstacle(pts, obs, params), O.closest_obstacle(pts, obs, params), "closest_obstacle nan")


def mirrored_obstacles() -> Obstacles:
    """Yaw 0 and two obstacles mirrored about the x axis: points on the x axis are exact ties."""
    centers = np.array([[[0.0, 10.0], [0.0, -10.0], [15.0, 15.0]], [[3.0, 7.0], [3.0, -7.0], [-20.0, 0.0]]])
    return Obstacles(centers, np.zeros((2, 3)))


def test_closest_obstacle_ties_draw_as_oracle(params):
    obs = mirrored_obstacles()
    rng = np.random.default_rng(5)
    xs = rng.uniform(-8, 8, (2, 40))
    pts = np.stack((xs, np.zeros_like(xs)), axis=-1)
    pts[:, ::3, 1] = rng.uniform(-3, 3, pts[:, ::3, 1].shape)  # some untied points
    for seed in range(5):
        r1, r2 = np.random.default_rng(seed), np.random.default_rng(seed)
        same(geometry.closest_obstacle(pts, obs, params, r1), O.closest_obstacle(pts, obs, params, r2), "ties")
        assert r1.bit_generator.state == r2.bit_generator.state, "rng draws differ"
    assert len(set(geometry.closest_obstacle(pts, obs, params, np.random.default_rng(0))[0, 1::3])) == 2, (
        "tie-break not exercised"
    )


def test_commands_with_ties_and_episode_mask_equal_oracle(params):
    rng = np.random.default_rng(9)
    herders = np.stack([np.stack((rng.uniform(-8, 8, 6), np.zeros(6)), axis=-1) for _ in range(3)])
    herders[:, ::2, 1] = rng.uniform(-2, 2, (3, 3))
    targets = rng.uniform(-20, 20, (3, 15, 2))
    centers = np.array([[[0.0, 10.0], [0.0, -10.0], [30.0 + b, 30.0]] for b in range(3)])
    obs = Obstacles(centers, np.zeros((3, 3)))
    vc = VortexController(params)
    ep = np.array([True, False, True])
    r1, r2 = np.random.default_rng(3), np.random.default_rng(3)
    expected = O.herder_commands(vc, herders[ep], targets[ep], obs.take(np.flatnonzero(ep)), params, r1)
    got = selection.herder_commands(vc, herders, targets, obs, params, r2, episodes=ep)
    same(got[ep], expected, "commands with rng ties")
    assert r1.bit_generator.state == r2.bit_generator.state, "rng draws differ"
    assert r1.bit_generator.state != np.random.default_rng(3).bit_generator.state, "no tie drawn"
    # the herder node's function: the same command and draws, herder by herder
    for j in range(6):
        r1, r2 = np.random.default_rng(j), np.random.default_rng(j)
        full = O.herder_commands(vc, herders[:1], targets[:1], obs.take(np.array([0])), params, r1)
        one = selection.single_herder_command(j, vc, herders[:1], targets[:1], obs.take(np.array([0])), params, r2)
        same(one, full[0, j], f"single herder {j}")


def test_selection_equals_oracle(params):
    rng = np.random.default_rng(2)
    for nb, n, m, c in CONFIGS:
        h, t, _ = random_state(rng, params, nb, n, m, c)
        t[:, : m // 5] *= 0.2  # some targets inside the goal
        if n > 1:
            h[0, 1] = h[0, 0]  # coincident herders: no target is strictly closest to either
        for xi in (None, 6.0, 15.0, np.inf):
            same(
                selection.admissible_targets(h, t, params, xi),
                O.admissible_targets(h, t, params, xi),
                f"admissible xi={xi}",
            )
            for k, o in zip(selection.select_targets(h, t, params, xi), O.select_targets(h, t, params, xi)):
                same(k, o, f"select_targets xi={xi}")
        same(selection.idle_command(h, params), O.idle_command(h, params), "idle_command")
    # NaN positions
    h, t, _ = random_state(rng, params, 3, 5, 30, 2)
    h[0, 2] = np.nan
    h[1, :] = np.nan
    t[2, 3] = np.nan
    h[2, 0] = 0.0
    for xi in (None, 6.0):
        same(
            selection.admissible_targets(h, t, params, xi),
            O.admissible_targets(h, t, params, xi),
            f"admissible nan xi={xi}",
        )
        same(
            selection.select_targets(h, t, params, xi)[0], O.select_targets(h, t, params, xi)[0], f"chosen nan xi={xi}"
        )
    same(selection.idle_command(h, params), O.idle_command(h, params), "idle_command nan/0")


@pytest.mark.parametrize("xi", [None, 6.0, 15.0])
def test_inactive_herders_are_no_competitors(params, xi):
    """With an active mask, the active herders choose as the oracle does without the inactive ones;
    inactive herders get no target and a zero command."""
    rng = np.random.default_rng(12)
    h, t, obs = random_state(rng, params, 6, 10, 60, 3)
    act = rng.random((6, 10)) < 0.6
    act[0] = True
    act[1] = False
    chosen, has = selection.select_targets(h, t, params, xi, act)
    assert not has[~act].any() and (chosen[~act] == -1).all()
    for b in range(6):
        sub = np.flatnonzero(act[b])
        if sub.size:
            cs, hs = O.select_targets(h[b : b + 1, sub], t[b : b + 1], params, xi)
            same(chosen[b, sub], cs[0], f"chosen b={b}")
            same(has[b, sub], hs[0], f"has b={b}")
    commands = selection.herder_commands(VortexController(params), h, t, obs, params, sensing_radius=xi, active=act)
    same(commands[~act], np.zeros(((~act).sum(), 2)), "inactive herders stand still")
    assert has[act].any() and not has[1].any()
    with pytest.raises(ValueError, match="active mask"):
        selection.select_targets(h, t, params, xi, act[:, :3])


def test_sqrt_rounding_tie_is_a_tie(params):
    """Two herders whose squared distances differ but whose distances round to the same double:
    numpy sees a tie (no target for either); the kernel compares squared distances and must agree."""
    rng = np.random.default_rng(2)
    t1 = np.array([[[10.3, 7.1]]])
    found = 0
    for _ in range(20000):
        ang = rng.uniform(0, 2 * np.pi)
        h1 = t1[0, 0] + np.array([2.0, 0.0])
        h2 = t1[0, 0] + 2.0 * np.array([np.cos(ang), np.sin(ang)])
        e1, e2 = h1 - t1[0, 0], h2 - t1[0, 0]
        q1, q2 = e1[0] * e1[0] + e1[1] * e1[1], e2[0] * e2[0] + e2[1] * e2[1]
        if q1 != q2 and np.sqrt(q1) == np.sqrt(q2):
            hh = np.stack((h1, h2))[None]
            for k, o in zip(selection.select_targets(hh, t1, params), O.select_targets(hh, t1, params)):
                same(k, o, "sqrt-rounding tie")
            assert not O.select_targets(hh, t1, params)[1].any()
            found += 1
            if found == 5:
                break
    assert found, "no sqrt-rounding tie constructed"


def test_step_equals_oracle(params):
    rng = np.random.default_rng(3)
    projected = 0
    for nb, n, m, c in CONFIGS:
        h, t, obs = random_state(rng, params, nb, n, m, c)
        k = min(n, m)
        h[:, :k] = t[:, :k] + rng.uniform(-2, 2, (nb, k, 2))  # repulsion exercised
        h[0, 0] = t[0, 0]  # coincident herder and target
        u = rng.uniform(-15, 15, (nb, n, 2))
        xi = rng.standard_normal((nb, m, 2)) * rng.choice([1.0, 30.0], (nb, m, 1))
        hk, tk = dynamics.step(h, t, u, obs, xi, params)
        hn, tn = O.step(h, t, u, obs, xi, params)
        same(hk, hn, f"step herders {nb, n, m, c}")
        same(tk, tn, f"step targets {nb, n, m, c}")
        if c:
            raw_t = t + np.sqrt(2.0 * params.diffusion * params.dt) * xi + O.target_drift(h, t, obs, params) * params.dt
            projected += int((O.surface_distance(raw_t, obs, params) < 0).any(-1).sum())
    assert projected > 20, f"projection in step barely exercised ({projected})"


def test_step_with_walls_equals_oracle_and_keeps_agents_inside(params):
    """arena_half_width a > 0: every agent ends the step in [-a, a]^2, the clipped ones on the wall,
    bit for bit as the oracle (obstacles and unicycles included: the walls act after both)."""
    walled = params.replace(arena_half_width=26.0)
    rng = np.random.default_rng(13)
    clipped = 0
    for nb, n, m, c in CONFIGS[:4]:
        h, t, obs = random_state(rng, walled, nb, n, m, c, spread=27.0)
        u = rng.uniform(-15, 15, (nb, n, 2))
        xi = rng.standard_normal((nb, m, 2)) * 30.0
        hk, tk = dynamics.step(h, t, u, obs, xi, walled)
        hn, tn = O.step(h, t, u, obs, xi, walled)
        same(hk, hn, f"walled herders {nb, n, m, c}")
        same(tk, tn, f"walled targets {nb, n, m, c}")
        assert np.abs(hk).max() <= 26.0 and np.abs(tk).max() <= 26.0
        clipped += int((np.abs(tk) == 26.0).sum() + (np.abs(hk) == 26.0).sum())
        free_h, free_t = dynamics.step(h, t, u, obs, xi, params)
        inside = (np.abs(free_t) < 26.0).all(-1)
        same(tk[inside], free_t[inside], "walls change only the agents that reach them")
    assert clipped > 20, f"walls barely exercised ({clipped})"
    uni = walled.replace(herder_model="unicycle")
    h, t, obs = random_state(rng, uni, 4, 6, 20, 2, spread=27.0)
    yaw = rng.uniform(-np.pi, np.pi, (4, 6))
    vw = np.stack([rng.uniform(-8, 8, (4, 6)), rng.uniform(-3, 3, (4, 6))], -1)
    hu, _, _ = dynamics.step_unicycle(h, t, vw, obs, rng.standard_normal((4, 20, 2)), uni, yaw)
    assert np.abs(hu).max() <= 26.0


def test_metrics_equal_oracle(params):
    rng = np.random.default_rng(4)
    for n in (1, 7, 10, 50, 300, 1100):  # pairwise summation above 128 herders included
        nb, m = 6, 20
        mine, oracle = MetricsTracker(nb, n, params), O.MetricsTracker(nb, n, params)
        t = rng.uniform(-8, 8, (nb, m, 2))
        t[0] *= 0.1  # gathered at the start
        mine.start(t)
        oracle.start(t)
        h = rng.uniform(-20, 20, (nb, n, 2))
        for k in range(40):
            new = h + rng.standard_normal(h.shape) * np.exp(rng.standard_normal(h.shape) * 3)
            t = t * 0.9
            active = rng.random(nb) < 0.8
            mine.update(h, new, t, active)
            oracle.update(h, new, t, active)
            h = new
            for key in ("steps", "path", "chi", "gathering_step", "path_at_gathering", "min_d2", "contact_steps"):
                same(getattr(mine, key), getattr(oracle, key), f"metrics {key} N={n} step {k}")
        assert mine.gathered.sum() >= 2


def closed_loop(controller, params, nb, n, m, c, steps, rng_seed=None, sensing_radius=None) -> BatchSim:
    """run_batch's loop on the kernels vs the oracle's, state and metrics compared after every step."""
    seeds = list(range(nb))
    sim = BatchSim.sample(params, n, m, c, seeds, max_steps=steps)
    oracle = O.OracleSim(BatchSim.sample(params, n, m, c, seeds, max_steps=steps))
    r_k = None if rng_seed is None else np.random.default_rng(rng_seed)
    r_o = None if rng_seed is None else np.random.default_rng(rng_seed)
    k = 0
    while oracle.step_closed_loop(controller, r_o, sensing_radius):
        episodes = ~sim.done
        sim.step(
            selection.herder_commands(
                controller, sim.herders, sim.targets, sim.obstacles, params, r_k, sensing_radius, episodes=episodes
            )
        )
        k += 1
        same(sim.herders, oracle.herders, f"herders step {k}")
        same(sim.targets, oracle.targets, f"targets step {k}")
        for key in ("steps", "path", "chi", "gathering_step", "path_at_gathering", "min_d2", "contact_steps"):
            same(getattr(sim.metrics, key), getattr(oracle.metrics, key), f"{key} step {k}")
    assert sim.done.all() and k == sim.metrics.steps.max()
    return sim


def test_closed_loop_vortex_2000_steps(params):
    assert closed_loop(VortexController(params), params, 4, 10, 100, 3, 2000).metrics.steps.max() == 2000


def test_closed_loop_policy_2000_steps(params):
    assert closed_loop(load_policy(default_model_path()), params, 4, 10, 100, 3, 2000).metrics.steps.max() == 2000


def test_closed_loop_finishing_episodes_ties_sensing(params):
    """Episodes that finish at different steps (chi* = 0.2), a shared rng for ties, a sensing radius."""
    p = params.replace(chi_star=0.2)
    sim = closed_loop(VortexController(p), p, 6, 6, 10, 2, 600, rng_seed=7, sensing_radius=8.0)
    gathered = sim.metrics.gathering_step[sim.metrics.gathered]
    assert len(set(gathered.tolist())) >= 2, "episodes did not finish at different steps"


def test_batch_equals_single_runs(params):
    """A batch of B episodes gives each episode's single run bit for bit (records and final states)."""
    seeds = [3, 4, 5, 6]
    policy = load_policy(default_model_path())
    batch = BatchSim.sample(params, 10, 100, 3, seeds, max_steps=400)
    records = run_batch(batch, policy)
    for b, s in enumerate(seeds):
        one = BatchSim.sample(params, 10, 100, 3, [s], max_steps=400)
        assert repr(run_batch(one, policy)[0].as_dict()) == repr(records[b].as_dict())  # repr: NaN == NaN
        same(one.herders[0], batch.herders[b], f"herders seed {s}")
        same(one.targets[0], batch.targets[b], f"targets seed {s}")
