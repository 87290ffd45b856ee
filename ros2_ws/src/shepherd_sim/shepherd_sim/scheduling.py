"""When the world takes its next step, and with which commands: lockstep and realtime, ROS-free.

The world node feeds these classes what happens (a state published, a herder's command, a timer
firing) with the wall time ``now`` in seconds (``time.monotonic()``), and they answer whether to
step and with which commands (N, 2) a.u./s. No rclpy: unit-tested with made-up times.

Herders (ids 0..N-1): one that is active and silent for longer than ``herder_timeout_s`` (or,
before it was ever heard, ``startup_timeout_s``) becomes inactive (its command counts as zero and
the world does not wait for it); any command from it makes it active again.

- :class:`Lockstep`: state k is published, step k+1 is taken once every active herder has
  answered with a command stamped like state k.
- :class:`Realtime`: one step per timer period with each herder's last command; a command older
  than ``max_command_age_s`` counts as zero (a stale command); periods the timer missed, states a
  herder never answered and commands answering an older state than the newest are counted.

:class:`CommandFaults` is the herders' test-only fault injection (dropped and delayed commands).
"""

from __future__ import annotations

import collections
import math
from typing import Any

import numpy as np

MODES = ("lockstep", "realtime")


class HerderRoster:
    """Which herders are active, what they last sent and when; shared by both schedules.

    active, heard: (N,) bool; commands: (N, 2) a.u./s; command_time: (N,) s (-inf: never).
    """

    def __init__(self, num_herders: int, herder_timeout_s: float, startup_timeout_s: float, now: float) -> None:
        self.herder_timeout_s = herder_timeout_s
        self.startup_timeout_s = startup_timeout_s
        self.created = now
        self.run_start = now
        self.active = np.zeros(num_herders, dtype=bool)
        self.heard = np.zeros(num_herders, dtype=bool)
        self.commands = np.zeros((num_herders, 2))
        self.command_time = np.full(num_herders, -math.inf)
        self.inactive_events = 0  # herders marked inactive in this episode
        self.ticks = 0  # realtime timer periods of this episode (0 in lockstep)
        self.missed = 0  # realtime timer periods missed in this episode (0 in lockstep)

    def startup_over(self, all_found: bool, now: float) -> bool:
        """True once every herder was found, or ``startup_timeout_s`` after creation."""
        return all_found or now - self.created >= self.startup_timeout_s

    def start(self, found: np.ndarray, now: float) -> np.ndarray:
        """The run starts: the ``found`` (N,) herders are active; returns the ids of the others."""
        self.active[:] = found
        self.run_start = now
        return np.flatnonzero(~self.active)

    def new_episode(self) -> None:
        """Reset the per-episode counters."""
        self.inactive_events = 0
        self.ticks = 0
        self.missed = 0

    def missed_fraction(self) -> float | None:
        """Missed periods / all periods of the episode (None without a timer period)."""
        return self.missed / (self.missed + self.ticks) if self.ticks else None

    def published(self, stamp_ns: int, now: float) -> None:
        """The world published the state ``stamp_ns`` at ``now`` (lockstep waits for its answers)."""

    def counters(self) -> dict[str, Any]:
        """Per-episode command counts for the metrics record (none in lockstep, where every state is answered)."""
        return {}

    def timeouts(self) -> np.ndarray:
        """(N,) s of silence after which each herder is inactive (startup timeout until first heard)."""
        return np.where(self.heard, self.herder_timeout_s, self.startup_timeout_s)

    def _heard_from(self, ids: np.ndarray) -> np.ndarray:
        """Herders ``ids`` (K,) sent something: they are active; returns those of them that were inactive."""
        self.heard[ids] = True
        back = ids[~self.active[ids]]
        self.active[ids] = True
        return back

    def on_command(self, i: int, stamp_ns: int, velocity: np.ndarray, now: float) -> bool:
        """:meth:`on_commands` of one herder ``i``; True if it was inactive and is active again."""
        return self.on_commands(np.array([i]), stamp_ns, np.asarray(velocity, dtype=float).reshape(1, 2), now).size > 0

    def on_commands(self, ids: np.ndarray, stamp_ns: int, velocities: np.ndarray, now: float) -> np.ndarray:
        """Herders ``ids`` (K,) distinct answered the state ``stamp_ns`` with ``velocities`` (K, 2); returns
        the ids that were inactive and are active again."""
        raise NotImplementedError

    def deactivate(self, mask: np.ndarray) -> np.ndarray:
        """Mark the (N,) ``mask`` herders inactive; returns their ids."""
        self.active[mask] = False
        self.inactive_events += int(mask.sum())
        return np.flatnonzero(mask)


class Lockstep(HerderRoster):
    """Step k+1 once every active herder has answered state k."""

    def __init__(self, num_herders: int, herder_timeout_s: float, startup_timeout_s: float, now: float) -> None:
        super().__init__(num_herders, herder_timeout_s, startup_timeout_s, now)
        self.answered = np.zeros(num_herders, dtype=bool)
        self.stamp_ns: int | None = None
        self.published_at = now

    def published(self, stamp_ns: int, now: float) -> None:
        """State ``stamp_ns`` went out at ``now``: wait for its answers."""
        self.stamp_ns, self.published_at = stamp_ns, now
        self.answered[:] = False

    def on_commands(self, ids: np.ndarray, stamp_ns: int, velocities: np.ndarray, now: float) -> np.ndarray:
        """Herders ``ids`` (K,) distinct answered the state ``stamp_ns`` with ``velocities`` (K, 2); returns
        the ids that were inactive and are active again.

        Only the first answer to the current state counts; an answer to an older state only
        shows that the herder is alive.
        """
        back = self._heard_from(ids)
        if stamp_ns == self.stamp_ns:
            first = ~self.answered[ids]
            take = ids[first]
            self.commands[take], self.command_time[take] = velocities[first], now
            self.answered[take] = True
        return back

    def ready(self) -> bool:
        """True when every active herder has answered the current state."""
        return not (self.active & ~self.answered).any()

    def step_commands(self) -> np.ndarray:
        """(N, 2) commands of the next step: the answers of the active herders, zero for the others."""
        return np.where(self.active[:, None], self.commands, 0.0)

    def expire(self, now: float) -> np.ndarray:
        """Mark inactive the active herders that have not answered the current state in time; their ids."""
        late = self.active & ~self.answered & (now - self.published_at > self.timeouts())
        return self.deactivate(late)


class Realtime(HerderRoster):
    """One step per period of ``period_s`` with each active herder's last command, if fresh."""

    def __init__(
        self,
        num_herders: int,
        herder_timeout_s: float,
        startup_timeout_s: float,
        max_command_age_s: float,
        period_s: float,
        now: float,
    ) -> None:
        super().__init__(num_herders, herder_timeout_s, startup_timeout_s, now)
        self.max_command_age_s = max_command_age_s
        self.period_s = period_s
        self.last_tick: float | None = None
        self._reset_counts()

    def _reset_counts(self) -> None:
        n = self.active.size
        self.published_states = 0  # states of this episode
        self.latest_stamp_ns = -1
        self.answered = np.zeros(n, dtype=np.int64)  # distinct states each herder answered
        self.answered_stamp = np.full(n, -1, dtype=np.int64)
        self.stale = np.zeros(n, dtype=np.int64)  # ticks an active herder's last command was too old (zero used)
        self.late = np.zeros(n, dtype=np.int64)  # commands that arrived after a newer state was out

    def new_episode(self) -> None:
        super().new_episode()
        self.last_tick = None
        self._reset_counts()

    def published(self, stamp_ns: int, now: float) -> None:
        """State ``stamp_ns`` went out: one more state to answer."""
        self.published_states += 1
        self.latest_stamp_ns = stamp_ns

    def on_commands(self, ids: np.ndarray, stamp_ns: int, velocities: np.ndarray, now: float) -> np.ndarray:
        """Herders ``ids`` (K,) distinct sent ``velocities`` (K, 2) (any stamp): their commands from now on;
        returns the ids that were inactive and are active again."""
        back = self._heard_from(ids)
        self.commands[ids], self.command_time[ids] = velocities, now
        # a stamp beyond every published state answers none of them (a herder's watchdog zero)
        newer = ids[(stamp_ns > self.answered_stamp[ids]) & (stamp_ns <= self.latest_stamp_ns)]
        self.answered[newer] += 1
        self.answered_stamp[newer] = stamp_ns
        if stamp_ns < self.latest_stamp_ns:
            self.late[ids] += 1
        return back

    def counters(self) -> dict[str, Any]:
        """stale_commands, late_commands, unanswered_states (states published in the episode that a
        herder never answered: commands dropped on the way or states it skipped), each a list over herders."""
        unanswered = np.maximum(0, self.published_states - self.answered)
        return {
            "stale_commands": self.stale.tolist(),
            "late_commands": self.late.tolist(),
            "unanswered_states": unanswered.tolist(),
            "published_states": self.published_states,
        }

    def tick(self, now: float) -> tuple[np.ndarray, np.ndarray]:
        """The timer fired at ``now``: (commands (N, 2) of this step, ids of herders just marked inactive).

        Periods since the last tick beyond the one expected count as missed.
        """
        if self.last_tick is not None:
            self.missed += max(0, round((now - self.last_tick) / self.period_s) - 1)
        self.last_tick = now
        self.ticks += 1
        silent_for = np.where(self.heard, now - self.command_time, now - self.run_start)
        silent = self.deactivate(self.active & (silent_for > self.timeouts()))
        fresh = self.active & (now - self.command_time <= self.max_command_age_s)
        self.stale += self.active & ~fresh
        return np.where(fresh[:, None], self.commands, 0.0), silent


def make_schedule(
    mode: str,
    num_herders: int,
    herder_timeout_s: float,
    startup_timeout_s: float,
    max_command_age_s: float,
    period_s: float,
    now: float,
) -> HerderRoster:
    """The schedule of ``mode`` (one of :data:`MODES`); ValueError on another."""
    if mode == "lockstep":
        return Lockstep(num_herders, herder_timeout_s, startup_timeout_s, now)
    if mode == "realtime":
        return Realtime(num_herders, herder_timeout_s, startup_timeout_s, max_command_age_s, period_s, now)
    raise ValueError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")


class CommandFaults:
    """Test-only fault injection on one herder's commands (never set in a real run): each command
    is dropped with probability ``drop_rate``; the others go out ``delay_s`` later (0: at once).

    ``submit(item, now)`` and ``due(now)`` return the items to send now, in order. Seeded, so a
    run's drops are reproducible. Counts: ``dropped``, ``delayed``.
    """

    def __init__(self, drop_rate: float = 0.0, delay_s: float = 0.0, seed: int = 0) -> None:
        if not (0.0 <= drop_rate <= 1.0):
            raise ValueError(f"fault_drop_rate must be in [0, 1], got {drop_rate}")
        if not (math.isfinite(delay_s) and delay_s >= 0.0):
            raise ValueError(f"fault_delay_s must be >= 0 s, got {delay_s}")
        self.drop_rate, self.delay_s = drop_rate, delay_s
        self.rng = np.random.default_rng(seed)
        self.queue: collections.deque = collections.deque()  # (due time s, item)
        self.dropped = 0
        self.delayed = 0

    @property
    def active(self) -> bool:
        return self.drop_rate > 0.0 or self.delay_s > 0.0

    def submit(self, item: Any, now: float) -> list:
        """A command to send at ``now``: the items to send now (it, or none if dropped or delayed)."""
        if self.drop_rate > 0.0 and self.rng.random() < self.drop_rate:
            self.dropped += 1
        elif self.delay_s > 0.0:
            self.queue.append((now + self.delay_s, item))
            self.delayed += 1
        else:
            return self.due(now) + [item]
        return self.due(now)

    def due(self, now: float) -> list:
        """The delayed items whose time has come."""
        out = []
        while self.queue and self.queue[0][0] <= now:
            out.append(self.queue.popleft()[1])
        return out
