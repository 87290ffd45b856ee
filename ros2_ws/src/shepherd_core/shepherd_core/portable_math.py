"""Transcendental functions with the same bits on every x86-64 CPU, with numpy's shapes and broadcasting.

numpy dispatches float64 ``cos``, ``sin``, ``arctan2``, ``arccos`` to its own SIMD code by CPU: on
an AVX-512 CPU (numpy's X86_V4 targets) they come from SVML-style kernels whose last bits can
differ from the C library's, on an AVX2 CPU from glibc. In a chaotic closed loop one last bit
moves a trajectory, so the simulation (scenario sampling, obstacle orientation, the vortex
controller) calls these instead: numba loops that call glibc's scalar functions on every CPU
(equal to numpy's results wherever numpy does not use AVX-512). Inputs are taken as float64 and
broadcast as numpy's; a 0-d result is a numpy float64 scalar, as a ufunc's.

The loops are cached ``njit`` kernels rather than numba ``vectorize`` ufuncs: a ufunc builds its
loop wrapper at every import (about 50 ms each, 0.2 s for the four, in every process that imports
the core), a cached kernel loads in a few ms at its first call.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _cos(x, out):
    for i in range(x.shape[0]):
        out[i] = math.cos(x[i])


@njit(cache=True)
def _sin(x, out):
    for i in range(x.shape[0]):
        out[i] = math.sin(x[i])


@njit(cache=True)
def _arccos(x, out):
    for i in range(x.shape[0]):
        out[i] = math.acos(x[i])


@njit(cache=True)
def _arctan2(y, x, out):
    for i in range(x.shape[0]):
        out[i] = math.atan2(y[i], x[i])


def _flat(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a).reshape(-1)


def _result(out: np.ndarray) -> np.ndarray | np.float64:
    return out[()] if out.ndim == 0 else out


def _unary(loop, x: np.ndarray | float) -> np.ndarray | np.float64:
    """``loop`` (one of the kernels above) over x (any shape) taken as float64, in x's shape."""
    x = np.asarray(x, dtype=np.float64)
    out = np.empty(x.shape)
    loop(_flat(x), out.reshape(-1))
    return _result(out)


def cos(x: np.ndarray | float) -> np.ndarray | np.float64:
    """cos of x (any shape) rad, elementwise."""
    return _unary(_cos, x)


def sin(x: np.ndarray | float) -> np.ndarray | np.float64:
    """sin of x (any shape) rad, elementwise."""
    return _unary(_sin, x)


def arccos(x: np.ndarray | float) -> np.ndarray | np.float64:
    """arccos of x (any shape), rad in [0, pi] (NaN outside [-1, 1])."""
    return _unary(_arccos, x)


def arctan2(y: np.ndarray | float, x: np.ndarray | float) -> np.ndarray | np.float64:
    """arctan2(y, x) rad in [-pi, pi], y and x broadcast together."""
    y = np.asarray(y, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    if y.shape != x.shape:
        y, x = np.broadcast_arrays(y, x)
    out = np.empty(x.shape)
    _arctan2(_flat(y), _flat(x), out.reshape(-1))
    return _result(out)


def warm() -> None:
    """Compile (or load from the cache) the four loops (``python -m shepherd_core.kernels --warm``)."""
    x = np.zeros(1)
    cos(x), sin(x), arccos(x), arctan2(x, x)
