"""One PPO minibatch's two MLPs (5 x 64 ReLU, 9 features, 1024 rows), forward and backward: numpy by hand
(OpenBLAS) against torch autograd and torch ops without autograd, ms per minibatch (median of 7 x 50).

Usage (repository root, after source scripts/env.sh): python experiments/speed/update_backward.py
(the README: also with OPENBLAS_NUM_THREADS=1)
"""

import time
import numpy as np
import torch

torch.set_num_threads(1)
rng = np.random.default_rng(0)
K = 1024
F = 9
W = 64
L = 5


def mk(nout):
    ws = []
    dims = [F] + [W] * L + [nout]
    for a, b in zip(dims, dims[1:]):
        ws.append((rng.normal(size=(b, a)).astype(np.float32) * 0.2, np.zeros(b, np.float32)))
    return ws


A = mk(2)
C = mk(1)
z = rng.normal(size=(K, F)).astype(np.float32)
dy2 = rng.normal(size=(K, 2)).astype(np.float32)


def fwd_bwd(ws, z, dout, grads):
    hs = [z]
    h = z
    for i, (w, b) in enumerate(ws):
        h = h @ w.T
        h += b
        if i < len(ws) - 1:
            np.maximum(h, 0, out=h)
        hs.append(h)
    d = dout
    for i in range(len(ws) - 1, -1, -1):
        w, b = ws[i]
        gw, gb = grads[i]
        np.matmul(d.T, hs[i], out=gw)
        d.sum(0, out=gb)
        if i > 0:
            d = d @ w
            d *= hs[i] > 0
    return hs[-1]


gA = [(np.empty_like(w), np.empty_like(b)) for w, b in A]
gC = [(np.empty_like(w), np.empty_like(b)) for w, b in C]


def np_mb():
    fwd_bwd(A, z, dy2.copy(), gA)
    fwd_bwd(C, z, dy2[:, :1].copy(), gC)


# torch autograd
def tmlp(ws):
    mods = []
    for i, (w, b) in enumerate(ws):
        lin = torch.nn.Linear(w.shape[1], w.shape[0])
        lin.weight.data = torch.from_numpy(w.copy())
        lin.bias.data = torch.from_numpy(b.copy())
        mods.append(lin)
        if i < len(ws) - 1:
            mods.append(torch.nn.ReLU())
    return torch.nn.Sequential(*mods)


ta = tmlp(A)
tc = tmlp(C)
tz = torch.from_numpy(z)
tdy = torch.from_numpy(dy2)


def t_mb():
    for p in list(ta.parameters()) + list(tc.parameters()):
        p.grad = None
    out = (ta(tz) * tdy).sum() + (tc(tz) * tdy[:, :1]).sum()
    out.backward()


def t_manual():
    with torch.no_grad():
        for ws, dout in ((A, tdy), (C, tdy[:, :1])):
            hs = [tz]
            h = tz
            tw = [(torch.from_numpy(w), torch.from_numpy(b)) for w, b in ws]
            for i, (w, b) in enumerate(tw):
                h = torch.addmm(b, h, w.T)
                if i < len(tw) - 1:
                    h.clamp_(min=0)
                hs.append(h)
            d = dout
            grads = []
            for i in range(len(tw) - 1, -1, -1):
                w, b = tw[i]
                grads.append((d.T @ hs[i], d.sum(0)))  # the layer's weight and bias gradients
                if i > 0:
                    d = (d @ w) * (hs[i] > 0)


for f in (np_mb, t_mb, t_manual):
    for _ in range(20):
        f()
    ts = []
    for r in range(7):
        t0 = time.perf_counter()
        for _ in range(50):
            f()
        ts.append((time.perf_counter() - t0) / 50 * 1e3)
    print(f.__name__, "ms", round(float(np.median(ts)), 3))
