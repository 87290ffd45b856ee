"""Realtime bookkeeping (stale, late and unanswered commands) and the herders' test-only command
faults, with made-up wall times (shepherd_sim.scheduling, no ROS needed)."""

from __future__ import annotations

import numpy as np
import pytest

from test_scheduling import DT, MAX_AGE, realtime, scheduling

NS = 10_000_000  # one period in ns


def test_stale_late_and_unanswered_commands_are_counted_per_herder():
    s = realtime(2)
    for k in range(4):  # states 0..3 go out, one per period
        s.published(k * NS, now=k * DT)
        if k < 3:
            s.on_command(0, k * NS, np.array([1.0, 0.0]), now=k * DT + 0.002)  # herder 0 answers 0..2 at once
        s.tick(now=k * DT + 0.005)
    s.on_command(1, 0, np.array([0.0, 1.0]), now=4 * DT)  # herder 1 answers state 0 only, after state 3 is out
    s.on_command(1, 0, np.array([0.0, 1.0]), now=4 * DT + 0.001)  # the same state again: not a second answer
    c = s.counters()
    assert c["published_states"] == 4
    assert c["unanswered_states"] == [1, 3]
    assert c["late_commands"] == [0, 2]
    # herder 1 had no command at any of the 4 ticks: stale (zero used) each time; herder 0 was always fresh
    assert c["stale_commands"] == [0, 4]
    s.new_episode()
    assert s.counters() == {
        "stale_commands": [0, 0],
        "late_commands": [0, 0],
        "unanswered_states": [0, 0],
        "published_states": 0,
    }


def test_a_command_older_than_max_age_is_stale_at_the_tick():
    s = realtime(1)
    s.published(0, now=0.0)
    s.on_command(0, 0, np.array([1.0, 1.0]), now=0.001)
    commands, _ = s.tick(now=0.001 + MAX_AGE + 0.001)
    assert commands.tolist() == [[0.0, 0.0]] and s.counters()["stale_commands"] == [1]


def test_lockstep_has_no_realtime_counters():
    from test_scheduling import lockstep

    assert lockstep(2).counters() == {}


def test_faults_drop_the_given_fraction_reproducibly():
    runs = []
    for _ in range(2):
        f = scheduling.CommandFaults(drop_rate=0.3, seed=7)
        runs.append([bool(f.submit(k, now=0.0)) for k in range(10_000)])
        assert f.dropped == runs[-1].count(False)
    assert runs[0] == runs[1]
    assert 0.28 < runs[0].count(False) / 10_000 < 0.32


def test_faults_delay_and_keep_order():
    f = scheduling.CommandFaults(delay_s=0.02)
    assert f.submit("a", now=0.0) == [] and f.submit("b", now=0.01) == []
    assert f.due(0.019) == [] and f.due(0.02) == ["a"]
    assert f.submit("c", now=0.031) == ["b"] and f.due(0.052) == ["c"] and f.delayed == 3
    assert scheduling.CommandFaults().submit("x", now=0.0) == ["x"] and not scheduling.CommandFaults().active


@pytest.mark.parametrize("drop, delay", [(-0.1, 0.0), (1.5, 0.0), (0.0, -1.0), (0.0, float("nan"))])
def test_faults_reject_bad_values(drop, delay):
    with pytest.raises(ValueError, match="fault_"):
        scheduling.CommandFaults(drop, delay)
