"""The watchdog of a local Ray that sinergy started (``--backend ray`` without ``--address``).

Run as a script, ``python -I -S _ray_watchdog.py COORDINATOR_PID``, in a session of its own,
with its standard input a pipe from the coordinator; it imports nothing of sinergy's (nor of
Ray's). While the coordinator lives, it notes every process descended from it that is Ray's
(``gcs_server``, ``raylet``, ``ray::DashboardAgent``, ``ray::RuntimeEnvAgent``, the actors'
workers, …), with its start time. When its input ends — the coordinator closed it after
``ray.shutdown()``, or the coordinator died, however (SIGKILL included) — it kills those still
running (the same process: the same start time) and exits.

Measured without it: a coordinator SIGKILLed under ``--backend ray`` took its actors, raylet
and GCS along, but Ray's dashboard and runtime-env agents, reparented to init, lived on for over
a minute. Linux only (it reads ``/proc``); elsewhere it exits at once.
"""

from __future__ import annotations

import contextlib
import os
import select
import signal
import sys

POLL = 0.5  # seconds between two looks at the coordinator's descendants


def _stat(pid: int) -> tuple[int, int] | None:
    """(parent pid, start time) of ``pid``, or None."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            text = f.read()
    except OSError:
        return None
    fields = text[text.rindex(b")") + 2 :].split()
    return int(fields[1]), int(fields[19])


def _is_rays(pid: int) -> bool:
    """A process of Ray's: a program of its package (``…/ray/core/src/ray/raylet/raylet``,
    ``…/ray/dashboard/dashboard.py``) or a worker or agent it named (``ray::…``)."""
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            cmdline = f.read()
    except OSError:
        return False
    return cmdline.startswith(b"ray::") or b"/ray/" in cmdline


def _descendants(root: int) -> dict[int, int]:
    """The processes descended from ``root`` that name Ray: pid -> start time."""
    parents: dict[int, tuple[int, int]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            found = _stat(int(entry))
            if found is not None:
                parents[int(entry)] = found
    out: dict[int, int] = {}
    for pid in parents:
        up, seen = pid, 0
        while up in parents and up != root and seen < 64:
            up, seen = parents[up][0], seen + 1
        if up == root and pid not in (root, os.getpid()) and _is_rays(pid):
            out[pid] = parents[pid][1]
    return out


def main(coordinator: int) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the terminal's Ctrl-C is the coordinator's
    noted: dict[int, int] = {}
    while True:
        if os.getppid() == coordinator:
            noted.update(_descendants(coordinator))
        ready, _, _ = select.select([sys.stdin], [], [], POLL)
        if ready and not os.read(sys.stdin.fileno(), 4096):
            break  # the end of the coordinator's pipe: closed, or the coordinator is gone
        if os.getppid() != coordinator:
            break
    for pid, started in noted.items():
        found = _stat(pid)
        if found is not None and found[1] == started:
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)


if __name__ == "__main__":
    if sys.platform.startswith("linux") and len(sys.argv) == 2 and sys.argv[1].isdigit():
        main(int(sys.argv[1]))
