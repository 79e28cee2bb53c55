"""What kind of file a path names, for the files sinergy reads and writes.

sinergy reads its inputs (domains, problems, plans, checkpoints) from regular files only: a
device (``/dev/zero``, ``/dev/urandom``) would be read until memory ran out, and a FIFO is read
more than once (a PDDL file is recognised by its first lines, then read whole). The files it
writes (the plan, the JSON log, a drawing, a checkpoint) are regular files too, written
beside their name and renamed over it (:func:`replace_checked`): a rename over a device or a
FIFO would replace the node itself (as root, ``/dev/null`` for the whole machine), and opening
a FIFO with no reader blocks forever. The null device is the one exception for outputs that may
be thrown away (``--plan-file /dev/null``): written in place, never replaced.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from ..errors import InputError

__all__ = ["MAX_INPUT_BYTES", "check_input", "check_output", "is_null_device", "kind_of", "replace_checked"]

MAX_INPUT_BYTES = 1 << 30
"""The largest input file read (1 GiB): a larger one is refused before it is read, not read
until memory runs out (the largest IPC problem files are a few megabytes)."""


def kind_of(mode: int) -> str:
    """A file's kind in words, from its ``st_mode``."""
    for test, what in (
        (stat.S_ISDIR, "a folder"),
        (stat.S_ISFIFO, "a FIFO (named pipe)"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return what
    return "not a regular file"


def is_null_device(path: str | Path) -> bool:
    """Whether ``path`` is (a link to) the null device."""
    try:
        here, null = os.stat(path), os.stat(os.devnull)
    except OSError:
        return False
    return stat.S_ISCHR(here.st_mode) and stat.S_ISCHR(null.st_mode) and here.st_rdev == null.st_rdev


def check_input(path: str | Path, what: str) -> None:
    """An :class:`InputError` naming the file unless ``path`` is a regular file of at most
    :data:`MAX_INPUT_BYTES` (a missing file is left to the reader, which says so its own way)."""
    try:
        info = os.stat(path)
    except OSError:
        return
    if not stat.S_ISREG(info.st_mode):
        raise InputError(f"cannot read the {what}: {kind_of(info.st_mode)}, not a regular file", file=str(path))
    if info.st_size > MAX_INPUT_BYTES:
        size = info.st_size / (1 << 20)
        raise InputError(f"cannot read the {what}: {size:,.0f} MiB, more than the 1 GiB sinergy reads", file=str(path))


def check_output(option: str, name: str, *, null_ok: bool = True) -> Path:
    """Before a run: the real path ``option`` (``--plan-file``, …) will write, or an
    :class:`InputError` naming the option and the path: a name ending in ``/`` (a folder), an
    existing path that is not a regular file (the null device aside when ``null_ok``), a
    missing folder, a path through a file, or a folder that refuses a new file."""
    if name.endswith(("/", os.sep, "/.", "/..")) or name in (".", ".."):
        raise InputError(f"{option}: {name} names a folder, not a file")
    try:
        real = Path(os.path.realpath(name))
    except OSError as error:
        raise InputError(f"{option}: {name}: {_why(error)}") from None
    try:
        info = os.stat(real)
    except FileNotFoundError:
        info = None
    except OSError as error:
        raise InputError(f"{option}: {name}: {_why(error)}") from None
    if info is not None and not stat.S_ISREG(info.st_mode):
        if null_ok and is_null_device(real):
            return real
        if stat.S_ISDIR(info.st_mode):
            raise InputError(f"{option}: {name} is a folder, not a file")
        raise InputError(f"{option}: {name} is {kind_of(info.st_mode)}: sinergy writes regular files only")
    folder = real.parent
    if not folder.exists():
        if not os.path.isabs(name):
            with_cwd = _why(FileNotFoundError(2, "no such folder"))
            if with_cwd != "no such folder":
                raise InputError(f"{option}: {name}: {with_cwd}")
        raise InputError(f"{option}: {name}: no such folder {folder}")
    if not folder.is_dir():
        raise InputError(f"{option}: {name}: {folder} is not a folder")
    probe = folder / f".{real.name}.{os.getpid()}.probe"
    try:
        os.close(os.open(probe, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o600))
        os.unlink(probe)
    except OSError as error:
        raise InputError(f"{option}: cannot write {name}: {error.strerror or error}") from None
    return real


def _why(error: OSError) -> str:
    """An error's reason in words; a relative path in a working folder removed says so."""
    try:
        os.getcwd()
    except OSError:
        return "the working folder no longer exists"
    return error.strerror or str(error)


def replace_checked(temporary: Path, target: Path) -> None:
    """Rename ``temporary`` over ``target`` unless ``target`` is there and is not a regular
    file (a FIFO or a device made since the run's check): then an :class:`OSError`, and the
    temporary file is left for the caller to remove."""
    try:
        mode = os.lstat(target).st_mode
    except FileNotFoundError:
        mode = None
    if mode is not None and not stat.S_ISREG(mode):
        raise OSError(0, f"{kind_of(mode)}, not replaced", str(target))
    os.replace(temporary, target)
