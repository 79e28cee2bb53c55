"""Islands: sub-populations evolving side by side, with migration, in processes or Ray actors.

``Settings.islands`` sub-populations of ``Settings.population`` programs each evolve in epochs
of ``migration_interval`` generations. Island ``i`` starts its epoch ``k`` by taking in copies
of the ``migrants`` best programs island ``i-1`` (a ring) had after its epoch ``k-2``; they
replace its worst. (One epoch of slack: neighbours may run an epoch apart rather than wait for
each other at every migration.) Island 0 has the run's seed; island ``i`` a seed derived from it
(:func:`island_seed`).

What a run computes depends on the settings alone: the islands, their seeds, the epochs and the
migrations are the same whatever runs them —

* ``workers=1``: the islands in turn, in this process;
* ``backend="process"``: ``workers`` forked processes, the islands dealt round-robin;
* ``backend="ray"``: ``workers`` Ray actors, on this machine or a Ray cluster (``address``), the
  task rebuilt in each actor from a :class:`Source`.

— so the same seed and settings give the identical run with 1, 2 or 8 workers and either
backend (the time limit aside: it stops islands at whatever generation they have reached).
The run ends at the first epoch at which an island's budget ended (generations, time limit, or
its first solution with ``stop_at_first``), every island read at that epoch. Ctrl-C asks every
island to stop at its next generation and keeps the best program found so far.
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
from collections import deque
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

_STOP_ORDER = ("interrupted", "first-solution", "time-limit", "evaluations", "generations")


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
# A runner takes commands for single islands — ("start"), ("epoch", until, immigrants) — and
# hands back their reports as they finish (next()); interrupt() makes every island stop at its
# next generation and returns the reports still owed.


def _execute(island: Island, command: str, until: int, immigrants: Sequence[Program]) -> Report:
    """Run a command ("start" or "epoch") on one island."""
    return island.start() if command == "start" else island.epoch(until, immigrants)


class _Serial:
    """The islands in turn, in this process (commands run when their report is asked for)."""

    def __init__(self, islands: list[Island]) -> None:
        self.islands = islands
        self.queue: deque[tuple[int, str, int, Sequence[Program]]] = deque()

    def submit(self, index: int, command: str, until: int = 0, immigrants: Sequence[Program] = ()) -> None:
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
        if command == "close":
            return
        try:
            reply: Any = _execute(islands[index], command, until, immigrants)
        except BaseException:
            reply = ("error", traceback.format_exc())
        connection.send(reply)


class _Processes:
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

    def submit(self, index: int, command: str, until: int = 0, immigrants: Sequence[Program] = ()) -> None:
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
                connection.send((0, "close", 0, None))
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
    """Some islands in a Ray actor (made a Ray actor class when the backend starts: commands run
    in order in its default concurrency group, ``stop`` in a group of its own, mid-epoch)."""

    def __init__(self, source: Source, settings: Settings, indexes: list[int]) -> None:
        encoding = source.load()
        self.stopped = False
        self.islands = {i: Island(encoding, settings, i) for i in indexes}
        for island in self.islands.values():
            island.stop = lambda: self.stopped

    def execute(self, index: int, command: str, until: int, immigrants: Sequence[Program]) -> Report:
        return _execute(self.islands[index], command, until, immigrants)

    def stop(self) -> None:
        self.stopped = True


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

    def submit(self, index: int, command: str, until: int = 0, immigrants: Sequence[Program] = ()) -> None:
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
        run = Run(encoding, settings, on_generation=on_generation)
        try:
            return run.run()
        except KeyboardInterrupt:  # interrupted outside the loop: keep what we have
            return run.result("interrupted")
    t0 = time.perf_counter()
    runner: Any
    if backend == "ray":
        if source is None:
            raise InputError("the ray backend needs the run's Source (domain and problem as given)")
        runner = _Ray(source, settings, workers, address)
    else:
        islands = [Island(encoding, settings, i) for i in range(settings.islands)]
        runner = _Serial(islands) if workers == 1 else _Processes(islands, workers)
    merged = _Merge(settings.islands, on_generation)
    schedule = _Schedule(settings.islands, settings.migration_interval)
    try:
        merged.offset = time.perf_counter() - t0
        for i in range(settings.islands):
            runner.submit(i, "start")
        while schedule.busy:
            report = runner.next()
            epoch = schedule.done(report)
            merged.add(report, epoch, schedule.ready_generation())
            for i, until, immigrants in schedule.next_epochs():
                runner.submit(i, "epoch", until, immigrants)
        final = schedule.final_reports()
        stopped = _Merge.stopped(final)
        merged.finish(schedule.final)
    except KeyboardInterrupt:
        stopped = "interrupted"
        with contextlib.suppress(KeyboardInterrupt):  # a second Ctrl-C: keep what had come in
            for report in runner.interrupt():
                schedule.latest[report.index] = report
        final = list(schedule.latest.values())
        merged.finish(None)
    finally:
        runner.close()
    return merged.result(final, stopped or "generations", time.perf_counter() - t0)


class _Schedule:
    """Which island runs which epoch when. Epoch 0 is the start (generation 1), epoch k breeds up
    to generation ``1 + k * interval``; island i's epoch k takes in the emigrants island i-1 had
    after epoch k-2. That one epoch of slack lets neighbours run an epoch apart instead of
    waiting for each other, and leaves the run independent of who finishes first. The run ends
    at the smallest epoch at which an island stopped; islands that ran past it are read at it."""

    def __init__(self, n: int, interval: int) -> None:
        self.n = n
        self.interval = interval
        self.completed = [-1] * n
        self.running = [True] * n  # every island starts
        self.reports: list[dict[int, Report]] = [{} for _ in range(n)]
        self.latest: dict[int, Report] = {}
        self.final: int | None = None

    @property
    def busy(self) -> bool:
        return any(self.running)

    def done(self, report: Report) -> int:
        i = report.index
        self.running[i] = False
        self.completed[i] += 1
        k = self.completed[i]
        self.reports[i][k] = report
        self.latest[i] = report
        if report.stopped is not None:
            self.final = k if self.final is None else min(self.final, k)
        oldest = min(self.completed) - 2
        for reports in self.reports:
            for old in [e for e in reports if e < oldest]:
                del reports[old]
        return k

    def next_epochs(self) -> list[tuple[int, int, list[Program]]]:
        out = []
        for i in range(self.n):
            k = self.completed[i] + 1
            if self.running[i] or (self.final is not None and k > self.final):
                continue
            if self.reports[i][k - 1].stopped is not None:
                continue
            before = (i - 1) % self.n
            if k >= 2 and self.completed[before] < k - 2:
                continue  # the neighbour's emigrants of epoch k-2 are not in yet
            immigrants = self.reports[before][k - 2].emigrants if k >= 2 else []
            self.running[i] = True
            out.append((i, 1 + k * self.interval, immigrants))
        return out

    def ready_generation(self) -> int:
        """Every island has reported up to this generation."""
        return min(self.latest[i].generation if i in self.latest else 0 for i in range(self.n))

    def final_reports(self) -> list[Report]:
        assert self.final is not None
        return [self.reports[i][self.final] for i in range(self.n)]


class _Merge:
    """The islands' reports, merged into one run's statistics and result."""

    def __init__(self, n: int, on_generation: Callable[[GenerationStats], None] | None) -> None:
        self.n = n
        self.offset = 0.0  # when the islands started, on the coordinator's clock
        self.pending: dict[int, list[tuple[int, int, GenerationStats]]] = {}  # generation -> (island, epoch, stats)
        self.history: list[GenerationStats] = []
        self.on_generation = on_generation

    def add(self, report: Report, epoch: int, ready: int) -> None:
        for stats in report.history:
            self.pending.setdefault(stats.generation, []).append((report.index, epoch, stats))
        self._emit(ready, None)

    def finish(self, final: int | None) -> None:
        """Emit what is left (but what islands ran past the final epoch)."""
        self._emit(max(self.pending, default=0), final)

    def _emit(self, upto: int, final: int | None) -> None:
        for g in sorted(self.pending):
            if g > upto:
                break
            # in island order, whatever order they came in (float sums and ties depend on it)
            stats = [s for _, e, s in sorted(self.pending.pop(g), key=lambda x: x[0]) if final is None or e <= final]
            if stats:
                self.history.append(self._combined(g, stats))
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

    def result(self, reports: list[Report], stopped: str, seconds: float) -> Result:
        reports = sorted(reports, key=lambda r: r.index)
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
