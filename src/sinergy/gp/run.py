"""The evolution engine: a population of flat post-order programs bred by GP.

* **Initialisation**: ramped half-and-half over depths ``init_min_depth … init_max_depth``.
* **Selection** biased to fitness, from the :data:`SELECTION` registry: tournament (default)
  or fitness-proportionate (the paper's).
* **Breeding**: each offspring is a subtree mutation with probability ``mutation_rate``
  (0 reproduces the paper), else a crossover child with probability ``crossover_rate`` (two
  children a crossover), else a reproduced parent; the best ``elitism`` individuals are kept.
  A child over ``max_size`` nodes or ``max_depth`` levels is replaced by its parent.
* **Ranking**: goal fitness first; among programs whose plan reaches every goal, the shorter
  executed plan (length pressure only once a program solves).
* The initial population is generation 1, as in the paper. The generation of the first
  solution is recorded and the run goes on shortening the plan until its budget ends
  (generations or ``time_limit`` seconds), or stops there with ``stop_at_first``.

One ``random.Random(seed)`` drives a run: the same seed and settings give the identical run.

A :class:`Run` is what a generation does; everything its future depends on is one
:class:`~sinergy.gp.state.RunState` (:attr:`Run.state`), of which a checkpoint keeps a
:class:`~sinergy.gp.state.Snapshot`. :class:`Driver` is the one loop that advances a run, with
the stop rules and the hooks told after each generation: ``Run.run()``, islands, anytime
iteration and hierarchy levels all go through it.
"""

from __future__ import annotations

import random
import time
from array import array
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass, field
from enum import StrEnum
from typing import Any

from ..deadline import Deadline
from ..search.registry import resolve
from .breeding import Breeder
from .encoding import Encoding
from .fitness import WORST
from .growth import Growth, state_digest
from .local import LocalSearch, eliminate
from .programs import Program
from .selection import key_of
from .settings import Settings
from .simulator import Checkpoint, Evaluation, Simulator
from .state import RunState, Snapshot

__all__ = ["BestHook", "Driver", "GenerationStats", "Result", "Run", "RunState", "Snapshot", "Stop", "state_digest"]


class Stop(StrEnum):
    """Why a run ended (the ``stopped`` of a result and of ``--json``)."""

    GENERATIONS = "generations"
    EVALUATIONS = "evaluations"
    TIME_LIMIT = "time-limit"
    FIRST_SOLUTION = "first-solution"
    INTERRUPTED = "interrupted"
    WORKER_DIED = "worker-died"  # a worker process or Ray actor running islands died: the best so far
    MEMORY_LIMIT = "memory-limit"  # the process's memory budget ran out (--memory-limit): the best so far


# -- a run -----------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class GenerationStats:
    generation: int
    best_fitness: float
    mean_fitness: float
    best_length: int
    best_solved: bool
    solved_count: int
    mean_size: float
    evaluations: int
    seconds: float


@dataclass(slots=True)
class Result:
    """What a run found. ``plan_length`` and ``program`` are those of the best program."""

    solved: bool
    program: Program
    evaluation: Evaluation
    first_solution_generation: int | None
    first_solution_length: int | None
    generations: int
    evaluations: int
    seconds: float
    stopped: Stop
    history: list[GenerationStats] = field(default_factory=list)
    first_solution_seconds: float | None = None  # since the run started, when it was evaluated
    local_search: dict[str, int] | None = None  # hill-climbs, improvements, states (None: no local search)
    growth: dict[str, int] | None = None  # commits, backtracks, segments, committed steps (None: no growth)

    def to_json(self) -> dict[str, Any]:
        return {
            "solved": self.solved,
            "fitness": self.evaluation.fitness if self.evaluation.fitness != WORST else None,
            "plan_length": self.evaluation.length,
            "plan_cost": self.evaluation.cost,
            "program_size": len(self.program),
            "first_solution_generation": self.first_solution_generation,
            "first_solution_length": self.first_solution_length,
            "first_solution_seconds": (
                None if self.first_solution_seconds is None else round(self.first_solution_seconds, 6)
            ),
            "generations": self.generations,
            "evaluations": self.evaluations,
            "seconds": round(self.seconds, 6),
            "stopped": self.stopped,
            "local_search": self.local_search,
            "growth": self.growth,
            "history": [asdict(s) for s in self.history],
        }


def program_packer(codes: int) -> Callable[[Program], bytes]:
    """How programs of codes ``0 … codes-1`` are packed into a cache key: 2, 4 or 8 bytes a code,
    the smallest that holds them. ``codes`` counts the terminals, the lcm of the instance counts
    (:mod:`sinergy.gp.encoding`), which six types of 71…97 objects already take past 2^32 and more
    prime-sized types past 2^64: then each code is written in as many bytes as it needs, after
    its length (a code of ``k`` bytes is at most 2^(8k)), which is as unique."""
    for typecode in "HIQ":
        if codes <= 1 << 8 * array(typecode).itemsize:
            return lambda program, t=typecode: array(t, program).tobytes()  # type: ignore[misc]

    def varied(program: Program) -> bytes:
        out = bytearray()
        for c in program:
            k = (c.bit_length() + 7) // 8
            out += k.to_bytes(2, "little") + c.to_bytes(k, "little")
        return bytes(out)

    return varied


def _of_state(name: str) -> Any:
    """A :class:`Run` attribute that is its state's field ``name``."""
    return property(lambda run: getattr(run.state, name), lambda run, value: setattr(run.state, name, value))


class Run:
    """One GP run on an encoding: what a generation does (:meth:`start`, :meth:`step`), its state
    (:attr:`state`, a :class:`~sinergy.gp.state.RunState`) and its result. :class:`Driver` runs it
    generation by generation; ``run()`` evolves until the budget ends."""

    def __init__(
        self,
        encoding: Encoding,
        settings: Settings,
        *,
        simulator: Simulator | None = None,
        deadline: Deadline | None = None,
    ) -> None:
        self.encoding = encoding
        # the command's deadline (sinergy.deadline), when it made one: the run stops there, however
        # late it started; None: the run's own, ``time_limit`` from its start (:meth:`start`)
        self.deadline = deadline
        self.settings = settings
        self.simulator = simulator or Simulator(encoding, fitness=settings.fitness)
        self.state = RunState(random.Random(settings.seed))
        # the cache's keys: a program's codes packed in 2 (4, 8) bytes each, a quarter (a half) of
        # a tuple's memory, which dominated a long run's footprint
        self._pack = program_packer(encoding.n_ops + encoding.n_terminals)
        self._cache_budget = settings.cache_megabytes << 20
        self.breeder = Breeder(encoding, settings)
        self._start = 0.0
        self._deadline: Deadline | None = None  # the deadline the run reads (None: no time limit)
        # the simulator's checkpoints of each program's prefixes (only save time: not state)
        self.checkpoints: list[list[Checkpoint] | None] = []
        # local search (sinergy.gp.local)
        self.search = resolve(settings.search, encoding.task, settings.fitness)  # the search local search runs
        self.local = LocalSearch(encoding, self.simulator, self.search) if settings.local_search else None
        # goal-by-goal growth (sinergy.gp.growth): committed plan prefixes the programs start after
        self.growth: Growth | None = None
        if settings.growth and encoding.turns is None:
            writer = self.local or LocalSearch(encoding, self.simulator)
            self.growth = Growth(encoding, self.simulator, writer.sequence, settings.growth, settings.backtrack)
        self._late = False  # the time limit passed during this generation: its end is no snapshot

    # the state's fields the rest of sinergy reads (and a benchmark or a test sets)
    generation = _of_state("generation")
    evaluations = _of_state("evaluations")
    best = _of_state("best")
    history = _of_state("history")
    population = _of_state("population")
    evals = _of_state("evals")
    rng = _of_state("rng")
    first_solution_generation = _of_state("first_solution_generation")
    first_solution_length = _of_state("first_solution_length")
    first_solution_seconds = _of_state("first_solution_seconds")

    # -- evaluation ------------------------------------------------------------------
    def evaluate(
        self, program: Program, parent: list[Checkpoint] | None = None, shared: int = 0
    ) -> tuple[Evaluation, list[Checkpoint] | None]:
        """Evaluate ``program`` (once: identical programs come from a cache).

        ``parent``: the checkpoints of a program whose first ``shared`` codes equal this one's;
        the simulation resumes from the last of them at or before ``shared``. Returns the
        evaluation and this program's checkpoints (``None`` for a cache hit).
        """
        state = self.state
        key = self._pack(program) if self.settings.cache_size else b""
        ev = state.cache.get(key) if key else None
        checkpoints: list[Checkpoint] | None = None
        if ev is None:
            resume = None
            checkpoints = [] if self.settings.incremental else None
            if parent and checkpoints is not None:
                i = min(shared // self.simulator.checkpoint_every, len(parent)) - 1
                if i >= 0:
                    resume = parent[i]
                    checkpoints = parent[: i + 1]
            ev = self.simulator.evaluate(program, resume=resume, checkpoints=checkpoints)
            state.evaluations += 1
            if key:  # the cache is on
                if len(state.cache) >= self.settings.cache_size or state.cache_bytes > self._cache_budget:
                    state.cache = {}  # a new dict, not cleared: a snapshot may hold the old one
                    state.cache_bytes = 0
                state.cache[key] = ev
                state.cache_bytes += len(key)
        # with committed steps, the program reported runs them first
        growth = self.growth if self.growth is not None and self.growth.segments else None
        k = key_of(ev, len(program) + growth.size if growth is not None else len(program))
        best = state.best
        if best is None or k < best[0]:
            if growth is not None:
                state.best = (k, growth.full(program), ev)
                state.best_suffix = (list(program), growth.steps)
            else:
                state.best = (k, program, ev)
            if ev.solved and state.first_solution_generation is None:
                state.first_solution_generation = state.generation
                state.first_solution_length = ev.length
                state.first_solution_seconds = time.perf_counter() - self._start
        return ev, checkpoints

    def out_of_time(self) -> bool:
        """Whether the time limit has passed (then the generation under way is no snapshot's)."""
        if self._deadline is not None and self._deadline.passed():
            self._late = True
            return True
        return False

    def _initial(self) -> list[Program]:
        """The initial population (:meth:`Breeder.initial`), in the time limit."""
        return self.breeder.initial(self.state.rng, self.out_of_time)

    # -- the loop --------------------------------------------------------------------
    def _record(self, population: list[Program], evals: list[Evaluation]) -> GenerationStats:
        finite = [e.fitness for e in evals if e.fitness != WORST]
        assert self.state.best is not None
        _, prog, ev = self.state.best
        stats = GenerationStats(
            generation=self.state.generation,
            best_fitness=ev.fitness,
            mean_fitness=sum(finite) / len(finite) if finite else WORST,
            best_length=ev.length,
            best_solved=ev.solved,
            solved_count=sum(1 for e in evals if e.solved),
            mean_size=sum(len(p) for p in population) / len(population),
            evaluations=self.state.evaluations,
            seconds=time.perf_counter() - self._start,
        )
        self.state.history.append(stats)
        return stats

    def run(self) -> Result:
        """Evolve until the budget ends (:meth:`Driver.complete`, no hooks)."""
        return Driver(self).complete()

    def advance(self, until: int, stop: Callable[[], bool] | None = None) -> Stop | None:
        """Breed generations up to generation ``until`` (:meth:`Driver.advance`, no hooks)."""
        return Driver(self).advance(until, stop)

    def start(self) -> GenerationStats:
        """Generation 1: the initial population, evaluated (the run's clock starts here)."""
        self._start = time.perf_counter()
        self._deadline = self._the_deadline()
        self._late = False
        self.state.generation = 1
        self.state.population = self._initial()
        # the time limit holds here too: programs left when it passes are not evaluated (they
        # get the worst fitness) and the run stops before generation 2 (with h_FF on a 100x100
        # grid, the first generation alone took twice a 20 s limit)
        self._evaluate_population()
        self._climb()
        self._grow()
        return self._record(self.state.population, self.state.evals)

    def step(self) -> GenerationStats | None:
        """Breed the next generation; None when the time limit cut it short (its statistics are
        not recorded, and the population stays the one before)."""
        state = self.state
        state.generation += 1
        self._late = False
        parents = (state.population, state.evals, self.checkpoints)
        bred = self.breeder.breed(
            state.rng, parents, self.evaluate, self.out_of_time if self._deadline is not None else None
        )
        if bred is None:
            return None
        state.population, state.evals, self.checkpoints = bred
        self._climb()
        self._grow()
        return self._record(state.population, state.evals)

    def _climb(self, tries: int = 4) -> None:
        """Local search: hill-climb from the final state of the best program (of the first
        ``tries`` by rank) whose state has not been climbed from; the program written back
        replaces the worst of the population."""
        local = self.local
        if local is None:
            return
        if self.state.best is not None and self.state.best[2].solved:
            self._shorten()
            return
        keys = [key_of(e, len(p)) for e, p in zip(self.state.evals, self.state.population)]
        order = sorted(range(len(self.state.population)), key=keys.__getitem__)
        world = self.simulator.world
        for i in order[:tries]:
            program, ev = self.state.population[i], self.state.evals[i]
            if ev.solved or ev.raised:
                return
            self.simulator.evaluate(program)
            digest = state_digest(world.facts)
            if digest in self.state.climbed and not local.goes_on:  # a search kept across generations goes on
                continue
            self.state.climbed[digest] = None
            if len(self.state.climbed) > 100_000:
                self.state.climbed = {}
            found, climb = local.improve(program, self.settings.local_search, self.settings.max_size, self.out_of_time)
            if climb is None:
                return
            self.state.local_climbs += 1
            self.state.local_evaluations += climb.evaluations
            self.state.evaluations += climb.evaluations
            if found is not None:
                self.state.local_improvements += 1
                if climb.solved:  # the plan it found, without its redundant actions
                    found = local.shorten(found) or found
                child, cps = self.evaluate(found)
                worst = order[-1]
                self.state.population[worst], self.state.evals[worst], self.checkpoints[worst] = found, child, cps
            return

    def _grow(self) -> None:
        """Goal-by-goal growth (:mod:`sinergy.gp.growth`): commit the best program's plan up to its
        best point when it reaches enough more goals; re-open the last segment when the
        population has not improved for ``backtrack`` generations since."""
        growth = self.growth
        if growth is None or self.state.best is None or self.state.best[2].solved:
            return
        keys = [key_of(e, len(p)) for e, p in zip(self.state.evals, self.state.population)]
        i = min(range(len(keys)), key=keys.__getitem__)
        if self.state.population_best is None or keys[i] < self.state.population_best:
            self.state.population_best = keys[i]
            self.state.stalled = 0
        else:
            self.state.stalled += 1
        # a complete search that ran out of states from the committed prefix proves it a dead end
        dead = self.local is not None and self.local.dead_start()
        moved = False if dead else growth.commit(self.simulator.plan(self.state.population[i]))
        if not moved and (dead or self.state.stalled >= growth.backtrack_after):
            moved = growth.backtrack()
        if moved:
            self._restart()

    def _restart(self) -> None:
        """Evaluate the population again from the simulator's new start (the cache and the
        checkpoints describe the old one; past the time limit, the worst fitness)."""
        self.state.cache = {}
        self.state.cache_bytes = 0
        self.state.stalled = 0
        self.state.population_best = None
        self._evaluate_population()

    def _evaluate_population(self) -> None:
        """Evaluate the population; past the time limit, the programs left get the worst fitness."""
        evaluated: list[tuple[Evaluation, list[Checkpoint] | None]] = []
        for p in self.state.population:
            if evaluated and self.out_of_time():
                evaluated.append((Evaluation(WORST, False, 0), None))
            else:
                evaluated.append(self.evaluate(p))
        self.state.evals = [e for e, _ in evaluated]
        self.checkpoints = [c for _, c in evaluated]

    def _shorten(self) -> None:
        """Redundant-action elimination on a new best solved program, written back (local search)."""
        assert self.local is not None and self.state.best is not None
        program = self.state.best[1]
        if program is self.state.shortened:
            return
        if self.growth is not None and self.growth.segments:
            self._shorten_grown()
            self.state.shortened = self.state.best[1]
            return
        shorter = self.local.shorten(program)
        if shorter is not None:
            self.immigrate([shorter])  # in place of the worst
        self.state.shortened = self.state.best[1]  # the shorter program when it is the new best, else this one

    def _shorten_grown(self) -> None:
        """Elimination on the whole plan of a solved program that runs after committed steps:
        the steps kept before the program's become the one committed segment, and the program's
        kept steps, written as a sequence, join the population."""
        assert self.growth is not None and self.local is not None
        suffix, prefix = self.state.best_suffix
        plan = [*prefix, *self.simulator.plan(suffix)]
        task, ops = self.encoding.task, self.encoding.operators
        kept = eliminate(task, [(task.body(ops[code]), objects) for code, objects in plan], self.local.exact)
        if kept is None or len(kept) == len(plan):
            return
        head = [plan[i] for i in kept if i < len(prefix)]
        tail = [plan[i] for i in kept if i >= len(prefix)]
        if not tail:  # a program needs a step: the last committed one moves into it
            head, tail = head[:-1], head[-1:]
        program = self.local.sequence(tail)
        if len(program) > self.settings.max_size:
            return
        self.growth.rebase(head)
        self._restart()
        self.immigrate([program])

    def emigrants(self, count: int) -> list[Program]:
        """Copies of the ``count`` best programs of the population (best first)."""
        keys = [key_of(e, len(p)) for e, p in zip(self.state.evals, self.state.population)]
        order = sorted(range(len(self.state.population)), key=keys.__getitem__)
        return [list(self.state.population[i]) for i in order[:count]]

    def immigrate(self, programs: Sequence[Program]) -> None:
        """Replace the worst programs of the population by ``programs`` (evaluated here)."""
        if not programs:
            return
        keys = [key_of(e, len(p)) for e, p in zip(self.state.evals, self.state.population)]
        order = sorted(range(len(self.state.population)), key=keys.__getitem__, reverse=True)
        for i, program in zip(order, programs):
            ev, cps = self.evaluate(list(program))
            self.state.population[i] = list(program)
            self.state.evals[i] = ev
            self.checkpoints[i] = cps

    # -- snapshots and checkpoints ---------------------------------------------------
    def snapshot(self) -> Snapshot | None:
        """The run as it is at the end of a generation (:class:`~sinergy.gp.state.Snapshot`), with
        its local search's and growth's memories; None when the time limit cut into the
        generation (its end depends on the clock, not on the seed)."""
        if self._late:
            return None
        local = self.local.memory() if self.local is not None else None
        growth = self.growth.state() if self.growth is not None else None
        return self.state.snapshot(local, growth, time.perf_counter() - self._start)

    def restore(self, layout: dict[str, Any]) -> None:
        """Go on from ``layout`` (:meth:`Snapshot.layout` of a run of the same encoding and
        settings, budgets aside; or a checkpoint's older layout): the next generation is the one
        that came after it. The clock counts the time before it as spent (``seconds``); the time
        limit is the command's deadline (or, without one, counts from now). A layout of another
        shape raises."""
        snapshot = Snapshot.read(layout)
        self.state = snapshot.state
        self.checkpoints = [None] * len(self.state.population)
        if self.local is not None and snapshot.local is not None:
            self.local.remember(snapshot.local)
        if self.growth is not None and snapshot.growth is not None:
            self.growth.restore(snapshot.growth)
        self._start = time.perf_counter() - snapshot.elapsed
        self._deadline = self._the_deadline()
        self._late = False

    def _the_deadline(self) -> Deadline | None:
        """The command's deadline if it gave one, else ``time_limit`` from now; None: no limit."""
        deadline = self.deadline if self.deadline is not None else Deadline.after(self.settings.time_limit)
        return deadline if deadline.limited else None

    def result(self, stopped: Stop = Stop.INTERRUPTED) -> Result:
        """The best found so far (also usable after an interrupt)."""
        if self.state.best is None:
            empty = Evaluation(WORST, False, 0)
            state = self.state
            return Result(
                False, [], empty, None, None, state.generation, state.evaluations, 0.0, stopped, state.history
            )
        _, prog, ev = self.state.best
        return Result(
            solved=ev.solved,
            program=list(prog),
            evaluation=ev,
            first_solution_generation=self.state.first_solution_generation,
            first_solution_length=self.state.first_solution_length,
            generations=self.state.generation,
            evaluations=self.state.evaluations,
            seconds=time.perf_counter() - self._start,
            stopped=stopped,
            history=self.state.history,
            first_solution_seconds=self.state.first_solution_seconds,
            local_search=self.local_stats(),
            growth=self.growth_stats(),
        )

    def growth_stats(self) -> dict[str, int] | None:
        """Goal-by-goal growth's counts (``--json``'s ``growth``); None without it."""
        return None if self.growth is None else self.growth.stats()

    def local_stats(self) -> dict[str, int] | None:
        """The local search's counts (``--json``'s ``local_search``); None without one."""
        if self.local is None:
            return None
        return {
            "climbs": self.state.local_climbs,
            "improvements": self.state.local_improvements,
            "evaluations": self.state.local_evaluations,
            "goal_count_alone": self.local.alone,
            "width_searches": self.local.width.searches if self.local.width is not None else 0,
        }


BestHook = Callable[[Program, Evaluation, int], None]
"""Told of a run's new best program: ``(program, evaluation, generation)``."""


class Driver:
    """The one loop that runs a :class:`Run`, generation by generation: whole runs (the command
    line, the library, hierarchy levels: :func:`sinergy.parallel.evolve`), islands epoch by epoch
    (:class:`sinergy.parallel.island.Island`) and anytime iteration (:class:`sinergy.Anytime`).

    Between two generations it asks the stop rules, in this order: the first solution
    (``stop_at_first``; ``after_first`` generations after it), the generation cap, the
    evaluation budget (this island's share), the time limit (the run's
    :class:`~sinergy.deadline.Deadline`), and ``stop()`` (an interrupt asked by whoever runs
    it). After each generation it tells ``on_generation(stats)``, then ``on_best(program,
    evaluation, generation)`` of a new best program, then, with ``marking``, takes the run's
    :meth:`~Run.snapshot` (:attr:`mark`; none of a generation the time limit cut into) and tells
    ``on_mark(mark)``."""

    def __init__(
        self,
        run: Run,
        *,
        on_generation: Callable[[GenerationStats], None] | None = None,
        on_best: BestHook | None = None,
        marking: bool = False,
        on_mark: Callable[[Snapshot], None] | None = None,
    ) -> None:
        self.run = run
        self.on_generation = on_generation
        self.on_best = on_best
        self.marking = marking
        self.on_mark = on_mark
        self.mark: Snapshot | None = None  # the run at the end of its last whole generation (marking)
        self.stopped: Stop | None = None  # why the last :meth:`generations` ended (None: it reached ``until``)
        s = run.settings
        self._budget = None if s.evaluations is None else max(1, s.evaluations // s.islands)
        self._told = run.state.best  # the best told on_best

    def restore(self, layout: dict[str, Any]) -> None:
        """The run goes on from ``layout`` (:meth:`Run.restore`), which is its mark; its best is
        not told again."""
        self.run.restore(layout)
        self._told = self.run.state.best
        if self.marking:
            self.mark = self.run.snapshot()

    def generations(
        self, until: int | None = None, stop: Callable[[], bool] | None = None
    ) -> Iterator[GenerationStats]:
        """Start the run if it has not started (generation 1), then breed generations up to
        ``until`` (None: until a stop rule ends the run), each one's statistics yielded once its
        hooks are told. :attr:`stopped` then says why it ended (None: it reached ``until``)."""
        run = self.run
        self.stopped = None
        if run.state.generation == 0:  # else restored (:meth:`Run.restore`): it goes on from there
            yield self._ended(run.start())
        while True:
            self.stopped = self._spent() or (Stop.INTERRUPTED if stop is not None and stop() else None)
            if self.stopped is not None or (until is not None and run.state.generation >= until):
                return
            stats = run.step()
            if stats is None:
                self.stopped = Stop.TIME_LIMIT
                return
            yield self._ended(stats)

    def advance(self, until: int | None = None, stop: Callable[[], bool] | None = None) -> Stop | None:
        """:meth:`generations` to their end: why the run ended, or None when it reached ``until``."""
        for _ in self.generations(until, stop):
            pass
        return self.stopped

    def complete(self) -> Result:
        """The run until a stop rule ends it, and its result; a ``KeyboardInterrupt`` ends it with
        the best so far (``interrupted``), sinergy's own ``MemoryError`` as ``memory-limit``."""
        try:
            stopped = self.advance()
        except KeyboardInterrupt:
            stopped = Stop.INTERRUPTED
        except MemoryError:  # sinergy's own memory (the domain's code raises a DomainCodeError): as a limit
            stopped = Stop.MEMORY_LIMIT
        return self.run.result(stopped or Stop.GENERATIONS)

    def tell_best(self) -> None:
        """Tell ``on_best`` of the run's best program if it is new (after each generation; also
        for a generation the time limit cut short, when the caller wants it told)."""
        best = self.run.state.best
        if self.on_best is not None and best is not None and best is not self._told:
            self._told = best
            self.on_best(best[1], best[2], self.run.state.generation)

    def _spent(self) -> Stop | None:
        """The stop rule that ends the run now, if any (the class's docstring, but ``stop()``)."""
        run, s = self.run, self.run.settings
        state = run.state
        first = state.first_solution_generation
        if first is not None and (
            s.stop_at_first or (s.after_first is not None and state.generation >= first + s.after_first)
        ):
            return Stop.FIRST_SOLUTION
        if s.generations is not None and state.generation >= s.generations:
            return Stop.GENERATIONS
        if self._budget is not None and state.evaluations >= self._budget:
            return Stop.EVALUATIONS
        if run.out_of_time():
            return Stop.TIME_LIMIT
        return None

    def _ended(self, stats: GenerationStats) -> GenerationStats:
        if self.on_generation is not None:
            self.on_generation(stats)
        self.tell_best()
        if self.marking:
            mark = self.run.snapshot()
            if mark is not None:
                self.mark = mark
                if self.on_mark is not None:
                    self.on_mark(mark)
        return stats
