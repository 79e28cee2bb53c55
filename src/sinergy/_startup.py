"""The ``sinergy`` command's first moments: a Ctrl-C while its modules are still being imported
(a few hundred milliseconds, before the command's own handler, :mod:`sinergy.app.signals`, is
installed) ends it with one line and exit status 130, not a traceback of the import under way.

Imported first by the package, and installed then only when the process is the command (``sys.argv[0]`` is the
``sinergy`` script, or ``-m`` while ``python -m sinergy`` imports the package), and taken back
by the command's ``main`` once its handler is in place: a program importing sinergy keeps its
own ``sys.excepthook``.
"""

from __future__ import annotations

import os
import sys
from types import TracebackType

__all__ = ["is_the_command", "quiet_interrupts", "restore"]

_previous: list = []  # (no typing import for its type: typing alone takes 10 ms)


def is_the_command() -> bool:
    """Whether this process is the ``sinergy`` command, starting."""
    first = sys.argv[0] if sys.argv else ""
    return first == "-m" or os.path.basename(first) in ("sinergy", "sinergy.exe")


def quiet_interrupts() -> None:
    """Until :func:`restore`: an uncaught ``KeyboardInterrupt`` is one line and exit status 130."""
    if not _previous:
        _previous.append(sys.excepthook)
        sys.excepthook = _hook


def restore() -> None:
    """Put back the ``sys.excepthook`` :func:`quiet_interrupts` replaced."""
    if _previous and sys.excepthook is _hook:
        sys.excepthook = _previous.pop()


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
