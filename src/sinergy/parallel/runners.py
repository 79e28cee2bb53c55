"""Where islands run: in turn in this process, in forked worker processes, or in Ray actors.

A runner (:class:`Runner`) takes commands for single islands — :attr:`Command.START`,
:attr:`Command.EPOCH` with the generation to breed up to and the immigrants — and hands back
their reports as they finish (``next()``); ``interrupt()`` makes every island stop at its next
generation and returns the reports still owed. Which runner runs the islands changes nothing in
what they compute (:mod:`sinergy.parallel.islands`).
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import signal
import traceback
from collections import deque
from collections.abc import Sequence
from enum import StrEnum
from multiprocessing.connection import Connection
from typing import Any, Protocol

from ..errors import InputError
from ..gp.encoding import Encoding
from ..gp.programs import Program
from ..gp.settings import Settings
from .island import Island, Report

__all__ = ["Command", "EncodingSource", "Runner", "Serial", "Processes", "Ray"]


class Command(StrEnum):
    """What a runner is told to do with an island (or, ``CLOSE``, with a worker)."""

    START = "start"
    EPOCH = "epoch"
    CLOSE = "close"


class Runner(Protocol):
    """Runs islands' commands; see the module's docstring."""

    def submit(self, index: int, command: Command, until: int = 0, immigrants: Sequence[Program] = ()) -> None: ...

    def next(self) -> Report: ...

    def interrupt(self) -> list[Report]: ...

    def close(self) -> None: ...


class EncodingSource(Protocol):
    """How to rebuild a run's encoding in another process or on another machine (picklable):
    :class:`sinergy.solving.load.Source`."""

    def load(self) -> Encoding: ...


def _execute(island: Island, command: Command, until: int, immigrants: Sequence[Program]) -> Report:
    """Run a command (start or epoch) on one island."""
    return island.start() if command == Command.START else island.epoch(until, immigrants)


class Serial:
    """The islands in turn, in this process (commands run when their report is asked for)."""

    def __init__(self, islands: list[Island]) -> None:
        self.islands = islands
        self.queue: deque[tuple[int, Command, int, Sequence[Program]]] = deque()

    def submit(self, index: int, command: Command, until: int = 0, immigrants: Sequence[Program] = ()) -> None:
        self.queue.append((index, command, until, immigrants))

    def next(self) -> Report:
        index, command, until, immigrants = self.queue.popleft()
        return _execute(self.islands[index], command, until, immigrants)

    def interrupt(self) -> list[Report]:
        self.queue.clear()
        return [island.interrupted() for island in self.islands]

    def close(self) -> None:
        pass


def _deal(n_islands: int, workers: int) -> list[list[int]]:
    """Island indexes per worker, round-robin."""
    return [list(range(w, n_islands, workers)) for w in range(min(workers, n_islands))]


def _serve(connection: Connection, islands: dict[int, Island], stop: Any) -> None:
    """A worker process: run its islands' commands in order until told to close."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the coordinator decides what Ctrl-C means
    for island in islands.values():
        island.stop = stop.is_set
    while True:
        try:
            index, command, until, immigrants = connection.recv()
        except EOFError:
            return
        if command == Command.CLOSE:
            return
        try:
            reply: Any = _execute(islands[index], command, until, immigrants)
        except BaseException:
            reply = ("error", traceback.format_exc())
        connection.send(reply)


class Processes:
    """The islands in ``workers`` forked processes (the encoding is inherited, not pickled)."""

    def __init__(self, islands: list[Island], workers: int) -> None:
        context = multiprocessing.get_context("fork")
        self.stop = context.Event()
        self.workers: list[tuple[Any, Connection]] = []
        self.owner: dict[int, int] = {}
        for w, indexes in enumerate(_deal(len(islands), workers)):
            parent, child = context.Pipe()
            mine = {i: islands[i] for i in indexes}
            process = context.Process(target=_serve, args=(child, mine, self.stop), daemon=True)
            process.start()
            child.close()
            self.workers.append((process, parent))
            self.owner.update({i: w for i in indexes})
        self.pending = [0] * len(self.workers)

    def submit(self, index: int, command: Command, until: int = 0, immigrants: Sequence[Program] = ()) -> None:
        w = self.owner[index]
        self.workers[w][1].send((index, command, until, list(immigrants)))
        self.pending[w] += 1

    def next(self) -> Report:
        waiting = {self.workers[w][1]: w for w in range(len(self.workers)) if self.pending[w]}
        ready = multiprocessing.connection.wait(list(waiting))
        connection = ready[0]
        assert isinstance(connection, Connection)
        reply = connection.recv()
        self.pending[waiting[connection]] -= 1
        if isinstance(reply, tuple):
            raise RuntimeError(f"an island's worker process failed:\n{reply[1]}")
        report: Report = reply
        return report

    def interrupt(self) -> list[Report]:
        self.stop.set()
        owed = []
        while any(self.pending):
            owed.append(self.next())
        return owed

    def close(self) -> None:
        for process, connection in self.workers:
            with contextlib.suppress(BrokenPipeError, OSError):
                connection.send((0, Command.CLOSE, 0, None))
            process.join(timeout=5)
            if process.is_alive():
                process.terminate()


class _RayIslands:
    """Some islands in a Ray actor (made a Ray actor class when the backend starts: commands run
    in order in its default concurrency group, ``stop`` in a group of its own, mid-epoch)."""

    def __init__(self, source: EncodingSource, settings: Settings, indexes: list[int]) -> None:
        encoding = source.load()
        self.stopped = False
        self.islands = {i: Island(encoding, settings, i) for i in indexes}
        for island in self.islands.values():
            island.stop = lambda: self.stopped

    def execute(self, index: int, command: Command, until: int, immigrants: Sequence[Program]) -> Report:
        return _execute(self.islands[index], command, until, immigrants)

    def stop(self) -> None:
        self.stopped = True


class Ray:
    """The islands in ``workers`` Ray actors (``ray.init(address)`` unless Ray is running)."""

    def __init__(self, source: EncodingSource, settings: Settings, workers: int, address: str | None) -> None:
        try:
            import ray
        except ImportError:
            raise InputError("--backend ray needs Ray: pip install 'sinergy[ray]'") from None
        self.ray = ray
        if not ray.is_initialized():
            if address:
                ray.init(address=address, logging_level=logging.ERROR, log_to_driver=False)
            else:
                ray.init(include_dashboard=False, logging_level=logging.ERROR, log_to_driver=False)
        controlled = type(
            "RayIslands", (_RayIslands,), {"stop": ray.method(concurrency_group="control")(_RayIslands.stop)}
        )
        actor: Any = ray.remote(concurrency_groups={"control": 1})(controlled)  # type: ignore[call-overload]
        self.actors = []
        self.owner: dict[int, Any] = {}
        for indexes in _deal(settings.islands, workers):
            a = actor.remote(source, settings, indexes)
            self.actors.append(a)
            self.owner.update({i: a for i in indexes})
        self.futures: list[Any] = []

    def submit(self, index: int, command: Command, until: int = 0, immigrants: Sequence[Program] = ()) -> None:
        self.futures.append(self.owner[index].execute.remote(index, command, until, list(immigrants)))

    def next(self) -> Report:
        ready, self.futures = self.ray.wait(self.futures, num_returns=1)
        report: Report = self.ray.get(ready[0])
        return report

    def interrupt(self) -> list[Report]:
        self.ray.get([a.stop.remote() for a in self.actors])
        owed = []
        while self.futures:
            owed.append(self.next())
        return owed

    def close(self) -> None:
        for a in self.actors:
            self.ray.kill(a)
