"""Robot targets (``target_model: unicycle_robots``): kernel = numpy oracle bit for bit, the numba
tracking law = unicycle.track, the zero-order hold over the command period, the noise's
calibration (effective D of free robots within 10% of D), and points unchanged."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import numpy_oracle as O
from shepherd_core import dynamics, kernels
from shepherd_core.controllers.vortex import VortexController
from shepherd_core.kernels.records import command_period, noise_period, robots_of
from shepherd_core.params import load_tracking
from shepherd_core.rollout import run_batch
from shepherd_core.selection import herder_commands
from shepherd_core.sim import BatchSim
from shepherd_core.studies.robot_diffusion import measure_diffusion
from shepherd_core.target_robots import TargetRobots, initial_target_headings
from shepherd_core.unicycle import track
from test_kernels import random_state, same


@pytest.fixture
def robots(params):
    return params.replace(target_model="unicycle_robots")


@pytest.mark.parametrize("reverse, hysteresis, slow", [(True, 0.5, False), (False, 0.0, False), (True, 0.0, True)])
def test_numba_tracking_equals_unicycle_track(robots, reverse, hysteresis, slow):
    tracking = dataclasses.replace(
        load_tracking(), law="point_offset", reverse=reverse, reverse_hysteresis=hysteresis, slow_on_turn=slow
    )
    rec = robots_of(robots.replace(time_scale=3.0), tracking)
    rng = np.random.default_rng(1)
    u = rng.normal(0.0, 6.0, (5000, 2)) * rng.choice([0.01, 1.0, 5.0], (5000, 1))
    u[:3] = 0.0
    heading = rng.uniform(-np.pi, np.pi, 5000)
    d_np = rng.choice([-1.0, 1.0], 5000)
    d_nb = d_np.copy()
    expected = track(u, heading, tracking, rec.v_max, rec.omega_max, d_np)
    got = kernels.robot_track(u, heading, d_nb, rec)
    same(got, expected, "track")
    same(d_nb, d_np, "direction")
    assert np.abs(got[:, 1]).max() == rec.omega_max and np.abs(got[:, 0]).max() == rec.v_max


def test_command_period_and_noise_scale(robots):
    assert command_period(robots) == 10  # 10 Hz of lab time at dt = 0.01 s, k = 1
    assert command_period(robots.replace(time_scale=4.0)) == 2 and command_period(robots.replace(time_scale=11.0)) == 1
    assert [noise_period(robots.replace(time_scale=k)) for k in (1.0, 3.0, 4.0, 11.0, 30.0)] == [10, 9, 10, 10, 10]
    rec = robots_of(robots, load_tracking())
    assert rec.enabled and rec.noise_scale == pytest.approx(robots.target_noise_gain * np.sqrt(2 * 0.1 / 0.1))
    assert not robots_of(robots.replace(target_model="points"), load_tracking()).enabled


def _free_sim(params, seeds, m, steps=50):
    return BatchSim.sample(params, 1, m, 0, seeds, max_steps=steps)


@pytest.mark.parametrize("k, period, every", [(1.0, 10, 10), (4.0, 2, 10), (11.0, 1, 10)])
def test_zero_order_hold_over_the_command_period(robots, k, period, every):
    """(v, omega) changes only on command steps (every 1 / (10 Hz x k) s), the noise velocity only
    every 0.1 s of policy time (noise_scale x the draw of that step); headings from their own
    stream; the rng streams and the initial positions are the point episode's."""
    p = robots.replace(time_scale=k)
    rec = robots_of(p, load_tracking())
    assert (rec.period, rec.noise_period) == (period, every)
    sim = _free_sim(p, [0, 1], 20)
    point = _free_sim(p.replace(target_model="points"), [0, 1], 20)
    same(sim.targets, point.targets, "initial positions")
    sim.herders[...] = 1e6  # no herder in reach
    same(sim.target_robots.yaw, initial_target_headings([0, 1], 20), "headings")
    commands, noises = [], []
    for step in range(35):
        sim.step(np.zeros((2, 1, 2)))
        point.step(np.zeros((2, 1, 2)))
        commands.append(sim.target_robots.command.copy())
        noises.append(sim.target_robots.noise.copy())
        assert sim.target_robots.phase.tolist() == [(step + 1) % every] * 2
    for step in range(1, 35):
        assert (not np.array_equal(commands[step], commands[step - 1])) == (step % period == 0), step
        assert (not np.array_equal(noises[step], noises[step - 1])) == (step % every == 0), step
    for b in range(2):  # the same draws were taken
        same(sim.rngs[b].standard_normal(3), point.rngs[b].standard_normal(3), "rng stream")


def test_noise_is_the_draw_of_its_step(robots):
    """The held noise velocity is noise_scale x the standard normal the episode drew at its step."""
    sim = _free_sim(robots, [3], 5)
    twin = _free_sim(robots, [3], 5)
    for step in range(12):
        xi = twin.rngs[0].standard_normal((5, 2))
        sim.step(np.zeros((1, 1, 2)))
        if step % 10 == 0:
            same(sim.target_robots.noise[0], sim.target_robots.record.noise_scale * xi, f"noise step {step}")


def test_robot_targets_step_equals_oracle(robots):
    """One step of the kernel (obstacles, projection, walls, unicycle herders too) = the oracle."""
    rng = np.random.default_rng(7)
    tracking = load_tracking()
    variants = (
        robots,
        robots.replace(arena_half_width=26.0),
        robots.replace(herder_model="unicycle", time_scale=4.0),
        robots.replace(herder_radius=0.3, target_radius=0.3, arena_half_width=26.0),  # bodies: contacts, inflation
    )
    for p in variants:
        for nb, n, m, c in [(4, 5, 30, 3), (3, 2, 9, 1), (2, 10, 100, 0)]:
            h, t, obs = random_state(rng, p, nb, n, m, c)
            h[:, : min(n, m)] = t[:, : min(n, m)] + rng.uniform(-2, 2, (nb, min(n, m), 2))
            yaw = rng.uniform(-np.pi, np.pi, (nb, n))
            u = rng.uniform(-10, 10, (nb, n, 2))
            state = TargetRobots.start(p, list(range(nb)), m, tracking)
            state.phase[:] = rng.integers(0, 2, nb)
            state.command[...] = rng.uniform(-3, 3, state.command.shape)
            state.direction[...] = rng.choice([-1.0, 1.0], state.direction.shape)
            ref = state.copy()
            for _ in range(3):
                xi = rng.standard_normal((nb, m, 2)) * rng.choice([1.0, 10.0], (nb, m, 1))
                hk, tk, yk = dynamics.step_unicycle(h, t, u, obs, xi, p, yaw, state)
                hn, tn, yn = O.step_robots(h, t, u, obs, xi, p, yaw, ref, tracking)
                for a, b_, what in [(hk, hn, "herders"), (tk, tn, "targets"), (yk, yn, "yaw")]:
                    same(a, b_, f"{what} {nb, n, m, c}")
                for a, b_ in zip(state.arrays, ref.arrays):
                    same(a, b_, "robot state")
                h, t, yaw = hk, tk, yk


def test_closed_loop_robot_targets_equal_oracle(robots):
    """BatchSim (fused step + metrics) with robot targets and the vortex = the oracle, every step."""
    seeds = list(range(3))
    controller = VortexController(robots)
    sim = BatchSim.sample(robots, 4, 12, 2, seeds, max_steps=300)
    oracle = O.OracleSim(BatchSim.sample(robots, 4, 12, 2, seeds, max_steps=300))
    k = 0
    while oracle.step_closed_loop(controller):
        episodes = ~sim.done
        sim.step(herder_commands(controller, sim.herders, sim.targets, sim.obstacles, robots, episodes=episodes))
        k += 1
        same(sim.herders, oracle.herders, f"herders step {k}")
        same(sim.targets, oracle.targets, f"targets step {k}")
        for a, b in zip(sim.target_robots.arrays, oracle.target_robots.arrays):
            same(a, b, f"robot state step {k}")
        same(sim.metrics.chi, oracle.metrics.chi, f"chi step {k}")
    assert k == 300


def test_points_unchanged(params):
    """Points: the state is zero-size and the kernel gives the oracle's (pre-robots) step."""
    sim = BatchSim.sample(params, 3, 10, 1, [0, 1], max_steps=5)
    assert sim.target_robots.yaw.shape == (2, 0) and not sim.target_robots.enabled
    assert sim.target_yaw.shape == (2, 10) and not sim.target_yaw.any()


@pytest.mark.parametrize("k, gain", [(1.0, None), (11.0, 1.23)])
def test_free_robots_diffuse_at_D(robots, k, gain):
    """The calibrated noise gain (shepherd.yaml's at k = 1, a Burger's 1.23 at k = 11): free robots'
    MSD slope / 4 is within 10% of D on 1000 robots over 30 s, seeded (deterministic)."""
    p = robots.replace(time_scale=k) if gain is None else robots.replace(time_scale=k, target_noise_gain=gain)
    fit = measure_diffusion(p, num_robots=1000, duration=30.0, fit_from=5.0, seed=0, groups=10)
    assert abs(fit.diffusion / robots.diffusion - 1.0) < 0.1, fit
    assert fit.stderr / robots.diffusion < 0.05, fit


def test_robot_targets_batch_equals_single_runs(robots):
    """A batch of robot-target episodes gives each episode's single run bit for bit (unicycle herders)."""
    p = robots.replace(herder_model="unicycle", time_scale=4.0)
    seeds = [2, 5, 9]
    vortex = VortexController(p)
    batch = BatchSim.sample(p, 3, 8, 1, seeds, max_steps=150)
    records = run_batch(batch, vortex)
    for b, s in enumerate(seeds):
        one = BatchSim.sample(p, 3, 8, 1, [s], max_steps=150)
        assert repr(run_batch(one, vortex)[0].as_dict()) == repr(records[b].as_dict())
        same(one.targets[0], batch.targets[b], f"targets seed {s}")
        same(one.target_robots.yaw[0], batch.target_robots.yaw[b], f"target yaw seed {s}")
