"""Transcendental functions with the same bits on every x86-64 CPU, as numpy ufuncs.

numpy dispatches float64 ``cos``, ``sin``, ``arctan2``, ``arccos`` to its own SIMD code by CPU: on
an AVX-512 CPU (numpy's X86_V4 targets) they come from SVML-style kernels whose last bits can
differ from the C library's, on an AVX2 CPU from glibc. In a chaotic closed loop one last bit
moves a trajectory, so the simulation (scenario sampling, obstacle orientation, the vortex
controller) calls these instead: numba ufuncs that call glibc's scalar functions on every CPU
(equal to numpy's results wherever numpy does not use AVX-512). Shapes and broadcasting as numpy's.
"""

from __future__ import annotations

import math

from numba import vectorize

_F64 = ["float64(float64)"]


@vectorize(_F64, cache=True)
def cos(x):
    return math.cos(x)


@vectorize(_F64, cache=True)
def sin(x):
    return math.sin(x)


@vectorize(_F64, cache=True)
def arccos(x):
    return math.acos(x)


@vectorize(["float64(float64, float64)"], cache=True)
def arctan2(y, x):
    return math.atan2(y, x)
