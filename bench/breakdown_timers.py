"""Shared pieces of bench/training_breakdown.py and bench/evaluator_breakdown.py: exclusive timers wrapped
around a program's own functions, and the OUT.md / OUT.json writer.

A :class:`Pieces` clock wraps functions (by monkeypatching the attribute the program calls them through)
so that each call's wall and CPU time are charged to a named piece, exclusive of the time spent in other
wrapped calls nested inside it: the pieces of one run add up to at most its wall time, and the rest is
what no wrapper covers. The wrappers call the original function with the same arguments and return its
result unchanged, so the program behaves as without them (only slower by the timer calls, ~1 us each).
"""

from __future__ import annotations

import json
import statistics
import time
from pathlib import Path
from typing import Any, Callable


class Pieces:
    """Wall and CPU seconds, and call counts, per named piece (exclusive of nested wrapped calls)."""

    def __init__(self) -> None:
        self.wall: dict[str, float] = {}
        self.cpu: dict[str, float] = {}
        self.calls: dict[str, int] = {}
        self._stack: list[list[float]] = []  # per open call: [wall of nested calls, cpu of nested calls]
        self._undo: list[tuple[Any, str, Any]] = []

    def reset(self) -> None:
        """Zero every piece (between repeats); the wrappers stay in place."""
        self.wall, self.cpu, self.calls = {}, {}, {}

    def charge(self, name: str, wall: float, cpu: float) -> None:
        """Add ``wall`` and ``cpu`` seconds and one call to piece ``name``."""
        self.wall[name] = self.wall.get(name, 0.0) + wall
        self.cpu[name] = self.cpu.get(name, 0.0) + cpu
        self.calls[name] = self.calls.get(name, 0) + 1

    def timed(self, fn: Callable[..., Any], name: str | Callable[..., str]) -> Callable[..., Any]:
        """``fn`` wrapped: each call charged to ``name`` (or to ``name(*args, **kwargs)``, evaluated at the call)."""

        def wrapper(*args: Any, **kwargs: Any) -> Any:
            label = name(*args, **kwargs) if callable(name) else name
            self._stack.append([0.0, 0.0])
            w0, c0 = time.perf_counter(), time.process_time()
            try:
                return fn(*args, **kwargs)
            finally:
                wall, cpu = time.perf_counter() - w0, time.process_time() - c0
                nested = self._stack.pop()
                self.charge(label, wall - nested[0], cpu - nested[1])
                if self._stack:
                    self._stack[-1][0] += wall
                    self._stack[-1][1] += cpu

        wrapper.__wrapped__ = fn  # type: ignore[attr-defined]
        return wrapper

    def wrap(self, owner: Any, attr: str, name: str | Callable[..., str]) -> None:
        """Replace ``owner.attr`` (a module's function, a class's method) by its timed wrapper."""
        original = getattr(owner, attr)
        self._undo.append((owner, attr, original))
        setattr(owner, attr, self.timed(original, name))

    def unwrap(self) -> None:
        """Put every wrapped attribute back."""
        for owner, attr, original in reversed(self._undo):
            setattr(owner, attr, original)
        self._undo = []


def medians(rows: list[dict[str, float]]) -> dict[str, float]:
    """Per key, the median over ``rows`` (a key missing from a row counts as 0 there)."""
    keys = sorted({k for r in rows for k in r})
    return {k: statistics.median(r.get(k, 0.0) for r in rows) for k in keys}


def write_outputs(out: Path, markdown: list[str], record: dict[str, Any]) -> None:
    """Write ``out``.md (the lines of ``markdown``) and ``out``.json (``record``, indented); print the table."""
    out.parent.mkdir(parents=True, exist_ok=True)
    out.with_suffix(".md").write_text("\n".join(markdown) + "\n")
    out.with_suffix(".json").write_text(json.dumps(record, indent=2) + "\n")
    print("\n".join(markdown))
    print(f"wrote {out.with_suffix('.md')} and {out.with_suffix('.json')}")
