"""The project's own inference arithmetic for the driving policy: one numba kernel, the same bits on every x86-64 CPU.

torch's CPU ``Linear`` calls a library GEMM that picks its kernels by CPU (vector width, block
sizes, summation order), so the last bits of an action, and with them a chaotic closed loop,
differ between machines. Here the arithmetic is fixed by this file alone:

* float32 throughout (the trained weights' precision), the observation rounded to float32 first;
* each Linear layer as ``y_j = ((b_j + x_0 w_0j) + x_1 w_1j) + ...``: a sequential sum from the
  bias over the inputs in index order, a separate IEEE multiply and add (never a fused
  multiply-add: the IR carries no fast-math or contraction flags), then ReLU as max(y, 0);
* |P| by the correctly rounded IEEE sqrt, divisions and the clip as IEEE operations.

The sums are written as explicit LLVM vector code (:func:`_unit_tile`): 8-lane float32 vectors
across output units, one lane per unit, so a lane does exactly one unit's sequence of
operations whatever the CPU splits the vector into (2 SSE registers, 1 AVX2, half an AVX-512).
The result depends neither on the CPU's vector width nor on the batch size or a row's position
in it, since every row runs alone through the same code.
``tests/test_policy_kernel.py`` compiles the kernel for the baseline x86-64 target and for
the host CPU and asserts bit-identical actions (a committed golden hash pins them).

Shapes: obs (K, 6) a.u. -> actions (K, 2) a.u./s; (K, 8) for a policy that also observes its
driving direction (``FRAME_HEADING``). The network (``NetworkWeights``) is read from a torch
module by :func:`network_weights`: the exported ``DeterministicActor`` of a ``FrameActor``
(obstacle-frame features, with or without the heading) or of ``Sequential(ObsFeatures, MLP)``.
:func:`network_outputs` is the same arithmetic without the clip and the scale: the actor's raw mean, or a
critic's value, for the PPO trainer's rollout (``learn/rollout_kernel.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

FRAME, LINEAR, FRAME_HEADING = 0, 1, 2
"""Input stages: the obstacle frame (``ObstacleFrame``, 9 features, output rotated back), a
fixed linear map of S (``ObsFeatures``, 6 features), or the obstacle frame of S plus the
driving direction d = obs[6:8] rotated into it (``ObstacleFrame(heading=True)``, 11 features),
applied before the MLP."""
STAGE_NAMES = {FRAME: "frame", LINEAR: "linear", FRAME_HEADING: "frame_heading"}
LANES = 8
"""float32 lanes of one vector of output units (the packed widths are multiples of it)."""


@dataclass(frozen=True)
class NetworkWeights:
    """A ReLU MLP on fixed observation features, packed for the kernel (all float32).

    ``weights`` (L, W, W): layer l's weight transposed (inputs x outputs), zero-padded to a width
    W that is a multiple of LANES; ``biases`` (L, W); ``dims`` (L + 1,) int64: the layer widths,
    dims[0] the feature count;
    ``stage``: FRAME, LINEAR or FRAME_HEADING; ``feature_map`` (6, 6): the LINEAR stage's matrix (y = W S);
    ``consts`` (4,): goal radius, domain radius, obstacle length (the frame's scales), action scale.
    """

    weights: np.ndarray
    biases: np.ndarray
    dims: np.ndarray
    stage: int
    feature_map: np.ndarray
    consts: np.ndarray

    @staticmethod
    def pack(
        layers: list[tuple[np.ndarray, np.ndarray]],
        stage: int,
        feature_map: np.ndarray | None,
        consts: tuple[float, float, float, float],
    ) -> "NetworkWeights":
        """From ``layers`` [(weight (J, I), bias (J,)), ...] in torch's layout."""
        widths = [layers[0][0].shape[1]] + [w.shape[0] for w, _ in layers]
        for (w, b), (i, j) in zip(layers, zip(widths, widths[1:])):
            if w.shape != (j, i) or b.shape != (j,):
                raise ValueError(f"layer shapes {w.shape}, {b.shape} do not chain from {i} inputs")
        big = -(-max(widths) // LANES) * LANES
        weights = np.zeros((len(layers), big, big), dtype=np.float32)
        biases = np.zeros((len(layers), big), dtype=np.float32)
        for layer, (w, b) in enumerate(layers):
            weights[layer, : w.shape[1], : w.shape[0]] = w.T
            biases[layer, : b.shape[0]] = b
        fmap = (
            np.eye(6, dtype=np.float32) if feature_map is None else np.ascontiguousarray(feature_map, dtype=np.float32)
        )
        return NetworkWeights(
            weights, biases, np.asarray(widths, dtype=np.int64), int(stage), fmap, np.asarray(consts, dtype=np.float32)
        )

    @property
    def architecture(self) -> str:
        """E.g. 'frame 9-64-64-64-64-64-2'."""
        return f"{STAGE_NAMES[self.stage]} " + "-".join(str(int(d)) for d in self.dims)

    @property
    def inputs(self) -> int:
        """Columns of the observation: 8 (S and the driving direction) for FRAME_HEADING, else 6."""
        return 8 if self.stage == FRAME_HEADING else 6


def _unit_tile(rows: int, vectors: int):
    """An intrinsic ``tile(y_addr, x_addr, row_stride, w_addr, b_addr, n_in, w_stride, relu)``:
    ``rows`` rows times ``vectors`` x LANES units at once.

    For row q < rows and unit u < vectors * LANES, with x_q = x + q * row_stride and
    y_q = y + q * row_stride: y_q[u] = b[u] + the sum over i < n_in, in order from 0, of
    x_q[i] * w[i * w_stride + u] (float32, each product and sum rounded: fmul and fadd without
    fast-math flags), then, if ``relu`` is nonzero, y_q[u] = 0 where y_q[u] < 0 (NaN passes).
    The rows x vectors accumulators stay in registers over the loop (LLVM's auto-vectoriser
    will not arrange that without reordering sums) and the rows share each weight load; a row's
    bits are the same in any tile. Addresses are raw data pointers of float32 arrays, strides
    in elements.
    """

    @intrinsic
    def tile(typingctx, y_addr, x_addr, row_stride, w_addr, b_addr, n_in, w_stride, relu):
        sig = types.void(*([types.intp] * 8))

        def codegen(context, builder, signature, args):
            y_addr, x_addr, row_stride, w_addr, b_addr, n_in, w_stride, relu = args
            f32, i32, i64 = ir.FloatType(), ir.IntType(32), ir.IntType(64)
            vec = ir.VectorType(f32, LANES)
            x, w, y, b = (builder.inttoptr(a, f32.as_pointer()) for a in (x_addr, w_addr, y_addr, b_addr))

            def vector_at(ptr, offset):
                return builder.bitcast(builder.gep(ptr, [offset]), vec.as_pointer())

            def unit(v):
                return ir.Constant(i64, v * LANES)

            row_offsets = [builder.mul(row_stride, ir.Constant(i64, q)) for q in range(rows)]
            zero = ir.Constant(vec, [0.0] * LANES)
            starts = [builder.load(vector_at(b, unit(v)), align=4) for v in range(vectors)]
            entry = builder.basic_block
            loop, done = builder.append_basic_block("tile.loop"), builder.append_basic_block("tile.done")
            builder.cbranch(builder.icmp_signed(">", n_in, ir.Constant(i64, 0)), loop, done)

            builder.position_at_end(loop)
            i = builder.phi(i64)
            i.add_incoming(ir.Constant(i64, 0), entry)
            accs = [[builder.phi(vec) for _ in range(vectors)] for _ in range(rows)]
            w_row = builder.gep(w, [builder.mul(i, w_stride)])
            weights = [builder.load(vector_at(w_row, unit(v)), align=4) for v in range(vectors)]
            sums = []
            for q in range(rows):
                xi = builder.load(builder.gep(x, [builder.add(row_offsets[q], i)]), align=4)
                lane0 = builder.insert_element(ir.Constant(vec, ir.Undefined), xi, ir.Constant(i32, 0))
                splat = builder.shuffle_vector(
                    lane0, ir.Constant(vec, ir.Undefined), ir.Constant(ir.VectorType(i32, LANES), [0] * LANES)
                )
                sums.append([builder.fadd(acc, builder.fmul(splat, wv)) for acc, wv in zip(accs[q], weights)])
            nxt = builder.add(i, ir.Constant(i64, 1))
            i.add_incoming(nxt, loop)
            for q in range(rows):
                for acc, start, total in zip(accs[q], starts, sums[q]):
                    acc.add_incoming(start, entry)
                    acc.add_incoming(total, loop)
            builder.cbranch(builder.icmp_signed("<", nxt, n_in), loop, done)

            builder.position_at_end(done)
            outs = [[builder.phi(vec) for _ in range(vectors)] for _ in range(rows)]
            for q in range(rows):
                for out, start, total in zip(outs[q], starts, sums[q]):
                    out.add_incoming(start, entry)
                    out.add_incoming(total, loop)
            floor = builder.select(
                builder.icmp_signed("!=", relu, ir.Constant(i64, 0)), zero, ir.Constant(vec, [float("-inf")] * LANES)
            )
            for q in range(rows):
                for v, out in enumerate(outs[q]):
                    clipped = builder.select(
                        builder.fcmp_ordered("<", out, floor), floor, out
                    )  # NaN is unordered: kept
                    builder.store(clipped, vector_at(y, builder.add(row_offsets[q], unit(v))), align=4)
            return context.get_dummy_value()

        return sig, codegen

    return tile


# Wide tiles keep 8 accumulators busy: 64 units of one row, 32 units of two rows or 16 of four.
# Four rows share each weight load: a 64-wide layer's 16 KB of weights come from L2 half as often.
_tile_1x64, _tile_1x8 = _unit_tile(1, 8), _unit_tile(1, 1)
_tile_2x32, _tile_2x8 = _unit_tile(2, 4), _unit_tile(2, 1)
_tile_4x16, _tile_4x8 = _unit_tile(4, 2), _unit_tile(4, 1)
ROWS = 4
"""Rows that go through the MLP together (a row's bits do not depend on it)."""


@njit(cache=True)
def _mlp_rows(x, rows, weights, biases, dims, h, y):
    """The MLP on ``rows`` (1, 2 or 4) feature rows x[:rows] of the (ROWS, W) float32 buffers; returns
    the buffer holding the outputs (h or y, padded width)."""
    layers = len(dims) - 1
    stride = weights.shape[2]
    # layer addresses from the packed arrays' own (C-contiguous): views per layer would cost a
    # reference count each, every ROWS rows
    w_base, b_base, w_step, b_step = weights.ctypes.data, biases.ctypes.data, 4 * stride * stride, 4 * stride
    src = x
    for layer in range(layers):
        n_in, n_out = dims[layer], (dims[layer + 1] + LANES - 1) // LANES * LANES
        dst = y if layer % 2 == 0 else h
        relu = 1 if layer < layers - 1 else 0
        w, b, x_addr, y_addr = w_base + w_step * layer, b_base + b_step * layer, src.ctypes.data, dst.ctypes.data
        wide = 2 * LANES if rows == 4 else 4 * LANES if rows == 2 else 8 * LANES
        j = 0  # units; 4-byte float32 offsets below
        while j < n_out:
            if j + wide <= n_out:
                if rows == 4:
                    _tile_4x16(y_addr + 4 * j, x_addr, stride, w + 4 * j, b + 4 * j, n_in, stride, relu)
                elif rows == 2:
                    _tile_2x32(y_addr + 4 * j, x_addr, stride, w + 4 * j, b + 4 * j, n_in, stride, relu)
                else:
                    _tile_1x64(y_addr + 4 * j, x_addr, stride, w + 4 * j, b + 4 * j, n_in, stride, relu)
                j += wide
            else:
                if rows == 4:
                    _tile_4x8(y_addr + 4 * j, x_addr, stride, w + 4 * j, b + 4 * j, n_in, stride, relu)
                elif rows == 2:
                    _tile_2x8(y_addr + 4 * j, x_addr, stride, w + 4 * j, b + 4 * j, n_in, stride, relu)
                else:
                    _tile_1x8(y_addr + 4 * j, x_addr, stride, w + 4 * j, b + 4 * j, n_in, stride, relu)
                j += LANES
        src = dst
    return src


@njit(cache=True)
def _frame_features(obs, r, x, q, consts):
    """ObstacleFrame features of S = obs[r, :6] float32 into x[q, :9]; returns (cos, sin) of P's bearing.
    Rows by index, not as views: a view made per row costs more than the features (its reference count)."""
    hx, hy, tx, ty, px, py = obs[r, 0], obs[r, 1], obs[r, 2], obs[r, 3], obs[r, 4], obs[r, 5]
    goal, domain, length = consts[0], consts[1], consts[2]
    rad = np.sqrt(px * px + py * py)
    safe = rad if rad > np.float32(1e-6) or rad != rad else np.float32(1e-6)
    c, sn = px / safe, py / safe
    vx, vy = tx - hx, ty - hy
    x[q, 0], x[q, 1] = (c * vx + sn * vy) / goal, (-sn * vx + c * vy) / goal
    x[q, 2], x[q, 3] = (c * tx + sn * ty) / domain, (-sn * tx + c * ty) / domain
    vx, vy = px - tx, py - ty
    x[q, 4], x[q, 5] = (c * vx + sn * vy) / length, (-sn * vx + c * vy) / length
    vx, vy = hx - px, hy - py
    x[q, 6], x[q, 7] = (c * vx + sn * vy) / length, (-sn * vx + c * vy) / length
    x[q, 8] = rad / domain
    return c, sn


@njit(cache=True)
def _clip_unit(v):
    if v > np.float32(1.0):
        return np.float32(1.0)
    if v < np.float32(-1.0):
        return np.float32(-1.0)
    return v  # NaN passes through


@njit(cache=True)
def _features(obs, r, x, q, stage, feature_map, consts):
    """The input stage's features of S = obs[r] (6,) (FRAME_HEADING: (8,)) float32 into x[q]; returns
    (cos, sin) of the frame (1, 0 for LINEAR)."""
    if stage == FRAME:
        return _frame_features(obs, r, x, q, consts)
    if stage == FRAME_HEADING:
        c, sn = _frame_features(obs, r, x, q, consts)
        x[q, 9], x[q, 10] = c * obs[r, 6] + sn * obs[r, 7], -sn * obs[r, 6] + c * obs[r, 7]
        return c, sn
    for i in range(6):
        acc = np.float32(0.0)
        for m in range(6):
            acc = acc + feature_map[i, m] * obs[r, m]
        x[q, i] = acc
    return np.float32(1.0), np.float32(0.0)


@njit(cache=True)
def _disc_unit(ax, ay):
    """(ax, ay) scaled onto the unit disc where its norm exceeds 1 (IEEE sqrt and divisions; NaN passes)."""
    n2 = ax * ax + ay * ay
    if n2 > np.float32(1.0):
        n = np.sqrt(n2)
        return ax / n, ay / n
    return ax, ay


@njit(cache=True, nogil=True)
def network_outputs(obs, weights, biases, dims, stage, feature_map, consts, rotate):
    """The network's raw outputs (K, dims[-1]) float32 of obs (K, 6) (FRAME_HEADING: (K, 8)) float32: the last
    layer's units, neither clipped nor scaled (``consts[3]`` is not used).

    With ``rotate`` (an actor: 2 outputs) a frame stage's output is rotated back to the world frame (what
    :func:`policy_actions` limits and scales); without it (a critic: 1 output, its value) the outputs are the
    MLP's as they are. Rows go through the MLP in fours, then a pair and a
    single for the rest: a row's bits do not depend on its partners.
    """
    k = obs.shape[0]
    n = dims[len(dims) - 1]
    width = weights.shape[2]
    out = np.empty((k, n), dtype=np.float32)
    x, h, y = (
        np.zeros((ROWS, width), np.float32),
        np.zeros((ROWS, width), np.float32),
        np.zeros((ROWS, width), np.float32),
    )
    cos, sin = np.empty(ROWS, np.float32), np.empty(ROWS, np.float32)
    turn = rotate and stage != LINEAR
    r0 = 0
    while r0 < k:
        rows = ROWS if k - r0 >= ROWS else 2 if k - r0 >= 2 else 1
        for q in range(rows):
            cos[q], sin[q] = _features(obs, r0 + q, x, q, stage, feature_map, consts)
        a = _mlp_rows(x, rows, weights, biases, dims, h, y)
        for q in range(rows):
            if turn:
                out[r0 + q, 0] = cos[q] * a[q, 0] - sin[q] * a[q, 1]
                out[r0 + q, 1] = sin[q] * a[q, 0] + cos[q] * a[q, 1]
            else:
                for j in range(n):
                    out[r0 + q, j] = a[q, j]
        r0 += rows
    return out


@njit(cache=True)
def policy_actions(obs, weights, biases, dims, stage, feature_map, consts, disc=False):
    """Deterministic actions (K, 2) float32 of obs (K, 6) (FRAME_HEADING: (K, 8)) float32:
    clip(actor(S), -1, 1) * scale, or with ``disc`` the actor's output scaled onto the unit disc
    (its direction kept) * scale.

    The actor's output is :func:`network_outputs`' (rotated back to the world frame), then the limit
    and the scale, row by row.
    """
    a = network_outputs(obs, weights, biases, dims, stage, feature_map, consts, True)
    out = np.empty((obs.shape[0], 2), dtype=np.float32)
    scale = consts[3]
    for r in range(obs.shape[0]):
        if disc:
            ax, ay = _disc_unit(a[r, 0], a[r, 1])
        else:
            ax, ay = _clip_unit(a[r, 0]), _clip_unit(a[r, 1])
        out[r, 0] = ax * scale
        out[r, 1] = ay * scale
    return out


@njit(cache=True)
def policy_actions_into(obs, rows, out, weights, biases, dims, stage, feature_map, consts, disc=False):
    """out[r] = :func:`policy_actions` of obs[r] (rounded to float32) for every r with rows[r]; obs (K, inputs)
    float64, rows (K,) bool, out (K, 2) float64, the other rows of out left as they are. The same bits
    as policy_actions on obs[rows] (a row's actions do not depend on the others), without the
    gather, conversions and scatter as separate numpy passes."""
    idx = np.flatnonzero(rows)
    sub = np.empty((idx.shape[0], obs.shape[1]), dtype=np.float32)
    for q in range(idx.shape[0]):
        for c in range(obs.shape[1]):
            sub[q, c] = obs[idx[q], c]
    a = policy_actions(sub, weights, biases, dims, stage, feature_map, consts, disc)
    for q in range(idx.shape[0]):
        out[idx[q], 0] = a[q, 0]
        out[idx[q], 1] = a[q, 1]


def run_outputs(net: NetworkWeights, obs: np.ndarray, rotate: bool) -> np.ndarray:
    """:func:`network_outputs` (K, outputs) float32 of obs (K, ``net.inputs``) a.u. under ``net``."""
    obs32 = np.ascontiguousarray(obs, dtype=np.float32).reshape(-1, net.inputs)
    return network_outputs(obs32, net.weights, net.biases, net.dims, net.stage, net.feature_map, net.consts, rotate)


def run_kernel(net: NetworkWeights, obs: np.ndarray, disc: bool = False) -> np.ndarray:
    """Actions (K, 2) float64 a.u./s of obs (K, ``net.inputs``) a.u. under ``net``; ``disc``: limit each
    action's norm instead of each axis (see :func:`policy_actions`)."""
    obs32 = np.ascontiguousarray(obs, dtype=np.float32).reshape(-1, net.inputs)
    return policy_actions(
        obs32, net.weights, net.biases, net.dims, net.stage, net.feature_map, net.consts, disc
    ).astype(np.float64)


def run_kernel_into(
    net: NetworkWeights, obs: np.ndarray, rows: np.ndarray, out: np.ndarray, disc: bool = False
) -> None:
    """out[rows] = :func:`run_kernel` (net, obs[rows], disc), in place: obs (..., ``net.inputs``) a.u., rows (...)
    bool, out (..., 2) float64 a.u./s C-contiguous (ValueError otherwise: a copy would lose the writes)."""
    if out.dtype != np.float64 or not out.flags.c_contiguous:
        raise ValueError("run_kernel_into writes into a C-contiguous float64 array")
    flat = np.ascontiguousarray(obs, dtype=np.float64).reshape(-1, net.inputs)
    mask = np.ascontiguousarray(rows, dtype=np.bool_).reshape(-1)
    policy_actions_into(
        flat, mask, out.reshape(-1, 2), net.weights, net.biases, net.dims, net.stage, net.feature_map, net.consts, disc
    )


def _name(module) -> str:
    """A module's class name, scripted (``original_name``) or eager."""
    return getattr(module, "original_name", None) or type(module).__name__


def _mlp_layers(seq) -> list[tuple[np.ndarray, np.ndarray]] | None:
    """[(weight, bias), ...] of a Sequential of Linear, ReLU, ..., Linear; None for any other structure."""
    mods = list(seq.children())
    kinds = [_name(m) for m in mods]
    if len(kinds) < 1 or kinds != ["Linear", "ReLU"] * (len(kinds) // 2) + ["Linear"]:
        return None
    return [
        (m.weight.detach().cpu().numpy().astype(np.float32), m.bias.detach().cpu().numpy().astype(np.float32))
        for m in mods[::2]
    ]


def stage_weights(features, seq, scale: float) -> NetworkWeights | None:
    """The packed network of an input stage ``features`` (``ObstacleFrame`` or ``ObsFeatures``, scripted or eager)
    followed by the MLP ``seq``, with action scale ``scale``; None for any other structure."""
    layers = _mlp_layers(seq)
    if layers is None:
        return None
    if _name(features) == "ObstacleFrame":
        stage, size = (FRAME_HEADING, 11) if bool(getattr(features, "heading", False)) else (FRAME, 9)
        consts = (float(features.goal_radius), float(features.domain_radius), float(features.length), scale)
        return None if layers[0][0].shape[1] != size else NetworkWeights.pack(layers, stage, None, consts)
    if _name(features) == "ObsFeatures":
        fmap = features.weight.detach().cpu().numpy()
        return None if layers[0][0].shape[1] != 6 else NetworkWeights.pack(layers, LINEAR, fmap, (1.0, 1.0, 1.0, scale))
    return None


def network_weights(module) -> NetworkWeights | None:
    """The packed network of a ``DeterministicActor`` (scripted or eager), or None if its structure is another."""
    try:
        if _name(module) != "DeterministicActor":
            return None
        actor, scale = module.actor, float(module.action_scale)
        if _name(actor) == "FrameActor" and _name(actor.features) == "ObstacleFrame":
            return stage_weights(actor.features, actor.net, scale)
        parts = list(actor.children())
        if _name(actor) == "Sequential" and len(parts) == 2 and _name(parts[0]) == "ObsFeatures":
            return stage_weights(parts[0], parts[1], scale)
    except (AttributeError, RuntimeError, ValueError):
        return None
    return None


def warm() -> None:
    """Compile (or load from numba's cache) the kernel and its in-place form (one compiled function each serves
    every stage and batch)."""
    layers = [
        (np.ones((4, 9), np.float32), np.zeros(4, np.float32)),
        (np.ones((2, 4), np.float32), np.zeros(2, np.float32)),
    ]
    net = NetworkWeights.pack(layers, FRAME, None, (1.0, 1.0, 1.0, 1.0))
    run_kernel(net, np.ones((3, 6)))
    run_kernel_into(net, np.ones((3, 6)), np.ones(3, dtype=bool), np.zeros((3, 2)))
