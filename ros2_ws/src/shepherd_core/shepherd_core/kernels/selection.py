"""Decentralized target selection (eq. 10) and the fused observation of every herder.

herders (B, N, 2), targets (B, M, 2), active (B, N) bool; ``sensing`` a :class:`~.records.Sensing`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from shepherd_core.kernels.geometry import _closest_point
from shepherd_core.kernels.idle import _idle_point
from shepherd_core.kernels.numeric import _less_nan_last


@njit(cache=True, error_model="numpy")
def _admit_rows(owner, rad, want_mask, adm, has, best_r, chosen):
    """Every target i with owner[i] >= 0 (M,) int64 is admissible for herder owner[i] (-1: for none), at
    radius rad[i] (M,) from the goal: mark it and keep each herder's farthest (first on equal radius, as
    np.argmax). One call per episode: the loop body inline, as a call per target costs more than
    the selection's distance passes together (numba's calls with array arguments)."""
    for i in range(owner.shape[0]):
        j = owner[i]
        if j >= 0:
            if want_mask:
                adm[j, i] = True
            has[j] = True
            if rad[i] > best_r[j]:
                best_r[j] = rad[i]
                chosen[j] = i


@njit(cache=True, error_model="numpy")
def _select_unlimited(h, t, act, goal_radius, chosen, has, adm, best_r):
    """Unlimited sensing: target i belongs to its strictly nearest active herder (numpy: d ==
    partition(d)[0] < partition(d)[1], NaN sorted last; one herder: every target outside the
    goal). Vectorised over targets, herders in order.

    The two smallest distances are tracked as squared distances d2 = x*x + y*y (numpy's
    norm before its sqrt) and square-rooted at the end: sqrt is monotone, so the order, the
    NaN positions and the argmin agree, and ties that only appear after rounding the sqrt
    (d2 differ, sqrt(d2) equal) are caught by the final sqrt(m1) < sqrt(m2) as in numpy.
    Every row of m1, m2, k1 is read before it is written: LLVM then vectorises the updates as
    selects (a conditional store of k1 alone keeps the loop scalar, ~4x slower)."""
    n = h.shape[0]
    m = t.shape[0]
    want_mask = adm.shape[0] > 0
    tx = np.empty(m)
    ty = np.empty(m)
    for i in range(m):
        tx[i] = t[i, 0]
        ty[i] = t[i, 1]
    m1 = np.empty(m)
    m2 = np.empty(m)
    k1 = np.empty(m, dtype=np.int64)
    na = 0
    for j in range(n):
        if not act[j]:
            continue
        hx = h[j, 0]
        hy = h[j, 1]
        if na == 0:
            for i in range(m):
                dx = hx - tx[i]
                dy = hy - ty[i]
                m1[i] = dx * dx + dy * dy
                k1[i] = j
        elif na == 1:
            for i in range(m):
                dx = hx - tx[i]
                dy = hy - ty[i]
                v = dx * dx + dy * dy
                a = m1[i]
                k = k1[i]
                lt = _less_nan_last(v, a)
                m2[i] = a if lt else v
                m1[i] = v if lt else a
                k1[i] = j if lt else k
        else:
            for i in range(m):
                dx = hx - tx[i]
                dy = hy - ty[i]
                v = dx * dx + dy * dy
                a = m1[i]
                bb = m2[i]
                k = k1[i]
                lt1 = _less_nan_last(v, a)
                lt2 = _less_nan_last(v, bb)
                m2[i] = a if lt1 else (v if lt2 else bb)
                m1[i] = v if lt1 else a
                k1[i] = j if lt1 else k
        na += 1
    if na == 0:
        return
    # branch-free over targets (LLVM vectorises the square roots; k1 -1: admissible for none), then the
    # admissions in order
    rad = np.empty(m)
    for i in range(m):
        r = math.sqrt(tx[i] * tx[i] + ty[i] * ty[i])
        s1 = math.sqrt(m1[i])
        s2 = math.sqrt(m2[i]) if na >= 2 else np.inf
        rad[i] = r
        ok = (r > goal_radius) & ((na < 2) | ((s1 == s1) & (s1 < s2)))
        k1[i] = k1[i] if ok else -1
    _admit_rows(k1, rad, want_mask, adm, has, best_r, chosen)


@njit(cache=True, error_model="numpy")
def _select_episode(h, t, act, sensing, chosen, has, adm):
    """select_targets for one episode; fills chosen (N,), has (N,) and, if adm.shape[0] > 0,
    the admissibility mask adm (N, M)."""
    goal_radius, sensing_radius, use_sensing = sensing
    n = h.shape[0]
    m = t.shape[0]
    want_mask = adm.shape[0] > 0
    best_r = np.full(n, -np.inf)
    for j in range(n):
        chosen[j] = -1
        has[j] = False
    if not use_sensing:
        _select_unlimited(h, t, act, goal_radius, chosen, has, adm, best_r)
        return
    # sensing radius xi: competitor = min over visible active others (NaN propagates, np.min)
    d = np.empty((n, m))
    for j in range(n):
        for i in range(m):
            dx = h[j, 0] - t[i, 0]
            dy = h[j, 1] - t[i, 1]
            d[j, i] = math.sqrt(dx * dx + dy * dy)
    vis = np.zeros((n, n), dtype=np.bool_)
    for j in range(n):
        for k in range(n):
            if k != j and act[k]:
                dx = h[j, 0] - h[k, 0]
                dy = h[j, 1] - h[k, 1]
                vis[j, k] = math.sqrt(dx * dx + dy * dy) <= sensing_radius
    rad = np.empty(m)
    for i in range(m):
        rad[i] = math.sqrt(t[i, 0] * t[i, 0] + t[i, 1] * t[i, 1])
    owner = np.empty(m, dtype=np.int64)
    for j in range(n):
        if not act[j]:
            continue
        for i in range(m):
            dji = d[j, i]
            owner[i] = -1
            if not (rad[i] > goal_radius and dji <= sensing_radius):
                continue
            comp = np.inf
            for k in range(n):
                if vis[j, k]:
                    v = d[k, i]
                    if v != v:
                        comp = v
                        break
                    if v < comp:
                        comp = v
            owner[i] = j if dji < comp else -1
        _admit_rows(owner, rad, want_mask, adm, has, best_r, chosen)


@njit(cache=True, error_model="numpy")
def select_targets(herders, targets, active, sensing):
    """numpy_oracle.select_targets: chosen (B, N) int64 (-1: none), has_target (B, N) bool.

    ``sensing.limited`` False: unlimited sensing (the radius ignored, numpy's None).
    """
    nb, n = herders.shape[0], herders.shape[1]
    chosen = np.empty((nb, n), dtype=np.int64)
    has = np.empty((nb, n), dtype=np.bool_)
    no_mask = np.zeros((0, 0), dtype=np.bool_)
    for b in range(nb):
        _select_episode(herders[b], targets[b], active[b], sensing, chosen[b], has[b], no_mask)
    return chosen, has


@njit(cache=True, error_model="numpy")
def admissible_targets(herders, targets, active, sensing):
    """numpy_oracle.admissible_targets: mask (B, N, M) bool."""
    nb, n, m = herders.shape[0], herders.shape[1], targets.shape[1]
    adm = np.zeros((nb, n, m), dtype=np.bool_)
    chosen = np.empty(n, dtype=np.int64)
    has = np.empty(n, dtype=np.bool_)
    for b in range(nb):
        _select_episode(herders[b], targets[b], active[b], sensing, chosen, has, adm[b])
    return adm


@njit(cache=True, error_model="numpy")
def _observe_episode(h, t, cen, oc, os, act, sensing, shape, motion, chosen, has, nearest, ntied, obs, idle):
    no_mask = np.zeros((0, 0), dtype=np.bool_)
    _select_episode(h, t, act, sensing, chosen, has, no_mask)
    ncen = cen.shape[0]
    for j in range(h.shape[0]):
        hx = h[j, 0]
        hy = h[j, 1]
        obs[j, 0] = hx
        obs[j, 1] = hy
        c = chosen[j]
        if c >= 0:
            obs[j, 2] = t[c, 0]
            obs[j, 3] = t[c, 1]
        else:
            obs[j, 2] = hx
            obs[j, 3] = hy
        if ncen > 0:
            k, nt = _closest_point(hx, hy, cen, oc, os, shape)
            nearest[j] = k
            ntied[j] = nt
            obs[j, 4] = cen[k, 0]
            obs[j, 5] = cen[k, 1]
        if not has[j]:  # a herder with a target drives: its idle command would be overwritten
            ux, uy = _idle_point(hx, hy, sensing.goal_radius, motion.herder_speed, motion.dt)
            idle[j, 0] = ux
            idle[j, 1] = uy


def _observe(herders, targets, centers, ocos, osin, active, ep_mask, sensing, shape, motion):
    """Fused numpy_oracle.herder_commands minus the controller, for the episodes in ep_mask.

    Returns obs (B, N, 6) = [H, T*, P], chosen (B, N), has_target (B, N) (False outside
    ep_mask), nearest (B, N) obstacle index (first minimum), ntied (B, N) (caller breaks ties
    with its rng), idle (B, N, 2) the idle commands of the herders without a target (0 for those
    with one: the controller's commands replace them). ``obs[has_target]`` are the controller rows
    in numpy's order. With C = 0 the P slot is left 0 (selection.observe writes the virtual
    obstacle of shepherd_core.open_field)."""
    nb, n = herders.shape[0], herders.shape[1]
    obs = np.zeros((nb, n, 6))
    chosen = np.full((nb, n), -1, dtype=np.int64)
    has = np.zeros((nb, n), dtype=np.bool_)
    nearest = np.zeros((nb, n), dtype=np.int64)
    ntied = np.zeros((nb, n), dtype=np.int64)
    idle = np.zeros((nb, n, 2))
    for b in prange(nb):
        if ep_mask[b]:
            _observe_episode(
                herders[b],
                targets[b],
                centers[b],
                ocos[b],
                osin[b],
                active[b],
                sensing,
                shape,
                motion,
                chosen[b],
                has[b],
                nearest[b],
                ntied[b],
                obs[b],
                idle[b],
            )
    return obs, chosen, has, nearest, ntied, idle


observe = njit(cache=True, error_model="numpy")(_observe)
