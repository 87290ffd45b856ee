"""Compiled (numba) kernels: the one physics of the core, by domain.

  numeric      numpy ufunc semantics for scalars, numpy's pairwise summation
  geometry     rounded-rectangle obstacles: distance, force F_o, projection, closest obstacle
  selection    target selection (eq. 10) and the fused observation of every herder
  idle         the idle rules' kernels (goal rim, follow)
  guard        the collision guard: barrier certificates, one exact 2-D QP per body
  dynamics     one step of herders and targets
  bodies       body radii: inflated obstacles, the targets' contact repulsion, the contact metrics
  unicycle     the exact (arc) step of unicycle herders (x, y, theta) under (v, omega)
  robots       robot targets: the target law tracked by unicycles at the command rate
  target_law   the target law's inputs (repulsion, F_o, contact) and the drivers' command step alone
  metrics      chi, path length, t_g, and the fused closed-loop step
  noise        every episode's Gaussian noise in one call: numpy's PCG64 and ziggurat, numpy's bits
  grid         square cells over a swarm, for the herder repulsion of large swarms
  cache        drops compile-cache entries built from older kernel sources
  records      the named-tuple parameter records every kernel takes (no long scalar lists)

Array API (float64 C-contiguous arrays, bool masks, int64 indices) plus parameter records;
the modules shepherd_core.geometry / selection / dynamics / metrics map
:class:`~shepherd_core.params.Params` and :class:`~shepherd_core.geometry.Obstacles` onto them. The plain numpy version
of the same physics is the test oracle ``tests/numpy_oracle.py``; ``tests/test_kernels.py`` holds
the two equal bit for bit.

Shapes: B episodes, N herders, M targets, C obstacles, P query points; units a.u., s.
  herders (B, N, 2), targets (B, M, 2), commands (B, N, 2) a.u./s, noise (B, M, 2) standard
  normal, centers (B, C, 2), ocos / osin (B, C) = cos / sin of the obstacle yaw, computed once
  per obstacle set by shepherd_core.portable_math (Obstacles.arrays), so the kernels never
  evaluate trigonometric functions.
  ep_mask (B,) bool: episodes to compute; active (B, N) bool: herders taking part in target
  selection (inactive ones are no competitors and get no target).

Bit-identity rules (each held by tests/test_kernels.py):
  * the same operation order as the numpy expression, no FMA contraction (numba's default),
    |v| as sqrt(x*x + y*y) (geometry.norm) and hypot only where numpy uses np.hypot;
  * np.maximum / np.minimum semantics: NaN propagates, equal operands give the second one;
    np.clip as min(max(x, lo), hi) with NaN passing through;
  * sums over herders (repulsion) and obstacles (forces, projection) are numpy's sequential
    reductions: 0.0 + x0 + x1 + ..., every term included (zeros too, for the sign of zero); the
    binned repulsion of large swarms (target_law._repulsion_grid) skips only terms 0 * d with d
    finite, which never change a sum that starts at +0.0, and keeps the herder order;
  * mean over herders (path length at gathering) is numpy's pairwise summation;
  * error_model="numpy": x / 0 gives inf/NaN as in numpy (and lets LLVM vectorise);
  * the numpy projection's batch-wide side effect on signed zeros is replicated
    (_signed_zero_fixup).
  * bodies: radii 0 run none of kernels.bodies (the same Shape, no contact terms); with radii,
    each kind's Shape has corner radius + r, and the contact terms are added onto F_o(T) in the
    oracle's order (herders, then targets by index) as masked products (a skipped pair adds +0.0,
    which never changes the sum), whatever order the x sort finds the pairs in;
  * contact metrics compare squared distances and take one sqrt of the minimum (exact: sqrt is
    monotone and correctly rounded), pruned only where fl(dx^2) >= the best (exact).
Selection compares squared distances and takes the sqrt only of the two smallest (exact:
see _select_unlimited).

Compilation is lazy (each kernel on its first call, per argument types) and cached on disk
(``cache=True``: ``__pycache__`` next to these files, or NUMBA_CACHE_DIR where that is not
writable). ``python -m shepherd_core.kernels --warm`` compiles every kernel with the argument
types the core uses and reads the committed policy once into the policy loader's cache
(controllers/policy_cache.py); scripts/setup runs it. The episode loops use ``prange``, which is a plain
range in these serial kernels; ``njit(parallel=True)(kernel.py_func)`` gives a threaded variant
(bench/evaluator_parallelism.py, bench/core_steps.py measure it against worker processes).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from shepherd_core.kernels.cache import keep_consistent
from shepherd_core.kernels.dynamics import step
from shepherd_core.kernels.geometry import (
    closest_obstacle,
    obstacle_force,
    project_outside,
    signed_distance,
    surface_distance,
)
from shepherd_core.kernels.guard import guard_body, guard_herders
from shepherd_core.kernels.idle import follow_idle, idle_command
from shepherd_core.kernels.metrics import chi, metrics_start, metrics_update, step_measure
from shepherd_core.kernels.records import Bodies, Drive, Force, Gathering, Motion, Robots, Sensing, Shape
from shepherd_core.kernels.robots import track as robot_track
from shepherd_core.kernels.selection import admissible_targets, observe, select_targets
from shepherd_core.kernels.target_law import target_commands
from shepherd_core.kernels.unicycle import unicycle_step

# before any kernel is called (and loaded from the cache): entries compiled from older sources go
keep_consistent(Path(__file__).parent, getattr(getattr(step, "_cache", None), "_cache_path", None))

__all__ = [
    "admissible_targets",
    "chi",
    "closest_obstacle",
    "follow_idle",
    "guard_body",
    "guard_herders",
    "idle_command",
    "metrics_start",
    "metrics_update",
    "observe",
    "obstacle_force",
    "project_outside",
    "robot_track",
    "select_targets",
    "signed_distance",
    "step",
    "step_measure",
    "surface_distance",
    "target_commands",
    "unicycle_step",
    "warm",
]


def warm() -> list[str]:
    """Compile (or load from the cache) every kernel with the argument types the core passes;
    returns the names. Idempotent; seconds on a warm cache."""
    b, n, m, c = 2, 3, 5, 2
    rng = np.random.default_rng(0)
    h = rng.uniform(-20.0, 20.0, (b, n, 2))
    t = rng.uniform(-20.0, 20.0, (b, m, 2))
    cen = rng.uniform(-10.0, 10.0, (b, c, 2))
    yaw = rng.uniform(0.0, 3.0, (b, c))
    oc, os = np.cos(yaw), np.sin(yaw)
    u = np.zeros((b, n, 2))
    noise = rng.standard_normal((b, m, 2))
    act = np.ones((b, n), dtype=np.bool_)
    ep = np.ones(b, dtype=np.bool_)
    shape, force = Shape(3.5, 0.5, 0.5), Force(3.0, 10.0, 0.05)
    motion, gathering = Motion(1.0, 0.05, 2.5, 5.0, 1.0, 0.01, 0.0), Gathering(5.0, 0.9)
    state = (
        np.zeros(b, dtype=np.int64),
        np.zeros((b, n)),
        np.zeros(b),
        np.full(b, -1, dtype=np.int64),
        np.full(b, np.nan),
        (
            np.full((b, 3), np.inf),
            np.zeros((b, 4), dtype=np.int64),
            np.tile(np.arange(m), (b, 1)),
            np.empty((b, 2, m)),
            np.zeros(3),
        ),
    )
    bodies = Bodies(0.3, 0.3, 20.0, 0.1)
    surface_distance(h, cen, oc, os, shape)
    signed_distance(h, cen, oc, os, shape)
    obstacle_force(h, cen, oc, os, shape, force)
    project_outside(h, cen, oc, os, shape)
    closest_obstacle(h, cen, oc, os, shape)
    for sensing in (Sensing(5.0, np.inf, False), Sensing(5.0, 6.0, True)):
        select_targets(h, t, act, sensing)
        admissible_targets(h, t, act, sensing)
        observe(h, t, cen, oc, os, act, ep, sensing, shape, motion)
    idle_command(h, 5.0, 5.0, 0.01)
    yaw_h, drive = np.zeros((b, n)), Drive(True, 5.0, 2.0, 0.01)
    robots = Robots(True, 2, 10, 1.0, 8.0, 2.84, 0.01, 0.5, True, 0.5, False)
    tstate = (np.zeros((b, m)), np.zeros((b, m, 2)), np.zeros((b, m, 2)), np.ones((b, m)), np.zeros(b, dtype=np.int64))
    step(h, t, u, cen, oc, os, noise, motion, force, shape, yaw_h, drive, tstate, robots, bodies)
    robot_track(u[0], yaw_h[0], np.ones(n), robots)
    held, ones = np.zeros((m, 2)), np.ones(m)
    target_commands(
        h[0], t[0], tstate[0][0], cen[0], oc[0], os[0], noise[0], True, held, ones, motion, force, shape, bodies, robots
    )
    unicycle_step(np.zeros((n, 3)), u[0], drive)
    chi(t, 5.0)
    metrics_start(t, state, gathering)
    metrics_update(h, h.copy(), t, ep, state, gathering)
    step_measure(
        h,
        t,
        u,
        cen,
        oc,
        os,
        noise,
        ep,
        np.empty_like(h),
        np.empty_like(t),
        state,
        motion,
        force,
        shape,
        gathering,
        yaw_h,
        np.empty_like(yaw_h),
        drive,
        tstate,
        robots,
        bodies,
    )
    from shepherd_core import registry  # the idle rules' kernels (follow_idle, ...) and the policy's
    from shepherd_core.controllers import policy_kernel

    rules = registry.warm_idle_rules()
    guards = registry.warm_guards()
    policy_kernel.warm()
    from shepherd_core.kernels import noise

    noise.layout_ok()  # compiles fill_normals on its check
    from shepherd_core import portable_math  # cos, sin, arccos, arctan2 (compiled at their first call)

    portable_math.warm()
    from shepherd_core.kernels.neighbours import herder_observations  # the multi-agent env's observation

    hint_t, hint_h = np.full((b, n, 2), -1, dtype=np.int64), np.full((b, n, 1), -1, dtype=np.int64)
    out = np.empty((b, n, 2 + 5 + 3 * 2 + 3 * 1), dtype=np.float32)
    no_yaw = np.zeros((b, 0))
    herder_observations(h, no_yaw, no_yaw, t, np.zeros((b, n, 6)), act, ep, 0.0, False, 0.02, 10.0, hint_t, hint_h, out)
    return [
        *(name for name in __all__ if name not in ("warm", "follow_idle")),
        *(f"idle rule {r}" for r in rules),
        *(f"collision guard {g}" for g in guards),
        "policy_actions",
        "policy_actions_into",
        "fill_normals",
        "herder_observations",
        "portable_math",
    ]


def main(argv: list[str] | None = None) -> int:
    """``python -m shepherd_core.kernels --warm``: fill the compile cache, report the time."""
    import argparse
    import time

    parser = argparse.ArgumentParser(
        prog="python -m shepherd_core.kernels", description="Compile the core's numba kernels into the on-disk cache."
    )
    parser.add_argument("--warm", action="store_true", help="compile (or load) every kernel now")
    args = parser.parse_args(argv)
    if not args.warm:
        parser.print_help()
        return 0
    start = time.perf_counter()
    names = warm()
    print(
        f"kernels: {len(names)} kernels ready in {time.perf_counter() - start:.1f} s (cache: "
        f"{surface_distance.stats.cache_path})"
    )
    return warm_policy()


def warm_policy() -> int:
    """Read the committed policy once (controllers/policy_cache.py keeps its checked, packed weights), so that
    the evaluator's processes and the herder nodes load it without torch; 1 with one line if it does not load."""
    from shepherd_core.controllers import policy_cache
    from shepherd_core.controllers.policy import PolicyError, load_policy
    from shepherd_core.paths import default_model_path

    path = default_model_path()
    if not path.is_file():  # a core installed without the repository's models/
        print(f"kernels: no committed policy at {path}: nothing to cache")
        return 0
    try:
        policy = load_policy(path)
    except PolicyError as exc:
        print(f"kernels: error: {exc}")
        return 1
    print(f"kernels: policy {path.name} ready (packed weights: {policy_cache.entry_path(policy.sha256)})")
    return 0
