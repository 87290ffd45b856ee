"""The world's stepping rules (shepherd_sim.scheduling) with made-up wall times, no ROS needed."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

try:
    from shepherd_sim import scheduling
except ImportError:  # a plain venv without the ROS packages: the module itself is pure Python
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "ros2_ws" / "src" / "shepherd_sim"))
    from shepherd_sim import scheduling

HERDER_TIMEOUT, STARTUP_TIMEOUT, MAX_AGE, DT = 2.0, 10.0, 0.05, 0.01
U = [np.array([0.5, -0.5]), np.array([1.0, 2.0]), np.array([-3.0, 0.25])]


def lockstep(n: int = 3, found=None) -> "scheduling.Lockstep":
    s = scheduling.Lockstep(n, HERDER_TIMEOUT, STARTUP_TIMEOUT, now=0.0)
    s.start(np.ones(n, dtype=bool) if found is None else np.asarray(found), now=0.0)
    s.new_episode()
    return s


def realtime(n: int = 3, found=None) -> "scheduling.Realtime":
    s = scheduling.Realtime(n, HERDER_TIMEOUT, STARTUP_TIMEOUT, MAX_AGE, DT, now=0.0)
    s.start(np.ones(n, dtype=bool) if found is None else np.asarray(found), now=0.0)
    s.new_episode()
    return s


# --- startup --------------------------------------------------------------------------------


def test_startup_ends_when_all_found_or_after_the_timeout():
    s = scheduling.Lockstep(2, HERDER_TIMEOUT, STARTUP_TIMEOUT, now=100.0)
    assert not s.startup_over(False, 100.0 + STARTUP_TIMEOUT - 0.01)
    assert s.startup_over(True, 100.5)
    assert s.startup_over(False, 100.0 + STARTUP_TIMEOUT)


def test_herders_not_found_at_startup_start_inactive_and_are_not_waited_for():
    s = scheduling.Lockstep(3, HERDER_TIMEOUT, STARTUP_TIMEOUT, now=0.0)
    missing = s.start(np.array([True, False, True]), now=STARTUP_TIMEOUT)
    assert missing.tolist() == [1]
    s.published(0, STARTUP_TIMEOUT)
    s.on_command(0, 0, U[0], STARTUP_TIMEOUT + 0.1)
    assert not s.ready()
    s.on_command(2, 0, U[2], STARTUP_TIMEOUT + 0.1)
    assert s.ready()
    np.testing.assert_array_equal(s.step_commands(), [U[0], [0.0, 0.0], U[2]])


def test_never_heard_herder_gets_the_startup_timeout_not_the_herder_timeout():
    s = lockstep(2)
    s.published(0, 0.0)
    s.on_command(0, 0, U[0], 0.01)  # herder 0 heard, herder 1 never
    s.published(1, 1.0)
    assert s.expire(1.0 + HERDER_TIMEOUT + 0.1).tolist() == [0]
    assert s.expire(1.0 + STARTUP_TIMEOUT - 0.1).tolist() == []
    assert s.expire(1.0 + STARTUP_TIMEOUT + 0.1).tolist() == [1]
    assert s.inactive_events == 2


# --- lockstep -------------------------------------------------------------------------------


def test_lockstep_steps_once_every_active_herder_answered_the_current_state():
    s = lockstep()
    s.published(500, 1.0)
    for i in (2, 0):  # arrival order does not matter: commands are indexed by herder id
        s.on_command(i, 500, U[i], 1.001)
        assert not s.ready()
    s.on_command(1, 500, U[1], 1.002)
    assert s.ready()
    np.testing.assert_array_equal(s.step_commands(), np.stack(U))


def test_lockstep_ignores_answers_to_other_states_and_second_answers():
    s = lockstep(1)
    s.published(500, 1.0)
    s.on_command(0, 400, U[1], 1.001)  # an answer to the previous state
    assert not s.ready()
    s.on_command(0, 500, U[0], 1.002)
    s.on_command(0, 500, U[2], 1.003)  # a duplicate answer to the same state
    assert s.ready()
    np.testing.assert_array_equal(s.step_commands(), [U[0]])
    s.published(510, 1.01)  # the next state waits for new answers
    assert not s.ready()


def test_lockstep_silent_herder_goes_inactive_and_comes_back_when_it_answers():
    s = lockstep(2)
    s.published(0, 0.0)
    s.on_command(0, 0, U[0], 0.01)
    s.on_command(1, 0, U[1], 0.01)
    s.published(10, 0.02)
    s.on_command(0, 10, U[0], 0.03)  # herder 1 falls silent
    assert s.expire(0.02 + HERDER_TIMEOUT - 0.01).tolist() == []
    assert not s.ready()
    assert s.expire(0.02 + HERDER_TIMEOUT + 0.01).tolist() == [1]
    assert s.ready() and s.inactive_events == 1
    np.testing.assert_array_equal(s.step_commands(), [U[0], [0.0, 0.0]])
    s.published(20, 3.0)
    assert s.on_command(1, 20, U[2], 3.01)  # True: it was inactive and is active again
    assert not s.ready()  # the world waits for it again
    s.on_command(0, 20, U[0], 3.02)
    np.testing.assert_array_equal(s.step_commands(), [U[0], U[2]])
    assert not s.on_command(1, 20, U[2], 3.03)


def test_lockstep_with_no_active_herder_is_always_ready():
    s = lockstep(2, found=[False, False])
    s.published(0, 0.0)
    assert s.ready()
    np.testing.assert_array_equal(s.step_commands(), np.zeros((2, 2)))
    assert s.missed == 0 and s.missed_fraction() is None


# --- realtime -------------------------------------------------------------------------------


def test_realtime_uses_each_herders_last_fresh_command():
    s = realtime(3)
    s.on_command(0, 0, U[0], 1.0)
    s.on_command(0, 0, U[1], 1.005)  # the newer command replaces the older one
    s.on_command(1, 0, U[2], 1.0)
    commands, silent = s.tick(1.0 + MAX_AGE / 2)
    assert silent.tolist() == []
    np.testing.assert_array_equal(commands, [U[1], U[2], [0.0, 0.0]])  # herder 2 never sent one


def test_realtime_command_older_than_max_age_counts_as_zero():
    s = realtime(1)
    s.on_command(0, 0, U[0], 1.0)
    np.testing.assert_array_equal(s.tick(1.0 + MAX_AGE - 1e-6)[0], [U[0]])
    commands, silent = s.tick(1.0 + MAX_AGE + 1e-6)
    np.testing.assert_array_equal(commands, [[0.0, 0.0]])
    assert silent.tolist() == [] and s.active.all()  # stale, but not yet inactive


def test_realtime_counts_missed_periods():
    s = realtime(1)
    s.tick(0.0)
    s.tick(DT)  # on time
    s.tick(4 * DT)  # two periods missed
    s.tick(4 * DT + 1.4 * DT)  # late but within the next period: none missed
    assert s.ticks == 4 and s.missed == 2
    assert s.missed_fraction() == pytest.approx(2 / 6)
    s.new_episode()
    assert s.ticks == 0 and s.missed == 0 and s.missed_fraction() is None
    s.tick(10.0)  # the first tick of an episode has nothing to be late against
    assert s.missed == 0


def test_realtime_silent_herder_goes_inactive_and_comes_back():
    s = realtime(2)
    s.on_command(0, 0, U[0], 0.0)
    s.on_command(1, 0, U[1], 0.0)
    s.on_command(0, 0, U[0], HERDER_TIMEOUT)
    commands, silent = s.tick(HERDER_TIMEOUT + 0.01)
    assert silent.tolist() == [1] and s.active.tolist() == [True, False] and s.inactive_events == 1
    np.testing.assert_array_equal(commands, [U[0], [0.0, 0.0]])
    assert s.on_command(1, 0, U[2], HERDER_TIMEOUT + 0.02)
    commands, silent = s.tick(HERDER_TIMEOUT + 0.03)
    assert silent.tolist() == [] and s.active.all()
    np.testing.assert_array_equal(commands, [U[0], U[2]])


def test_realtime_never_heard_herder_is_inactive_after_the_startup_timeout_from_the_run_start():
    s = scheduling.Realtime(1, HERDER_TIMEOUT, STARTUP_TIMEOUT, MAX_AGE, DT, now=0.0)
    s.start(np.array([True]), now=5.0)
    assert s.tick(5.0 + STARTUP_TIMEOUT - 0.01)[1].tolist() == []
    assert s.tick(5.0 + STARTUP_TIMEOUT + 0.01)[1].tolist() == [0]


def test_make_schedule_by_mode():
    assert isinstance(scheduling.make_schedule("lockstep", 2, 1.0, 1.0, 0.1, DT, 0.0), scheduling.Lockstep)
    assert isinstance(scheduling.make_schedule("realtime", 2, 1.0, 1.0, 0.1, DT, 0.0), scheduling.Realtime)
    with pytest.raises(ValueError, match="lockstep, realtime"):
        scheduling.make_schedule("fast", 2, 1.0, 1.0, 0.1, DT, 0.0)


def test_realtime_command_stamped_beyond_every_state_answers_none():
    """A herder's watchdog zero (stamped with the system clock) is a command but answers no state."""
    from shepherd_sim.scheduling import Realtime

    rt = Realtime(1, 2.0, 60.0, 0.05, 0.01, 0.0)
    rt.start(np.array([True]), 0.0)
    rt.published(0, 0.0)
    rt.on_commands(np.array([0]), 1_800_000_000 * 10**9, np.zeros((1, 2)), 0.001)
    assert rt.counters()["unanswered_states"] == [1] and not rt.commands.any()
    rt.published(10_000_000, 0.01)
    rt.on_commands(np.array([0]), 10_000_000, np.ones((1, 2)), 0.011)
    assert rt.counters()["unanswered_states"] == [1] and rt.commands.all()
