"""The twin's drills, judged from robot_sim's trace (shepherd_bringup.twin_drills), on synthetic traces:
the e-stop's stop time (every robot below 1 cm/s from then until off), the late herder's top speed,
motion after off; the frozen bridge's zero time (every newest command zero until SIGCONT); the frozen
herder's base stop. A drill that never acted is reported as not done."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.ros  # shepherd_bringup is not in check_core's venv

T = np.round(np.arange(0.0, 10.0, 0.01), 2)  # 100 Hz captures, s


def _trace(path, speeds: dict, cmds: dict) -> None:
    names = list(speeds)
    header = ",".join(["t_s"] + [f"{n}_speed" for n in names] + [f"{n}_cmd" for n in names])
    rows = np.column_stack([T] + [speeds[n] for n in names] + [cmds[n] for n in names])
    np.savetxt(path, rows, delimiter=",", header=header, comments="", fmt="%.6g")


def test_first_held_is_the_start_of_the_last_run_that_lasts_to_the_end():
    from shepherd_bringup.twin_drills import first_held

    ok = (T < 2.0) | (T >= 3.5)
    assert first_held(T, ok, 1.0, 8.0) == pytest.approx(2.5)  # from 3.5, not 1.0
    assert first_held(T, np.ones_like(T, bool), 1.0, 8.0) == 0.0
    assert first_held(T, T < 5.0, 1.0, 8.0) is None  # not held at the end


def test_estop_drill_measures_the_stop_the_late_herder_and_the_release(tmp_path):
    from shepherd_bringup.twin_drills import Drill

    drill = Drill("estop", 8.0, 3.0, 2)
    assert drill.late == 1 and drill.serve_args()[-1] == "--stdin"
    drill.times.update(begin=2.0, late_start=3.0, late_ready=5.0, end=7.0)
    moving = np.where((T > 2.3) & (T < 7.2), 0.0, 0.3)
    late = np.where(T < 7.1, 0.0, 0.3)  # never moves before off
    _trace(tmp_path / "t.csv", {"herder_0": moving, "herder_1": late}, {"herder_0": moving, "herder_1": late})
    m = drill.measure(tmp_path / "t.csv")
    assert m["drill_done"] and m["stop_s"] == pytest.approx(0.31, abs=0.011)
    assert m["late_max_speed"] == 0.0 and m["moved_after_off"]


def test_bridge_and_herder_drills(tmp_path):
    from shepherd_bringup.twin_drills import Drill

    cmd = np.where((T > 2.55) & (T < 5.2), 0.0, 1.0)
    speed = np.where(T > 2.9, 0.0, 0.5)
    _trace(tmp_path / "t.csv", {"herder_0": speed, "target_0": speed}, {"herder_0": cmd, "target_0": cmd})
    bridge = Drill("bridge_stop", 8.0, 3.0, 1)
    bridge.times.update(begin=2.0, end=5.0)
    m = bridge.measure(tmp_path / "t.csv")
    assert m["zero_s"] == pytest.approx(0.56, abs=0.011) and m["zero_held"]
    herder = Drill("herder_stop", 8.0, 3.0, 1)
    herder.times.update(begin=2.0)
    assert herder.measure(tmp_path / "t.csv")["base_stop_s"] == pytest.approx(0.91, abs=0.011)
    assert Drill("estop", 8.0, 3.0, 2).measure(tmp_path / "t.csv") == {"drill": "estop", "drill_done": False}
    assert Drill("none", 8.0, 3.0, 2).measure(tmp_path / "t.csv") == {}


def test_twin_loop_delay_sums_latency_pose_period_step_and_braking():
    from shepherd_bringup.twin import parse_args, twin_params

    p = twin_params(parse_args(["--time-scale", "2", "--latency-ms", "50"]))
    assert p.loop_delay_s == pytest.approx(0.05 + 0.01 + 0.02 + 1.2 / 20)
    assert p.delay_gain_cap == pytest.approx(2 / (np.e * 0.14))


def test_an_interrupt_inside_a_numba_call_is_the_interrupt():
    from shepherd_sim.ros_common import caused_by_interrupt

    try:
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:
            raise SystemError("returned a result with an exception set") from exc
    except SystemError as exc:
        assert caused_by_interrupt(exc)
    assert not caused_by_interrupt(ValueError("x"))


def test_stop_kills_what_a_process_left_in_its_group_and_names_it(tmp_path):
    """A leader that exits leaving a child in its group (a node whose ros2 run died) is reported,
    and the child is killed: nothing of a run outlives it."""
    import os
    import sys
    import time

    from shepherd_bringup.launcher import Proc, stop

    pid_file = tmp_path / "child.pid"
    leader = (
        "import subprocess, sys, time\n"
        f"c = subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(120)'])\n"
        f"open({str(pid_file)!r}, 'w').write(str(c.pid))\n"
    )  # the leader exits at once; its child sleeps on in the group
    orphaning = Proc("orphaning", [sys.executable, "-c", leader], dict(os.environ), tmp_path)
    clean = Proc("clean", [sys.executable, "-c", "pass"], dict(os.environ), tmp_path)
    end = time.monotonic() + 20
    while (orphaning.poll() is None or not pid_file.exists()) and time.monotonic() < end:
        time.sleep(0.05)
    child = int(pid_file.read_text())
    assert stop([orphaning, clean], 1.0) == ["orphaning"]
    time.sleep(0.2)
    assert not Path(f"/proc/{child}").exists() or "Z" in Path(f"/proc/{child}/stat").read_text().split()[2]
