"""The target driver's law (shepherd_core.target_robots.target_commands) is the physics step's:
on the step's own inputs (positions, headings, held noise, directions, the draw) it gives the
command the step holds, bit for bit, at every command step of seeded robot-target episodes; the
noise is held for the core's count of commands."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from shepherd_core.controllers.vortex import VortexController
from shepherd_core.kernels.records import command_period, noise_period
from shepherd_core.selection import herder_commands
from shepherd_core.sim import BatchSim
from shepherd_core.target_robots import DriverState, noise_commands, target_commands


@pytest.fixture
def robots(params):
    return params.replace(target_model="unicycle_robots")


@pytest.mark.parametrize(
    "k, radii, obstacles",
    [(1.0, 0.0, 2), (4.0, 0.3, 1), (3.0, 0.0, 0)],
)
def test_driver_law_equals_the_physics_step_bit_for_bit(robots, k, radii, obstacles):
    p = robots.replace(time_scale=k, herder_radius=radii, target_radius=radii)
    sim = BatchSim.sample(p, 3, 8, obstacles, [5], max_steps=400)
    controller = VortexController(p)
    period, hold = command_period(p), noise_period(p) // command_period(p)
    driver = DriverState.start(8)
    checked = moved = 0
    for step in range(120):
        tr = sim.target_robots
        command_step = tr.phase[0] % period == 0
        if command_step:
            # the step's inputs: positions at its start, headings, held noise, directions, its draw
            draw = copy.deepcopy(sim.rngs[0]).standard_normal((8, 2))
            driver.noise[...] = tr.noise[0]
            driver.direction[...] = tr.direction[0]
            driver.commands = (tr.phase[0] // period) % hold
            got = target_commands(
                sim.herders[0], sim.targets[0], tr.yaw[0], sim.obstacles.take([0]), p, driver, draw, hold=hold
            )
        u = herder_commands(controller, sim.herders, sim.targets, sim.obstacles, p)
        sim.step(u)
        if command_step:
            np.testing.assert_array_equal(got.view(np.int64), tr.command[0].view(np.int64), err_msg=f"step {step}")
            np.testing.assert_array_equal(driver.direction, tr.direction[0])
            np.testing.assert_array_equal(driver.noise, tr.noise[0])
            checked += 1
            moved += int(np.any(got != 0.0))
    assert checked == -(-120 // period) and moved == checked


@pytest.mark.parametrize("k", [1.0, 3.0, 4.0, 11.0])
def test_noise_is_held_for_the_cores_count_of_commands(robots, k):
    """At the core's own command rate (1 / (period k dt) Hz of lab time: target_command_rate up to
    the rounding to whole steps) the driver holds the noise as many commands as the core; at any
    rate it keeps the noise's correlation time (noise_period dt policy s = k times that lab s)."""
    p = robots.replace(time_scale=k)
    core_rate = 1.0 / (command_period(p) * p.dt * k)
    assert noise_commands(p, core_rate) == noise_period(p) // command_period(p)
    assert noise_commands(p, 40.0) == round(noise_period(p) * p.dt * k * 40.0)
    assert noise_commands(p) == round(noise_period(p) * p.dt * k * p.target_command_rate)


def test_held_noise_is_drawn_every_hold_commands(robots):
    p = robots.replace(time_scale=1.0)
    state = DriverState.start(2)
    herders, targets, yaw = np.full((1, 2), 1e6), np.zeros((2, 2)), np.zeros(2)
    sim = BatchSim.sample(p, 1, 2, 0, [0], max_steps=10)
    held = []
    for i in range(5):
        target_commands(herders, targets, yaw, sim.obstacles, p, state, np.full((2, 2), float(i)), hold=2)
        held.append(state.noise[0, 0])
    scale = held[2] / 2.0
    assert held == [0.0, 0.0, 2 * scale, 2 * scale, 4 * scale] and scale > 0 and state.commands == 5


def test_points_have_no_driver(params):
    sim = BatchSim.sample(params, 1, 2, 0, [0], max_steps=10)
    with pytest.raises(ValueError, match="unicycle_robots"):
        target_commands(
            np.zeros((1, 2)),
            np.zeros((2, 2)),
            np.zeros(2),
            sim.obstacles,
            params,
            DriverState.start(2),
            np.zeros((2, 2)),
        )
