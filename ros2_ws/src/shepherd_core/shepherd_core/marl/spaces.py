"""What each herder of the multi-agent env observes and commands: the layout, the spaces, the arrays.

Observation of herder n, float32, positions in units of R (``domain_radius``), goal at the origin,
every entry clipped to +-``observation_bound``:

  own      H_n / R (2), and for unicycle herders (cos yaw_n, sin yaw_n) (2) (glibc's: portable_math)
  target   [has T*] (1), (T*_n - H_n) / R (2): its target of the paper's selection (eq. 10, among
           what it senses; zeros without one)
  obstacle (P_n - H_n) / R (2): the centre of its closest obstacle (C = 0: the virtual obstacle of
           shepherd_core.open_field), the P of the driving policy's S = [H, T*, P]
  targets  the k_T nearest targets within xi: (T_i - H_n) / R (k_T, 2), then their mask (k_T)
  herders  the k_H nearest other herders within xi: (H_j - H_n) / R (k_H, 2), then their mask (k_H)

Nothing is shared: every entry is computed from herder n's own position and what lies within xi of
it (the selection's competitors too). Action: holonomic herders a velocity (2,) a.u./s in
[-v_H, v_H]^2; unicycles (v a.u./s, omega rad/s) in [-v_max, v_max] x [-omega_max, omega_max]
(``Params.unicycle_v_max``, ``Params.policy_omega_max``).
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from shepherd_core import portable_math as pm
from shepherd_core.kernels.neighbours import herder_observations
from shepherd_core.marl.settings import MarlConfig
from shepherd_core.params import Params
from shepherd_core.selection import observe
from shepherd_core.sim import BatchSim


def target_offset_at(unicycle: bool) -> int:
    """Where (T*_n - H_n) / R starts in the observation: after the own entries and the has-T* flag."""
    return (4 if unicycle else 2) + 1


def observation_size(config: MarlConfig, unicycle: bool) -> int:
    """Entries of one herder's observation (see the module's layout)."""
    return (4 if unicycle else 2) + 3 + 2 + 3 * config.observed_targets + 3 * config.observed_herders


def observation_space(config: MarlConfig, unicycle: bool) -> spaces.Box:
    """The Box of one herder's observation, float32, +-``observation_bound``."""
    bound = np.float32(config.observation_bound)
    return spaces.Box(-bound, bound, shape=(observation_size(config, unicycle),), dtype=np.float32)


def action_space(params: Params) -> spaces.Box:
    """The Box of one herder's command: a velocity a.u./s (holonomic) or (v a.u./s, omega rad/s) (unicycle)."""
    if params.unicycle:
        high = np.array([params.unicycle_v_max, params.policy_omega_max], dtype=np.float32)
    else:
        high = np.full(2, params.herder_speed, dtype=np.float32)
    return spaces.Box(-high, high, dtype=np.float32)


class Hints:
    """The last observation's k nearest targets and herders of every herder, (B, N, k_T) and (B, N, k_H)
    indices (-1: none): where :func:`~shepherd_core.kernels.neighbours.herder_observations` starts
    ranking (speed only: the result does not depend on them)."""

    def __init__(self, shape: tuple[int, int], config: MarlConfig) -> None:
        self.targets = np.full((*shape, config.observed_targets), -1, dtype=np.int64)
        self.herders = np.full((*shape, config.observed_herders), -1, dtype=np.int64)


def observations(
    sim: BatchSim,
    config: MarlConfig,
    sensing_radius: float | None,
    active: np.ndarray | None,
    live: np.ndarray | None = None,
    hints: Hints | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Every herder's observation (B, N, D) float32 and whether it has a target T* (B, N) bool.

    ``sensing_radius`` xi a.u. (None: unlimited); ``active`` (B, N) the herders taking part (None:
    all; a lost herder is no competitor in the selection); only the episodes in ``live`` (B,) bool
    are computed (None: all; the others' rows are zeros); ``hints`` the last call's neighbours (updated)."""
    p = sim.params
    herders = sim.herders
    b, n = herders.shape[:2]
    live = np.ones(b, dtype=bool) if live is None else np.ascontiguousarray(live, dtype=bool)
    hints = Hints((b, n), config) if hints is None else hints
    s, has, _ = observe(herders, sim.targets, sim.obstacles, p, live, None, sensing_radius, active)
    yaw = sim.yaw if p.unicycle else np.zeros((b, 0))
    out = np.empty((b, n, observation_size(config, p.unicycle)), dtype=np.float32)
    radius2 = 0.0 if sensing_radius is None else float(sensing_radius) ** 2
    herder_observations(
        herders,
        np.ascontiguousarray(pm.cos(yaw), dtype=float),
        np.ascontiguousarray(pm.sin(yaw), dtype=float),
        sim.targets,
        s,
        has,
        live,
        radius2,
        sensing_radius is not None,
        1.0 / p.domain_radius,
        float(config.observation_bound),
        hints.targets,
        hints.herders,
        out,
    )
    return out, has
