"""The time scale k (``Params.time_scale``, >= 1): lab time is k x the policy's time.

The core, the policy and its records run in the policy's time: step dt s, speeds in a.u./s,
turn rates in rad/s. A lab that runs the same episodes k times slower (slow robots in a large
arena, docs/real-robots.md) converts at its boundary only, with these functions and nowhere
else:

- a duration: ``lab_time(t, k)`` = k t lab s; back: ``policy_time(t_lab, k)`` = t_lab / k;
- a speed or a turn rate (any quantity per second): ``to_lab_speed(u, k)`` = u / k per lab s;
  back: ``to_policy_speed(u_lab, k)`` = k u_lab per policy s.

With every speed divided by k, the diffusion D divided by k and dt multiplied by k, the
Euler-Maruyama step x + v dt + sqrt(2 D dt) xi is the same number, so the core keeps its own
dt, speeds and D, and the episode is the same one, step for step, taking k times as long.
The robot's omega_max is a lab quantity (rad per lab second): the policy's is k x it
(``Params.policy_omega_max``).

Floating point: ``to_policy_speed(to_lab_speed(u, k), k)``, i.e. (u / k) * k, is u exactly when
k is a power of two (2, 4, 8, ...: both operations only change the exponent; barring subnormals)
and within 1 ulp of u otherwise (two correctly rounded operations); k = 1 is exact. The world,
which multiplies a herder's lab command back, limits it in lab units (the policy's limit / k,
the same rounding as the herder's), so a command at the limit is never counted as clamped;
the core saturates the 1-ulp excess. Stamps in integer ns are ``lab_step_ns``: round(k dt 1e9).
"""

from __future__ import annotations

from typing import TypeVar

import numpy as np

Number = TypeVar("Number", float, np.ndarray)


def lab_time(t: Number, k: float) -> Number:
    """Policy seconds ``t`` (scalar or array) -> lab seconds: k t."""
    return t * k


def policy_time(t_lab: Number, k: float) -> Number:
    """Lab seconds ``t_lab`` (scalar or array) -> the policy's seconds: t_lab / k."""
    return t_lab / k


def to_lab_speed(u: Number, k: float) -> Number:
    """A rate in the policy's time (a.u./s, m/s, rad/s; scalar or array) -> the same per lab second: u / k."""
    return u / k


def to_policy_speed(u_lab: Number, k: float) -> Number:
    """A rate per lab second (a.u./s, rad/s; scalar or array) -> the same per policy second: k u_lab."""
    return u_lab * k


def lab_step_ns(dt: float, k: float) -> int:
    """One step of ``dt`` policy seconds in integer lab nanoseconds: round(k dt 1e9) (stamps, /clock)."""
    return round(lab_time(dt, k) * 1e9)


LAB_RECORD_TIMES = ("gathering_time", "hold_s")  # the seconds fields of an episode record (EpisodeSummary.as_dict)


def lab_record(record: dict, k: float) -> dict:
    """An episode record with its times (``LAB_RECORD_TIMES``, where present and not None) in lab
    seconds (x k); step counts, chi and path lengths unchanged. A new dict."""
    out = dict(record)
    for key in LAB_RECORD_TIMES:
        if out.get(key) is not None:
            out[key] = lab_time(out[key], k)
    return out
