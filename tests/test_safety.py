"""The safety rules without a ROS graph: the stale-state watchdog, the e-stop latch (require_estop, a
lost owner), and the pose bridge's clock-skew check (arrival - stamp) with its clamp of future stamps."""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.ros


class Log:
    """A logger that keeps what it was told."""

    def __init__(self) -> None:
        self.lines: list[tuple[str, str]] = []

    def info(self, text: str) -> None:
        self.lines.append(("info", text))

    def warning(self, text: str) -> None:
        self.lines.append(("warning", text))

    def error(self, text: str) -> None:
        self.lines.append(("error", text))


def test_watchdog_is_stale_after_the_timeout_logs_once_and_resumes():
    from shepherd_sim.safety import StateWatchdog

    log = Log()
    dog = StateWatchdog(log, 0.5)
    assert not dog.check(100.0)  # no state yet: nothing commanded, nothing to stop
    dog.on_state(0.0)
    assert not dog.check(0.4)
    assert dog.check(0.6) and dog.check(0.7) and dog.check(5.0)
    assert [kind for kind, _ in log.lines] == ["warning"] and "no state for 0.60 s" in log.lines[0][1]
    dog.on_state(5.1)
    assert not dog.check(5.2) and dog.periods == 1 and "states again after 5.1 s" in log.lines[-1][1]


def test_estop_latch_arms_or_requires_an_owner():
    from std_msgs.msg import Bool

    from shepherd_sim.safety import EstopLatch

    free, strict = EstopLatch(Log(), require=False), EstopLatch(Log(), require=True)
    assert not free.stopped and strict.stopped  # no owner yet
    for latch in (free, strict):
        latch.on_msg(Bool(data=True))
        assert latch.stopped
        latch.on_msg(Bool(data=False))
        assert not latch.stopped
        latch.check_owner(0)  # the owner left the graph
    assert not free.stopped and strict.stopped and "e-stop owner gone" in strict.log.lines[-1][1]
    strict.on_msg(Bool(data=False))  # back
    assert not strict.stopped


def test_clock_skew_warns_once_with_the_median_offset():
    from shepherd_sim.pose_tracking import SKEW_MIN_SAMPLES, ClockSkew

    ok = ClockSkew(0.3, 0.05)
    assert all(ok.add(20_000_000) is None for _ in range(500))  # 20 ms of latency: in sync
    for offset, says in ((2.0, "+2.000 s after"), (-2.0, "-2.000 s after")):
        skew = ClockSkew(0.3, 0.05)
        got = [skew.add(round(offset * 1e9) + k) for k in range(10 * SKEW_MIN_SAMPLES)]
        warnings = [w for w in got if w is not None]
        assert len(warnings) == 1 and says in warnings[0] and "stamp_source:=arrival" in warnings[0], warnings


def test_future_stamps_count_as_their_arrival():
    from shepherd_core.params import load_params
    from shepherd_sim.lab_layout import load_lab_layout
    from shepherd_sim.pose_messages import PlanarPose
    from shepherd_sim.pose_tracking import PoseTracker
    from shepherd_core.paths import repo_root

    layout = load_lab_layout(str(repo_root() / "config" / "lab_example.yaml"), load_params())
    tracker = PoseTracker(layout, 0.3)
    now = 10**12
    tracker.on_pose("herder", 0, PlanarPose(now + 2 * 10**9, layout.frame, 1.5, 1.0, 0.0), now)
    assert tracker.fresh("herder", now + 200_000_000)[0]
    assert not tracker.fresh("herder", now + 400_000_000)[0]  # stale 0.3 s after it arrived, not 2.3 s
    arrival = PoseTracker(layout, 0.3, stamp_source="arrival")
    arrival.on_pose("herder", 0, PlanarPose(now - 5 * 10**9, layout.frame, 1.5, 1.0, 0.0), now)
    assert arrival.fresh("herder", now)[0] and np.isclose(arrival.agents["herder"].stamp_ns[0], now)


def test_estop_bad_arguments_are_one_line_exit_2(capsys):
    from shepherd_sim.estop import main

    for argv in (["estop"], ["estop", "bogus"], ["estop", "on", "--timeout", "0"]):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("estop: error:"), err
