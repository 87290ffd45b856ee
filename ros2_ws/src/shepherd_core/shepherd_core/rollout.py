"""Closed-loop rollout of a BatchSim under a driving controller (ROS-free).

The same selection and observation code as the herder node (``selection.herder_commands``)
turns states into commands: one controller call per step for every herder of every
unfinished episode. :func:`run_batch` is the one loop of every evaluation tool; what a tool
records per step is a :class:`StepHook` (:class:`Record`, :func:`trajectory`); the evaluator's
progress comes from its :class:`~shepherd_core.feed.Feed`.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

from dataclasses import dataclass
from functools import lru_cache

from shepherd_core import registry
from shepherd_core.feed import Feed
from shepherd_core.guard import guard_commands
from shepherd_core.metrics import EpisodeSummary
from shepherd_core.geometry import Obstacles
from shepherd_core.params import HerdingConfig, Params, TrackingConfig, load_tracking
from shepherd_core.selection import Controller, herder_commands
from shepherd_core.sim import BatchSim
from shepherd_core.unicycle import drive_commands, driving_headings, observed_positions, reversing_points


class StepHook:
    """Watches a rollout without changing it: ``start`` before the first step, ``step`` after
    every step, ``end`` once every episode is done. Subclasses override what they need; a hook
    must only read ``sim`` (the runs stay bit-identical with and without hooks)."""

    def start(self, sim: BatchSim) -> None:
        pass

    def step(self, sim: BatchSim) -> None:
        pass

    def end(self, sim: BatchSim) -> None:
        pass


class _CallEachStep(StepHook):
    def __init__(self, fn: Callable[[BatchSim], None]) -> None:
        self.fn = fn

    def step(self, sim: BatchSim) -> None:
        self.fn(sim)


class Record(StepHook):
    """``values``: ``fn(sim)`` at step 0 and after every step (K+1 entries for a K-step rollout).

    ``fn`` must return copies (e.g. ``sim.herders[0].copy()``), not views of the live arrays.
    """

    def __init__(self, fn: Callable[[BatchSim], Any]) -> None:
        self.fn = fn
        self.values: list[Any] = []

    def start(self, sim: BatchSim) -> None:
        self.values.append(self.fn(sim))

    step = start


def trajectory(b: int = 0) -> Record:
    """A Record hook of episode ``b``'s positions: values[k] = (herders (N, 2), targets (M, 2)) at step k."""
    return Record(lambda s: (s.herders[b].copy(), s.targets[b].copy()))


@lru_cache(maxsize=4096)
def _victims(seed: int, num_herders: int, k: int, salt: int) -> np.ndarray:
    return np.random.default_rng([seed, salt]).choice(num_herders, size=k, replace=False)


@dataclass(frozen=True)
class HerderLoss:
    """k herders of every episode stop at ``kill_at`` s and, if ``revive_at`` is set, come back then.

    Which ones is drawn per episode from ``numpy.random.default_rng([seed, SALT])``: seeded by
    the episode's seed, independent of its noise stream. A stopped herder stands still (zero
    command) and is no competitor in the others' target selection, as the world node treats a
    herder that went silent; it still repels targets where it stands.
    """

    k: int
    kill_at: float
    revive_at: float | None = None

    SALT = 0x5EED1055

    def victims(self, seed: int, num_herders: int) -> np.ndarray:
        """Indices (k,) of the herders lost in the episode of ``seed``."""
        return _victims(seed, num_herders, self.k, self.SALT)

    def active(self, sim: BatchSim) -> np.ndarray:
        """(B, N) bool: which herders of each episode are working at its current time."""
        t = sim.metrics.steps * sim.params.dt
        down = (t >= self.kill_at) & ((t < self.revive_at) if self.revive_at is not None else True)
        active = np.ones(sim.herders.shape[:2], dtype=bool)
        for b in np.flatnonzero(down):
            active[b, self.victims(sim.seeds[b], sim.herders.shape[1])] = False
        return active


def herder_views(
    herders: np.ndarray, yaw: np.ndarray, params: Params, tracking: TrackingConfig | None, direction: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """What the selection and the driving policy read of the herders (B, N, 2) a.u. with yaw (B, N) rad:
    the positions every herder sees of the others (B, N, 2), where each sees itself (``own``, None:
    the same) and its driving direction (``heading`` (B, N, 2), None for holonomic herders); the
    ``herders``, ``own`` and ``heading`` arguments of :func:`~shepherd_core.selection.herder_commands`."""
    if not params.unicycle:
        return herders, None, None
    return (
        observed_positions(herders, yaw, tracking),
        reversing_points(herders, yaw, tracking, direction),
        driving_headings(yaw, direction),
    )


def closed_loop_commands(
    controller: Controller,
    herders: np.ndarray,
    yaw: np.ndarray,
    targets: np.ndarray,
    obstacles: Obstacles,
    params: Params,
    t: np.ndarray | float,
    direction: np.ndarray | None,
    tracking: TrackingConfig | None,
    rng: np.random.Generator | None = None,
    sensing_radius: float | None = None,
    active: np.ndarray | None = None,
    episodes: np.ndarray | None = None,
    herding: HerdingConfig | None = None,
    memory: Any = None,
) -> np.ndarray:
    """One step's commands (B, N, 2) of every herder: :func:`~shepherd_core.selection.herder_commands`,
    the collision guard of ``herding`` (:func:`~shepherd_core.guard.guard_commands`; ``none``, the
    default without bodies, leaves them as they are) and, for unicycle herders
    (``params.herder_model``), the conversion to (v, omega).

    herders (B, N, 2) a.u. (axle centres), yaw (B, N) rad, targets (B, M, 2); ``t`` each episode's
    time in s. Unicycles: ``direction`` (B, N) their driving directions (updated in place) and
    ``tracking`` the law; both unused (None) for holonomic herders. The other arguments are
    :func:`run_batch`'s. The closed loop of the evaluator and of the fleet training env.
    """
    seen, own, heading = herder_views(herders, yaw, params, tracking, direction)
    commands = herder_commands(
        controller,
        seen,
        targets,
        obstacles,
        params,
        rng,
        sensing_radius,
        active,
        episodes,
        herding,
        t,
        memory,
        own,
        heading,
    )
    guarded = None if episodes is None else np.asarray(episodes, dtype=bool)[:, None] & np.ones(yaw.shape, dtype=bool)
    guard_commands(
        commands,
        herders,
        yaw,
        targets,
        params,
        herding,
        sensing_radius,
        active,
        guarded,
        tracking,
        direction,
        obstacles,
    )
    return robot_commands(commands, yaw, params, tracking, direction)


def robot_commands(
    commands: np.ndarray, yaw: np.ndarray, params: Params, tracking: TrackingConfig | None, direction: np.ndarray | None
) -> np.ndarray:
    """What the herders (B, N) are sent: the holonomic commands (B, N, 2) a.u./s themselves, or for
    unicycle herders (v, omega) by ``tracking``'s law (:func:`~shepherd_core.unicycle.drive_commands`;
    ``direction`` updated in place)."""
    return drive_commands(commands, yaw, params, tracking, direction) if params.unicycle else commands


def run_batch(
    sim: BatchSim,
    controller: Controller,
    rng: np.random.Generator | None = None,
    sensing_radius: float | None = None,
    on_step: StepHook | Callable[[BatchSim], None] | None = None,
    herding: HerdingConfig | None = None,
    loss: HerderLoss | None = None,
    tracking: TrackingConfig | None = None,
    feed: Feed | None = None,
) -> list[EpisodeSummary]:
    """Step ``sim`` until every episode is done; returns one summary per episode.

    The one closed loop of the evaluation tools. ``rng`` breaks exact closest-obstacle ties
    (None: first index); ``sensing_radius`` is xi in a.u. (None: unlimited); ``on_step`` is a
    :class:`StepHook` or a plain callable run after every step (progress bars, recording);
    ``herding`` the idle rule (None: the paper's goal rim); ``loss`` herders lost mid-episode;
    ``tracking`` how unicycle herders (``sim.params.herder_model``) turn the holonomic commands
    into (v, omega) and which position they observe (None: ``config/unicycle.yaml``; unused for
    holonomic herders). With a ``feed`` (:class:`~shepherd_core.feed.Feed`) a slot whose episode
    ended takes the next waiting episode, until none waits, and the summaries are the feed's
    records, in the order the episodes ended (hooks then see slots, not episodes).
    """
    unicycle = sim.params.unicycle
    if unicycle and tracking is None:
        tracking = load_tracking()
    # the idle rule's per-herder state (search: each herder's coverage map), for this batch's episodes
    memory = registry.idle_memory(herding, sim.herders.shape[:2], sim.params, sensing_radius)
    direction = np.ones(sim.herders.shape[:2]) if unicycle else None  # each unicycle's driving direction
    hook = on_step if isinstance(on_step, StepHook) else _CallEachStep(on_step) if on_step is not None else StepHook()
    hook.start(sim)
    while True:
        if feed is not None:
            fresh_slots(feed.swap(sim), sim, memory, direction, herding, sensing_radius)
        episodes = ~sim.done
        if not episodes.any():
            break
        active = loss.active(sim) if loss is not None else None
        t = sim.metrics.steps * sim.params.dt
        commands = closed_loop_commands(
            controller,
            sim.herders,
            sim.yaw,
            sim.targets,
            sim.obstacles,
            sim.params,
            t,
            direction,
            tracking,
            rng,
            sensing_radius,
            active,
            episodes,
            herding,
            memory,
        )
        sim.step(commands)
        hook.step(sim)
    hook.end(sim)
    return sim.summaries() if feed is None else feed.records


def fresh_slots(
    rows: np.ndarray,
    sim: BatchSim,
    memory: Any,
    direction: np.ndarray | None,
    herding: HerdingConfig | None,
    sensing_radius: float | None,
) -> None:
    """The loop's own state of the episodes just loaded into ``rows``: a fresh idle-rule memory, driving forwards."""
    if rows.size == 0:
        return
    if memory is not None:
        memory.load(rows, registry.idle_memory(herding, (rows.size, sim.herders.shape[1]), sim.params, sensing_radius))
    if direction is not None:
        direction[rows] = 1.0
