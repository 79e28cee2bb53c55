"""What SIGINT (Ctrl-C), SIGTERM and SIGHUP do to a command: the same thing, in three phases.

* Before a run (reading, compiling) and after its files are written: the command stops at once,
  exit status 130 (SIGINT), 143 (SIGTERM) or 129 (SIGHUP: the terminal closed), nothing written.
* During a run (:meth:`Signals.running`): the first signal ends the run with the best plan found
  so far (a ``KeyboardInterrupt`` the engine catches); a second one only hurries the end along
  (:meth:`Signals.hurry`: stop waiting for the islands to report), it never loses the plan.
* From the end of the run (:meth:`Signals.protect`, called by the engine as its run ends) until
  its plan is printed and its files are written: signals are noted and change nothing.

A signal the command was started with ignored (``nohup``, a background job of a shell without
job control) stays ignored. SIGKILL cannot be caught: the plan is lost, and so is nothing else
(files are written atomically, workers end with their coordinator). In the command's own process
SIGXFSZ is ignored: a file-size limit (``ulimit -f``) fails the write that passes it (a failure
the command reports and survives) instead of killing the process with its plan.
"""

from __future__ import annotations

import contextlib
import enum
import os
import signal
import threading
from collections.abc import Iterator
from types import FrameType
from typing import Any

from ..errors import TimeUp  # defined below the app layer: the run's set-up raises it too

__all__ = ["Signals", "TimeUp", "as_a_worker"]

CAUGHT = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name))
WORDS = {signal.SIGINT: "interrupted", signal.SIGTERM: "terminated", getattr(signal, "SIGHUP", -1): "hung up"}


def as_a_worker(signum: int) -> None:
    """A signal in a process forked from the command's before it set its own handlers (a
    worker starting): SIGINT is its coordinator's to decide (ignored), SIGTERM and SIGHUP end
    it as their default action would — a coordinator ending terminates its workers, and one
    that ignored the signal would be waited for forever."""
    if signum == signal.SIGINT:
        return
    signal.signal(signum, signal.SIG_DFL)
    os.kill(os.getpid(), signum)


class _Phase(enum.Enum):
    FREE = "free"  # a signal stops the command
    RUN = "run"  # the first ends the run with the best so far, the next ones hurry
    PROTECTED = "protected"  # noted, no effect: the plan is being printed and written


class Signals:
    """The command line's handler of SIGINT, SIGTERM and SIGHUP (see the module's docstring)."""

    def __init__(self) -> None:
        self.received: list[int] = []
        self._phase = _Phase.FREE
        self._previous: dict[int, Any] = {}
        self._done = False
        self._pid = os.getpid()

    def install(self, own: bool = False) -> None:
        """Handle SIGINT, SIGTERM and SIGHUP in this process (the main thread only; ignored ones
        stay ignored); ``own``: the process is the command's own, SIGXFSZ is ignored too."""
        if threading.current_thread() is not threading.main_thread():
            return
        if own and hasattr(signal, "SIGXFSZ"):
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        for signum in CAUGHT:
            previous = signal.getsignal(signum)
            if previous == signal.SIG_IGN:
                continue
            self._previous[signum] = previous
            signal.signal(signum, self._handle)

    def done(self) -> None:
        """The process's command is over, its exit status decided: from here on SIGINT and
        SIGTERM are ignored (while Python shuts down, which puts back the default handlers,
        not an ignored signal: a late Ctrl-C would end the process by the signal)."""
        self._phase = _Phase.PROTECTED
        self._done = True
        for signum in self._previous:
            signal.signal(signum, signal.SIG_IGN)
        self._previous.clear()

    def restore(self) -> None:
        """Put back the handlers :meth:`install` replaced."""
        for signum, previous in self._previous.items():
            signal.signal(signum, previous if previous is not None else signal.SIG_DFL)
        self._previous.clear()

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        if os.getpid() != self._pid:  # a worker forked with this handler, before it sets its own
            as_a_worker(signum)
            return
        self.received.append(signum)
        if self._phase is _Phase.FREE or (self._phase is _Phase.RUN and len(self.received) == 1):
            raise KeyboardInterrupt

    def hurry(self) -> bool:
        """A second signal came: an interrupted run should stop waiting for its islands."""
        return len(self.received) >= 2

    @property
    def what(self) -> str:
        """What the first signal did, in a word: interrupted, terminated, hung up."""
        return WORDS.get(self.received[0] if self.received else signal.SIGINT, "interrupted")

    @property
    def status(self) -> int:
        """The exit status of a command a signal stopped: 128 + the first signal's number."""
        return 128 + (self.received[0] if self.received else signal.SIGINT)

    def protect(self) -> None:
        """The run is over: until the end of :meth:`running`, signals change nothing."""
        if self._phase is _Phase.RUN:
            self._phase = _Phase.PROTECTED

    @contextlib.contextmanager
    def deferred(self) -> Iterator[None]:
        """A step of a run that must not be cut short (writing an anytime ``PLAN.N``): a signal
        that would end the run during it ends the run right after it instead."""
        if self._phase is not _Phase.RUN:
            yield
            return
        before = len(self.received)
        self._phase = _Phase.PROTECTED
        try:
            yield
        finally:
            self._phase = _Phase.RUN
        if before == 0 and self.received:
            raise KeyboardInterrupt

    @contextlib.contextmanager
    def running(self) -> Iterator[None]:
        """A run and the printing of its plan: the first signal ends the run with the best so
        far, the next ones hurry its end; after :meth:`protect`, signals change nothing."""
        self._phase = _Phase.RUN
        try:
            yield
        finally:
            if not self._done:
                self._phase = _Phase.FREE
