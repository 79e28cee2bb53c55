"""The command's one deadline (:mod:`sinergy.deadline`): what is left of it, how it travels to
another process, and the one alarm that enforces it."""

from __future__ import annotations

import gc
import pickle
import signal
import time

import pytest

from sinergy.deadline import Alarm, Deadline, Overtime, setting_up
from sinergy.errors import TimeUp


def test_a_deadline_counts_from_its_start_and_never_changes():
    start = time.monotonic() - 2.0  # a command that started two seconds ago (its process's start-up)
    deadline = Deadline.after(5.0, start)
    assert 2.5 < deadline.left() <= 3.0 and not deadline.passed() and deadline.limited
    assert Deadline.after(1.0, start).passed() and Deadline.after(1.0, start).left() == 0.0
    assert deadline.later(0.5).at == deadline.at + 0.5
    for unlimited in (Deadline.after(None), Deadline.after(float("inf"))):
        assert unlimited.left() is None and not unlimited.passed() and not unlimited.limited
        assert unlimited.later(1.0) == unlimited
    with pytest.raises(AttributeError):
        deadline.at = 0.0  # type: ignore[misc]


def test_a_deadline_travels_as_its_end_on_the_wall_clock(monkeypatch):
    """Pickled (a Ray actor's argument), a deadline arrives on the receiving machine's monotonic
    clock with the same end: a process whose monotonic clock counts from elsewhere still stops
    when the command does."""
    deadline = Deadline.after(10.0)
    data = pickle.dumps(deadline)
    real = time.monotonic
    monkeypatch.setattr(time, "monotonic", lambda: real() + 1000.0)  # another machine's clock
    arrived = pickle.loads(data)
    assert arrived.at is not None and deadline.at is not None
    assert abs(arrived.at - (deadline.at + 1000.0)) < 0.05
    assert 9.5 < arrived.left() <= 10.0
    assert pickle.loads(pickle.dumps(Deadline.after(None))).at is None


def test_the_alarm_raises_only_while_armed_and_puts_back_the_timer_it_found():
    previous = signal.signal(signal.SIGALRM, lambda *_: None)
    try:
        signal.setitimer(signal.ITIMER_REAL, 30.0)  # an earlier alarm, due in 30 s
        with Alarm(Deadline.after(0.05)) as alarm:
            time.sleep(0.2)  # the signal comes while disarmed: nothing
            assert not alarm.fired
            with pytest.raises(Overtime), alarm.armed():
                time.sleep(2)  # the next one, every REPEAT seconds, raises
            assert alarm.fired
        due, _ = signal.getitimer(signal.ITIMER_REAL)
        assert 28.0 < due <= 30.0  # the earlier alarm goes on, due when it was
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def test_no_limit_sets_no_timer():
    with Alarm(Deadline.after(None)) as alarm, alarm.armed():
        assert not alarm.active and signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)


def test_setting_up_past_the_deadline_is_time_up_and_leaves_the_collector_as_it_found_it():
    assert gc.isenabled()
    start = time.monotonic()
    with pytest.raises(TimeUp), setting_up(Deadline.after(0.1)):
        assert not gc.isenabled()  # paused while the set-up builds
        while True:
            pass
    assert time.monotonic() - start < 1.0 and gc.isenabled()
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)
    gc.disable()
    try:
        with setting_up(Deadline.after(None)):
            pass
        assert not gc.isenabled()  # a caller's paused collector stays paused
    finally:
        gc.enable()
