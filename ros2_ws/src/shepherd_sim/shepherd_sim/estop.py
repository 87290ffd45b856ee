"""`ros2 run shepherd_sim estop serve|on|off|status`: the lab's e-stop, a latch that holds while the lab runs.

A DDS transient-local sample lives with its writer: a process that publishes the stop and exits
takes it along, and a herder started later never sees it. So one long-lived process owns the latch:

- ``estop serve [--state on|off]`` is the owner: the one writer of ``/swarm/estop`` (std_msgs/Bool,
  reliable, transient local, depth 1). It starts ``on`` (stopped) unless ``--state off``, takes
  requests on ``/swarm/estop_request`` (std_msgs/Bool, reliable, volatile), publishes each change
  and logs it. It refuses to start (exit 2) when another writer of /swarm/estop is in the graph.
  Stopped by SIGINT/SIGTERM: exit 0; the herders then keep the last state they read, and those with
  ``require_estop`` stop (no owner, no stop to press). With ``--stdin`` (run in a terminal of its
  own, in the foreground) it reads its standard input: a line ``on`` or an empty line (Enter)
  stops, ``off`` releases; the fastest stop, with no process to start and nothing to discover.
- ``estop on`` / ``estop off`` send one request and return once the owner's latched state says
  so (exit 0), or exit 2 with one line when no owner answered within ``--timeout`` s.
- ``estop status`` prints ``on`` or ``off`` (the owner's latched state) and exits 1 for on, 0 for
  off, 2 when no owner answered within ``--timeout`` s.

Readers (herders, and any node that commands robots) use :class:`shepherd_sim.safety.EstopLatch`.
"""

from __future__ import annotations

import argparse
import queue
import sys
import threading
import time

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.utilities import remove_ros_args
from std_msgs.msg import Bool

from shepherd_sim import topics
from shepherd_sim.ros_common import fail, first_line, shutdown, spin_while

PROG = "estop"
DISCOVERY_S = 1.0  # serve: how long it looks for another owner before it writes the latch
STATES = ("on", "off")


class OneLineParser(argparse.ArgumentParser):
    """argparse that reports a usage error as one line (``estop: error: ...``), exit 2."""

    def error(self, message: str):  # noqa: D102
        self.exit(2, f"{PROG}: error: {message} (usage: estop serve|on|off|status)\n")


def parse_cli(argv: list[str]) -> argparse.Namespace:
    """The non-ROS arguments (argv without argv[0])."""
    parser = OneLineParser(prog=PROG, description="The lab's e-stop: a latch owner and its requests.")
    sub = parser.add_subparsers(dest="command", required=True)
    serve = sub.add_parser("serve", help="own the latched /swarm/estop for as long as it runs")
    serve.add_argument("--state", choices=STATES, default="on", help="the state it starts with (on)")
    serve.add_argument("--stdin", action="store_true", help="read lines from stdin: Enter or on stops, off releases")
    for name in ("on", "off", "status"):
        p = sub.add_parser(name, help=f"{name}: ask the owner" if name != "status" else "print the latched state")
        p.add_argument("--timeout", type=float, default=5.0, help="s to wait for the owner (5)")
    args = parser.parse_args(argv)
    if getattr(args, "timeout", 1.0) <= 0:
        parser.error(f"--timeout must be > 0, got {args.timeout}")
    return args


def request_qos() -> QoSProfile:
    """Reliable, volatile, keep last 10: requests to the owner (sent once its reader is matched)."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE)


class Owner:
    """The latch owner: the one writer of /swarm/estop."""

    def __init__(self, node, initial: bool) -> None:
        self.node, self.state = node, initial
        self.log = node.get_logger()
        self.pub = None
        self.error: str | None = None

    def start(self) -> None:
        """Become the writer (after discovery showed no other one) and publish the initial state."""
        others = self.node.count_publishers(topics.ESTOP)
        if others:
            self.error = f"another e-stop owner is running ({others} writer(s) on {topics.ESTOP}): use estop on|off"
            return
        self.pub = self.node.create_publisher(Bool, topics.ESTOP, topics.latched_qos())
        self.node.create_subscription(Bool, topics.ESTOP_REQUEST, self.on_request, request_qos())
        self.pub.publish(Bool(data=self.state))
        self.log.info(f"e-stop owner: {self._word()} (requests on {topics.ESTOP_REQUEST})")

    def _word(self) -> str:
        return "on (every command is zero)" if self.state else "off (commands go out)"

    def on_request(self, msg: Bool) -> None:
        """A request: publish the state asked for (again, if unchanged: the requester waits for it)."""
        self.set(bool(msg.data))

    def set(self, on: bool) -> None:
        """Publish ``on`` as the latched state, logging a change."""
        changed = on != self.state
        self.state = on
        self.pub.publish(Bool(data=self.state))
        if changed:
            self.log.warning(f"e-stop {self._word()}")


def read_lines(lines: queue.Queue) -> None:
    """Put every line of stdin on ``lines`` (a daemon thread; None at end of input)."""
    for line in sys.stdin:
        lines.put(line.strip().lower())
    lines.put(None)


def serve(node, executor, initial: bool, console: bool) -> int:
    """Run the owner until SIGINT/SIGTERM; with ``console``, stdin lines on / off / empty (on) too."""
    owner = Owner(node, initial)
    end = time.monotonic() + DISCOVERY_S
    spin_while(executor, lambda: time.monotonic() < end, 0.05)
    owner.start()
    if owner.error is not None:
        return fail(PROG, owner.error)
    if not console:
        spin_while(executor)
        return 0
    lines: queue.Queue = queue.Queue()
    threading.Thread(target=read_lines, args=(lines,), daemon=True).start()
    print("e-stop console: Enter or 'on' stops, 'off' releases", flush=True)
    while rclpy.ok():
        executor.spin_once(timeout_sec=0.01)
        while not lines.empty():
            line = lines.get()
            if line in ("", "on", "off"):
                owner.set(line != "off")
            elif line is not None:
                print(f"{PROG}: '{line}' ignored: Enter or 'on' stops, 'off' releases", file=sys.stderr, flush=True)
    return 0


def read_state(node, executor, timeout_s: float, wanted: bool | None = None, request=None) -> bool | None:
    """The owner's latched state (None: no owner answered within ``timeout_s``). With ``request`` (a
    publisher of /swarm/estop_request), sends ``wanted`` once the owner's reader is matched and waits
    until the latched state equals it."""
    seen: list[bool] = []
    node.create_subscription(Bool, topics.ESTOP, lambda m: seen.append(bool(m.data)), topics.latched_qos())
    end = time.monotonic() + timeout_s
    sent = request is None
    while time.monotonic() < end:
        if not sent and request.get_subscription_count() > 0:
            request.publish(Bool(data=wanted))
            sent = True
        if sent and seen and (wanted is None or seen[-1] == wanted):
            return seen[-1]
        executor.spin_once(timeout_sec=0.05)
    return None


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv if argv is None else argv
    try:
        cli = parse_cli(remove_ros_args(args=argv)[1:])
    except SystemExit as exc:
        return int(exc.code or 0)
    except Exception as exc:  # a malformed --ros-args block
        return fail(PROG, first_line(exc))
    try:
        rclpy.init(args=argv)
    except Exception as exc:
        return fail(PROG, f"invalid ROS arguments: {first_line(exc)}")
    node = None
    try:
        node = rclpy.create_node(PROG if cli.command == "serve" else f"estop_request_{time.monotonic_ns() % 10**9}")
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        if cli.command == "serve":
            return serve(node, executor, cli.state == "on", cli.stdin)
        wanted = None if cli.command == "status" else cli.command == "on"
        request = node.create_publisher(Bool, topics.ESTOP_REQUEST, request_qos()) if wanted is not None else None
        state = read_state(node, executor, cli.timeout, wanted, request)
        if state is None:
            what = "confirmed the request" if wanted is not None else "published its state"
            return fail(
                PROG,
                f"no e-stop owner {what} within {cli.timeout:g} s on {topics.ESTOP}: is `ros2 run shepherd_sim "
                "estop serve` running on this ROS_DOMAIN_ID?",
            )
        print("on" if state else "off", flush=True)
        if cli.command == "status":
            return 1 if state else 0
        return 0
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0 if cli.command == "serve" else 130
    finally:
        shutdown(node)


if __name__ == "__main__":
    sys.exit(main())
