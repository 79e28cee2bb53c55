"""Islands: sub-populations evolving side by side, with migration, in processes or Ray actors.

``Settings.islands`` sub-populations of ``Settings.population`` programs each evolve in
lockstep epochs of ``migration_interval`` generations. After each epoch, island ``i`` receives
copies of the ``migrants`` best programs of island ``i-1`` (a ring), which replace its worst.
Island 0 has the run's seed; island ``i`` a seed derived from it (:func:`island_seed`).

What a run computes depends on the settings alone: the islands, their seeds, the epochs and the
migrations are the same whatever runs them —

* ``workers=1``: the islands in turn, in this process;
* ``backend="process"``: ``workers`` forked processes, the islands dealt round-robin;
* ``backend="ray"``: ``workers`` Ray actors, on this machine or a Ray cluster (``address``), the
  task rebuilt in each actor from a :class:`Source`.

— so the same seed and settings give the identical run with 1, 2 or 8 workers and either
backend (the time limit aside: it stops islands at whatever generation they have reached).
The run stops at the end of the first epoch in which an island's budget ended (generations,
time limit, or its first solution with ``stop_at_first``). Ctrl-C asks every island to stop at
its next generation and keeps the best program found so far.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import signal
import tempfile
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

from .encoding import Encoding
from .errors import InputError
from .evolution import GenerationStats, Key, Program, Result, Run, Settings
from .simulator import WORST, Evaluation

__all__ = ["BACKENDS", "Island", "Report", "Source", "evolve", "island_seed"]

BACKENDS = ("process", "ray")

_STOP_ORDER = ("interrupted", "first-solution", "time-limit", "generations")


def island_seed(seed: int, index: int) -> int:
    """Island ``index``'s seed: the run's own for island 0, distinct derived ones after it."""
    return seed if index == 0 else (seed * 0x9E3779B1 + index * 0x85EBCA77) % (1 << 63)


@dataclass(slots=True)
class Report:
    """What an island tells after an epoch."""

    index: int
    stopped: str | None
    generation: int
    evaluations: int
    best: tuple[Key, Program, Evaluation] | None
    emigrants: list[Program]
    history: list[GenerationStats]  # the generations since the last report
    first_solution: tuple[int, int, float] | None  # generation, length, seconds since the island started


class Island:
    """One sub-population: a :class:`Run` with its own seed, advanced epoch by epoch.

    ``stop``: asked between generations; when it returns true the island stops where it is
    (what runs the island sets it: a shared event, a flag set by another thread)."""

    def __init__(self, encoding: Encoding, settings: Settings, index: int) -> None:
        self.index = index
        self.settings = settings
        self.run = Run(encoding, replace(settings, seed=island_seed(settings.seed, index)))
        self.stop: Callable[[], bool] = lambda: False
        self._reported = 0

    def start(self) -> Report:
        self.run.start()
        return self._report(self.run.advance(1))

    def epoch(self, until: int, immigrants: Sequence[Program]) -> Report:
        """Take in ``immigrants``, then breed up to generation ``until``."""
        if self.stop():
            return self.interrupted()
        self.run.immigrate(immigrants)
        return self._report(self.run.advance(until, self.stop))

    def interrupted(self) -> Report:
        """What the island has, as it stops."""
        return self._report("interrupted")

    def _report(self, stopped: str | None) -> Report:
        run = self.run
        history = run.history[self._reported :]
        self._reported = len(run.history)
        first = None
        if run.first_solution_generation is not None:
            assert run.first_solution_length is not None and run.first_solution_seconds is not None
            first = (run.first_solution_generation, run.first_solution_length, run.first_solution_seconds)
        return Report(
            self.index,
            stopped,
            run.generation,
            run.evaluations,
            run.best,
            run.emigrants(self.settings.migrants),
            history,
            first,
        )


# -- where the islands run ---------------------------------------------------------------
class _Serial:
    """The islands in turn, in this process."""

    def __init__(self, islands: list[Island]) -> None:
        self.islands = islands

    def start(self) -> list[Report]:
        return [island.start() for island in self.islands]

    def epoch(self, until: int, immigrants: dict[int, list[Program]]) -> list[Report]:
        return [island.epoch(until, immigrants[island.index]) for island in self.islands]

    def interrupt(self) -> list[Report]:
        return [island.interrupted() for island in self.islands]

    def close(self) -> None:
        pass


def _deal(n_islands: int, workers: int) -> list[list[int]]:
    """Island indexes per worker, round-robin."""
    return [list(range(w, n_islands, workers)) for w in range(min(workers, n_islands))]


def _serve(connection: Connection, islands: list[Island], stop: Any) -> None:
    """A worker process: run commands on its islands until told to close."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the coordinator decides what Ctrl-C means
    for island in islands:
        island.stop = stop.is_set
    while True:
        try:
            command, until, immigrants = connection.recv()
        except EOFError:
            return
        if command == "close":
            return
        try:
            if command == "start":
                reply: Any = [island.start() for island in islands]
            elif command == "epoch":
                reply = [island.epoch(until, immigrants[island.index]) for island in islands]
            else:  # "report"
                reply = [island.interrupted() for island in islands]
        except BaseException:
            reply = ("error", traceback.format_exc())
        connection.send(reply)


class _Processes:
    """The islands in ``workers`` forked processes (the encoding is inherited, not pickled)."""

    def __init__(self, islands: list[Island], workers: int) -> None:
        context = multiprocessing.get_context("fork")
        self.stop = context.Event()
        self.workers: list[tuple[Any, Connection]] = []
        for indexes in _deal(len(islands), workers):
            parent, child = context.Pipe()
            mine = [islands[i] for i in indexes]
            process = context.Process(target=_serve, args=(child, mine, self.stop), daemon=True)
            process.start()
            child.close()
            self.workers.append((process, parent))
        self.pending: set[int] = set()

    def _ask(self, command: str, until: int = 0, immigrants: dict[int, list[Program]] | None = None) -> list[Report]:
        for w, (_, connection) in enumerate(self.workers):
            connection.send((command, until, immigrants or {}))
            self.pending.add(w)
        return self._collect()

    def _collect(self) -> list[Report]:
        reports: list[Report] = []
        for w, (_, connection) in enumerate(self.workers):
            if w not in self.pending:
                continue
            reply = connection.recv()
            self.pending.discard(w)
            if isinstance(reply, tuple):
                raise RuntimeError(f"an island's worker process failed:\n{reply[1]}")
            reports.extend(reply)
        return sorted(reports, key=lambda r: r.index)

    def start(self) -> list[Report]:
        return self._ask("start")

    def epoch(self, until: int, immigrants: dict[int, list[Program]]) -> list[Report]:
        return self._ask("epoch", until, immigrants)

    def interrupt(self) -> list[Report]:
        """Ask every island to stop at its next generation; what they had by then."""
        self.stop.set()
        if self.pending:
            return self._collect()
        return self._ask("report")

    def close(self) -> None:
        for process, connection in self.workers:
            with contextlib.suppress(BrokenPipeError, OSError):
                connection.send(("close", 0, None))
            process.join(timeout=5)
            if process.is_alive():
                process.terminate()


@dataclass(frozen=True, slots=True)
class Source:
    """How to rebuild a run's encoding in another process or on another machine: the domain
    and problem as given on the command line (built-in names or files, whose text travels
    along, so a cluster's nodes need not share a file system) and the encoding's name."""

    domain: str
    problem: str
    encoding: str | None = None
    files: tuple[tuple[str, str], ...] = field(default=())  # (argument, file text) for file arguments

    @classmethod
    def of(cls, domain: str, problem: str, encoding: str | None = None) -> Source:
        files = tuple((arg, Path(arg).read_text()) for arg in (domain, problem) if Path(arg).is_file())
        return cls(domain, problem, encoding, files)

    def load(self) -> Encoding:
        from .domains import load_domain
        from .encoding import make_encoding
        from .instances import load_instance
        from .task import compile_task

        args = {self.domain: self.domain, self.problem: self.problem}
        with tempfile.TemporaryDirectory(prefix="sinergy-source-") as folder:
            for i, (arg, text) in enumerate(self.files):
                if Path(arg).is_file() and Path(arg).read_text() == text:
                    continue  # the same file is here
                path = Path(folder) / str(i) / Path(arg).name
                path.parent.mkdir()
                path.write_text(text)
                args[arg] = str(path)
            domain = load_domain(args[self.domain])
            task = compile_task(domain, load_instance(args[self.problem], domain))
        return make_encoding(task, self.encoding)


class _RayIslands:
    """A Ray actor holding some islands (made a Ray actor class when the backend starts)."""

    def __init__(self, source: Source, settings: Settings, indexes: list[int]) -> None:
        encoding = source.load()
        self.stopped = False
        self.islands = [Island(encoding, settings, i) for i in indexes]
        for island in self.islands:
            island.stop = lambda: self.stopped

    def start(self) -> list[Report]:
        return [island.start() for island in self.islands]

    def epoch(self, until: int, immigrants: dict[int, list[Program]]) -> list[Report]:
        return [island.epoch(until, immigrants[island.index]) for island in self.islands]

    def stop(self) -> None:
        self.stopped = True

    def report(self) -> list[Report]:
        return [island.interrupted() for island in self.islands]


class _Ray:
    """The islands in ``workers`` Ray actors (``ray.init(address)`` unless Ray is running)."""

    def __init__(self, source: Source, settings: Settings, workers: int, address: str | None) -> None:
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
        # a second thread per actor takes stop() while an epoch runs
        actor = ray.remote(max_concurrency=2)(_RayIslands)  # type: ignore[call-overload]
        self.actors = [actor.remote(source, settings, indexes) for indexes in _deal(settings.islands, workers)]
        self.pending: list[Any] = []

    def _wait(self, futures: list[Any]) -> list[Report]:
        self.pending = futures
        replies = self.ray.get(futures)
        self.pending = []
        return sorted((r for reply in replies for r in reply), key=lambda r: r.index)

    def start(self) -> list[Report]:
        return self._wait([a.start.remote() for a in self.actors])

    def epoch(self, until: int, immigrants: dict[int, list[Program]]) -> list[Report]:
        return self._wait([a.epoch.remote(until, immigrants) for a in self.actors])

    def interrupt(self) -> list[Report]:
        self.ray.get([a.stop.remote() for a in self.actors])
        if self.pending:
            return self._wait(self.pending)
        return self._wait([a.report.remote() for a in self.actors])

    def close(self) -> None:
        for a in self.actors:
            self.ray.kill(a)


# -- the coordinator ---------------------------------------------------------------------
def evolve(
    encoding: Encoding,
    settings: Settings,
    *,
    workers: int = 1,
    backend: str = "process",
    address: str | None = None,
    source: Source | None = None,
    on_generation: Callable[[GenerationStats], None] | None = None,
) -> Result:
    """Run ``settings.islands`` islands on ``workers`` workers (see the module's docstring);
    one island on one worker is a plain :class:`Run` in this process."""
    if backend not in BACKENDS:
        raise InputError(f"unknown backend {backend!r} (known: {', '.join(BACKENDS)})")
    if workers < 1:
        raise InputError("--workers must be at least 1")
    if settings.islands == 1 and backend == "process":
        return Run(encoding, settings, on_generation=on_generation).run()
    t0 = time.perf_counter()
    runner: Any
    if backend == "ray":
        if source is None:
            raise InputError("the ray backend needs the run's Source (domain and problem as given)")
        runner = _Ray(source, settings, workers, address)
    else:
        islands = [Island(encoding, settings, i) for i in range(settings.islands)]
        runner = _Serial(islands) if workers == 1 else _Processes(islands, workers)
    merged = _Merge(settings.islands, t0, on_generation)
    stopped: str | None = None
    try:
        started = time.perf_counter() - t0
        reports = runner.start()
        merged.add(reports, started)
        stopped = merged.stopped(reports)
        until = 1
        while stopped is None:
            until += settings.migration_interval
            n = len(reports)
            immigrants = {r.index: reports[(k - 1) % n].emigrants for k, r in enumerate(reports)}
            reports = runner.epoch(until, immigrants)
            merged.add(reports)
            stopped = merged.stopped(reports)
    except KeyboardInterrupt:
        stopped = "interrupted"
        with contextlib.suppress(KeyboardInterrupt):  # a second Ctrl-C: keep what the last epoch reported
            merged.add(runner.interrupt())
    finally:
        runner.close()
    return merged.result(stopped or "generations", time.perf_counter() - t0)


class _Merge:
    """The islands' reports, merged into one run's statistics and result."""

    def __init__(self, n: int, t0: float, on_generation: Callable[[GenerationStats], None] | None) -> None:
        self.n = n
        self.t0 = t0
        self.offset = 0.0  # when the islands started, on the coordinator's clock
        self.latest: dict[int, Report] = {}
        self.history: list[GenerationStats] = []
        self.on_generation = on_generation

    def add(self, reports: list[Report], offset: float | None = None) -> None:
        if offset is not None:
            self.offset = offset
        by_generation: dict[int, list[GenerationStats]] = {}
        for r in reports:
            self.latest[r.index] = r
            for stats in r.history:
                by_generation.setdefault(stats.generation, []).append(stats)
        for g in sorted(by_generation):
            self.history.append(self._combined(g, by_generation[g]))
            if self.on_generation is not None:
                self.on_generation(self.history[-1])

    def _combined(self, generation: int, stats: list[GenerationStats]) -> GenerationStats:
        best = min(stats, key=lambda s: (not s.best_solved, s.best_fitness, s.best_length))
        finite = [s.mean_fitness for s in stats if s.mean_fitness != WORST]
        return GenerationStats(
            generation=generation,
            best_fitness=best.best_fitness,
            mean_fitness=sum(finite) / len(finite) if finite else WORST,
            best_length=best.best_length,
            best_solved=best.best_solved,
            solved_count=sum(s.solved_count for s in stats),
            mean_size=sum(s.mean_size for s in stats) / len(stats),
            evaluations=sum(s.evaluations for s in stats),
            seconds=self.offset + max(s.seconds for s in stats),
        )

    @staticmethod
    def stopped(reports: list[Report]) -> str | None:
        reasons = {r.stopped for r in reports if r.stopped is not None}
        return next((s for s in _STOP_ORDER if s in reasons), None)

    def result(self, stopped: str, seconds: float) -> Result:
        reports = [self.latest[i] for i in sorted(self.latest)]
        bests = [(r.best[0], r.index, r.best) for r in reports if r.best is not None]
        firsts = [(r.first_solution, r.index) for r in reports if r.first_solution is not None]
        # the earliest generation, the lowest island among equals (not the clock: deterministic)
        first = min(firsts, key=lambda f: (f[0][0], f[1]))[0] if firsts else None
        evaluations = sum(r.evaluations for r in reports)
        generations = max((r.generation for r in reports), default=0)
        if not bests:
            empty = Evaluation(WORST, False, 0)
            return Result(False, [], empty, None, None, generations, evaluations, seconds, stopped, self.history)
        _, _, (_, program, evaluation) = min(bests, key=lambda b: (b[0], b[1]))
        return Result(
            solved=evaluation.solved,
            program=list(program),
            evaluation=evaluation,
            first_solution_generation=first[0] if first else None,
            first_solution_length=first[1] if first else None,
            generations=generations,
            evaluations=evaluations,
            seconds=seconds,
            stopped=stopped,
            history=self.history,
            first_solution_seconds=self.offset + first[2] if first else None,
        )


def default_workers() -> int:
    """All the cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1
