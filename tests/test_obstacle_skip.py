"""The obstacle kernels skip what is provably zero: the same bits as computing every term.

``kernels.geometry._force_soa`` leaves out the terms of obstacles a point is clearly beyond d_o* of,
and ``_project_soa`` the signed distance of obstacles a point is clearly outside
(``geometry._beyond``). Both are compared here, bit for bit, with the plain loops over every
point and obstacle, on points spread around rotated obstacles, on points within a few ulps of
the d_o* level set and of the surface, and on NaN, infinite, huge and tiny coordinates.
"""

import numpy as np
import pytest
from numba import njit

from shepherd_core.kernels import geometry
from shepherd_core.kernels.records import Shape, force_of, shape_of
from shepherd_core.params import load_params


@njit(cache=False)
def _force_every_term(x, y, cen, oc, os, shape, force, fx, fy):
    inv_d = 1.0 / force.activation
    for i in range(x.shape[0]):
        fx[i] = 0.0
        fy[i] = 0.0
    for k in range(cen.shape[0]):
        for i in range(x.shape[0]):
            tx, ty = geometry._force_term(x[i], y[i], cen[k, 0], cen[k, 1], oc[k], os[k], shape, force, inv_d)
            fx[i] += tx
            fy[i] += ty


@njit(cache=False)
def _project_every_obstacle(x, y, cen, oc, os, shape, flag):
    for i in range(x.shape[0]):
        flag[i] = False
    for k in range(cen.shape[0]):
        for i in range(x.shape[0]):
            flag[i] |= geometry._frame(x[i], y[i], cen[k, 0], cen[k, 1], oc[k], os[k], shape)[7] < 0.0
    found = False
    for i in range(x.shape[0]):
        if flag[i]:
            x[i], y[i] = geometry._project_point(x[i], y[i], cen, oc, os, shape)
            found = True
    return found


@njit(cache=False)
def _force_kernel(x, y, cen, oc, os, shape, force, fx, fy):
    geometry._force_soa(x, y, cen, oc, os, shape, force, fx, fy)


@njit(cache=False)
def _project_kernel(x, y, cen, oc, os, shape, flag):
    return geometry._project_soa(x, y, cen, oc, os, shape, flag)


def _level_points(shape: Shape, level: float, rng: np.random.Generator) -> np.ndarray:
    """Points of an obstacle at the origin, yaw 0, within a few ulps of signed distance ``level``: off
    the long and short sides, their corners, and on the diagonal past the corner arc."""
    half_l, half_s, r = shape
    base = [
        (0.0, half_s + r + level),
        (1.3, -(half_s + r + level)),
        (half_l + r + level, 0.1),
        (-(half_l + r + level), -0.2),
        (half_l + (r + level) / np.sqrt(2.0), half_s + (r + level) / np.sqrt(2.0)),
        (half_l, half_s + r + level),
    ]
    out = []
    for px, py in base:
        for k in range(-4, 5):
            out.append((px, _ulps(py, k)))
            out.append((_ulps(px, k), py))
    jitter = rng.uniform(-1e-12, 1e-12, (64, 2)) + np.array(base[4])
    return np.vstack([np.array(out), jitter])


def _ulps(v: float, k: int) -> float:
    for _ in range(abs(k)):
        v = np.nextafter(v, np.inf if k > 0 else -np.inf)
    return float(v)


def _odd_points() -> np.ndarray:
    big, tiny = 1e101, 1e-101
    vals = [np.nan, np.inf, -np.inf, big, -big, 1e99, 1e300, tiny, -tiny, 0.0, -0.0, 5e-324]
    return np.array([(a, b) for a in vals for b in (0.0, 0.7, 20.0, *vals[:3])], dtype=float)


def _cases(params, rng):
    shape = shape_of(params)
    force = force_of(params)
    cases = []
    level_sets = np.vstack([_level_points(shape, force.activation, rng), _level_points(shape, 0.0, rng)])
    cases.append((level_sets, np.zeros((1, 2)), np.array([1.0]), np.array([0.0])))
    yaw = rng.uniform(-np.pi, np.pi, 3)
    cen = rng.uniform(-15, 15, (3, 2))
    cloud = np.vstack([rng.uniform(-25, 25, (3000, 2)), cen[0] + rng.uniform(-1, 1, (300, 2)), _odd_points()])
    cases.append((cloud, cen, np.cos(yaw), np.sin(yaw)))
    cases.append((cloud, cen[:0], np.cos(yaw[:0]), np.sin(yaw[:0])))
    return shape, force, cases


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_force_skip_gives_every_terms_bits(seed):
    params = load_params()
    shape, force, cases = _cases(params, np.random.default_rng(seed))
    pushed = 0
    for pts, cen, oc, os in cases:
        x, y = pts[:, 0].copy(), pts[:, 1].copy()
        want = np.empty((2, len(x)))
        got = np.empty((2, len(x)))
        _force_every_term(x, y, cen, oc, os, shape, force, want[0], want[1])
        _force_kernel(x, y, cen, oc, os, shape, force, got[0], got[1])
        assert np.array_equal(got.view(np.uint64), want.view(np.uint64))
        pushed += np.count_nonzero(want)
    assert pushed > 0  # the points reach into the obstacles' range


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_projection_skip_gives_every_obstacles_bits(seed):
    params = load_params()
    shape, _, cases = _cases(params, np.random.default_rng(seed))
    inside = 0
    for pts, cen, oc, os in cases:
        want_x, want_y = pts[:, 0].copy(), pts[:, 1].copy()
        got_x, got_y = want_x.copy(), want_y.copy()
        want_flag = np.ones(len(pts), dtype=bool)
        got_flag = np.ones(len(pts), dtype=bool)
        want_found = _project_every_obstacle(want_x, want_y, cen, oc, os, shape, want_flag)
        got_found = _project_kernel(got_x, got_y, cen, oc, os, shape, got_flag)
        assert got_found == want_found
        assert np.array_equal(got_flag, want_flag)
        assert np.array_equal(np.stack([got_x, got_y]).view(np.uint64), np.stack([want_x, want_y]).view(np.uint64))
        inside += np.count_nonzero(want_flag)
    assert inside > 0  # some points start inside
