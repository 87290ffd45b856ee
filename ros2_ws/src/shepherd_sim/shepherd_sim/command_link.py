"""A herder's side of the state -> command link: which QoS it reads states with, and the test-only
fault injection on the commands it sends.

ROS parameters (declared on the herder's node, read-only):
  realtime         false (default): read every state (reliable, deep history; lockstep needs every
                   answer); true: read the freshest state only (best effort, keep last 1, see
                   :func:`shepherd_sim.topics.fresh_qos`), for a world in realtime mode
  fault_drop_rate  TEST ONLY: drop each command with this probability (0..1, default 0)
  fault_delay_s    TEST ONLY: send each command this many seconds late (default 0; 1 ms resolution)
  fault_seed       TEST ONLY: seed of the drops (default -1: the herder id)
The fault parameters exist to measure how the realtime world copes with lost and late commands
(bench/realtime_faults.py, tests/test_realtime_faults.py); a herder with either set says so in its log.
"""

from __future__ import annotations

import time

from shepherd_sim import topics
from shepherd_sim.ros_common import NodeConfigError, declare, steady_clock
from shepherd_sim.scheduling import CommandFaults

RELEASE_PERIOD_S = 0.001  # how often delayed commands are checked


class CommandLink:
    """Declares the link parameters on ``node``; ``state_qos`` for the state subscription and
    ``publish(pub, msg)`` for every command (through the fault injection when it is set).

    A bad parameter value does not raise: ``error`` holds its one-line message (the herder then
    exits 2 with it) and the link works without faults.
    """

    def __init__(self, node, herder_id: int) -> None:
        self.error: str | None = None
        self.faults = CommandFaults()
        try:
            self.realtime = declare(
                node,
                "realtime",
                False,
                "read the freshest state only (best effort; for a realtime world)",
                read_only=True,
            )
            drop = declare(
                node, "fault_drop_rate", 0.0, "TEST ONLY: probability of dropping each command", read_only=True
            )
            delay = declare(node, "fault_delay_s", 0.0, "TEST ONLY: seconds each command is held back", read_only=True)
            seed = declare(
                node, "fault_seed", -1, "TEST ONLY: seed of the command drops (-1: the herder id)", read_only=True
            )
            self.faults = CommandFaults(drop, delay, herder_id if seed < 0 else seed)
        except NodeConfigError as exc:
            self.error, self.realtime = str(exc), False
        except ValueError as exc:
            self.error = f"parameter {exc}"
        self.state_qos = topics.fresh_qos() if self.realtime else topics.stream_qos()
        self._pub = None
        if self.faults.delay_s > 0:
            node.create_timer(RELEASE_PERIOD_S, self._release, clock=steady_clock())
        if self.faults.active:
            node.get_logger().warning(
                f"TEST-ONLY fault injection: dropping {self.faults.drop_rate:.0%} of the commands, "
                f"delaying the others by {self.faults.delay_s:g} s"
            )

    def publish(self, pub, msg) -> None:
        """Send ``msg`` on ``pub`` now, or drop or delay it as the fault injection says."""
        if not self.faults.active:
            pub.publish(msg)
            return
        self._pub = pub
        for m in self.faults.submit(msg, time.monotonic()):
            pub.publish(m)

    def _release(self) -> None:
        if self._pub is not None:
            for m in self.faults.due(time.monotonic()):
                self._pub.publish(m)
