"""Errors that reach the user as one clear line (exit status 2), never a traceback, and the
warnings the library gives (through :mod:`warnings`; the command line prints them on stderr)."""

from __future__ import annotations

__all__ = ["InputError", "DomainError", "SinergyWarning", "TimeUp"]


class InputError(Exception):
    """Bad input: a malformed or inconsistent file, an unknown name, a wrong type.

    ``str(error)`` is the one line shown to the user: ``FILE:LINE: what is wrong``
    (``FILE:LINE:COLUMN`` where the column is known, ``FILE`` alone where no line is).
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | None = None,
        line: int | None = None,
        column: int | None = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.file = file
        self.line = line
        self.column = column

    def __str__(self) -> str:
        where = ""
        if self.file is not None:
            where = self.file
            if self.line is not None:
                where += f":{self.line}"
                if self.column is not None:
                    where += f":{self.column}"
            where += ": "
        return where + self.message

    def located(self, file: str) -> InputError:
        """This error with ``file`` filled in, if it had none."""
        if self.file is None:
            self.file = file
        return self


class DomainError(InputError):
    """A domain that is inconsistent (found when it is built or first run)."""


class SinergyWarning(UserWarning):
    """Something the user should know that does not stop the run (an operator left out, a
    problem written for another domain, a simulation that raised): the library says it with
    ``warnings.warn(text, SinergyWarning)`` and never prints."""


class TimeUp(KeyboardInterrupt):
    """The command's time limit passed before its run began (while reading, compiling, building
    what the run needs: :func:`sinergy.deadline.setting_up`): a ``KeyboardInterrupt``, so that nothing that
    catches ``Exception`` while reading a problem swallows it."""
