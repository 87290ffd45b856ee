"""The safety stops every node that commands robots shares: the e-stop latch and the stale-state watchdog.

:class:`EstopLatch` reads the latched ``/swarm/estop`` (std_msgs/Bool, reliable, transient local),
written by one long-lived owner (``ros2 run shepherd_sim estop serve``, :mod:`shepherd_sim.estop`).
:attr:`EstopLatch.stopped` is True while the owner says ``on``; with ``require`` also while no owner
has answered yet and after the owner left the graph (its writer gone: a stop that can no longer be
pressed). ``require`` False arms at once when no owner is there (a simulation); a node that drives
robots requires the owner, so it starts stopped until ``estop off``.

:class:`StateWatchdog` tells when the newest input state is older than ``timeout_s`` of steady wall
time (or none came yet): the node then publishes zero commands at :data:`ZERO_RATE_HZ` on its usual
command topics instead of falling silent, and resumes with the next state. Each change is logged
once.

:class:`Safety` puts both on a node: the subscription and one steady-clock timer at
:data:`ZERO_RATE_HZ` that checks the owner and publishes zeros (through a callback) while stale.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Callable

from std_msgs.msg import Bool

from shepherd_sim import topics
from shepherd_sim.ros_common import NodeConfigError, steady_clock

ZERO_RATE_HZ = 10.0  # zero commands per second while the state is stale


@dataclasses.dataclass(frozen=True)
class SafetyConfig:
    """``state_timeout_s``: s of wall time without a state before zero commands; ``require_estop``: stay
    stopped until an e-stop owner says ``off`` (and stop when it leaves)."""

    state_timeout_s: float = 0.5
    require_estop: bool = False

    def check(self) -> None:
        """NodeConfigError (one line) on a bad value."""
        if not (math.isfinite(self.state_timeout_s) and self.state_timeout_s > 0):
            raise NodeConfigError(
                f"parameter 'state_timeout_s' must be a positive number of seconds, got {self.state_timeout_s}"
            )


class EstopLatch:
    """The e-stop as a node sees it (see the module docstring); ``log``: an rclpy logger."""

    def __init__(self, log, require: bool) -> None:
        self.log, self.require = log, require
        self.on: bool | None = None  # the owner's last word (None: none yet)
        self.owner_lost = False
        self.sub = None

    @property
    def stopped(self) -> bool:
        """True while every command must be zero."""
        if self.on:
            return True
        return self.require and (self.on is None or self.owner_lost)

    def on_msg(self, msg: Bool) -> None:
        """A sample of /swarm/estop."""
        on = bool(msg.data)
        if on != self.on or self.owner_lost:
            if on:
                self.log.warning("e-stop on: every command is zero")
            else:
                self.log.info("e-stop off: commands go out")
        self.on, self.owner_lost = on, False

    def check_owner(self, writers: int) -> None:
        """``writers``: the publishers of /swarm/estop now; with ``require``, losing the last one stops."""
        if self.require and self.on is not None and writers == 0 and not self.owner_lost:
            self.owner_lost = True
            self.log.error("e-stop owner gone (no writer on /swarm/estop): every command is zero until it is back")


class StateWatchdog:
    """Stale when the newest state is older than ``timeout_s`` (steady s) or none came yet."""

    def __init__(self, log, timeout_s: float, now: float) -> None:
        self.log, self.timeout_s = log, timeout_s
        self.last: float | None = None
        self.started = now
        self.stale = False

    def on_state(self, now: float) -> None:
        """A state arrived at ``now``."""
        if self.stale:
            self.log.info(f"states again after {now - (self.last if self.last is not None else self.started):.1f} s")
        self.last, self.stale = now, False

    def check(self, now: float) -> bool:
        """True while stale; logs the first check of each stale period."""
        age = now - (self.last if self.last is not None else self.started)
        if age > self.timeout_s and not self.stale:
            self.stale = True
            what = f"no state for {age:.2f} s" if self.last is not None else "no state yet"
            self.log.warning(f"{what} (state_timeout_s {self.timeout_s:g}): publishing zero commands")
        return self.stale


class Safety:
    """The e-stop latch and the watchdog on ``node``; ``publish_zero()`` sends one zero command on
    every command topic and is called at :data:`ZERO_RATE_HZ` while the state is stale."""

    def __init__(self, node, cfg: SafetyConfig, publish_zero: Callable[[], None]) -> None:
        self.node, self.cfg, self.publish_zero = node, cfg, publish_zero
        log = node.get_logger()
        self.latch = EstopLatch(log, cfg.require_estop)
        self.watchdog = StateWatchdog(log, cfg.state_timeout_s, time.monotonic())
        self.zeros = 0  # zero commands sent by the watchdog
        self.latch.sub = node.create_subscription(Bool, topics.ESTOP, self.latch.on_msg, topics.latched_qos())
        node.create_timer(1.0 / ZERO_RATE_HZ, self._tick, clock=steady_clock())
        if cfg.require_estop:
            log.info("require_estop: stopped until the e-stop owner says off (ros2 run shepherd_sim estop off)")

    @property
    def stopped(self) -> bool:
        """True while the e-stop zeroes every command."""
        return self.latch.stopped

    def on_state(self) -> None:
        """Call for every input state."""
        self.watchdog.on_state(time.monotonic())

    def _tick(self) -> None:
        self.latch.check_owner(self.node.count_publishers(topics.ESTOP))
        if self.watchdog.check(time.monotonic()):
            self.zeros += 1
            self.publish_zero()
