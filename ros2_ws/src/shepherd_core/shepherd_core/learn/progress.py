"""The trainer's progress display: env steps so far / total, env steps/s, success so far and the ETA.

On a terminal it is a tqdm bar; written to a file or a pipe (a log, CI, ``nohup``) it is one plain
line per ``every_s`` seconds of wall time, and one for the last update, so that a log reads line by
line instead of holding a bar's carriage returns (``scripts/train --preset fast --total-steps 196608``)::

    runs/fast_short: 197k/197k env steps (100%), 16159 steps/s, success 1.000 (last 2 episodes), \
return -367.8, episodes 2, elapsed 12s, ETA 0s

Steps/s is the rate since the end of this process's first update (the first update, which holds
the warm-up, counts only on the first line), and the ETA is the remaining steps of this phase at
that rate. ``progress.csv``'s ``steps_per_s`` is the run's mean rate, first update included.
"""

from __future__ import annotations

import math
import sys
import time
from typing import TextIO

RECENT_EPISODES = 200  # the episodes behind the success and return the trainer shows and logs


def duration(seconds: float) -> str:
    """``seconds`` [s] as ``1h02m03s``, ``2m03s`` or ``3s``; ``?`` where it is unknown (nan, inf)."""
    if not math.isfinite(seconds):
        return "?"
    s = max(0, int(round(seconds)))
    h, rest = divmod(s, 3600)
    m, s = divmod(rest, 60)
    if h:
        return f"{h}h{m:02d}m{s:02d}s"
    return f"{m}m{s:02d}s" if m else f"{s}s"


def count(steps: float) -> str:
    """An env-step count as ``950``, ``32.8k``, ``3.28M`` (3 significant digits above 1000)."""
    for scale, suffix in ((1e9, "G"), (1e6, "M"), (1e3, "k")):
        if abs(steps) >= scale:
            return f"{steps / scale:.3g}{suffix}"
    return f"{steps:.0f}"


def progress_line(
    label: str,
    steps: int,
    total: int,
    steps_per_s: float,
    success: float,
    episode_return: float,
    episodes: int,
    recent: int,
    elapsed_s: float,
    eta_s: float,
) -> str:
    """One progress line: ``label``, env steps / total, env steps/s, the success rate (a fraction; nan before
    the first finished episode) and mean return of the last ``recent`` finished episodes (at most
    RECENT_EPISODES), the episodes finished in all, and the elapsed and remaining wall time [s]."""
    pct = 100.0 * steps / total if total else 100.0
    if recent and not math.isnan(success):
        finished = f"success {success:.3f} (last {recent} episodes), return {episode_return:.1f}"
    else:
        finished = "success n/a (no episode finished)"
    return (
        f"{label}: {count(steps)}/{count(total)} env steps ({pct:.0f}%), {steps_per_s:.0f} steps/s, "
        f"{finished}, episodes {episodes}, elapsed {duration(elapsed_s)}, ETA {duration(eta_s)}"
    )


class Progress:
    """Progress of one training phase, shown on ``stream`` (default stderr) as a bar on a terminal and as
    plain lines every ``every_s`` seconds [s] otherwise (0: a line per update); ``enabled=False`` shows
    nothing."""

    def __init__(
        self,
        label: str,
        total: int,
        initial: int = 0,
        enabled: bool = True,
        every_s: float = 10.0,
        stream: TextIO | None = None,
    ) -> None:
        self.label, self.total, self.initial, self.every_s = label, total, initial, every_s
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self._t0 = time.monotonic()
        self._last_line = -math.inf
        self._first: tuple[float, int] | None = None  # (time [s], env steps) at the end of the first update
        self._bar = None
        if enabled and getattr(self.stream, "isatty", lambda: False)():
            from tqdm import tqdm

            self._bar = tqdm(
                total=total,
                initial=initial,
                desc=label,
                unit="step",
                unit_scale=True,
                dynamic_ncols=True,
                file=self.stream,
            )

    def update(self, steps: int, success: float, episode_return: float, episodes: int, recent: int) -> None:
        """Show the state after an update: ``steps`` env steps done in all (this phase), the success rate
        (fraction) and mean return of the last ``recent`` finished episodes, ``episodes`` finished in all."""
        if not self.enabled:
            return
        if self._bar is not None:
            self._bar.update(steps - self._bar.n)
            self._bar.set_postfix(
                {"success": f"{success:.3f}", "return": f"{episode_return:.1f}", "episodes": episodes}
            )
            return
        now = time.monotonic()
        since = self._first if self._first is not None else (self._t0, self.initial)
        if self._first is None:
            self._first = (now, steps)
        if now - self._last_line < self.every_s and steps < self.total:
            return
        self._last_line = now
        elapsed = now - self._t0
        rate = (steps - since[1]) / (now - since[0]) if now > since[0] else math.nan
        eta = (self.total - steps) / rate if rate > 0 else math.nan
        line = progress_line(
            self.label, steps, self.total, rate, success, episode_return, episodes, recent, elapsed, eta
        )
        print(line, file=self.stream, flush=True)

    def close(self) -> None:
        """End the display (closes the bar)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
