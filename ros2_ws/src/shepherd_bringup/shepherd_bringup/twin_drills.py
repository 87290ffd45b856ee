"""The twin's fault drills (`scripts/twin --drill ...`): a stop, a frozen bridge, a frozen herder.

Each drill acts once lab time (the bridge's state) reaches ``--drill-at-s``, and is judged from
robot_sim's trace (``trace.csv``: per pose capture, every robot's speed in m/s and its newest
command; :mod:`shepherd_sim.robot_sim`). Times are the host's steady clock (``time.monotonic``).

- ``estop``: the e-stop owner (``estop serve --stdin``) reads ``on``; 1 s later the last herder's
  process starts (it was held back: its robot stands, a herder that never joined); once it is up and
  ``--drill-hold-s`` more seconds passed, ``off``. Measured: ``stop_s`` (from ``on`` until every robot
  is below :data:`STILL_M_S` and stays so until ``off``), ``late_max_speed`` (the late herder's robot
  between its start and ``off``, m/s) and ``moved_after_off`` (some robot above STILL_M_S after ``off``).
- ``bridge_stop``: the pose bridge's node process gets SIGSTOP, then SIGCONT ``--drill-hold-s`` s
  later. Measured: ``zero_s`` (from SIGSTOP until every robot's newest command is zero, for herders
  and targets alike: the herders' and the target driver's watchdogs) and ``zero_held`` (they stay zero
  until SIGCONT).
- ``herder_stop``: herder 0's node process gets SIGSTOP for the rest of the episode (SIGCONT before
  the stop). Measured: ``base_stop_s`` (from SIGSTOP until its robot is below STILL_M_S: the base
  timeout plus the braking).
"""

from __future__ import annotations

import contextlib
import csv
import os
import signal
import time
from pathlib import Path

import numpy as np

from shepherd_bringup.launcher import Proc

DRILLS = ("none", "estop", "bridge_stop", "herder_stop")
STILL_M_S = 0.01  # m/s: a robot below this is still (the e-stop row's 1 cm/s)
LATE_START_S = 1.0  # s after "on" that the late herder's process starts


def read_trace(path: Path) -> tuple[np.ndarray, dict[str, np.ndarray], dict[str, np.ndarray]]:
    """robot_sim's trace: t (T,) s, speed {robot: (T,) m/s}, newest command {robot: (T,)}."""
    with open(path) as f:
        header = next(csv.reader(f))
    rows = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    cols = {name: rows[:, c] if len(rows) else np.zeros(0) for c, name in enumerate(header)}
    speed = {n[: -len("_speed")]: v for n, v in cols.items() if n.endswith("_speed")}
    cmd = {n[: -len("_cmd")]: v for n, v in cols.items() if n.endswith("_cmd")}
    return cols["t_s"], speed, cmd


def first_held(t: np.ndarray, ok: np.ndarray, start: float, end: float) -> float | None:
    """The first time in [start, end] from which ``ok`` (T,) holds until ``end``, minus ``start``, s;
    None when it never does."""
    inside = (t >= start) & (t <= end)
    idx = np.flatnonzero(inside)
    if not len(idx) or not ok[idx[-1]]:
        return None
    bad = idx[~ok[idx]]
    first = idx[0] if not len(bad) else bad[-1] + 1
    return float(t[first] - start)


class Drill:
    """One drill of one episode: what it holds back, what it does at which time, and its measures."""

    def __init__(self, name: str, at_s: float, hold_s: float, num_herders: int) -> None:
        self.name, self.at_s, self.hold_s = name, at_s, hold_s
        self.late = num_herders - 1 if name == "estop" else None  # the herder started during the stop
        self.times: dict[str, float] = {}
        self.frozen: Proc | None = None

    def serve_args(self) -> list[str]:
        """The e-stop owner's arguments (the estop drill writes to its stdin)."""
        return ["serve", "--state", "off"] + (["--stdin"] if self.name == "estop" else [])

    def tick(self, t_lab: float, procs: dict[str, Proc], start_late) -> str | None:
        """Act at lab time ``t_lab``; ``start_late()`` starts the held-back herder and returns its Proc.
        Returns a fault phrase, or None."""
        now = time.monotonic()
        if self.name == "none" or t_lab < self.at_s and "begin" not in self.times:
            return None
        if "begin" not in self.times:
            self.times["begin"] = now
            return self._begin(procs)
        if self.name == "estop":
            return self._estop_step(now, procs, start_late)
        if self.name == "bridge_stop" and "end" not in self.times and now >= self.times["begin"] + self.hold_s:
            self.times["end"] = time.monotonic()
            _node_signal(procs["pose_bridge"], signal.SIGCONT)
        return None

    def _begin(self, procs: dict[str, Proc]) -> str | None:
        if self.name == "estop":
            return _write_line(procs["estop"], "on")
        self.frozen = procs["pose_bridge" if self.name == "bridge_stop" else "herder_0"]
        _node_signal(self.frozen, signal.SIGSTOP)
        return None

    def _estop_step(self, now: float, procs: dict[str, Proc], start_late) -> str | None:
        if "late_start" not in self.times and now >= self.times["begin"] + LATE_START_S:
            self.times["late_start"] = now
            procs[f"herder_{self.late}"] = start_late()
        late = procs.get(f"herder_{self.late}")
        if (
            late is not None
            and "late_ready" not in self.times
            and "] [herder_" in late.log_path.read_text(errors="replace")
        ):
            self.times["late_ready"] = now
        if "late_ready" in self.times and "end" not in self.times and now >= self.times["late_ready"] + self.hold_s:
            self.times["end"] = now
            return _write_line(procs["estop"], "off")
        return None

    def release(self) -> None:
        """Before the episode's processes stop: a frozen process continues (so that it can exit)."""
        if self.frozen is not None:
            _node_signal(self.frozen, signal.SIGCONT)

    def measure(self, trace_path: Path) -> dict:
        """The drill's measures (module doc) from robot_sim's trace; {} for ``none``."""
        if self.name == "none":
            return {}
        out: dict = {"drill": self.name, "drill_done": "begin" in self.times and self._complete()}
        if not out["drill_done"] or not trace_path.exists():
            return out
        t, speed, cmd = read_trace(trace_path)
        begin, end = self.times["begin"], self.times.get("end", float(t[-1]) if len(t) else 0.0)
        if self.name == "estop":
            still = np.all([v < STILL_M_S for v in speed.values()], axis=0)
            late = speed[f"herder_{self.late}"]
            during = (t >= self.times["late_start"]) & (t <= end)
            out.update(
                stop_s=first_held(t, still, begin, end),
                late_max_speed=float(late[during].max(initial=0.0)),
                moved_after_off=bool(np.any(~still[t > end])),
            )
        elif self.name == "bridge_stop":
            zero = np.all([v == 0.0 for v in cmd.values()], axis=0)
            out.update(zero_s=first_held(t, zero, begin, end))
            out["zero_held"] = out["zero_s"] is not None
        else:
            out.update(base_stop_s=first_held(t, speed["herder_0"] < STILL_M_S, begin, float(t[-1])))
        return out

    def _complete(self) -> bool:
        return self.name == "herder_stop" or "end" in self.times


def node_pids(pid: int) -> list[int]:
    """The processes that run the node started as ``pid``: the leaves of its process tree (``ros2 run``
    runs the node as its child; a process without children is the node itself)."""
    try:
        tasks = Path(f"/proc/{pid}/task").iterdir()
        children = [int(c) for t in tasks for c in (t / "children").read_text().split()]
    except OSError:
        return []
    return [leaf for c in children for leaf in node_pids(c)] or [pid]


def _node_signal(proc: Proc, sig: int) -> None:
    """Send ``sig`` to the node's own process (not ``ros2 run``, which forwards only INT/TERM/HUP)."""
    if proc.poll() is None:
        for pid in node_pids(proc.popen.pid):
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, sig)


def _write_line(proc: Proc, line: str) -> str | None:
    try:
        proc.popen.stdin.write(f"{line}\n".encode())
        proc.popen.stdin.flush()
    except (OSError, AttributeError) as exc:
        return f"could not write {line!r} to the e-stop owner: {exc}"
    return None
