"""Small rclpy helpers shared by the nodes: typed parameters, executors, errors, shutdown, clocks.

Message/array conversions (stamps included) are in :mod:`shepherd_sim.conversions`.
"""

from __future__ import annotations

import sys
import time
from typing import Any, Iterable

import rclpy
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.experimental import EventsExecutor

EXECUTORS = ("events", "single")


class NodeConfigError(ValueError):
    """A node parameter or input file is invalid; the message is one line."""


def fail(prog: str, message: str, code: int = 2) -> int:
    """Print ``prog: error: message`` on stderr (one line) and return ``code`` for sys.exit."""
    print(f"{prog}: error: {message}", file=sys.stderr, flush=True)
    return code


def first_line(exc: BaseException) -> str:
    """``ExceptionType: first line of its message``, for a one-line error report."""
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0] if text else ''}"


def shutdown(node=None) -> None:
    """Destroy ``node`` (if not None) and shut the default rclpy context down (no-op if already down)."""
    if node is not None:
        node.destroy_node()
    rclpy.try_shutdown()


def declare(node, name: str, default: Any, description: str = "", read_only: bool = False) -> Any:
    """Declare a parameter whose type follows ``default`` and return its value.

    Declared with dynamic typing so that an integer given for a float parameter (``-p dt:=1``)
    is accepted; the value is then checked here and a wrong type raises NodeConfigError.
    """
    descriptor = ParameterDescriptor(description=description, read_only=read_only, dynamic_typing=True)
    value = node.declare_parameter(name, default, descriptor).value
    return coerce(name, value, type(default))


def coerce(name: str, value: Any, kind: type) -> Any:
    """``value`` as ``kind`` (bool, int, float or str), or NodeConfigError naming the parameter."""
    if kind is bool:
        if isinstance(value, bool):
            return value
    elif kind is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
    elif kind is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
    elif kind is str:
        if isinstance(value, str):
            return value
    else:
        return value
    raise NodeConfigError(f"parameter '{name}' must be {kind.__name__}, got {type(value).__name__} {value!r}")


def make_executor(name: str, context=None):
    """The executor named ``name``: 'events' (rclpy.experimental.EventsExecutor) or 'single'."""
    if name == "events":
        return EventsExecutor(context=context)
    if name == "single":
        return SingleThreadedExecutor(context=context)
    raise NodeConfigError(f"parameter 'executor' must be one of {', '.join(EXECUTORS)}, got {name!r}")


def spin_while(executor, keep_going=lambda: True, period_s: float = 0.1) -> None:
    """Spin ``executor`` while rclpy is ok and ``keep_going()``.

    Uses spin_once with a timeout on purpose: with the rclpy 7.1.6 wheel, EventsExecutor.spin()
    and spin_until_future_complete() without a timeout busy-loop holding the GIL (a full core
    while idle, signals never handled); spin_once(timeout_sec) idles and stays interruptible. A
    Ctrl-C (SIGINT) that lands inside a numba-compiled call reaches the callback as a SystemError
    caused by the KeyboardInterrupt, and one during a message take as a RuntimeError: an exception
    caused by the interrupt, or followed by the context's shutdown, is raised as the
    KeyboardInterrupt it is, so the node stops as it does on any other SIGINT.
    """
    while rclpy.ok() and keep_going():
        try:
            executor.spin_once(timeout_sec=period_s)
        except Exception as exc:
            if caused_by_interrupt(exc) or shut_down_soon():
                raise KeyboardInterrupt from exc
            raise


def shut_down_soon(wait_s: float = 0.5) -> bool:
    """True when the default context is, or within ``wait_s`` s goes, down: rclpy shuts it down for
    a SIGINT/SIGTERM on a thread of its own, so an exception that the signal caused in a callback
    (e.g. a message take cut short) can come first."""
    end = time.monotonic() + wait_s
    while rclpy.ok() and time.monotonic() < end:
        time.sleep(0.01)
    return not rclpy.ok()


def caused_by_interrupt(exc: BaseException | None) -> bool:
    """True when a KeyboardInterrupt is in ``exc``'s chain of causes and contexts."""
    seen: set[int] = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


def wait_for_all_acked(publishers: Iterable, timeout_s: float) -> str | None:
    """Block until every reliable reader acknowledged every message of ``publishers`` (at most
    ``timeout_s`` in all), so slow readers get the last messages before the process exits.
    Returns None, or the topic of the first publisher still unacknowledged at the timeout."""
    end = time.monotonic() + timeout_s
    for pub in publishers:
        left = end - time.monotonic()
        if left <= 0 or not pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9))):
            return pub.topic_name
    return None


def steady_clock():
    """A steady (wall, monotonic) rclpy clock: node timers keep wall time even with use_sim_time."""
    return Clock(clock_type=ClockType.STEADY_TIME)
