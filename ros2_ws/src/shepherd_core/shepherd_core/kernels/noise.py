"""The episodes' Gaussian noise drawn in one kernel call: numpy's PCG64 and its ziggurat normal.

Each episode owns a ``numpy.random.Generator`` (PCG64); drawing its (M, 2) noise per step with
``standard_normal(out=...)`` costs a Python call per episode. :func:`fill_normals` draws the noise
of every episode of a batch in one call, with numpy's own arithmetic, reading each generator's
128-bit state where numpy keeps it (``bit_generator.ctypes``) once before its draws and writing it
back once after, so the numbers are the same bits and the generators stay in step with numpy for
any draw that follows:

* PCG64 (XSL-RR 128/64): state = state * 0x2360ED051FC65DA44385DF649FCCF645 + inc (mod 2^128),
  output rotr64(hi ^ lo, state >> 122), in LLVM's 128-bit integers; the state passes between
  draws as two 64-bit values, so it stays in registers for an episode's run of draws;
* numpy's ``random_standard_normal``: the 256-step ziggurat with numpy's tables (the copies numba
  ships for its own Generator), its tail by log1p and its wedges by exp. The sign is a multiply by
  +-1.0 (the same bits as numpy's negation) and the integers below 2^53 convert through int64: no
  branch on the random sign bit, one conversion instruction.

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
SIGNS = np.array([1.0, -1.0])
"""x * SIGNS[sign] is numpy's ``if sign: x = -x`` without the branch (mispredicted half the time)."""
MULTIPLIER = 0x2360ED051FC65DA44385DF649FCCF645  # PCG_DEFAULT_MULTIPLIER_128


U64 = types.uint64


@intrinsic
def _load_state(typingctx, addr):
    """(state lo, state hi, inc lo, inc hi) of the PCG64 generator at ``addr`` (numpy's memory:
    the 128-bit state, then the 128-bit increment, each low word first)."""

    def codegen(context, builder, signature, args):
        i64 = ir.IntType(64)
        ptr = builder.inttoptr(args[0], i64.as_pointer())
        words = [builder.load(builder.gep(ptr, [ir.Constant(i64, k)]), align=8) for k in range(4)]
        return context.make_tuple(builder, signature.return_type, words)

    return types.UniTuple(U64, 4)(types.intp), codegen


@intrinsic
def _store_state(typingctx, addr, lo, hi):
    """Write the 128-bit state (lo, hi) back to the generator at ``addr``."""

    def codegen(context, builder, signature, args):
        i64 = ir.IntType(64)
        ptr = builder.inttoptr(args[0], i64.as_pointer())
        builder.store(args[1], ptr, align=8)
        builder.store(args[2], builder.gep(ptr, [ir.Constant(i64, 1)]), align=8)
        return context.get_dummy_value()

    return types.none(types.intp, U64, U64), codegen


@intrinsic
def _next64(typingctx, lo, hi, inc_lo, inc_hi):
    """One PCG64 step of the state (lo, hi) with increment (inc_lo, inc_hi): (new lo, new hi, output),
    state = state * MUL + inc (mod 2^128), output rotr64(hi ^ lo, state >> 122). The state travels
    in values, not memory, so a run of draws keeps it in registers."""

    def codegen(context, builder, signature, args):
        i64, i128 = ir.IntType(64), ir.IntType(128)

        def join(low, high):
            return builder.or_(builder.shl(builder.zext(high, i128), ir.Constant(i128, 64)), builder.zext(low, i128))

        state = builder.add(builder.mul(join(args[0], args[1]), ir.Constant(i128, MULTIPLIER)), join(args[2], args[3]))
        new_lo = builder.trunc(state, i64)
        new_hi = builder.trunc(builder.lshr(state, ir.Constant(i128, 64)), i64)
        x = builder.xor(new_hi, new_lo)
        rot = builder.lshr(new_hi, ir.Constant(i64, 58))
        left = builder.and_(builder.sub(ir.Constant(i64, 64), rot), ir.Constant(i64, 63))
        out = builder.or_(builder.lshr(x, rot), builder.shl(x, left))
        return context.make_tuple(builder, signature.return_type, [new_lo, new_hi, out])

    return types.UniTuple(U64, 3)(U64, U64, U64, U64), codegen


@njit(cache=True)
def _as_double(r):
    """numpy's next_double of one 64-bit output: its top 53 bits / 2^53."""
    return np.float64(np.int64(r >> np.uint64(11))) * (1.0 / 9007199254740992.0)


@njit(cache=True, error_model="numpy")
def _off_strip(idx, rabs, x, lo, hi, inc_lo, inc_hi):
    """The ziggurat's rare branches, for a draw outside its strip ``idx``: the tail (idx 0, always
    accepted) or the wedge test. Returns (accepted, value, lo, hi); not accepted: draw again."""
    if idx == 0:
        while True:
            lo, hi, r = _next64(lo, hi, inc_lo, inc_hi)
            xx = -INV_R * np.log1p(-_as_double(r))
            lo, hi, r = _next64(lo, hi, inc_lo, inc_hi)
            yy = -np.log1p(-_as_double(r))
            if yy + yy > xx * xx:
                return True, (-(R + xx) if (rabs >> np.uint64(8)) & np.uint64(1) else R + xx), lo, hi
    lo, hi, r = _next64(lo, hi, inc_lo, inc_hi)
    return (FI[idx - 1] - FI[idx]) * _as_double(r) + FI[idx] < np.exp(-0.5 * x * x), x, lo, hi


@njit(cache=True, error_model="numpy")
def fill_normals(addresses, ep_mask, out):
    """out[b] (B, K, 2) = the next standard normals of episode b's generator, for b in ``ep_mask``,
    in C order, as ``standard_normal(out=out[b])`` draws them (numpy's random_standard_normal);
    addresses (B,) int64 of each generator's PCG64 state (:func:`state_addresses`), advanced in
    place: read once before an episode's draws and written once after."""
    for b in range(out.shape[0]):
        if not ep_mask[b]:
            continue
        lo, hi, inc_lo, inc_hi = _load_state(addresses[b])
        for i in range(out.shape[1]):
            for j in range(2):
                while True:
                    lo, hi, r = _next64(lo, hi, inc_lo, inc_hi)
                    idx = np.intp(r & np.uint64(0xFF))
                    r >>= np.uint64(8)
                    sign = np.intp(r & np.uint64(1))
                    rabs = (r >> np.uint64(1)) & np.uint64(0x000FFFFFFFFFFFFF)
                    # via int64 (exact below 2^63): one conversion instruction, not the unsigned sequence
                    x = np.float64(np.int64(rabs)) * WI[idx] * SIGNS[sign]
                    if rabs < KI[idx]:
                        break
                    accepted, x, lo, hi = _off_strip(idx, rabs, x, lo, hi, inc_lo, inc_hi)
                    if accepted:
                        break
                out[b, i, j] = x
        _store_state(addresses[b], lo, hi)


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
