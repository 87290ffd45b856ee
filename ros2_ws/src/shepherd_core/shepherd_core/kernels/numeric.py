"""Scalar helpers with numpy's ufunc semantics, and numpy's pairwise summation, for the kernels."""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, error_model="numpy")
def wrap_pi(a):
    """The angle a (rad) wrapped into [-pi, pi): (a + pi) mod 2 pi - pi."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True, error_model="numpy")
def _npmax(a, b):
    """np.maximum(a, b): NaN propagates, equal operands give b."""
    return a if ((a > b) | (a != a)) else b


@njit(cache=True, error_model="numpy")
def _npmin(a, b):
    """np.minimum(a, b): NaN propagates, equal operands give b."""
    return a if ((a < b) | (a != a)) else b


@njit(cache=True, error_model="numpy")
def _clip(x, limit):
    """np.clip(x, -limit, limit) (numpy's _NPY_CLIP: min(max(x, lo), hi), NaN passes)."""
    if x != x:
        return x
    lo = -limit
    t = x if x > lo else lo
    return t if t < limit else limit


@njit(cache=True, error_model="numpy")
def _less_nan_last(a, b):
    """a sorts before b in np.sort/np.partition order (NaN last)."""
    return (a < b) | ((b != b) & (a == a))


@njit(cache=True, error_model="numpy")
def _pairwise_leaf(a, start, n):
    """DOUBLE_pairwise_sum for n <= 128 (8 accumulators, then the rest in order)."""
    if n < 8:
        res = 0.0
        for i in range(start, start + n):
            res += a[i]
        return res
    r0 = a[start]
    r1 = a[start + 1]
    r2 = a[start + 2]
    r3 = a[start + 3]
    r4 = a[start + 4]
    r5 = a[start + 5]
    r6 = a[start + 6]
    r7 = a[start + 7]
    i = 8
    stop = n - (n % 8)
    while i < stop:
        r0 += a[start + i]
        r1 += a[start + i + 1]
        r2 += a[start + i + 2]
        r3 += a[start + i + 3]
        r4 += a[start + i + 4]
        r5 += a[start + i + 5]
        r6 += a[start + i + 6]
        r7 += a[start + i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[start + i]
        i += 1
    return res


@njit(cache=True, error_model="numpy")
def _pairwise_sum(a, start, n):
    """numpy's pairwise summation of a[start:start+n] (DOUBLE_pairwise_sum; the reduction adds
    it to the identity +0.0, which changes nothing but the sign of a zero).

    Above 128 elements numpy recurses on halves (rounded down to multiples of 8); the
    recursion is unrolled onto an explicit stack here (numba's on-disk cache crashes on
    recursive functions)."""
    if n <= 128:
        return _pairwise_leaf(a, start, n)
    ps = np.empty(64, dtype=np.int64)
    pn = np.empty(64, dtype=np.int64)
    ph = np.zeros(64, dtype=np.int64)
    lv = np.empty(64)
    top = 0
    ps[0] = start
    pn[0] = n
    while True:
        s = ps[top]
        m = pn[top]
        if ph[top] == 0 and m > 128:
            n2 = m // 2
            n2 -= n2 % 8
            ph[top] = 1
            top += 1
            ps[top] = s
            pn[top] = n2
            ph[top] = 0
            continue
        v = _pairwise_leaf(a, s, m)
        top -= 1
        while True:
            if top < 0:
                return v
            if ph[top] == 1:
                lv[top] = v
                ph[top] = 2
                s = ps[top]
                m = pn[top]
                n2 = m // 2
                n2 -= n2 % 8
                top += 1
                ps[top] = s + n2
                pn[top] = m - n2
                ph[top] = 0
                break
            v = lv[top] + v
            top -= 1
