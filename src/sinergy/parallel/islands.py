"""Islands: sub-populations evolving side by side, with migration, in processes or Ray actors.

``Settings.islands`` sub-populations of ``Settings.population`` programs each evolve in epochs
of ``migration_interval`` generations. Island ``i`` starts its epoch ``k`` by taking in copies
of the ``migrants`` best programs island ``i-1`` (a ring) had after its epoch ``k-2``; they
replace its worst. (One epoch of slack: neighbours may run an epoch apart rather than wait for
each other at every migration.) Island 0 has the run's seed; island ``i`` a seed derived from it
(:func:`island_seed`; in a portfolio, by ``i``'s rank among the islands of its search).

What a run computes depends on the settings alone: the islands, their seeds, the epochs and the
migrations are the same whatever runs them —

* ``workers=1``: the islands in turn, in this process;
* ``backend="process"``: ``workers`` forked processes, the islands dealt round-robin;
* ``backend="ray"``: ``workers`` Ray actors, on this machine or a Ray cluster (``address``), the
  task rebuilt in each actor from a source (:class:`sinergy.solving.load.Source`).

— so the same seed and settings give the identical run with 1, 2 or 8 workers and either
backend (the time limit aside: it stops islands at whatever generation they have reached).
The run ends at the first epoch at which an island's budget ended (generations, time limit, or
its first solution with ``stop_at_first``), every island read at that epoch — but for two
endings the clock decides anyway: the time limit (every island counts with what it reached) and
``stop_at_first`` with a time limit, which ends at the first plan the coordinator confirms, the
islands still in their epoch read at their last report (a portfolio's slower search is not
waited for). Ctrl-C asks every
island to stop at its next generation and keeps the best program found so far. A worker that
dies (killed, out of memory) ends the run the same way, with the stop reason ``worker-died``:
the other islands report where they are, the lost ones count with their last report (a
:class:`~sinergy.errors.SinergyWarning` says which worker died and how).
"""

from __future__ import annotations

import contextlib
import math
import os
import pickle
import sys
import time
import warnings
from collections.abc import Callable
from typing import TYPE_CHECKING, Unpack

from ..deadline import Alarm, setting_up
from ..errors import InputError, SinergyWarning
from ..gp.encoding import Encoding
from ..gp.fitness import WORST
from ..gp.programs import Program
from ..gp.run import Driver, GenerationStats, Result, Run, Snapshot, Stop
from ..gp.selection import Key
from ..gp.settings import Settings
from ..gp.simulator import Evaluation
from .context import BestHook, Context, ContextFields, Interrupts, SolvedHook
from .island import Island, Report
from .runners import OVERTIME, Command, Processes, Ray, Runner, Serial, WorkerLost

if TYPE_CHECKING:
    from .checkpointing import Checkpointing as Checkpoints

__all__ = ["BACKENDS", "BestHook", "Context", "Interrupts", "default_workers", "evolve"]

BACKENDS = ("process", "ray")

_STOP_ORDER = (
    Stop.INTERRUPTED,
    Stop.WORKER_DIED,
    Stop.MEMORY_LIMIT,
    Stop.FIRST_SOLUTION,
    Stop.TIME_LIMIT,
    Stop.EVALUATIONS,
    Stop.GENERATIONS,
)


def evolve(
    encoding: Encoding, settings: Settings, context: Context | None = None, **fields: Unpack[ContextFields]
) -> Result:
    """Run ``settings.islands`` islands as ``context`` says (:class:`~sinergy.parallel.context.Context`;
    ``fields``: its fields changed, ``evolve(encoding, settings, workers=2)``): on
    ``context.workers`` workers (see the module's docstring); one island on one worker is a
    plain :class:`Run` in this process. Its hooks:

    * ``interrupts``: told when the run is over, asked whether an interrupted run should stop
      waiting for its islands;
    * ``on_best(program, evaluation, generation)``: told of each new best program of the run:
      after the generation that found it with one island; with several, once every island has
      reported the epoch that found it, epoch by epoch and island by island (:class:`_Bests`),
      so that the same seed tells the same programs in the same order whatever the workers;
    * ``on_solved(program)``: with islands in worker processes or Ray actors, told at once of
      each solving program better than the ones told before, as reports come in (an order the
      clock decides: for work that changes nothing in the run, such as re-checking a plan while
      the workers go on); it returns true when it confirmed the program's plan: with
      ``stop_at_first`` and a time limit, that plan ends the run at once (the islands still in
      their epoch are read at their last report; the clock decides which plan comes first, as
      it decides where the time limit stops islands).

    ``checkpoints``: where the run writes its state, and the state it goes on from
    (:mod:`sinergy.solving.checkpoint`). ``deadline``: the command's (:mod:`sinergy.deadline`);
    None: ``settings.time_limit`` from now."""
    context = Context.of(context, fields)
    if context.backend not in BACKENDS:
        raise InputError(f"unknown backend {context.backend!r} (known: {', '.join(BACKENDS)})")
    if context.workers < 1:
        raise InputError("--workers must be at least 1")
    single = settings.islands == 1 and context.backend == "process"
    checkpoints = context.checkpoints
    if checkpoints is not None:
        checkpoints.bind(encoding, settings)
        resumed = checkpoints.resume
        if resumed is not None and resumed.kind != ("run" if single else "islands"):
            had = "one population in one process" if resumed.kind == "run" else "islands (or Ray actors)"
            raise InputError(
                f"{resumed.path}: a checkpoint of {had}: resume it with --islands {settings.islands}"
                f" and --backend {'process' if resumed.kind == 'run' else 'ray'}"
            )
    # the time limit is the command's, not each island's: islands started late (more islands
    # than workers, a slow Ray cluster) get what is left of it
    context = context.timed(settings)
    if single:
        return _evolve_one(encoding, settings, context)
    runner = _runner(encoding, settings, context)
    coordinator = _Coordinator(settings, runner, context)
    interrupts = context.interrupts
    try:
        coordinator.run(None if isinstance(runner, Serial) else context.on_solved, interrupts)  # Serial: no idle time
    finally:
        if interrupts is not None:
            interrupts.protect()
        runner.close()
    return coordinator.result()


def _evolve_one(encoding: Encoding, settings: Settings, context: Context) -> Result:
    """One island on one worker: a plain :class:`Run` in this process, run by its :class:`Driver`
    (checkpoints written at its marks every ``checkpoints.every`` generations, and at its end)."""
    deadline, checkpoints, interrupts = context.deadline, context.checkpoints, context.interrupts
    with setting_up(deadline):  # building its simulator (goals, relaxed task) counts
        run = Run(encoding, settings, deadline=deadline)
    writing = checkpoints is not None and checkpoints.path is not None
    written: list[int | None] = [None]

    def save(mark: Snapshot) -> None:
        assert checkpoints is not None
        if mark.generation != written[0]:
            written[0] = mark.generation
            checkpoints.write("run", mark.generation, mark.layout(), mark.elapsed)

    every = checkpoints.every if checkpoints is not None else 0
    driver = Driver(
        run,
        on_generation=context.on_generation,
        on_best=context.on_best,
        marking=writing,
        on_mark=lambda mark: save(mark) if mark.generation % every == 0 else None,
    )
    if checkpoints is not None and checkpoints.resume is not None:
        driver.restore(checkpoints.resume.state)  # its mark: the checkpoint it came from
        written[0] = run.state.generation
    guard = Alarm(deadline, OVERTIME)
    try:
        with guard.armed():
            result = driver.complete()  # an Overtime is a KeyboardInterrupt: the best so far is kept
    except KeyboardInterrupt:  # interrupted outside the loop: keep what we have
        result = run.result(Stop.INTERRUPTED)
    finally:
        guard.close()
    if guard.fired:
        result.stopped = Stop.TIME_LIMIT
    if interrupts is not None:
        interrupts.protect()
    if writing and driver.mark is not None:
        save(driver.mark)  # where the run is, however it ended: the end of its last whole generation
    return result


def _runner(encoding: Encoding, settings: Settings, context: Context) -> Runner:
    """What runs the islands (their simulators built within the time limit; a resumed run's
    islands restored from its checkpoint)."""
    every = _every(settings, context.checkpoints)
    resumed = context.checkpoints.resume if context.checkpoints is not None else None
    blobs: dict[int, tuple[int, bytes]] = resumed.state["islands"] if resumed is not None else {}
    if context.backend == "ray":
        return Ray(settings, context, every, {i: b for i, (_, b) in blobs.items()})
    with setting_up(context.deadline):  # building their simulators counts
        islands = [Island(encoding, settings, i, context.deadline, every) for i in range(settings.islands)]
    for i, (_, blob) in blobs.items():
        islands[i].restore(pickle.loads(blob))
    return Serial(islands) if context.workers == 1 else Processes(islands, context.workers)


def _every(settings: Settings, checkpoints: Checkpoints | None) -> int:
    """Every how many epochs the islands send their states (0: never, no checkpoint written)."""
    if checkpoints is None or checkpoints.path is None:
        return 0
    return math.ceil(checkpoints.every / settings.migration_interval)


class _Coordinator:
    """Several islands, or islands in Ray actors (see the module's docstring): the commands
    given to the runner, its reports merged into the run's statistics, best programs and
    checkpoints, and how the run ended."""

    def __init__(self, settings: Settings, runner: Runner, context: Context) -> None:
        self.t0 = time.perf_counter()
        self.n, self.interval = settings.islands, settings.migration_interval
        self.runner = runner
        checkpoints = context.checkpoints
        writing = checkpoints is not None and checkpoints.path is not None
        self.resumed = checkpoints.resume if checkpoints is not None else None
        self.merged = _Merge(self.n, context.on_generation)
        self.schedule = _Schedule(self.n, self.interval)
        self.cut = _Cut(self.n, self.schedule, checkpoints if writing else None)
        self.bests = _Bests(context.on_best)
        # a confirmed first solution ends the run (stop_at_first, a time limit)
        self.first_ends = settings.stop_at_first and context.deadline is not None and context.deadline.limited
        self.before = 0.0 if self.resumed is None else self.resumed.seconds  # the run's time before it
        self.final: list[Report] = []
        self.stopped: Stop | None = None

    def run(self, on_solved: SolvedHook | None, interrupts: Interrupts | None) -> None:
        """Start (or resume) the islands and read their reports until the run ends."""
        try:
            self.merged.offset = time.perf_counter() - self.t0
            self._begin()
            self._reports(on_solved)
        except (KeyboardInterrupt, WorkerLost) as why:
            if isinstance(why, WorkerLost):
                self.stopped = Stop.WORKER_DIED
                warnings.warn(f"{why}: the run ends with the best plan found so far", SinergyWarning, stacklevel=2)
            else:
                self.stopped = Stop.INTERRUPTED
            schedule, cut, bests = self.schedule, self.cut, self.bests
            with contextlib.suppress(KeyboardInterrupt):  # a second Ctrl-C: keep what had come in
                for report in self.runner.interrupt(None if interrupts is None else interrupts.hurry):
                    schedule.latest[report.index] = report
                    cut.add(report, None)
                    bests.add(report, _Bests.LAST)
            self.final = list(schedule.latest.values())
            self.merged.finish(None)
            with contextlib.suppress(KeyboardInterrupt):
                bests.tell(None)

    def _begin(self) -> None:
        schedule, runner, resumed = self.schedule, self.runner, self.resumed
        if resumed is None:
            for i in range(self.n):
                runner.submit(i, Command.START)
            return
        blobs: dict[int, tuple[int, bytes]] = resumed.state["islands"]
        states = {i: pickle.loads(blob) for i, (_, blob) in blobs.items()}
        schedule.restore({i: e for i, (e, _) in blobs.items()}, resumed.state["reports"])
        self.cut.restore(blobs)
        for i, state in sorted(states.items()):
            self.merged.restore(i, state["run"]["history"], self.interval)
        self.merged.add(None, 0, schedule.ready_generation())
        # what was told before the checkpoint is not told again
        keys = [s["run"]["best"][0] for s in states.values() if s["run"]["best"] is not None]
        self.bests.best = min(keys, default=None)
        for i, until, immigrants in schedule.next_epochs():
            runner.submit(i, Command.EPOCH, until, immigrants)

    def _reports(self, on_solved: SolvedHook | None) -> None:
        schedule, merged, bests = self.schedule, self.merged, self.bests
        solved: Key | None = None  # the best solving program's key told on_solved
        while schedule.busy:
            report = self.runner.next()
            b = report.best
            confirmed = False
            if on_solved is not None and b is not None and b[2].solved and (solved is None or b[0] < solved):
                solved = b[0]
                confirmed = bool(on_solved(b[1]))
            epoch = schedule.done(report)
            self.cut.add(report, self.before + time.perf_counter() - self.t0)
            merged.add(report, epoch, schedule.ready_generation())
            bests.add(report, epoch)
            bests.tell(min(schedule.completed))
            if confirmed and report.stopped is Stop.FIRST_SOLUTION and self.first_ends:
                # the first confirmed plan with stop_at_first: the islands still in their epoch
                # (a portfolio's hill-climbing may spend a minute in its first generation) are
                # not waited for, they count with their last report
                self._ended_by_the_clock(Stop.FIRST_SOLUTION)
                return
            for i, until, immigrants in schedule.next_epochs():
                self.runner.submit(i, Command.EPOCH, until, immigrants)
        if any(r.stopped is Stop.TIME_LIMIT for r in schedule.latest.values()):
            # the clock ended the run (never the same twice): what every island reached counts,
            # so that a plan an island found past the epoch its slower neighbour was stopped in
            # is kept (a portfolio: alt-BFWS solves depot p05 in its 2nd generation while
            # hill-climbing spends the whole minute in its 1st)
            self._ended_by_the_clock(None)
            return
        self.final, upto = schedule.final_reports(), schedule.final
        self.stopped = _Merge.stopped(self.final)
        merged.finish(upto)
        bests.tell(upto)

    def _ended_by_the_clock(self, stopped: Stop | None) -> None:
        """The run ends with what every island reached (its latest report)."""
        self.final = [self.schedule.latest[i] for i in sorted(self.schedule.latest)]
        self.stopped = stopped or _Merge.stopped(self.final)
        self.merged.finish(None)
        self.bests.tell(None)

    def result(self) -> Result:
        seconds = self.before + time.perf_counter() - self.t0
        self.cut.write(seconds)  # the latest states of the islands, however the run ended
        return self.merged.result(self.final, self.stopped or Stop.GENERATIONS, seconds)


class _Cut:
    """The islands' latest states (:attr:`Report.state`), and checkpoints made of them: each
    island at the end of some epoch of its own, with the reports of theirs the schedule still
    needs from there (the emigrants of the epoch before, and the reports of the epochs the run
    might end at). Written when the slowest island's state moves on, and when the run ends."""

    def __init__(self, n: int, schedule: _Schedule, checkpoints: Checkpoints | None) -> None:
        self.n = n
        self.schedule = schedule
        self.checkpoints = checkpoints
        self.states: dict[int, tuple[int, bytes]] = {}
        self.written: tuple[int, ...] | None = None  # the epochs of the last checkpoint written

    def restore(self, states: dict[int, tuple[int, bytes]]) -> None:
        self.states = dict(states)
        self.written = self._epochs()
        self.schedule.keep_from = self.floor()

    def _epochs(self) -> tuple[int, ...]:
        return tuple(self.states[i][0] for i in range(self.n)) if len(self.states) == self.n else ()

    def floor(self) -> int:
        """The earliest epoch of an island's state (0 until every island sent one)."""
        return min(e for e, _ in self.states.values()) if len(self.states) == self.n else 0

    def add(self, report: Report, seconds: float | None) -> None:
        """Keep ``report``'s state, if any (and the report without it); ``seconds``: write a
        checkpoint if the slowest island moved on (None: not now)."""
        if report.state is None:
            return
        epoch, blob = report.state
        report.state = None  # the schedule keeps the report, the state is kept here
        i = report.index
        if self.checkpoints is None or self.schedule.completed[i] < epoch:
            return  # not checkpointing; or the report of that epoch was lost on the way
        if i in self.states and self.states[i][0] >= epoch:
            return
        floor = self.floor()
        self.states[i] = (epoch, blob)
        self.schedule.keep_from = self.floor()
        if seconds is not None and len(self.states) == self.n and self.floor() > floor:
            self.write(seconds)

    def write(self, seconds: float) -> None:
        if self.checkpoints is None or len(self.states) < self.n or self._epochs() == self.written:
            return
        low = self.floor()
        reports = {
            i: {e: r for e, r in self.schedule.reports[i].items() if low - 1 <= e <= self.states[i][0]}
            for i in range(self.n)
        }
        generation = 1 + low * self.schedule.interval
        self.checkpoints.write("islands", generation, {"islands": dict(self.states), "reports": reports}, seconds)
        self.written = self._epochs()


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
        self.keep_from = sys.maxsize  # reports of this epoch and the one before are kept (checkpoints)

    def restore(self, completed: dict[int, int], reports: dict[int, dict[int, Report]]) -> None:
        """The schedule as a checkpoint left it: island i at the end of its epoch ``completed[i]``."""
        self.completed = [completed[i] for i in range(self.n)]
        self.running = [False] * self.n
        self.reports = [dict(reports[i]) for i in range(self.n)]
        self.latest = {i: self.reports[i][self.completed[i]] for i in range(self.n)}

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
        oldest = min(min(self.completed) - 2, self.keep_from - 1)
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


class _Bests:
    """The run's new best programs as the coordinator tells them (``on_best``), in an order the
    workers do not change: epoch by epoch, once every island has reported the epoch, the islands
    in order within it; an island's best is told when it beats every one told before. At the
    end, the epochs up to the final one (what islands ran past it is not the run's); after an
    interrupt, everything reported."""

    LAST = sys.maxsize  # the epoch of the reports read after an interrupt

    def __init__(self, on_best: BestHook | None) -> None:
        self.on_best = on_best
        self.pending: dict[tuple[int, int], tuple[tuple[Key, Program, Evaluation], int]] = {}
        self.best: Key | None = None

    def add(self, report: Report, epoch: int) -> None:
        if self.on_best is not None and report.best is not None:
            self.pending[(epoch, report.index)] = (report.best, report.generation)

    def tell(self, upto: int | None) -> None:
        """Tell the bests of the epochs up to ``upto`` (None: all), dropping what is past it
        when the run is over."""
        hook = self.on_best
        if hook is None:
            return
        for key in sorted(self.pending):
            if upto is not None and key[0] > upto:
                break
            (k, program, evaluation), generation = self.pending.pop(key)
            if self.best is None or k < self.best:
                self.best = k
                hook(program, evaluation, generation)


class _Merge:
    """The islands' reports, merged into one run's statistics and result."""

    def __init__(self, n: int, on_generation: Callable[[GenerationStats], None] | None) -> None:
        self.n = n
        self.offset = 0.0  # when the islands started, on the coordinator's clock
        self.pending: dict[int, list[tuple[int, int, GenerationStats]]] = {}  # generation -> (island, epoch, stats)
        self.history: list[GenerationStats] = []
        self.on_generation = on_generation

    def add(self, report: Report | None, epoch: int, ready: int) -> None:
        if report is not None:
            for stats in report.history:
                self.pending.setdefault(stats.generation, []).append((report.index, epoch, stats))
        self._emit(ready, None)

    def restore(self, index: int, history: list[GenerationStats], interval: int) -> None:
        """Island ``index``'s statistics before the checkpoint a run resumed from."""
        for stats in history:
            epoch = -(-(stats.generation - 1) // interval)  # generation 1: epoch 0; up to 1 + k*interval: k
            self.pending.setdefault(stats.generation, []).append((index, epoch, stats))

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
    def stopped(reports: list[Report]) -> Stop | None:
        reasons = {r.stopped for r in reports if r.stopped is not None}
        return next((s for s in _STOP_ORDER if s in reasons), None)

    def result(self, reports: list[Report], stopped: Stop, seconds: float) -> Result:
        reports = sorted(reports, key=lambda r: r.index)
        bests = [(r.best[0], r.index, r.best) for r in reports if r.best is not None]
        firsts = [(r.first_solution, r.index) for r in reports if r.first_solution is not None]
        # the earliest generation, the lowest island among equals (not the clock: deterministic)
        first = min(firsts, key=lambda f: (f[0][0], f[1]))[0] if firsts else None
        evaluations = sum(r.evaluations for r in reports)
        generations = max((r.generation for r in reports), default=0)
        local: dict[str, int] | None = None
        growth: dict[str, int] | None = None
        for r in reports:
            if r.local_search is not None:
                local = {k: (local or {}).get(k, 0) + v for k, v in r.local_search.items()}
            if r.growth is not None:
                growth = {k: (growth or {}).get(k, 0) + v for k, v in r.growth.items()}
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
            local_search=local,
            growth=growth,
        )


def default_workers() -> int:
    """All the cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1
