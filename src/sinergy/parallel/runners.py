"""Where islands run: in turn in this process, in forked worker processes, or in Ray actors.

A runner (:class:`Runner`) takes commands for single islands — :attr:`Command.START`,
:attr:`Command.EPOCH` with the generation to breed up to and the immigrants — and hands back
their reports as they finish (``next()``); ``interrupt()`` makes every island stop at its next
generation and returns the reports still owed. Which runner runs the islands changes nothing in
what they compute (:mod:`sinergy.parallel.islands`).

What can go wrong, and what a runner makes of it:

* an island raises an :class:`~sinergy.errors.InputError` (a domain breaking its contract): the
  same error, re-raised by ``next()``; anything else: :class:`WorkerFailed`, with the traceback;
* a worker dies (a process killed or out of memory, a Ray actor lost): :class:`WorkerLost`;
* the coordinator dies, however: its worker processes end with it (:func:`die_with`);
* an evaluation runs :data:`OVERTIME` seconds past the run's time limit (a Python operator that
  never returns): cut short by an :class:`~sinergy.deadline.Alarm`, the island reports with
  ``time-limit``;
* Ctrl-C (a signal handler that raises) while the coordinator reads a worker's report: held
  until the report is read whole (:func:`held`); commands are written by a thread of their own.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import signal
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING, Any, NoReturn, Protocol

from ..deadline import Alarm, Deadline, Overtime, setting_up
from ..errors import InputError, TimeUp
from ..gp.programs import Program
from ..gp.run import Stop
from ..gp.settings import Settings
from ..io.domains import end_with_stray_threads
from .context import Context, EncodingSource
from .island import Island, Report

# multiprocessing, queue, ctypes, logging, socket, subprocess and traceback are imported where
# the processes, Ray or a worker's failure use them: one worker (Serial) needs none of them, and
# they were 15-20 ms of every start
if TYPE_CHECKING:
    import queue
    import subprocess
    from multiprocessing.connection import Connection

__all__ = [
    "Command",
    "EncodingSource",
    "Overtime",
    "Processes",
    "Ray",
    "Runner",
    "Serial",
    "WorkerFailed",
    "WorkerLost",
    "die_with",
    "held",
    "reap",
    "setting_up",
]


class Command(StrEnum):
    """What a runner is told to do with an island (or, ``CLOSE``, with a worker)."""

    START = "start"
    EPOCH = "epoch"
    CLOSE = "close"


class Runner(Protocol):
    """Runs islands' commands; see the module's docstring."""

    def submit(self, index: int, command: Command, until: int = 0, immigrants: Sequence[Program] = ()) -> None: ...

    def next(self) -> Report: ...

    def interrupt(self, hurry: Callable[[], bool] | None = None) -> list[Report]: ...

    def close(self) -> None: ...


def _execute(island: Island, command: Command, until: int, immigrants: Sequence[Program]) -> Report:
    """Run a command (start or epoch) on one island."""
    return island.start() if command == Command.START else island.epoch(until, immigrants)


class Serial:
    """The islands in turn, in this process (commands run when their report is asked for)."""

    def __init__(self, islands: list[Island]) -> None:
        self.islands = islands
        self.queue: deque[tuple[int, Command, int, Sequence[Program]]] = deque()
        self.guard = Alarm(_deadline(islands), OVERTIME)

    def submit(self, index: int, command: Command, until: int = 0, immigrants: Sequence[Program] = ()) -> None:
        self.queue.append((index, command, until, immigrants))

    def next(self) -> Report:
        index, command, until, immigrants = self.queue.popleft()
        return _guarded(self.guard, self.islands[index], command, until, immigrants)

    def interrupt(self, hurry: Callable[[], bool] | None = None) -> list[Report]:
        self.queue.clear()
        return [island.interrupted() for island in self.islands]

    def close(self) -> None:
        self.guard.close()


def _deal(n_islands: int, workers: int) -> list[list[int]]:
    """Island indexes per worker, round-robin."""
    return [list(range(w, n_islands, workers)) for w in range(min(workers, n_islands))]


class WorkerLost(Exception):
    """A worker (a process or a Ray actor) died or stopped answering: its islands are lost.
    :func:`sinergy.parallel.islands.evolve` ends the run with the best plan found so far."""


class WorkerFailed(Exception):
    """An island raised something other than an :class:`InputError` in a worker: an internal
    error, with the worker's traceback (``str(error)`` is one line, :attr:`details` the rest)."""

    def __init__(self, summary: str, details: str) -> None:
        super().__init__(summary)
        self.details = details


@dataclass(frozen=True, slots=True)
class _Failure:
    """What a worker sends back when an island's command raised: the exception itself when it
    is an :class:`InputError` (re-raised as in one process), else its traceback."""

    error: InputError | None
    summary: str
    details: str

    @classmethod
    def of(cls, error: BaseException) -> _Failure:
        import traceback

        details = traceback.format_exc()
        summary = f"{type(error).__name__}: {error}".splitlines()[0] if str(error) else type(error).__name__
        if isinstance(error, InputError):
            try:
                pickle.dumps(error)
            except Exception:
                error = InputError(str(error))
            return cls(error, summary, details)
        return cls(None, summary, details)

    def raise_(self) -> NoReturn:
        if self.error is not None:
            raise self.error
        raise WorkerFailed(f"an island's worker failed: {self.summary}", self.details)


OVERTIME = 0.25
"""Seconds past the run's time limit after which an evaluation still running is cut short (then
every :data:`~sinergy.deadline.REPEAT` seconds, until the island stops): with the re-check of
the plan, also bounded (:data:`sinergy.solving.planner.CHECK_GRACE`), the command ends within a
second of its limit. Half a second here was most of what large tasks' commands ran past their
limit (an evaluation of the lifted h_FF on thousands of objects takes a tenth of a second and
more: ``benchmarks/time_limit_wall.py``)."""

STUCK = 0.25
"""Seconds past :data:`OVERTIME` the coordinator waits for a worker's report before it takes the
worker for stuck (SIGSTOPped, or in C code that never returns to Python, whose timer cannot
fire) and kills it: the run ends with what the others have."""


def _deadline(islands: Iterable[Island]) -> Deadline | None:
    """The run's deadline, as its islands know it (None: no time limit)."""
    return next((i.deadline for i in islands if i.deadline is not None), None)


def _guarded(guard: Alarm, island: Island, command: Command, until: int, immigrants: Sequence[Program]) -> Report:
    """:func:`_execute` under ``guard`` (:data:`OVERTIME` past the deadline): an island cut short
    reports where it is, stopped by the time limit."""
    try:
        with guard.armed():
            return _execute(island, command, until, immigrants)
    except Overtime:
        return island.overtime()
    except MemoryError:  # the process's budget (--memory-limit): the island ends with its best so far
        return island.overtime(Stop.MEMORY_LIMIT)


PR_SET_PDEATHSIG = 1  # <linux/prctl.h>
WATCH_SECONDS = 0.5  # how often a worker checks that its coordinator is alive


def reap(process: Any) -> None:
    """Wait for a worker process told to end (up to 5 s), killing it if it does not."""
    process.join(timeout=5)
    if process.is_alive():
        process.kill()
        process.join(timeout=5)


def die_with(coordinator: int) -> None:
    """Make this worker process end when its coordinator ends, whatever ends it (SIGKILL and the
    OOM killer included): on Linux the kernel sends it SIGKILL (``PR_SET_PDEATHSIG``); anywhere,
    a thread checks every :data:`WATCH_SECONDS` that its parent is still the coordinator."""
    if sys.platform.startswith("linux"):
        with contextlib.suppress(Exception):  # no libc, no prctl: the watcher alone
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    if os.getppid() != coordinator:  # it died before the call above
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(WATCH_SECONDS)
            if os.getppid() != coordinator:
                os._exit(1)

    threading.Thread(target=watch, name="sinergy-coordinator-watch", daemon=True).start()


def _serve(
    connection: Connection, islands: dict[int, Island], stop: Any, coordinator: int, inherited: list[Connection]
) -> None:
    """A worker process: run its islands' commands in order until told to close, or until the
    coordinator is gone (its end of the pipe closed, or the process itself)."""
    for other in inherited:  # the coordinator's ends of the pipes, forked along: only it may hold them
        other.close()
    die_with(coordinator)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the coordinator decides what Ctrl-C means
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not the coordinator's handler: a worker just ends
    for island in islands.values():
        island.stop = stop.is_set
    guard = Alarm(_deadline(islands.values()), OVERTIME)
    while True:
        try:
            index, command, until, immigrants = connection.recv()
        except (EOFError, OSError):
            return
        if command == Command.CLOSE:
            return
        try:
            reply: Any = _guarded(guard, islands[index], command, until, immigrants)
        except BaseException as error:
            reply = _Failure.of(error)
        try:
            connection.send(reply)
        except OSError:  # the coordinator is gone
            return


def _serve_and_end(*args: Any) -> None:
    """:func:`_serve`, then the worker ends at once even if a domain's operator left a thread
    running (Python would wait for it, and the coordinator 5 s for the worker)."""
    try:
        _serve(*args)
    finally:
        end_with_stray_threads(0, exit_handlers=False)


def _collect(
    next_report: Callable[[float], Report | None],
    pending: Callable[[], bool],
    hurry: Callable[[], bool] | None,
    grace: float,
) -> list[Report]:
    """The reports that come in (``next_report`` polled every 0.1 s) while ``pending()``, for at
    most ``grace`` seconds or until ``hurry()`` is true; a lost worker's islands owe nothing."""
    owed: list[Report] = []
    give_up = time.monotonic() + grace
    while pending():
        if (hurry is not None and hurry()) or time.monotonic() >= give_up:
            break
        with contextlib.suppress(WorkerLost):
            report = next_report(0.1)
            if report is not None:
                owed.append(report)
    return owed


@contextlib.contextmanager
def held() -> Iterator[None]:
    """SIGINT and SIGTERM held back for a step of the coordinator's talk with its workers (reading
    a message, counting it), then delivered as the step ends, each to the handler it would have
    had. A handler that raises (Ctrl-C's ``KeyboardInterrupt``) would otherwise cut a report in
    two, and the rest of it, read as the next message's length, would hang the coordinator; or
    leave a message read but not counted. Only handlers that are Python functions are held
    (the default action of SIGTERM ends the process, which cuts nothing that matters); only in
    the main thread, the only one Python's handlers run in."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    noted: list[int] = []
    me = os.getpid()

    def note(signum: int, frame: FrameType | None) -> None:
        if os.getpid() != me:  # a worker forked meanwhile, before its own handlers: SIGTERM ends it
            if signum != signal.SIGINT:
                signal.signal(signum, signal.SIG_DFL)
                os.kill(os.getpid(), signum)
            return
        noted.append(signum)

    caught = (signal.SIGINT, signal.SIGTERM, *((signal.SIGHUP,) if hasattr(signal, "SIGHUP") else ()))
    handlers: dict[int, Any] = {s: h for s in caught if callable(h := signal.getsignal(s))}
    for signum in handlers:
        signal.signal(signum, note)
    try:
        yield
    finally:
        for signum, handler in handlers.items():
            signal.signal(signum, handler)
        first: BaseException | None = None
        for signum in noted:  # every one, to its handler (a second Ctrl-C hurries the end)
            try:
                signal.raise_signal(signum)
            except BaseException as error:
                first = first or error
        if first is not None:
            raise first


class Processes:
    """The islands in ``workers`` forked processes (the encoding is inherited, not pickled).

    A worker that dies (killed, out of memory) is a :class:`WorkerLost` from :meth:`next` or
    :meth:`submit`; the others go on until :meth:`interrupt` or :meth:`close`. The workers end
    with the coordinator, however it ends (:func:`die_with`). Commands are written to the
    workers' pipes by a thread of the coordinator's (:meth:`_write`), reports read whole under
    :func:`held`: an interrupt never cuts a message in two."""

    GRACE = 10.0  # seconds an interrupt waits for the islands to report before giving up on them

    def __init__(self, islands: list[Island], workers: int) -> None:
        import multiprocessing
        import queue

        context = multiprocessing.get_context("fork")
        self.stop = context.Event()
        self.workers: list[tuple[Any, Connection]] = []
        self.owner: dict[int, int] = {}
        self.indexes: list[list[int]] = []
        self.lost: set[int] = set()
        me = os.getpid()
        for w, indexes in enumerate(_deal(len(islands), workers)):
            parent, child = context.Pipe()
            mine = {i: islands[i] for i in indexes}
            inherited = [c for _, c in self.workers] + [parent]
            process = context.Process(target=_serve_and_end, args=(child, mine, self.stop, me, inherited), daemon=True)
            with held():  # a Ctrl-C in the middle of the fork (in its at-fork hooks) would be ignored, not raised
                process.start()
            child.close()
            self.workers.append((process, parent))
            self.indexes.append(indexes)
            self.owner.update({i: w for i in indexes})
        self.pending = [0] * len(self.workers)  # the reports each worker owes
        # past the run's time limit, how long a report is waited for (:data:`OVERTIME`, :data:`STUCK`)
        deadline = _deadline(islands)
        self.give_up = None if deadline is None else deadline.later(OVERTIME + STUCK)
        self.heard = 0.0  # when the last report came in (time.monotonic)
        self.inbox: deque[Any] = deque()  # replies read whole, not yet handed out
        self.outbox: queue.SimpleQueue[tuple[int, memoryview] | None] = queue.SimpleQueue()
        # started once every worker is forked (a fork copies no thread but the caller's)
        self.writer = threading.Thread(target=self._write, name="sinergy-commands", daemon=True)
        self.writer.start()

    def _write(self) -> None:
        """The writer thread: each command written whole to its worker's pipe, in order, until
        told to end (None). Not the main thread's job: a signal handler cannot cut a command
        there, nor a worker busy with another of its islands (its pipe full) hold the main
        thread, and Ctrl-C, up. A worker gone is told by its own pipe's end of file."""
        while (item := self.outbox.get()) is not None:
            w, data = item
            with contextlib.suppress(OSError):
                self.workers[w][1].send_bytes(data)

    def submit(self, index: int, command: Command, until: int = 0, immigrants: Sequence[Program] = ()) -> None:
        w = self.owner[index]
        if w in self.lost:
            raise self._lost(w)
        from multiprocessing.reduction import ForkingPickler

        data = ForkingPickler.dumps((index, command, until, list(immigrants)))
        with held():  # queued and counted, or neither
            self.outbox.put((w, data))
            self.pending[w] += 1

    def next(self) -> Report:
        """The next report; past the time limit by :data:`OVERTIME` and :data:`STUCK`, and as
        long after the last report came in, the workers that owe one are taken for stuck: killed,
        a :class:`WorkerLost`. (Each island that reports past the time limit stops: a worker
        that starts its islands late, one after the other, on a loaded machine, is answering,
        not stuck.)"""
        wait = None
        if self.give_up is not None and self.give_up.at is not None:
            wait = max(self.give_up.at, self.heard + OVERTIME + STUCK) - time.monotonic()
            wait = max(wait, 0.0)
        report = self._next(wait)
        if report is None:
            raise self._stuck()
        return report

    def _stuck(self) -> WorkerLost:
        """The workers that owe a report past the time limit, killed (SIGKILL reaches a stopped
        process, and one in C code), as one :class:`WorkerLost`."""
        stuck = [w for w in range(len(self.workers)) if self.pending[w] and w not in self.lost]
        for w in stuck:
            with contextlib.suppress(OSError):
                self.workers[w][0].kill()
        late = round(OVERTIME + STUCK, 2)
        lost = [str(self._lost(w)).replace(" was killed by SIGKILL", "") for w in stuck]
        return WorkerLost(f"{'; '.join(lost)} did not answer {late} s past the time limit: killed")

    def _next(self, timeout: float | None) -> Report | None:
        """The next report of a worker that owes one (None: none within ``timeout`` seconds).
        Waiting can be interrupted; reading a report that has begun to come in cannot
        (:func:`held`): an interrupt then comes once it is read, and it is handed out next."""
        if not self.inbox:
            waiting = {
                self.workers[w][1]: w for w in range(len(self.workers)) if self.pending[w] and w not in self.lost
            }
            if not waiting:
                raise RuntimeError("no island is running")
            from multiprocessing.connection import Connection, wait

            ready = wait(list(waiting), timeout)
            if not ready:
                return None
            connection = ready[0]
            assert isinstance(connection, Connection)
            w = waiting[connection]
            with held():
                try:
                    self.inbox.append(connection.recv())
                    self.pending[w] -= 1
                    self.heard = time.monotonic()
                    dead = False
                except Exception:  # the end of file or half a message: it died while it answered
                    dead = True
            if dead:
                raise self._lost(w)
        reply = self.inbox.popleft()
        if isinstance(reply, _Failure):
            reply.raise_()
        report: Report = reply
        return report

    def owed(self) -> bool:
        """Some report is still to come in, or to be handed out."""
        return bool(self.inbox) or any(p for w, p in enumerate(self.pending) if w not in self.lost)

    def _lost(self, w: int) -> WorkerLost:
        """Worker ``w`` is gone: why, as the user is told."""
        self.lost.add(w)
        self.pending[w] = 0
        process = self.workers[w][0]
        process.join(timeout=1)
        code = process.exitcode
        how = "is not answering" if code is None else "died"
        if code is not None and code < 0:
            with contextlib.suppress(ValueError):
                how = f"was killed by {signal.Signals(-code).name}"
        elif code is not None:
            how = f"exited with status {code}"
        islands = ", ".join(map(str, self.indexes[w]))
        return WorkerLost(f"worker process {process.pid} (island{'s' * (len(self.indexes[w]) > 1)} {islands}) {how}")

    def interrupt(self, hurry: Callable[[], bool] | None = None) -> list[Report]:
        """Ask every island to stop at its next generation; their reports, as they come in
        within :attr:`GRACE` seconds (or until ``hurry()`` is true: a second Ctrl-C). A worker
        that dies meanwhile, or does not answer, owes nothing (its islands keep their last report)."""
        with held():
            self.stop.set()
        left = None if self.give_up is None else self.give_up.left()
        grace = self.GRACE if left is None else min(self.GRACE, max(left, 0.05))
        return _collect(self._next, self.owed, hurry, grace)

    def close(self) -> None:
        """End the workers: told to close when they have nothing in hand, else terminated; then
        the writer thread."""
        from multiprocessing.reduction import ForkingPickler

        close = ForkingPickler.dumps((0, Command.CLOSE, 0, None))
        for w in range(len(self.workers)):
            if w not in self.lost and not self.pending[w]:
                self.outbox.put((w, close))
        self.outbox.put(None)
        for w, (process, _) in enumerate(self.workers):
            if self.pending[w] or w in self.lost:
                process.terminate()  # a command the writer still has for it then fails, and it goes on
                with contextlib.suppress(OSError, TypeError):  # a stopped process gets SIGTERM once continued
                    os.kill(process.pid, signal.SIGCONT)
        for process, _ in self.workers:
            reap(process)
        self.writer.join(timeout=5)
        for _, connection in self.workers:
            connection.close()


class _RayIslands:
    """Some islands in a Ray actor (made a Ray actor class when the backend starts: commands run
    in order in its default concurrency group, ``stop`` in a group of its own, mid-epoch)."""

    def __init__(
        self,
        source: EncodingSource,
        settings: Settings,
        indexes: list[int],
        deadline: Deadline | None = None,
        checkpoint_every: int = 0,
        states: dict[int, bytes] | None = None,
    ) -> None:
        self.stopped = False
        self.islands: dict[int, Island] = {}  # none when the time limit cut their set-up short
        try:
            # within the time limit, as the process workers' islands are built (an actor's
            # constructor runs in its main thread, where the alarm can fire)
            with setting_up(deadline):
                encoding = source.load()
                for i in indexes:
                    self.islands[i] = Island(encoding, settings, i, deadline, checkpoint_every)
        except TimeUp:
            self.islands.clear()
        for i, island in self.islands.items():
            island.stop = lambda: self.stopped
            if states and i in states:
                island.restore(pickle.loads(states[i]))

    def execute(self, index: int, command: Command, until: int, immigrants: Sequence[Program]) -> Report:
        if index not in self.islands:  # its set-up was cut short: it stopped, by the time limit, before its start
            return Report(index, Stop.TIME_LIMIT, 0, 0, None, [], [], None)
        return _execute(self.islands[index], command, until, immigrants)

    def stop(self) -> None:
        self.stopped = True


def _check_address(address: str) -> None:
    """Fail at once, in one line, where no cluster can answer ``address`` (Ray itself retries
    for minutes): a HOST:PORT nothing listens on, or no HOST:PORT at all. ``auto`` and
    ``ray://`` addresses are Ray's to find."""
    if address == "auto" or "://" in address:
        return
    host, _, port = address.rpartition(":")
    if not host or not port.isdigit():
        raise InputError(f"--address {address}: expected HOST:PORT of a Ray cluster's head (or auto)")
    import socket

    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=5).close()
    except OSError as error:
        raise InputError(f"--address {address}: no Ray cluster answers there ({error.strerror or error})") from None


class Ray:
    """The islands in ``workers`` Ray actors (``ray.init(address)`` unless Ray is running; the
    Ray it started, it shuts down at :meth:`close`). An actor that dies is a
    :class:`WorkerLost`, as a process is."""

    GRACE = Processes.GRACE

    def __init__(
        self, settings: Settings, context: Context, checkpoint_every: int = 0, states: dict[int, bytes] | None = None
    ) -> None:
        """The actors' count, the cluster's address, the source they rebuild the task from and
        the deadline: ``context``'s; ``checkpoint_every`` and ``states``: the islands'
        (:class:`Island`), the states by island."""
        source, workers, address, deadline = context.source, context.workers, context.address, context.deadline
        if source is None:
            raise InputError("the ray backend needs the run's Source (domain and problem as given)")
        try:
            import ray
        except ImportError:
            raise InputError("--backend ray needs Ray: pip install 'sinergy[ray]'") from None
        import logging

        self.ray = ray
        self.started = False
        self.watchdog: subprocess.Popen[bytes] | None = None
        if not ray.is_initialized():
            if address:
                _check_address(address)
            else:  # before Ray's threads start: a local Ray's processes end with this one
                self.watchdog = _start_watchdog()
            main = threading.current_thread() is threading.main_thread()
            handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)} if main else {}
            try:
                if address:
                    ray.init(address=address, logging_level=logging.ERROR, log_to_driver=False)
                else:
                    ray.init(include_dashboard=False, logging_level=logging.ERROR, log_to_driver=False)
            except (ConnectionError, RuntimeError, ValueError) as error:
                self._stop_watchdog()
                where = f"join the Ray cluster at {address}" if address else "start Ray on this machine"
                raise InputError(f"--backend ray: could not {where}: {str(error).splitlines()[0]}") from None
            finally:
                for signum, handler in handlers.items():  # Ray's own would end this process on SIGTERM
                    if handler is not None:
                        signal.signal(signum, handler)
            self.started = True
        controlled = type(
            "RayIslands", (_RayIslands,), {"stop": ray.method(concurrency_group="control")(_RayIslands.stop)}
        )
        actor: Any = ray.remote(concurrency_groups={"control": 1})(controlled)  # type: ignore[call-overload]
        self.actors: list[Any] = []
        self.indexes = _deal(settings.islands, workers)
        self.owner: dict[int, int] = {}
        self.lost: set[int] = set()
        for a, indexes in enumerate(self.indexes):
            mine = {i: states[i] for i in indexes if states and i in states}
            self.actors.append(actor.remote(source, settings, indexes, deadline, checkpoint_every, mine))
            self.owner.update({i: a for i in indexes})
        self.futures: dict[Any, int] = {}  # what each actor owes, to the actor

    def submit(self, index: int, command: Command, until: int = 0, immigrants: Sequence[Program] = ()) -> None:
        a = self.owner[index]
        if a in self.lost:
            raise self._lost(a, "died")
        self.futures[self.actors[a].execute.remote(index, command, until, list(immigrants))] = a

    def next(self) -> Report:
        report = self._next(None)
        assert report is not None
        return report

    def _next(self, timeout: float | None) -> Report | None:
        if not self.futures:
            raise RuntimeError("no island is running")
        ready, _ = self.ray.wait(list(self.futures), num_returns=1, timeout=timeout)
        if not ready:
            return None
        a = self.futures.pop(ready[0])
        try:
            report: Report = self.ray.get(ready[0])
        except self.ray.exceptions.RayActorError as error:
            raise self._lost(a, "died" if "killed" not in str(error) else "was killed") from None
        except self.ray.exceptions.RayTaskError as error:
            cause = error.cause if isinstance(error.cause, BaseException) else None
            if isinstance(cause, InputError):
                raise cause from None
            what = str(cause or error).splitlines()[0]
            raise WorkerFailed(f"an island's Ray actor failed: {what}", str(error)) from None
        return report

    def _lost(self, a: int, how: str) -> WorkerLost:
        self.lost.add(a)
        self.futures = {f: owner for f, owner in self.futures.items() if owner != a}
        islands = ", ".join(map(str, self.indexes[a]))
        return WorkerLost(f"Ray actor {a} (island{'s' * (len(self.indexes[a]) > 1)} {islands}) {how}")

    def interrupt(self, hurry: Callable[[], bool] | None = None) -> list[Report]:
        """As :meth:`Processes.interrupt`, for the actors."""
        for a, actor in enumerate(self.actors):
            if a not in self.lost:
                with contextlib.suppress(self.ray.exceptions.RayError):
                    self.ray.get(actor.stop.remote(), timeout=self.GRACE)
        return _collect(self._next, lambda: bool(self.futures), hurry, self.GRACE)

    def close(self) -> None:
        for a in self.actors:
            with contextlib.suppress(Exception):
                self.ray.kill(a)
        if self.started:
            self.ray.shutdown()
        self._stop_watchdog()

    def _stop_watchdog(self) -> None:
        """The watchdog told that Ray is shut down: it kills what of it still runs, and ends."""
        if self.watchdog is not None:
            with contextlib.suppress(OSError):
                assert self.watchdog.stdin is not None
                self.watchdog.stdin.close()
            import subprocess

            with contextlib.suppress(subprocess.TimeoutExpired):
                self.watchdog.wait(timeout=5)
            self.watchdog = None


def _start_watchdog() -> subprocess.Popen[bytes] | None:
    """The watchdog of a local Ray (:mod:`sinergy.parallel._ray_watchdog`): it kills Ray's
    processes when this process ends, however it ends (Ray's dashboard and runtime-env agents
    outlive a SIGKILLed driver otherwise). Linux only; None elsewhere or if it cannot start."""
    if not sys.platform.startswith("linux"):
        return None
    import subprocess

    script = Path(__file__).with_name("_ray_watchdog.py")
    try:
        return subprocess.Popen(
            [sys.executable, "-I", "-S", str(script), str(os.getpid())],
            stdin=subprocess.PIPE,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,  # not in the terminal's group: Ctrl-C is the coordinator's
        )
    except OSError:
        return None
