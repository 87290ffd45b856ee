"""kernels.noise draws numpy's standard normals from numpy's own PCG64 state, bit for bit, and leaves
every generator where numpy's own draws would (so any later numpy draw is the same too)."""

from __future__ import annotations

import numpy as np

from shepherd_core.kernels.noise import fill_normals, layout_ok, state_addresses


def test_noise_kernel_is_numpys_standard_normal():
    assert layout_ok()
    ours = [np.random.default_rng(s) for s in (0, 1, 7, 2**40)]
    ref = [np.random.default_rng(s) for s in (0, 1, 7, 2**40)]
    at = state_addresses(ours)
    out = np.full((4, 50, 2), np.nan)
    mask = np.array([True, False, True, True])
    tail = 0
    for _ in range(400):  # 160,000 draws: the tail (idx 0) and wedge branches run too
        fill_normals(at, mask, out)
        for b in np.flatnonzero(mask):
            want = ref[b].standard_normal((50, 2))
            assert np.array_equal(out[b], want)
            tail += int((np.abs(want) > 3.6541528853610088).sum())  # beyond the ziggurat's base strip
    assert tail > 0
    assert np.isnan(out[1]).all()  # episodes outside the mask draw nothing
    assert [g.bit_generator.state for g in ours] == [g.bit_generator.state for g in ref]
    assert ours[0].random(3).tolist() == ref[0].random(3).tolist()


def test_other_bit_generators_fall_back_to_numpy():
    assert state_addresses([np.random.default_rng(0), np.random.Generator(np.random.MT19937(0))]) is None


def test_a_copied_batch_draws_from_its_own_generators(params):
    """A deep copy of a BatchSim (new generators) draws what the original draws and leaves the
    original's generators alone: the noise addresses follow the generators."""
    import copy

    from shepherd_core.sim import BatchSim

    sim = BatchSim.sample(params, 2, 4, 1, [5, 6], 20)
    before = [g.bit_generator.state for g in sim.rngs]
    twin = copy.deepcopy(sim)
    commands = np.zeros((2, 2, 2))
    twin.step(commands)
    assert [g.bit_generator.state for g in sim.rngs] == before
    sim.step(commands)
    assert np.array_equal(sim.targets, twin.targets)
    assert [g.bit_generator.state for g in sim.rngs] == [g.bit_generator.state for g in twin.rngs]
