"""One planner run as a measured subprocess: the same clock, limits and core for every planner.

Every run is a command in a fresh session (its own process group) started from this process:

* **clock**: the wall time from just before the fork to the exit (``waitid`` with ``WNOWAIT``, so
  the exit is timed when it happens, not at the next poll): interpreter start-up, imports, parsing
  and grounding are inside it, whatever the planner;
* **plan times**: every file matching the planner's plan pattern in its working folder is
  timed by its modification time minus the launch time, on the same wall clock (``time.time``);
* **limits**: ``RLIMIT_AS`` (address space, inherited by every process the planner starts) set
  in the child before it runs, and a wall-clock deadline at which the whole process group is
  killed (SIGKILL: a planner's clean-up never runs into the next run's time);
* **core**: the child's CPU affinity (``os.sched_setaffinity``) is set to the given cores before
  it runs, and every process it starts inherits it;
* **dying with the harness**: the child asks the kernel for SIGKILL when this process dies
  (``PR_SET_PDEATHSIG``) and so does the planner under ``/usr/bin/time`` (``setpriv --pdeathsig``);
  SIGTERM to this process ends it as an exception would, which kills the running group;
* **memory**: the peak resident set as ``/usr/bin/time -v`` reports it (its child is forked from
  the small ``time`` process, so the figure is the planner's own; ``wait4``'s ``ru_maxrss`` would
  include the copy of this Python forked before the exec) and, with psutil, the largest summed RSS
  of the process tree seen by polling.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

try:  # the [peers] extra: the tree's summed RSS, and leftover processes found by pid
    import psutil
except ImportError:  # pragma: no cover
    psutil = None

GNU_TIME = "/usr/bin/time"
POLL_SECONDS = 0.05
PR_SET_PDEATHSIG = 1


@dataclass(frozen=True)
class Limits:
    """What every planner of a sweep gets: wall seconds, address space (MB, 0: none), the cores it may run on."""

    seconds: float
    memory_mb: int = 4096
    cpus: tuple[int, ...] = (0,)


@dataclass
class Outcome:
    """What a run did, before any planner-specific reading of it."""

    returncode: int | None  # None when killed at the deadline
    timed_out: bool
    wall: float
    peak_mb: float | None  # the largest single process's peak RSS (GNU time), else the polled one
    tree_mb: float | None  # the largest summed RSS of the tree seen by polling (psutil), else None
    stdout: str
    stderr: str
    plans: list[tuple[Path, float]] = field(default_factory=list)  # plan files, seconds after launch
    leftovers: int = 0  # processes of the run still alive after it ended (killed)

    @property
    def signal(self) -> int | None:
        """The signal that ended the planner, if one did."""
        return -self.returncode if self.returncode is not None and self.returncode < 0 else None


def _libc() -> Any:
    try:
        return ctypes.CDLL(None, use_errno=True)
    except OSError:  # pragma: no cover
        return None


_LIBC = _libc()


def _child_setup(memory_mb: int, cpus: tuple[int, ...], parent: int) -> Any:
    """The child's set-up before the exec: default signals, death with the parent, limits, cores."""

    def setup() -> None:
        for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGPIPE):
            signal.signal(signum, signal.SIG_DFL)
        if _LIBC is not None:
            _LIBC.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        if os.getppid() != parent:  # the parent died before the prctl
            os._exit(137)
        if memory_mb > 0:
            cap = memory_mb * 1024 * 1024
            import resource

            resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
        if cpus:
            os.sched_setaffinity(0, set(cpus))

    return setup


def _wrapped(cmd: Sequence[str], time_file: Path) -> list[str]:
    """``cmd`` under GNU time (for the peak RSS) and setpriv (so that it dies when GNU time does)."""
    if not Path(GNU_TIME).exists():
        return list(cmd)
    inner = list(cmd)
    if shutil.which("setpriv"):
        inner = ["setpriv", "--pdeathsig", "KILL", "--", *inner]
    return [GNU_TIME, "-v", "-o", str(time_file), *inner]


def _terminate_as_exit() -> None:
    """SIGTERM ends this process as an exception would, so that the running planner is killed."""
    if threading.current_thread() is threading.main_thread() and signal.getsignal(signal.SIGTERM) is signal.SIG_DFL:
        signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(128 + signum))


def _plan_files(cwd: Path, patterns: Sequence[str], launched: float) -> list[tuple[Path, float]]:
    """The plan files in ``cwd``, each with its modification time in seconds after ``launched``, oldest first."""
    found: dict[Path, float] = {}
    for pattern in patterns:
        for path in cwd.glob(pattern):
            if path.is_file():
                with contextlib.suppress(OSError):
                    found[path] = path.stat().st_mtime - launched
    return sorted(found.items(), key=lambda item: (item[1], item[0].name))


class _Watch:
    """The polling thread: the tree's RSS, and the deadline at which the group is killed."""

    def __init__(self, proc: subprocess.Popen[bytes], start: float, seconds: float) -> None:
        self.proc, self.deadline = proc, start + seconds
        self.seen: dict[int, Any] = {}
        self.single = self.tree = 0  # KB
        self.timed_out = threading.Event()
        self.stop = threading.Event()
        self.exited = False
        self.lock = threading.Lock()
        self.thread = threading.Thread(target=self._run, daemon=True)

    def kill(self) -> None:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(self.proc.pid, signal.SIGKILL)
        self.kill_seen(include_leader=True)

    def kill_seen(self, include_leader: bool) -> int:
        """Kill the processes seen in the tree that are still running (psutil refuses a reused pid)."""
        killed = 0
        for pid, p in list(self.seen.items()):
            if pid == self.proc.pid and not include_leader:
                continue
            try:
                if p.is_running() and p.status() != psutil.STATUS_ZOMBIE:
                    p.kill()
                    killed += 1
            except psutil.Error:
                pass
        return killed

    def _sample(self, root: Any) -> None:
        try:
            procs = [root, *root.children(recursive=True)]
        except psutil.Error:
            return
        total = 0
        for p in procs:
            self.seen.setdefault(p.pid, p)
            try:
                rss = p.memory_info().rss // 1024
            except psutil.Error:
                continue
            self.single, total = max(self.single, rss), total + rss
        self.tree = max(self.tree, total)

    def _run(self) -> None:
        root = None
        if psutil is not None:
            with contextlib.suppress(psutil.Error):
                root = psutil.Process(self.proc.pid)
        while True:
            if root is not None:
                self._sample(root)
            left = self.deadline - time.perf_counter()
            if left <= 0:
                with self.lock:
                    if not self.exited:
                        self.timed_out.set()
                        self.kill()
                return
            if self.stop.wait(min(POLL_SECONDS, left)):
                return


def _group_alive(pgid: int) -> bool:
    """Whether a process of group ``pgid`` other than its leader still runs. The leader has exited
    but is not reaped yet (``waitid(WNOWAIT)``), so the group always answers ``killpg(pgid, 0)``:
    on Linux the group's members are read from ``/proc`` (the leader's zombie does not count)."""
    proc = Path("/proc")
    if not (proc / "self" / "stat").is_file():
        try:
            os.killpg(pgid, 0)
        except (ProcessLookupError, PermissionError):
            return False
        return True
    for entry in proc.iterdir():
        if not entry.name.isdigit() or int(entry.name) == pgid:
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rfind(")") + 2 :].split()  # state, ppid, pgrp, ...
        if len(fields) > 2 and fields[0] != "Z" and int(fields[2]) == pgid:
            return True
    return False


def child_env() -> dict[str, str]:
    """This process's environment, with ``PYTHONPATH`` made absolute: a run's folder is its working
    directory, and ``PYTHONPATH=src`` read from there would silently import another sinergy."""
    env = dict(os.environ)
    if env.get("PYTHONPATH"):
        env["PYTHONPATH"] = os.pathsep.join(str(Path(p).resolve()) for p in env["PYTHONPATH"].split(os.pathsep) if p)
    return env


def run(cmd: Sequence[str], cwd: Path, limits: Limits, plan_patterns: Sequence[str] = ()) -> Outcome:
    """Run ``cmd`` in ``cwd`` under ``limits``; kill its process group at the deadline, or when this
    process is interrupted or terminated. Any process of the group left after the planner's exit
    is killed too and counted in ``leftovers``."""
    _terminate_as_exit()
    cwd.mkdir(parents=True, exist_ok=True)
    time_file = cwd / ".time-v.txt"
    full = _wrapped(cmd, time_file)
    out_path, err_path = cwd / ".stdout.txt", cwd / ".stderr.txt"
    with out_path.open("wb") as out, err_path.open("wb") as err:
        launched = time.time()
        start = time.perf_counter()
        proc = subprocess.Popen(
            full,
            cwd=cwd,
            stdin=subprocess.DEVNULL,
            stdout=out,
            stderr=err,
            start_new_session=True,
            env=child_env(),
            preexec_fn=_child_setup(limits.memory_mb, limits.cpus, os.getpid()),
        )
        watch = _Watch(proc, start, limits.seconds)
        watch.thread.start()
        try:  # the exit, without reaping: the pid and its group stay ours while the watcher may kill them
            os.waitid(os.P_PID, proc.pid, os.WEXITED | os.WNOWAIT)
        except BaseException:
            watch.kill()
            raise
        wall = time.perf_counter() - start
        with watch.lock:
            watch.exited = True
        watch.stop.set()
        watch.thread.join()
        leftovers = 0
        if _group_alive(proc.pid):  # a child that outlived its planner
            leftovers = 1
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(proc.pid, signal.SIGKILL)
        if psutil is not None:
            leftovers = max(leftovers, watch.kill_seen(include_leader=False))
        _, status, _usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)  # reaped by wait4: Popen must not wait again
    stderr = err_path.read_text(errors="replace")
    peak = watch.single
    timed = time_file.read_text(errors="replace") if time_file.exists() else ""
    m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", timed)
    if m:
        peak = max(peak, int(m.group(1)))
    code: int | None = proc.returncode
    killed = re.search(r"Command terminated by signal (\d+)", timed)
    if killed:  # GNU time's own status is then 128 + N (or its own death); the planner's was the signal
        code = -int(killed.group(1))
    return Outcome(
        returncode=None if watch.timed_out.is_set() else code,
        timed_out=watch.timed_out.is_set(),
        wall=wall,
        peak_mb=round(peak / 1024, 1) if peak else None,
        tree_mb=round(watch.tree / 1024, 1) if watch.tree else None,
        stdout=out_path.read_text(errors="replace"),
        stderr=stderr,
        plans=_plan_files(cwd, plan_patterns, launched),
        leftovers=leftovers,
    )


# ---------------------------------------------------------------- the machine's load


def load_average() -> float:
    """The 1-minute load average (-1 when the system does not say)."""
    try:
        return round(os.getloadavg()[0], 2)
    except OSError:
        return -1.0


def wait_for_load(max_load: float, wait: float, poll: float = 5.0) -> float:
    """Wait up to ``wait`` seconds for the 1-minute load to fall to ``max_load``; the load at the end."""
    load = load_average()
    end = time.monotonic() + wait
    while load > max_load and time.monotonic() < end:
        time.sleep(min(poll, max(0.0, end - time.monotonic())))
        load = load_average()
    return load
