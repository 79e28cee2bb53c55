"""The ``sinergy`` command's first moments: a Ctrl-C while its modules are still being imported
(a few hundred milliseconds, before the command's own handler, :mod:`sinergy.app.signals`, is
installed) ends it with one line and exit status 130, not a traceback of the import under way;
and ``sinergy solve --time-limit S`` whose imports are still under way S seconds after the
process started (on a loaded machine they take many times their CPU time) ends then, as the
command does when its limit passes during its set-up: one line, exit status 1.

Imported first by the package, and installed then only when the process is the command (``sys.argv[0]`` is the
``sinergy`` script, or ``-m`` while ``python -m sinergy`` imports the package), and taken back
by the command's ``main`` once its handler is in place: a program importing sinergy keeps its
own ``sys.excepthook``.
"""

from __future__ import annotations

import os
import sys
from types import TracebackType

__all__ = ["is_the_command", "process_age", "quiet_interrupts", "restore", "watch_time_limit"]

_previous: list = []  # (no typing import for its type: typing alone takes 10 ms)


def is_the_command() -> bool:
    """Whether this process is the ``sinergy`` command, starting."""
    first = sys.argv[0] if sys.argv else ""
    return first == "-m" or os.path.basename(first) in ("sinergy", "sinergy.exe")


def process_age() -> float:
    """Seconds since this process started (Linux: ``/proc``; elsewhere 0): Python's start-up
    and sinergy's imports, which the command's time limit counts too."""
    try:
        with open("/proc/self/stat", "rb") as f:
            fields = f.read().rpartition(b")")[2].split()
        with open("/proc/uptime", "rb") as f:
            uptime = float(f.read().split()[0])
        return max(0.0, uptime - int(fields[19]) / os.sysconf("SC_CLK_TCK"))
    except (OSError, ValueError, IndexError):
        return 0.0


def _time_limit(args: list[str]) -> str | None:
    """``sinergy solve``'s ``--time-limit`` as given (the last one), or None."""
    commands = [a for a in args if not a.startswith("-")]
    if not commands or commands[0] != "solve":
        return None
    found = None
    for i, a in enumerate(args):
        if a == "--time-limit" and i + 1 < len(args):
            found = args[i + 1]
        elif a.startswith("--time-limit="):
            found = a.partition("=")[2]
    return found


def watch_time_limit() -> None:
    """Until :func:`restore`: end the command when its ``--time-limit`` passes (from the
    process's start) with the line the command itself prints then. A limit that is not a
    number of seconds is left to the command line's parser."""
    given = _time_limit(sys.argv[1:])
    try:
        limit = float(given) if given is not None else -1.0
    except ValueError:
        return
    if not 0 < limit <= 1e9:  # the command line's own range: others are its parser's to refuse
        return
    import signal

    if not hasattr(signal, "setitimer"):
        return
    text = str(int(limit)) if limit.is_integer() else f"{limit:.4g}"  # as app.output.fmt

    def _passed(signum: int, frame: object) -> None:
        try:
            if sys.stderr is not None:
                sys.stderr.write(f"sinergy: not solved: the time limit ({text} s) passed before the run began\n")
                sys.stderr.flush()
        finally:
            os._exit(1)  # as the command's own exit then: nothing written yet, no worker started

    _watch.append(signal.signal(signal.SIGALRM, _passed))
    signal.setitimer(signal.ITIMER_REAL, max(limit - process_age(), 1e-3))


_watch: list = []  # the SIGALRM handler watch_time_limit replaced


def quiet_interrupts() -> None:
    """Until :func:`restore`: an uncaught ``KeyboardInterrupt`` is one line and exit status 130."""
    if not _previous:
        _previous.append(sys.excepthook)
        sys.excepthook = _hook


def restore() -> None:
    """Put back the ``sys.excepthook`` :func:`quiet_interrupts` replaced, and stop the watch on
    the time limit (the command's own deadline takes it over)."""
    if _previous and sys.excepthook is _hook:
        sys.excepthook = _previous.pop()
    if _watch:
        import signal

        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, _watch.pop())


def _hook(kind: type[BaseException], value: BaseException, tb: TracebackType | None) -> None:
    if issubclass(kind, KeyboardInterrupt):
        try:
            if sys.stderr is not None:
                sys.stderr.write("sinergy: interrupted\n")
                sys.stderr.flush()
        finally:
            os._exit(130)  # nothing to clean up yet: no file written, no worker started
    (_previous[0] if _previous else sys.__excepthook__)(kind, value, tb)


if is_the_command():
    quiet_interrupts()
    watch_time_limit()
