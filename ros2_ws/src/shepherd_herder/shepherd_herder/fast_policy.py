"""A herder's single-row policy call without the TorchScript interpreter, bit for bit the same.

The committed driving policy (``shepherd_core.learn.ppo.FrameActor`` behind
``DeterministicActor``: obstacle-frame features (K, 9), a ReLU MLP, rotation back, clip, scale)
costs about 0.25 ms per call through TorchScript, almost all of it interpreter overhead. Here
the same arithmetic runs in one numba kernel on the weights read from the loaded module:

* float32 throughout, the same operation order as the scripted graph, no FMA contraction in the
  element-wise parts (numba's default);
* each Linear layer as MKL's sgemm computes it for the padded 16-row call that
  :class:`~shepherd_core.controllers.policy.TorchScriptPolicy` makes: per output a sequential
  fused multiply-add over the inputs starting from 0, then + bias;
* |P| by torch.sqrt on 16 elements (torch's float32 sqrt is not correctly rounded: ~0.6% of
  values differ from np.sqrt in the last bit), the one torch call left (a few us).
Equal bit for bit on 20000 single-row calls: ``tests/test_fleet_policy.py``.

:func:`fast_policy` accepts a module only if it has exactly that structure and its actions equal
the TorchScript module's bit for bit on a probe set; otherwise it returns None and the herder
keeps the TorchScript call. Shapes: obs (K, 6) a.u. -> actions (K, 2) a.u./s (float64).
"""
from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from shepherd_core.controllers.policy import MIN_BATCH_ROWS

PROBE_ROWS = 4096  # random observations on which the kernel must equal TorchScript bit for bit


@intrinsic
def _fma32(typingctx, a, b, c):
    """Hardware fused multiply-add a*b + c in float32 (llvm.fma.f32), one rounding."""
    sig = types.float32(types.float32, types.float32, types.float32)

    def codegen(context, builder, signature, args):
        f32 = ir.FloatType()
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(f32, [f32, f32, f32]), "llvm.fma.f32")
        return builder.call(fn, args)

    return sig, codegen


@njit(cache=True)
def _linear(x, w, b, relu):
    """y = x @ w.T + b per row as sgemm does it (acc = fma(x_k, w_jk, acc) from 0, then + b); x (K, I), w (J, I)."""
    out = np.empty((x.shape[0], w.shape[0]), dtype=np.float32)
    for r in range(x.shape[0]):
        for j in range(w.shape[0]):
            acc = np.float32(0.0)
            for k in range(x.shape[1]):
                acc = _fma32(x[r, k], w[j, k], acc)
            y = acc + b[j]
            if relu and not (y > np.float32(0.0)):
                y = np.float32(0.0) if y == y else y  # relu: NaN passes through
            out[r, j] = y
    return out


@njit(cache=True)
def _squared_norm_p(obs):
    """|P|^2 (K,) float32 of obs (K, 6) float32, as (p * p).sum(-1): p_x^2 + p_y^2."""
    out = np.empty(obs.shape[0], dtype=np.float32)
    for r in range(obs.shape[0]):
        out[r] = obs[r, 4] * obs[r, 4] + obs[r, 5] * obs[r, 5]
    return out


@njit(cache=True)
def _frame_actor(obs, rad, weights, biases, goal_radius, domain_radius, length, scale):
    """DeterministicActor(FrameActor) on obs (K, 6) float32 given |P| ``rad`` (K,); returns (K, 2) float32."""
    k = obs.shape[0]
    x = np.empty((k, 9), dtype=np.float32)
    c = np.empty(k, dtype=np.float32)
    s = np.empty(k, dtype=np.float32)
    for r in range(k):
        hx, hy, tx, ty, px, py = obs[r, 0], obs[r, 1], obs[r, 2], obs[r, 3], obs[r, 4], obs[r, 5]
        safe = rad[r] if rad[r] > np.float32(1e-6) or rad[r] != rad[r] else np.float32(1e-6)
        cr, sr = px / safe, py / safe
        c[r], s[r] = cr, sr
        vx, vy = tx - hx, ty - hy
        x[r, 0], x[r, 1] = (cr * vx + sr * vy) / goal_radius, (-sr * vx + cr * vy) / goal_radius
        x[r, 2], x[r, 3] = (cr * tx + sr * ty) / domain_radius, (-sr * tx + cr * ty) / domain_radius
        vx, vy = px - tx, py - ty
        x[r, 4], x[r, 5] = (cr * vx + sr * vy) / length, (-sr * vx + cr * vy) / length
        vx, vy = hx - px, hy - py
        x[r, 6], x[r, 7] = (cr * vx + sr * vy) / length, (-sr * vx + cr * vy) / length
        x[r, 8] = rad[r] / domain_radius
    last = len(weights) - 1
    for i in range(len(weights)):
        x = _linear(x, weights[i], biases[i], i < last)
    out = np.empty((k, 2), dtype=np.float32)
    for r in range(k):
        cr, sr = c[r], s[r]
        ax, ay = x[r, 0], x[r, 1]
        ux, uy = cr * ax - sr * ay, sr * ax + cr * ay  # rotate back (the scripted graph's order)
        ux = min(max(ux, np.float32(-1.0)), np.float32(1.0)) if ux == ux else ux
        uy = min(max(uy, np.float32(-1.0)), np.float32(1.0)) if uy == uy else uy
        out[r, 0], out[r, 1] = ux * scale, uy * scale
    return out


def torch_sqrt16(q: np.ndarray) -> np.ndarray:
    """sqrt of q (K,) float32 exactly as torch computes it inside a 16-row policy call.

    torch's float32 sqrt is not correctly rounded (about 0.6% of values differ in the last bit
    from np.sqrt), so this one op stays torch's: per 16 rows one 16-element call, a lone row
    repeated as the padded call repeats it.
    """
    import torch

    k = len(q)
    if k < MIN_BATCH_ROWS:
        q = np.concatenate((q, np.repeat(q[:1], MIN_BATCH_ROWS - k)))
    out = np.empty(len(q), dtype=np.float32)
    for i in range(0, len(q), MIN_BATCH_ROWS):
        out[i : i + MIN_BATCH_ROWS] = torch.sqrt(torch.from_numpy(q[i : i + MIN_BATCH_ROWS])).numpy()
    return out[:k]


class FastFramePolicy:
    """``policy(obs)`` (K, 6) -> (K, 2) a.u./s with the weights of a scripted FrameActor policy."""

    def __init__(self, weights, biases, goal_radius: float, domain_radius: float, length: float, scale: float, sha256: str) -> None:
        from numba.typed import List

        self.weights, self.biases = List(weights), List(biases)
        f32 = np.float32
        self.consts = (f32(goal_radius), f32(domain_radius), f32(length), f32(scale))
        self.sha256 = sha256

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        obs = np.ascontiguousarray(obs, dtype=np.float32)
        rad = torch_sqrt16(_squared_norm_p(obs))
        return _frame_actor(obs, rad, self.weights, self.biases, *self.consts).astype(float)


def _frame_actor_parts(module):
    """(weights, biases, goal_radius, domain_radius, length, scale) of a scripted DeterministicActor(FrameActor), or None."""
    try:
        actor = module.actor
        if module.original_name != "DeterministicActor" or actor.original_name != "FrameActor" or actor.features.original_name != "ObstacleFrame":
            return None
        layers = list(actor.net.children())
        kinds = [m.original_name for m in layers]
        if not kinds or kinds[-1] != "Linear" or kinds != ["Linear", "ReLU"] * (len(kinds) // 2) + ["Linear"]:
            return None
        linears = layers[::2]
        weights = [np.ascontiguousarray(m.weight.detach().numpy(), dtype=np.float32) for m in linears]
        biases = [np.ascontiguousarray(m.bias.detach().numpy(), dtype=np.float32) for m in linears]
        f = actor.features
        return weights, biases, float(f.goal_radius), float(f.domain_radius), float(f.length), float(module.action_scale)
    except (AttributeError, RuntimeError):
        return None


def probe_observations(rows: int = PROBE_ROWS, seed: int = 0) -> np.ndarray:
    """(rows, 6) observations spanning the domain (herder, target, obstacle up to ~60 a.u. from the goal)."""
    rng = np.random.default_rng(seed)
    return rng.normal(scale=20.0, size=(rows, 6))


def fast_policy(policy) -> FastFramePolicy | None:
    """A :class:`FastFramePolicy` equal to ``policy`` (a loaded TorchScriptPolicy) on the probe set, else None."""
    parts = _frame_actor_parts(policy.module)
    if parts is None:
        return None
    fast = FastFramePolicy(*parts, sha256=policy.sha256)
    obs = probe_observations()
    # Reference: calls of MIN_BATCH_ROWS rows, the path a padded single-row call takes (torch's
    # element-wise kernels, sqrt included, round differently on much larger tensors).
    rows = MIN_BATCH_ROWS
    reference = np.concatenate([policy(obs[i : i + rows]) for i in range(0, len(obs), rows)])
    return fast if np.array_equal(fast(obs), reference) else None
