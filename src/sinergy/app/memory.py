"""The command's memory budget: ``--memory-limit``.

A problem of 100,000 objects took all of a machine's memory within minutes, until the kernel's
OOM killer ended whatever it chose. With a budget, the planner meets a ``MemoryError`` of its own
instead, and says so: while reading and compiling, bad input (exit 2: the problem needs more than
the budget); during the run, the run ends with the best plan found so far (``stopped:
memory-limit``, the status of that plan), as at a time limit.

The budget is each process's data size (``RLIMIT_DATA``: its heap and private memory, not the
code and files it maps), set in the command's process before the problem is read and inherited
by the worker processes it forks. The default is three quarters of the memory available when the
command starts (``MemAvailable`` of ``/proc/meminfo``) divided among the worker processes, so
that the workers together stay under it (the coordinator mostly waits: what it holds, the task,
the workers share with it page for page until they write). Not on Ray (``--backend ray``: Ray's
processes are not the command's to bound), nor where the platform has no ``RLIMIT_DATA``.
"""

from __future__ import annotations

import contextlib
import re
from collections.abc import Iterator
from pathlib import Path

from ..errors import InputError

try:
    import resource
except ImportError:  # not on POSIX
    resource = None  # type: ignore[assignment]

__all__ = ["DEFAULT_SHARE", "MINIMUM", "available", "default_limit", "limited", "parse_size"]

DEFAULT_SHARE = 0.75
"""The share of the memory available at start that the command's workers may take in all."""

MINIMUM = 64 << 20
"""The smallest budget given (a Python process with sinergy's imports holds some 40 MB)."""

_UNITS = {"": 1 << 20, "k": 1 << 10, "m": 1 << 20, "g": 1 << 30, "t": 1 << 40}
_SIZE = re.compile(r"([0-9]+(?:\.[0-9]+)?)\s*([kmgt]?)(?:i?b)?", re.IGNORECASE)


def parse_size(text: str) -> int | None:
    """``--memory-limit``'s value in bytes: a number of MB, or with a suffix (``512M``, ``2G``,
    ``1.5g``, ``800k``); ``0`` or ``none``: no limit (None)."""
    if text.strip().lower() in ("0", "none", "off"):
        return None
    match = _SIZE.fullmatch(text.strip())
    if match is None:
        raise InputError(f"--memory-limit: {text!r} is not a size (MB, or with a suffix: 512M, 2G; 0: none)")
    size = int(float(match.group(1)) * _UNITS[match.group(2).lower()])
    if size < MINIMUM:
        raise InputError(f"--memory-limit: {text} is less than {MINIMUM >> 20} MB, too little to read a problem")
    return size


def available() -> int | None:
    """The memory available now (``MemAvailable``, bytes), where the system says (Linux)."""
    with contextlib.suppress(OSError, ValueError):
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) << 10
    return None


def _data_size() -> int:
    """This process's data size now (``VmData``, bytes; 0 where the system does not say)."""
    with contextlib.suppress(OSError, ValueError):
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmData:"):
                return int(line.split()[1]) << 10
    return 0


def default_limit(workers: int) -> int | None:
    """Each process's budget by default: :data:`DEFAULT_SHARE` of :func:`available`, divided among
    ``workers`` processes, and never less than what this process already holds and
    :data:`MINIMUM` more (a library caller's process may be large already); None where the
    memory available is not known."""
    free = available()
    if free is None:
        return None
    return max(int(free * DEFAULT_SHARE) // max(workers, 1), _data_size() + MINIMUM)


@contextlib.contextmanager
def limited(limit: int | None) -> Iterator[int | None]:
    """This process's data size bounded by ``limit`` bytes (None: as it is) until the end of the
    block, and in the processes it forks meanwhile; a lower limit already set stays. Yields the
    limit in force (None: none)."""
    if resource is None or not hasattr(resource, "RLIMIT_DATA"):
        yield None
        return
    soft, hard = resource.getrlimit(resource.RLIMIT_DATA)
    current = None if soft == resource.RLIM_INFINITY else soft
    if limit is None:
        yield current
        return
    new = limit if current is None else min(limit, current)
    if hard != resource.RLIM_INFINITY:
        new = min(new, hard)
    resource.setrlimit(resource.RLIMIT_DATA, (new, hard))
    try:
        yield new
    finally:
        resource.setrlimit(resource.RLIMIT_DATA, (soft, hard))
