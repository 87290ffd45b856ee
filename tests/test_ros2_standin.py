"""The `ros2` stand-in's `run` (scripts/ros2_standin.py): a child stopped and continued with its whole
process group (SIGSTOP / SIGCONT, as the twin's freeze drills or a shell's Ctrl-Z do) still gets the
SIGINT forwarded afterwards, and the stand-in returns its exit code instead of dying with a traceback."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

STANDIN = Path(__file__).resolve().parents[1] / "scripts" / "ros2_standin.py"
CHILD = (
    "import signal, sys, time\n"
    "signal.signal(signal.SIGINT, lambda *a: sys.exit(7))\n"
    "print('ready', flush=True)\n"
    "time.sleep(60)\n"
)
RUNNER = (
    "import runpy, sys\n"
    f"m = runpy.run_path({str(STANDIN)!r})\n"
    f"sys.exit(m['_run_child']([sys.executable, '-c', {CHILD!r}]))\n"
)


def test_run_forwards_sigint_after_the_group_was_stopped_and_continued():
    proc = subprocess.Popen(
        [sys.executable, "-c", RUNNER],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        assert proc.stdout.readline().strip() == "ready"
        os.killpg(proc.pid, signal.SIGSTOP)
        time.sleep(2.0)  # longer than the stand-in's 0.5 s wait
        os.killpg(proc.pid, signal.SIGCONT)
        time.sleep(0.5)
        proc.send_signal(signal.SIGINT)  # to the stand-in only: it forwards it to the child
        _, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 7, err  # the child's own exit code, through the stand-in
    assert "Traceback" not in err, err
