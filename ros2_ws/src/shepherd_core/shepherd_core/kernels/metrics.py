"""Metrics in place (chi, path length, t_g, contacts) and the fused closed-loop step (dynamics + metrics).

``gathering`` a :class:`~.records.Gathering`; ``state`` = (steps (B,) int64, path (B, N), chi (B,),
gathering_step (B,) int64, path_at_gathering (B,), contact) with ``contact`` the contact metrics'
tuple (kernels.bodies.contact_episode), updated after every step.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from shepherd_core.kernels.bodies import contact_episode
from shepherd_core.kernels.dynamics import _step_episode, step_scratch
from shepherd_core.kernels.geometry import _signed_zero_fixup
from shepherd_core.kernels.numeric import _pairwise_sum


@njit(cache=True, error_model="numpy")
def _chi_episode(t, goal_radius):
    cnt = 0
    for i in range(t.shape[0]):
        x = t[i, 0]
        y = t[i, 1]
        if math.sqrt(x * x + y * y) <= goal_radius:
            cnt += 1
    return cnt / t.shape[0]


@njit(cache=True, error_model="numpy")
def chi(targets, goal_radius):
    """Fraction (B,) of the targets (B, M, 2) inside the closed goal disc of radius goal_radius."""
    out = np.empty(targets.shape[0])
    for b in range(targets.shape[0]):
        out[b] = _chi_episode(targets[b], goal_radius)
    return out


@njit(cache=True, error_model="numpy")
def _mark_gathered(b, state, chi_star):
    steps, path, chi, gathering_step, path_at_gathering = state[0], state[1], state[2], state[3], state[4]
    if gathering_step[b] < 0 and chi[b] >= chi_star - 1e-12:
        gathering_step[b] = steps[b]
        n = path.shape[1]
        path_at_gathering[b] = (0.0 + _pairwise_sum(path[b], 0, n)) / n


@njit(cache=True, error_model="numpy")
def _metrics_episode(b, old_h, new_h, t, state, gathering):
    steps, path, chi = state[0], state[1], state[2]
    for j in range(old_h.shape[0]):
        dx = new_h[j, 0] - old_h[j, 0]
        dy = new_h[j, 1] - old_h[j, 1]
        path[b, j] += math.sqrt(dx * dx + dy * dy)
    steps[b] += 1
    chi[b] = _chi_episode(t, gathering.goal_radius)
    _mark_gathered(b, state, gathering.chi_star)
    contact_episode(b, new_h, t, state[5])


@njit(cache=True, error_model="numpy")
def metrics_start(targets, state, gathering):
    """numpy_oracle.MetricsTracker.start, in place on ``state`` (see the module docstring; the
    contacts count from the first step)."""
    chi = state[2]
    for b in range(targets.shape[0]):
        chi[b] = _chi_episode(targets[b], gathering.goal_radius)
        _mark_gathered(b, state, gathering.chi_star)


@njit(cache=True, error_model="numpy")
def metrics_update(old_herders, new_herders, targets, ep_mask, state, gathering):
    """numpy_oracle.MetricsTracker.update(old, new, targets, active=ep_mask), in place on ``state`` (see
    metrics_start)."""
    for b in range(targets.shape[0]):
        if ep_mask[b]:
            _metrics_episode(b, old_herders[b], new_herders[b], targets[b], state, gathering)


def _step_measure(
    herders,
    targets,
    commands,
    centers,
    ocos,
    osin,
    noise,
    ep_mask,
    out_h,
    out_t,
    state,
    motion,
    force,
    shape,
    gathering,
    yaw,
    out_yaw,
    drive,
    bodies,
):
    """numpy_oracle.BatchSim.step (dynamics + metrics): episodes in ep_mask advance into out_h/out_t (others are
    copied unchanged) and their metrics are updated in place (``state``, see metrics_start).
    yaw (B, N) rad -> out_yaw (B, N): the herders' headings (``drive`` a Drive: holonomic herders
    keep theirs); ``bodies`` a Bodies (radii, contact repulsion). out_* must not alias inputs."""
    nb = herders.shape[0]
    flag_h, flag_t, found_h, found_t, work = step_scratch(herders, targets)
    for b in prange(nb):
        if ep_mask[b]:
            fh, ft = _step_episode(
                herders[b],
                targets[b],
                commands[b],
                centers[b],
                ocos[b],
                osin[b],
                noise[b],
                motion,
                force,
                shape,
                out_h[b],
                out_t[b],
                flag_h[b],
                flag_t[b],
                work[b],
                (yaw[b], out_yaw[b], drive),
                bodies,
            )
            found_h[b] = fh
            found_t[b] = ft
            _metrics_episode(b, herders[b], out_h[b], out_t[b], state, gathering)
        else:
            out_h[b] = herders[b]
            out_t[b] = targets[b]
            out_yaw[b] = yaw[b]
    # the metrics above only use norms, which the sign of a zero does not change
    _signed_zero_fixup(out_h, flag_h, ep_mask, found_h)
    _signed_zero_fixup(out_t, flag_t, ep_mask, found_t)


step_measure = njit(cache=True, error_model="numpy")(_step_measure)
