"""A uniform grid of cells over a set of points, for the pair loops of large swarms.

The herder repulsion (the targets within lambda of each herder, kernels.target_law) compares
every herder with every target: N x M pairs a step, a large part of the cost of 100H-1000T.
With the targets binned into square cells, a herder only looks at the cells around it. The
repulsion computes every pair it keeps with the same arithmetic as the full loop and skips only
pairs that cannot change the result, so the bits are the full loop's (tests/test_grid_kernels.py).
It runs the grid on finite coordinates only (:func:`finite`); NaN or infinite positions take the
full loop, which defines what they give.

A grid: origin (x0, y0) a.u., cell side ``side`` a.u., gx x gy cells numbered cx + gx * cy;
``start`` (gx * gy + 1,) int64 and ``order`` (K,) int64 list the points of cell c as
order[start[c]:start[c + 1]], in index order.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

LIMIT = 1e100
"""Coordinates up to this magnitude (a.u.) take the grid: far below overflow of the squares."""
MARGIN = 1e-9
"""Relative slack of every distance bound, far above the rounding of the cell arithmetic (~1e-16)."""


@njit(cache=True, error_model="numpy")
def finite(x, y):
    """Whether every coordinate of x, y (K,) is finite and within LIMIT."""
    for i in range(x.shape[0]):
        if not (abs(x[i]) <= LIMIT and abs(y[i]) <= LIMIT):
            return False
    return True


@njit(cache=True, error_model="numpy")
def cell_index(v, v0, side, g):
    """The cell (0 .. g - 1) of coordinate v along an axis of g cells from v0: floor((v - v0) / side), clamped."""
    c = math.floor((v - v0) / side)
    if c < 0.0:
        return 0
    if c > g - 1.0:
        return g - 1
    return int(c)


@njit(cache=True, error_model="numpy")
def build(x, y, side, max_cells):
    """Bin the points x, y (K,) a.u. into square cells of at least ``side`` a.u. over their
    bounding box, widened so there are at most about ``max_cells``. Returns (x0, y0, side, gx, gy,
    start, order) (module doc). Coordinates must pass :func:`finite`."""
    count = x.shape[0]
    x0, x1, y0, y1 = 0.0, 0.0, 0.0, 0.0
    if count > 0:
        x0, x1, y0, y1 = np.inf, -np.inf, np.inf, -np.inf
        for i in range(count):
            x0, x1 = min(x0, x[i]), max(x1, x[i])
            y0, y1 = min(y0, y[i]), max(y1, y[i])
    per_axis = math.ceil(math.sqrt(max(max_cells, 1)))
    side = max(side, max(x1 - x0, y1 - y0) / per_axis)
    if not side > 0.0:
        side = 1.0
    gx = int(math.floor((x1 - x0) / side)) + 1
    gy = int(math.floor((y1 - y0) / side)) + 1
    cells = np.empty(count, dtype=np.int64)
    start = np.zeros(gx * gy + 1, dtype=np.int64)
    for i in range(count):
        cells[i] = cell_index(x[i], x0, side, gx) + gx * cell_index(y[i], y0, side, gy)
        start[cells[i] + 1] += 1
    for c in range(gx * gy):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(count, dtype=np.int64)
    for i in range(count):
        order[fill[cells[i]]] = i
        fill[cells[i]] += 1
    return x0, y0, side, gx, gy, start, order
