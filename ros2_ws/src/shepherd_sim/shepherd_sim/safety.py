"""The safety stops every node that commands robots shares: the e-stop latch and the stale-state watchdog.

:class:`EstopLatch` reads the latched ``/swarm/estop`` (std_msgs/Bool, reliable, transient local),
written by one long-lived owner (``ros2 run shepherd_sim estop serve``, :mod:`shepherd_sim.estop`).
:attr:`EstopLatch.stopped` is True while the owner says ``on``; with ``require`` also while no owner
has answered yet and after the owner left the graph (its writer gone: a stop that can no longer be
pressed). ``require`` False arms at once when no owner is there (a simulation); a node that drives
robots requires the owner, so it starts stopped until ``estop off``.

:class:`StateWatchdog` tells when the newest input state is older than ``timeout_s`` of steady wall
time: the node then publishes zero commands at :data:`ZERO_RATE_HZ` on its usual command topics
instead of falling silent, and resumes with the next state. Each change is logged once. Before its
first state a node has commanded nothing and publishes nothing.

:class:`Safety` puts both on a node: the subscription and one steady-clock timer at
:data:`CHECK_RATE_HZ` that checks the state's age (so the first zero goes out within one check
period of ``timeout_s``) and, at :data:`ZERO_RATE_HZ`, the owner and the zeros (through a callback)
while stale.
A node that starts while an owner holds the stop must not answer its first states before the
latched sample arrives (DDS delivers the two in no set order): without ``require_estop`` the node
holds its states unanswered (:meth:`Safety.settling`) until a sample came, for at most
``estop_settle_s`` after it started, or :data:`ESTOP_SETTLE_MAX_S` while a writer of /swarm/estop
is in the graph; then the held state is answered (``on_settled``). Only nodes that drive robots
(``metres_per_au`` > 0) wait: a simulated herder answers at once, so that a lockstep world's
herder timeout never sees it silent. That covers discovery on a
lightly loaded host but guarantees nothing: only ``require_estop`` makes "a node that joins during a
stop starts stopped" hold whatever the order of discovery.

A node that commands robots (the herders' :class:`shepherd_herder.answering.Herders`) uses it so:
``cfg = declare_safety_params(node, robot)``, ``cfg.check()``, ``safety = Safety(node, cfg,
publish_zero, answer_held)``; for each input state ``safety.on_state()``, then hold the state while
``safety.settling()``, and answer zero while ``safety.stopped``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Callable

from std_msgs.msg import Bool

from shepherd_sim import topics
from shepherd_sim.ros_common import NodeConfigError, declare, steady_clock

ZERO_RATE_HZ = 10.0  # zero commands per second while the state is stale
CHECK_RATE_HZ = 50.0  # staleness checks per second (a whole multiple of ZERO_RATE_HZ)
ESTOP_SETTLE_S = 2.0  # the nodes' estop_settle_s: s after start that states wait for the e-stop's latched sample
ESTOP_SETTLE_MAX_S = 5.0  # ... and while a writer of /swarm/estop is known but its sample has not come


@dataclasses.dataclass(frozen=True)
class SafetyConfig:
    """``state_timeout_s``: s of wall time without a state before zero commands; ``require_estop``: stay
    stopped until an e-stop owner says ``off`` (and stop when it leaves); ``estop_settle_s``: s after the
    start that states wait for the latched e-stop sample (0: none; the nodes use :data:`ESTOP_SETTLE_S`)."""

    state_timeout_s: float = 0.5
    require_estop: bool = False
    estop_settle_s: float = 0.0

    def check(self) -> None:
        """NodeConfigError (one line) on a bad value."""
        if not (math.isfinite(self.state_timeout_s) and self.state_timeout_s > 0):
            raise NodeConfigError(
                f"parameter 'state_timeout_s' must be a positive number of seconds, got {self.state_timeout_s}"
            )


def declare_safety_params(node, robot: bool) -> SafetyConfig:
    """Declare ``state_timeout_s`` and ``require_estop`` (read-only) on ``node`` and return the settings;
    ``robot``: the node drives robots (the ``require_estop`` default). Checked with :meth:`SafetyConfig.check`."""
    return SafetyConfig(
        state_timeout_s=declare(
            node, "state_timeout_s", 0.5, "s without a state before zero commands go out at 10 Hz", read_only=True
        ),
        require_estop=declare(
            node,
            "require_estop",
            robot,
            "stay stopped until an e-stop owner (estop serve) says off (default: true for robots)",
            read_only=True,
        ),
        estop_settle_s=ESTOP_SETTLE_S if robot else 0.0,  # a simulated herder answers at once (lockstep timing)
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
    """Stale when the newest state is older than ``timeout_s`` (steady s); never before the first state."""

    def __init__(self, log, timeout_s: float) -> None:
        self.log, self.timeout_s = log, timeout_s
        self.last: float | None = None
        self.stale = False
        self.periods = 0  # stale periods so far

    def on_state(self, now: float) -> None:
        """A state arrived at ``now``."""
        if self.stale:
            self.log.info(f"states again after {now - self.last:.1f} s: answering them")
        self.last, self.stale = now, False

    def check(self, now: float) -> bool:
        """True while stale; logs the first check of each stale period."""
        if self.last is None or self.stale or now - self.last <= self.timeout_s:
            return self.stale
        self.stale = True
        self.periods += 1
        self.log.warning(
            f"no state for {now - self.last:.2f} s (state_timeout_s {self.timeout_s:g}): publishing zero commands "
            f"at {ZERO_RATE_HZ:g} Hz"
        )
        return True


class Safety:
    """The e-stop latch and the watchdog on ``node``; ``publish_zero()`` sends one zero command on
    every command topic and is called at :data:`ZERO_RATE_HZ` while the state is stale;
    ``on_settled()`` (optional) is called once when :meth:`settling` turns False."""

    def __init__(
        self,
        node,
        cfg: SafetyConfig,
        publish_zero: Callable[[], None],
        on_settled: Callable[[], None] | None = None,
    ) -> None:
        self.node, self.cfg, self.publish_zero, self.on_settled = node, cfg, publish_zero, on_settled
        log = node.get_logger()
        self.latch = EstopLatch(log, cfg.require_estop)
        self.watchdog = StateWatchdog(log, cfg.state_timeout_s)
        self.started = time.monotonic()
        self.writers = 0  # writers of /swarm/estop at the last check
        self.settled = cfg.require_estop or cfg.estop_settle_s <= 0
        self.zeros = 0  # zero commands sent by the watchdog
        self.ticks = 0
        self.latch.sub = node.create_subscription(Bool, topics.ESTOP, self.on_estop, topics.latched_qos())
        node.create_timer(1.0 / CHECK_RATE_HZ, self._tick, clock=steady_clock())
        if cfg.require_estop:
            log.info("require_estop: stopped until the e-stop owner says off (ros2 run shepherd_sim estop off)")

    @property
    def stopped(self) -> bool:
        """True while the e-stop zeroes every command."""
        return self.latch.stopped

    def settling(self) -> bool:
        """True while states must wait for the latched e-stop sample (see the module docstring)."""
        if self.settled:
            return False
        waited = time.monotonic() - self.started
        if self.latch.on is None and (
            waited < self.cfg.estop_settle_s or (self.writers > 0 and waited < ESTOP_SETTLE_MAX_S)
        ):
            return True
        self.settled = True
        if self.on_settled is not None:
            self.on_settled()
        return False

    def on_estop(self, msg: Bool) -> None:
        """A /swarm/estop sample."""
        self.latch.on_msg(msg)
        self.settling()

    def on_state(self) -> None:
        """Call for every input state."""
        self.watchdog.on_state(time.monotonic())

    def _tick(self) -> None:
        every = round(CHECK_RATE_HZ / ZERO_RATE_HZ)
        self.ticks += 1
        if self.ticks % every == 1 or every == 1:
            self.writers = self.node.count_publishers(topics.ESTOP)
            self.latch.check_owner(self.writers)
            self.settling()
        was_stale = self.watchdog.stale
        if not self.watchdog.check(time.monotonic()):
            return
        if not was_stale:
            self.ticks = 1  # the first zero now, then every ``every`` checks
        if self.ticks % every == 1 or every == 1:
            self.zeros += 1
            self.publish_zero()
