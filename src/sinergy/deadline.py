"""The command's one deadline, and the one mechanism that enforces it.

A command's time limit counts from its start: reading the problem, compiling it, building the
islands' simulators (goals, relaxed tasks), the run, the re-check of its plan. So the limit is
turned into one :class:`Deadline` once, when the command starts (the command line: at its
process's start; the library: at the call), and that object is passed down to everything that
can take time, which asks it what is left (:meth:`Deadline.left`) or whether it has passed
(:meth:`Deadline.passed`) instead of starting a clock of its own. Its clock is
:func:`time.monotonic` (no jump when the wall clock is set), which forked workers share; a
deadline sent to another process or machine (a Ray actor) travels as its end on the wall clock
and arrives on that machine's monotonic clock (:meth:`Deadline.__reduce__`).

Code that checks the deadline stops by itself; code that cannot be relied on to check it (a
user's operator that loops, a large build) runs under an :class:`Alarm`: a real-time timer
(SIGALRM) that raises into the main thread a given time past the deadline, only while it is
armed. It is the one such timer: reading and compiling (:func:`setting_up`, raising
:class:`~sinergy.errors.TimeUp`), an island's evaluations (:class:`Overtime`), the re-check of
the plan at the end all arm it.

This module sits below every layer (it imports :mod:`sinergy.errors` only): the command line,
the library, the islands and the GP run all import it.
"""

from __future__ import annotations

import contextlib
import gc
import math
import signal
import threading
import time
from collections.abc import Iterator
from typing import Any

from .errors import TimeUp

__all__ = ["REPEAT", "Alarm", "Deadline", "Overtime", "setting_up"]

REPEAT = 0.5
"""Seconds between an alarm's first signal and the next ones (while it stays armed): an
exception raised into code that catches it and goes on is raised again."""


class Deadline:
    """The end of a command's time limit on :func:`time.monotonic`'s clock (``at`` None: no
    limit). Made once (:meth:`after`), read everywhere; immutable."""

    __slots__ = ("at",)

    def __init__(self, at: float | None) -> None:
        object.__setattr__(self, "at", at)

    at: float | None

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("a Deadline does not change")

    @classmethod
    def after(cls, seconds: float | None, start: float | None = None) -> Deadline:
        """``seconds`` after ``start`` (a :func:`time.monotonic` time; None: now); ``seconds``
        None or infinite: no limit."""
        if seconds is None or math.isinf(seconds):
            return cls(None)
        return cls((time.monotonic() if start is None else start) + seconds)

    @property
    def limited(self) -> bool:
        """There is a time limit."""
        return self.at is not None

    def left(self) -> float | None:
        """Seconds left (0 once passed); None: no limit."""
        return None if self.at is None else max(self.at - time.monotonic(), 0.0)

    def passed(self) -> bool:
        """The time limit has passed (never without one)."""
        return self.at is not None and time.monotonic() >= self.at

    def later(self, seconds: float) -> Deadline:
        """This deadline moved ``seconds`` later (a grace past it); no limit stays no limit."""
        return Deadline(None if self.at is None else self.at + seconds)

    def __reduce__(self) -> tuple[Any, tuple[float | None]]:
        # pickled as its end on the wall clock, rebuilt on the receiving machine's monotonic clock
        return _arrived, (None if self.at is None else time.time() + (self.at - time.monotonic()),)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Deadline) and other.at == self.at

    def __hash__(self) -> int:
        return hash(self.at)

    def __repr__(self) -> str:
        left = self.left()
        return "Deadline(no limit)" if left is None else f"Deadline({left:.3f} s left)"


NEVER = Deadline(None)


def _arrived(wall: float | None) -> Deadline:
    return Deadline(None if wall is None else time.monotonic() + (wall - time.time()))


class Overtime(KeyboardInterrupt):
    """Code under an armed :class:`Alarm` still ran past the deadline and its grace (a Python
    operator that never returns): it stops there (a ``KeyboardInterrupt``, so that an
    operator's ``except Exception`` does not swallow it)."""


class Alarm:
    """The one enforcement of a :class:`Deadline`: in the main thread, a real-time timer
    (SIGALRM) raises ``raises`` ``grace`` seconds past ``deadline`` (at once if that is past
    already), and every :data:`REPEAT` seconds after, but only inside :meth:`armed` — never
    while the process does what must not be cut (talks to its coordinator, writes a file). No
    limit, no timer (nor off the main thread, nor without ``setitimer``). :meth:`close` puts
    back the handler and the timer it found, so an alarm may be set while another is."""

    def __init__(self, deadline: Deadline | None, grace: float = 0.0, raises: type[BaseException] = Overtime) -> None:
        self.armed_now = False
        self.fired = False
        self.raises = raises
        self.active = (
            deadline is not None
            and deadline.at is not None
            and hasattr(signal, "setitimer")
            and threading.current_thread() is threading.main_thread()
        )
        self._previous: Any = None
        self._timer: tuple[float, float] = (0.0, 0.0)  # the timer found: when it was due (monotonic), its interval
        if self.active:
            assert deadline is not None and deadline.at is not None
            self._previous = signal.signal(signal.SIGALRM, self._fire)
            first = max(deadline.at + grace - time.monotonic(), 1e-3)
            delay, interval = signal.setitimer(signal.ITIMER_REAL, first, REPEAT)
            self._timer = (time.monotonic() + delay if delay > 0 else 0.0, interval)

    def _fire(self, signum: int, frame: Any) -> None:
        if self.armed_now:
            self.fired = True
            raise self.raises

    @contextlib.contextmanager
    def armed(self) -> Iterator[None]:
        """Past the deadline and its grace, the alarm's exception here."""
        self.armed_now = self.active
        try:
            yield
        finally:
            self.armed_now = False

    def close(self) -> None:
        if self.active:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, self._previous if self._previous is not None else signal.SIG_DFL)
            due, interval = self._timer
            if due > 0:  # an alarm set before this one goes on, due when it was
                signal.setitimer(signal.ITIMER_REAL, max(due - time.monotonic(), 1e-3), interval)
            self.active = False

    def __enter__(self) -> Alarm:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@contextlib.contextmanager
def setting_up(deadline: Deadline | None) -> Iterator[None]:
    """A command's set-up (reading and compiling the problem, building the islands' simulators:
    goals compiled, relaxed tasks built, which took 25 s on a goal of 2^18 bindings) within its
    time limit: past ``deadline``, :class:`~sinergy.errors.TimeUp` (the time limit passed
    before the run began).

    Python's cycle collector is paused meanwhile, and what the set-up made is then handed to its
    oldest generation without a walk (:func:`gc.freeze` then :func:`gc.unfreeze`): set-up makes
    millions of long-lived objects and few cycles, and the first collection after it (the
    relaxed task's build pauses the collector too, and its first allocation after turns it back
    on) walked all of them — 0.6 s on blocksworld with 500 blocks, spent past the deadline when
    the time limit had cut the build short."""
    collecting = gc.isenabled()
    gc.disable()
    try:
        with Alarm(deadline, raises=TimeUp) as alarm, alarm.armed():
            yield
    finally:
        gc.freeze()
        gc.unfreeze()
        if collecting:
            gc.enable()
