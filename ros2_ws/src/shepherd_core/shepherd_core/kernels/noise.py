"""The episodes' Gaussian noise drawn in one kernel call: numpy's PCG64 and its ziggurat normal.

Each episode owns a ``numpy.random.Generator`` (PCG64); drawing its (M, 2) noise per step with
``standard_normal(out=...)`` costs a Python call per episode. :func:`fill_normals` draws the noise
of every episode of a batch in one call, with numpy's own arithmetic, reading and writing each
generator's 128-bit state where numpy keeps it (``bit_generator.ctypes``), so the numbers are the
same bits and the generators stay in step with numpy for any draw that follows:

* PCG64 (XSL-RR 128/64): state = state * 0x2360ED051FC65DA44385DF649FCCF645 + inc (mod 2^128),
  output rotr64(hi ^ lo, state >> 122), in LLVM's 128-bit integers;
* numpy's ``random_standard_normal``: the 256-step ziggurat with numpy's tables (the copies numba
  ships for its own Generator), its tail by log1p and its wedges by exp.

:func:`state_addresses` checks, once per process, that a fresh generator gives numpy's draws
through this kernel; where it does not (another bit generator, another memory layout of numpy's
state) it returns None and the caller draws with numpy.
"""

from __future__ import annotations

import ctypes
from functools import lru_cache
from typing import Sequence

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic
from numba.np.random._constants import fi_double, ki_double, wi_double, ziggurat_nor_inv_r, ziggurat_nor_r

KI = np.asarray(ki_double, dtype=np.uint64)
WI = np.asarray(wi_double, dtype=np.float64)
FI = np.asarray(fi_double, dtype=np.float64)
R, INV_R = float(ziggurat_nor_r), float(ziggurat_nor_inv_r)
MULTIPLIER = 0x2360ED051FC65DA44385DF649FCCF645  # PCG_DEFAULT_MULTIPLIER_128


@intrinsic
def _next64(typingctx, addr):
    """One PCG64 output of the generator whose 128-bit state and increment are at ``addr`` (numpy's
    memory, the state advanced in place): state = state * MUL + inc, rotr64(hi ^ lo, state >> 122)."""

    def codegen(context, builder, signature, args):
        i64, i128 = ir.IntType(64), ir.IntType(128)
        ptr = builder.inttoptr(args[0], i128.as_pointer())
        state = builder.load(ptr, align=8)
        inc = builder.load(builder.gep(ptr, [ir.Constant(i64, 1)]), align=8)
        state = builder.add(builder.mul(state, ir.Constant(i128, MULTIPLIER)), inc)
        builder.store(state, ptr, align=8)
        hi = builder.trunc(builder.lshr(state, ir.Constant(i128, 64)), i64)
        x = builder.xor(hi, builder.trunc(state, i64))
        rot = builder.lshr(hi, ir.Constant(i64, 58))
        left = builder.and_(builder.sub(ir.Constant(i64, 64), rot), ir.Constant(i64, 63))
        return builder.or_(builder.lshr(x, rot), builder.shl(x, left))

    return types.uint64(types.intp), codegen


@njit(cache=True)
def _next_double(addr):
    return np.float64(_next64(addr) >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True, error_model="numpy")
def _standard_normal(addr):
    """numpy's random_standard_normal on the PCG64 generator at ``addr``."""
    while True:
        r = _next64(addr)
        idx = np.intp(r & np.uint64(0xFF))
        r >>= np.uint64(8)
        sign = r & np.uint64(1)
        rabs = (r >> np.uint64(1)) & np.uint64(0x000FFFFFFFFFFFFF)
        x = np.float64(rabs) * WI[idx]
        if sign:
            x = -x
        if rabs < KI[idx]:
            return x
        if idx == 0:
            while True:
                xx = -INV_R * np.log1p(-_next_double(addr))
                yy = -np.log1p(-_next_double(addr))
                if yy + yy > xx * xx:
                    return -(R + xx) if (rabs >> np.uint64(8)) & np.uint64(1) else R + xx
        elif (FI[idx - 1] - FI[idx]) * _next_double(addr) + FI[idx] < np.exp(-0.5 * x * x):
            return x


@njit(cache=True, error_model="numpy")
def fill_normals(addresses, ep_mask, out):
    """out[b] (B, K, 2) = the next standard normals of episode b's generator, for b in ``ep_mask``,
    in C order, as ``standard_normal(out=out[b])`` draws them; addresses (B,) int64 of each
    generator's PCG64 state (:func:`state_addresses`), advanced in place."""
    for b in range(out.shape[0]):
        if ep_mask[b]:
            for i in range(out.shape[1]):
                out[b, i, 0] = _standard_normal(addresses[b])
                out[b, i, 1] = _standard_normal(addresses[b])


def _address(rng: np.random.Generator) -> int:
    """The address of ``rng``'s 128-bit state and increment (numpy's pcg64_state points at them)."""
    return int(ctypes.c_void_p.from_address(rng.bit_generator.ctypes.state_address).value)


@lru_cache(maxsize=1)
def layout_ok() -> bool:
    """Whether this process's numpy keeps PCG64's state where :func:`fill_normals` reads it and the
    kernel gives numpy's draws (checked on two fresh generators, 4096 normals each)."""
    ours, ref = np.random.default_rng(12345), np.random.default_rng(12345)
    if not isinstance(ours.bit_generator, np.random.PCG64):
        return False
    got = np.empty((1, 2048, 2))
    fill_normals(np.array([_address(ours)], dtype=np.int64), np.ones(1, dtype=np.bool_), got)
    return bool(np.array_equal(got[0], ref.standard_normal((2048, 2))) and ours.random() == ref.random())


def state_addresses(rngs: Sequence[np.random.Generator]) -> np.ndarray | None:
    """(B,) int64 addresses for :func:`fill_normals` of ``rngs`` (PCG64 generators, kept alive by the
    caller), or None where a generator is not PCG64 or the layout check fails."""
    if not layout_ok() or any(not isinstance(r.bit_generator, np.random.PCG64) for r in rngs):
        return None
    return np.array([_address(r) for r in rngs], dtype=np.int64)
