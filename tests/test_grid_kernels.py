"""The herder repulsion's loops (target_law._repulsion_all skips the pairs beyond reach, the binned
_repulsion_grid the cells beyond it) give the bits of every term summed, and the kernel cache
drops entries compiled from older sources."""

from __future__ import annotations

import os

import numpy as np
import pytest

from numba import njit

from shepherd_core.kernels import cache, target_law
from shepherd_core.kernels.grid import build, cell_index


@njit(cache=False)
def _every_term(h, tx, ty, lam, ax, ay):
    """The reference: every herder's term at every target, in herder order."""
    for j in range(h.shape[0]):
        for i in range(tx.shape[0]):
            dx = tx[i] - h[j, 0]
            dy = ty[i] - h[j, 1]
            g = target_law._gain(dx * dx + dy * dy, lam)
            ax[i] += g * dx
            ay[i] += g * dy


def _repulsion(fn, h, t, lam):
    tx, ty = np.ascontiguousarray(t[:, 0]), np.ascontiguousarray(t[:, 1])
    ax, ay = np.zeros(len(t)), np.zeros(len(t))
    fn(h, tx, ty, lam, ax, ay)
    return ax, ay


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.tobytes() == b.tobytes()


@pytest.mark.parametrize("scale", [1e-3, 1.0, 25.0, 1e4])
def test_binned_repulsion_is_the_full_loop(scale):
    """Random swarms at several scales, with exact ties (herders on a lattice, targets on herders,
    targets exactly lambda away): the same sums, signs of zero included."""
    rng = np.random.default_rng(int(scale * 1000) % 2**32)
    lam = 2.5 * scale / 25.0
    for trial in range(60):
        n, m = int(rng.integers(1, 120)), int(rng.integers(1, 1200))
        h = rng.uniform(-scale, scale, (n, 2))
        t = rng.uniform(-scale, scale, (m, 2)) * rng.uniform(0.2, 2.0)
        if trial % 3 == 0:
            h = np.round(h / lam * 4) * lam / 4
            t = np.round(t / lam * 4) * lam / 4
        if trial % 3 == 1:
            t[: m // 4] = h[rng.integers(0, n, m // 4)]
            t[m // 4 : m // 2] = h[0] + np.array([lam, 0.0])
        every = _repulsion(_every_term, h, t, lam)
        full = _repulsion(target_law._repulsion_all, h, t, lam)
        binned = _repulsion(target_law._repulsion_grid, h, t, lam)
        assert _same_bits(full[0], every[0]) and _same_bits(full[1], every[1])
        assert _same_bits(full[0], binned[0]) and _same_bits(full[1], binned[1])


def test_target_drift_takes_the_full_loop_on_non_finite_positions():
    """A NaN or infinite herder or target: the full loop's result (NaN where numpy's would be)."""
    rng = np.random.default_rng(5)
    h, t = rng.uniform(-20, 20, (60, 2)), rng.uniform(-20, 20, (400, 2))
    for bad_h, bad_t in ((np.nan, None), (None, np.inf), (None, np.nan), (np.inf, None), (None, 1e200)):
        hh, tt = h.copy(), t.copy()
        if bad_h is not None:
            hh[7, 0] = bad_h
        if bad_t is not None:
            tt[11, 1] = bad_t
        full = _repulsion(target_law._repulsion_all, hh, tt, 2.5)
        every = _repulsion(_every_term, hh, tt, 2.5)
        assert _same_bits(full[0], every[0]) and _same_bits(full[1], every[1])
        tx, ty = np.ascontiguousarray(tt[:, 0]), np.ascontiguousarray(tt[:, 1])
        ax, ay = np.full(len(tt), 9.0), np.full(len(tt), 9.0)
        target_law.herder_repulsion(hh, tx, ty, 2.5, ax, ay)
        assert _same_bits(full[0], ax) and _same_bits(full[1], ay)
        if bad_t is not None and np.isnan(bad_t):
            assert np.isnan(ay[11])  # 0 * NaN: what numpy gives a target at NaN


def test_grid_lists_every_point_once_by_cell():
    rng = np.random.default_rng(2)
    x, y = rng.uniform(-5, 30, 500), rng.uniform(-1, 2, 500)
    x0, y0, side, gx, gy, start, order = build(x, y, 0.5, 400)
    assert sorted(order.tolist()) == list(range(500))
    assert side >= 0.5 and gx * gy <= 2 * 400 and start[-1] == 500
    for c in range(gx * gy):
        for i in order[start[c] : start[c + 1]]:
            assert cell_index(x[i], x0, side, gx) + gx * cell_index(y[i], y0, side, gy) == c
        assert list(order[start[c] : start[c + 1]]) == sorted(order[start[c] : start[c + 1]])


def test_a_changed_kernel_source_drops_the_cache(tmp_path):
    src, store = tmp_path / "kernels", tmp_path / "cache"
    src.mkdir()
    store.mkdir()
    (src / "law.py").write_text("x = 1\n")
    (src / "step.py").write_text("y = 1\n")
    entries = [store / "step.run-10.py311.nbi", store / "step.run-10.py311.1.nbc", store / "other.f-3.py311.nbi"]
    for entry in entries:
        entry.write_bytes(b"cached")
    assert cache.keep_consistent(src, str(store))  # no stamp yet: nothing of these modules is trusted...
    assert not entries[0].exists() and not entries[1].exists() and entries[2].exists()  # ...another module's stays
    entries[0].write_bytes(b"cached")
    assert not cache.keep_consistent(src, str(store)) and entries[0].exists()  # unchanged sources: kept
    (src / "law.py").write_text("x = 2  # edited\n")
    os.utime(src / "law.py", ns=(1, 1))
    assert cache.keep_consistent(src, str(store)) and not entries[0].exists()  # the callee changed
    assert cache.keep_consistent(src, None) is False
