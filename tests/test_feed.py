"""A batch whose finished slots take the next waiting episode (shepherd_core.feed) gives every
episode's own run bit for bit, under every state the loop carries: hold, unicycle herders and
their driving direction, robot targets with bodies, herder loss and the search memory."""

from __future__ import annotations

import numpy as np
import pytest

from shepherd_core.controllers.vortex import VortexController
from shepherd_core.feed import Feed
from shepherd_core.hold import hold_steps_of
from shepherd_core.params import load_herding
from shepherd_core.rollout import HerderLoss, run_batch
from shepherd_core.sim import BatchSim

SEEDS = [3, 8, 4, 11, 6, 9, 2]
STEPS = 800


def _cases(params):
    points = params.replace(target_radius=0.0, herder_radius=0.0)
    robots = params.replace(
        target_model="unicycle_robots", herder_model="unicycle", time_scale=4.0, herder_radius=0.3, target_radius=0.3
    )
    return {
        "hold": (points, dict(), 0.4),
        "unicycle robot bodies": (robots.replace(arena_half_width=26.0), dict(), 0.0),
        "loss and search memory": (points, dict(loss=HerderLoss(1, 0.5, 2.0), sensing_radius=15.0), 0.0),
    }


@pytest.mark.parametrize("case", ["hold", "unicycle robot bodies", "loss and search memory"])
def test_feed_records_equal_single_runs(params, case):
    physics, kw, hold_s = _cases(params)[case]
    hold = hold_steps_of(hold_s, physics.dt)
    herding, vortex = load_herding(), VortexController(physics)

    def sample(seeds):
        return BatchSim.sample(physics, 3, 3, 1, seeds, STEPS, hold)

    feed = Feed(SEEDS, sample)
    sim = feed.first(2)
    loads = []
    original = feed.swap

    def swap(s):
        rows = original(s)
        loads.append(rows.size)
        return rows

    feed.swap = swap
    streamed = run_batch(sim, vortex, herding=herding, feed=feed, **kw)
    assert sorted(r.seed for r in streamed) == sorted(SEEDS)
    assert sum(loads) == len(SEEDS) - 2
    by_seed = {r.seed: r for r in streamed}
    for s in SEEDS:
        [alone] = run_batch(sample([s]), vortex, herding=herding, **kw)
        assert repr(alone.as_dict()) == repr(by_seed[s].as_dict()), f"seed {s}"
    if case != "unicycle robot bodies":  # those all run to the limit, so their slots refill together
        assert len({r.steps for r in streamed}) > 1  # episodes ended at different steps: slots refilled mid-run


def test_feed_skips_infeasible_seeds_and_stops_when_empty(params):
    """Seeds a sampler cannot build are dropped; an empty queue leaves the slots to drain."""
    vortex = VortexController(params)

    def sample(seeds):
        ok = [s for s in seeds if s % 2]
        return BatchSim.sample(params, 2, 3, 0, ok, 50) if ok else None

    feed = Feed([2, 4, 1, 6, 3, 5], sample)
    sim = feed.first(2)
    assert sim.seeds == [1]  # 2 and 4 give no batch; [1, 6] gives one episode
    records = run_batch(sim, vortex, feed=feed)
    assert sorted(r.seed for r in records) == [1, 3, 5]
    assert np.all(sim.done)
