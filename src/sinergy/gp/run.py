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
"""

from __future__ import annotations

import contextlib
import random
import sys
import time
from array import array
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from enum import StrEnum
from itertools import islice
from typing import Any

from ..deadline import Deadline
from ..search.registry import resolve
from .encoding import Encoding
from .fitness import WORST
from .growth import Growth, state_digest
from .local import LocalSearch, eliminate
from .programs import Program, ProgramTooLarge, depth, random_program, subtree_start
from .selection import SELECTION, Key, _cumulative_weights, key_of
from .settings import Settings
from .simulator import Checkpoint, Evaluation, Simulator

__all__ = ["GenerationStats", "Result", "Run", "Stop", "state_digest"]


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


class Run:
    """One GP run on an encoding. ``run()`` evolves until the budget ends."""

    def __init__(
        self,
        encoding: Encoding,
        settings: Settings,
        *,
        simulator: Simulator | None = None,
        on_generation: Callable[[GenerationStats], None] | None = None,
        deadline: Deadline | None = None,
    ) -> None:
        self.encoding = encoding
        # the command's deadline (sinergy.deadline), when it made one: the run stops there, however
        # late it started; None: the run's own, ``time_limit`` from its start (:meth:`start`)
        self.deadline = deadline
        self.settings = settings
        self.simulator = simulator or Simulator(encoding, fitness=settings.fitness)
        self.on_generation = on_generation
        self.rng = random.Random(settings.seed)
        self.evaluations = 0
        self.generation = 0
        self.history: list[GenerationStats] = []
        self.best: tuple[Key, Program, Evaluation] | None = None
        self.first_solution_generation: int | None = None
        self.first_solution_length: int | None = None
        self.first_solution_seconds: float | None = None
        # programs already evaluated, keyed by their codes packed in 2 (4, 8) bytes each: a
        # quarter (a half) of a tuple's memory, which dominated a long run's footprint
        self._cache: dict[bytes, Evaluation] = {}
        self._pack = program_packer(encoding.n_ops + encoding.n_terminals)
        self._cache_bytes = 0
        self._cache_budget = settings.cache_megabytes << 20
        self._n_ops = encoding.n_ops
        self._arity = encoding.arity
        self._start = 0.0
        self._deadline: Deadline | None = None  # the deadline the run reads (None: no time limit)
        self.population: list[Program] = []
        self.evals: list[Evaluation] = []
        self.checkpoints: list[list[Checkpoint] | None] = []
        # local search (sinergy.gp.local), and its counts
        self.search = resolve(settings.search, encoding.task, settings.fitness)  # the search local search runs
        self.local = LocalSearch(encoding, self.simulator, self.search) if settings.local_search else None
        # goal-by-goal growth (sinergy.gp.growth): committed plan prefixes the programs start after
        self.growth: Growth | None = None
        if settings.growth and encoding.turns is None:
            writer = self.local or LocalSearch(encoding, self.simulator)
            self.growth = Growth(encoding, self.simulator, writer.sequence, settings.growth, settings.backtrack)
        self._best_suffix: tuple[Program, list[tuple[int, tuple[int, ...]]]] = ([], [])
        self._stalled = 0  # generations since the population's best improved or the start moved
        self._population_best: Key | None = None
        self._climbed: dict[bytes, None] = {}  # digests of the final states already climbed from, in order
        self._shortened: Program | None = None  # the last best program redundant actions were removed from
        self.local_climbs = 0  # hill-climbs made
        self.local_improvements = 0  # ... that found a better state (a program written back)
        self.local_evaluations = 0  # states they evaluated (also counted in ``evaluations``)
        # checkpoints (sinergy.solving.checkpoint): with ``marking`` on, the run's state at the end
        # of every generation the time limit did not cut into is kept (:meth:`state`), and
        # ``on_mark`` told of it
        self.marking = False
        self.on_mark: Callable[[Run], None] | None = None
        self._mark: dict[str, Any] | None = None
        self._late = False  # the time limit passed during this generation: its end is no mark

    # -- evaluation ------------------------------------------------------------------
    def evaluate(
        self, program: Program, parent: list[Checkpoint] | None = None, shared: int = 0
    ) -> tuple[Evaluation, list[Checkpoint] | None]:
        """Evaluate ``program`` (once: identical programs come from a cache).

        ``parent``: the checkpoints of a program whose first ``shared`` codes equal this one's;
        the simulation resumes from the last of them at or before ``shared``. Returns the
        evaluation and this program's checkpoints (``None`` for a cache hit).
        """
        key = self._pack(program) if self.settings.cache_size else b""
        ev = self._cache.get(key) if key else None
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
            self.evaluations += 1
            if key:  # the cache is on
                if len(self._cache) >= self.settings.cache_size or self._cache_bytes > self._cache_budget:
                    self._cache = {}  # a new dict, not cleared: a mark may hold the old one
                    self._cache_bytes = 0
                self._cache[key] = ev
                self._cache_bytes += len(key)
        # with committed steps, the program reported runs them first
        growth = self.growth if self.growth is not None and self.growth.segments else None
        k = key_of(ev, len(program) + growth.size if growth is not None else len(program))
        if self.best is None or k < self.best[0]:
            if growth is not None:
                self.best = (k, growth.full(program), ev)
                self._best_suffix = (list(program), growth.steps)
            else:
                self.best = (k, program, ev)
            if ev.solved and self.first_solution_generation is None:
                self.first_solution_generation = self.generation
                self.first_solution_length = ev.length
                self.first_solution_seconds = time.perf_counter() - self._start
        return ev, checkpoints

    def _out_of_time(self) -> bool:
        if self._deadline is not None and self._deadline.passed():
            self._late = True
            return True
        return False

    # -- breeding --------------------------------------------------------------------
    def _initial(self) -> list[Program]:
        s = self.settings
        depths = list(range(s.init_min_depth, s.init_max_depth + 1))
        out = []
        # a tree past the size cap is abandoned while it grows: at twice the cap where operators
        # take three GP arguments or more (a full tree of depth 10 over PDDL actions of arity 4
        # has a million nodes, and growing the trees to abandon took 7 s of depot's first
        # generation); at 100 caps for binary ones, which leaves the random stream of the
        # paper's domains as it was
        widest = max((self.encoding.arity[c] for c in self.encoding.functions), default=0)
        give_up = (100 if widest <= 2 else 2) * s.max_size
        for i in range(s.population):
            if i >= 2 and i % 64 == 0 and self._out_of_time():
                break  # the time limit holds while the programs are grown too: a smaller first generation
            d = depths[i % len(depths)]
            full = (i // len(depths)) % 2 == 0
            prog: Program | None = None
            with contextlib.suppress(ProgramTooLarge):
                prog = random_program(self.rng, self.encoding, d, full=full, give_up=give_up)
            while prog is None or len(prog) > s.max_size:
                try:
                    prog = random_program(self.rng, self.encoding, s.init_min_depth, full=False, give_up=s.max_size)
                except ProgramTooLarge:
                    prog = None
            out.append(prog)
        return out

    def _point(self, program: Program) -> int:
        """A crossover point: an internal node with probability ``internal_bias``, else a leaf
        (uniform among them: drawn at random until one is of the kind wanted, which takes a
        few draws, instead of listing them all)."""
        n_ops, arity, rng = self._n_ops, self._arity, self.rng
        internal = rng.random() < self.settings.internal_bias
        n = len(program)
        for _ in range(16):
            i = rng.randrange(n)
            c = program[i]
            if (c < n_ops and arity[c] > 0) == internal:
                return i
        points = [i for i, c in enumerate(program) if (c < n_ops and arity[c] > 0) == internal]
        if not points:
            return self.rng.randrange(len(program))
        return points[self.rng.randrange(len(points))]

    def _fits(self, program: Program) -> bool:
        s = self.settings
        if len(program) > s.max_size:
            return False
        # a program is no deeper than it is long: the depth needs computing only past that
        return len(program) <= s.max_depth or depth(program, self._n_ops, self._arity) <= s.max_depth

    def crossover(self, a: Program, b: Program) -> tuple[tuple[Program, int], tuple[Program, int]]:
        """Swap a random subtree of ``a`` with one of ``b``.

        Returns each child with the length of the prefix it shares with its first parent
        (``a`` for the first child, ``b`` for the second); an oversized child is that parent
        itself, with the whole of it shared.
        """
        ea = self._point(a)
        sa = subtree_start(a, ea, self._n_ops, self._arity)
        eb = self._point(b)
        sb = subtree_start(b, eb, self._n_ops, self._arity)
        c1 = a[:sa] + b[sb : eb + 1] + a[ea + 1 :]
        c2 = b[:sb] + a[sa : ea + 1] + b[eb + 1 :]
        return ((c1, sa) if self._fits(c1) else (a, len(a))), ((c2, sb) if self._fits(c2) else (b, len(b)))

    def mutate(self, a: Program) -> tuple[Program, int]:
        """Replace a random subtree by a random one grown to depth ≤ 4 (with the shared prefix)."""
        ea = self._point(a)
        sa = subtree_start(a, ea, self._n_ops, self._arity)
        child = a[:sa] + random_program(self.rng, self.encoding, 4, full=False) + a[ea + 1 :]
        return (child, sa) if self._fits(child) else (a, len(a))

    # -- the loop --------------------------------------------------------------------
    def _record(self, population: list[Program], evals: list[Evaluation]) -> GenerationStats:
        finite = [e.fitness for e in evals if e.fitness != WORST]
        assert self.best is not None
        _, prog, ev = self.best
        stats = GenerationStats(
            generation=self.generation,
            best_fitness=ev.fitness,
            mean_fitness=sum(finite) / len(finite) if finite else WORST,
            best_length=ev.length,
            best_solved=ev.solved,
            solved_count=sum(1 for e in evals if e.solved),
            mean_size=sum(len(p) for p in population) / len(population),
            evaluations=self.evaluations,
            seconds=time.perf_counter() - self._start,
        )
        self.history.append(stats)
        if self.on_generation is not None:
            self.on_generation(stats)
        return stats

    def run(self) -> Result:
        """Evolve until the budget ends; a ``KeyboardInterrupt`` ends the run with the best so far."""
        try:
            if self.generation == 0:  # else restored (:meth:`restore`): it goes on from there
                self.start()
            cap = self.settings.generations
            stopped = self.advance(cap if cap is not None else sys.maxsize)
        except KeyboardInterrupt:
            stopped = Stop.INTERRUPTED
        except MemoryError:  # sinergy's own memory (the domain's code raises a DomainCodeError): as a limit
            stopped = Stop.MEMORY_LIMIT
        return self.result(stopped or Stop.GENERATIONS)

    def start(self) -> None:
        """Generation 1: the initial population, evaluated (the run's clock starts here)."""
        self._start = time.perf_counter()
        self._deadline = self._the_deadline()
        self._late = False
        self.generation = 1
        self.population = self._initial()
        # the time limit holds here too: programs left when it passes are not evaluated (they
        # get the worst fitness) and the run stops before generation 2 (with h_FF on a 100x100
        # grid, the first generation alone took twice a 20 s limit)
        self._evaluate_population()
        self._climb()
        self._grow()
        self._record(self.population, self.evals)
        self._marked()

    def advance(self, until: int, stop: Callable[[], bool] | None = None) -> Stop | None:
        """Breed generations up to generation ``until``. Returns why the run ended — the
        generation budget, the time limit, the first solution with ``stop_at_first``, or
        ``stop()`` returning true (``"interrupted"``, checked between generations) — or None
        when it reached ``until`` with budget left (the evaluation budget and ``after_first`` end
        it too, as ``"evaluations"`` and ``"first-solution"``)."""
        s = self.settings
        select = SELECTION[s.selection]
        budget = None if s.evaluations is None else max(1, s.evaluations // s.islands)
        while True:
            first = self.first_solution_generation
            if first is not None and (
                s.stop_at_first or (s.after_first is not None and self.generation >= first + s.after_first)
            ):
                return Stop.FIRST_SOLUTION
            if s.generations is not None and self.generation >= s.generations:
                return Stop.GENERATIONS
            if budget is not None and self.evaluations >= budget:
                return Stop.EVALUATIONS
            if self._out_of_time():
                return Stop.TIME_LIMIT
            if stop is not None and stop():
                return Stop.INTERRUPTED
            if self.generation >= until:
                return None
            self.generation += 1
            self._late = False
            bred = self._breed(self.population, self.evals, self.checkpoints, select)
            if bred is None:
                return Stop.TIME_LIMIT
            self.population, self.evals, self.checkpoints = bred
            self._climb()
            self._grow()
            self._record(self.population, self.evals)
            self._marked()

    def _climb(self, tries: int = 4) -> None:
        """Local search: hill-climb from the final state of the best program (of the first
        ``tries`` by rank) whose state has not been climbed from; the program written back
        replaces the worst of the population."""
        local = self.local
        if local is None:
            return
        if self.best is not None and self.best[2].solved:
            self._shorten()
            return
        keys = [key_of(e, len(p)) for e, p in zip(self.evals, self.population)]
        order = sorted(range(len(self.population)), key=keys.__getitem__)
        world = self.simulator.world
        for i in order[:tries]:
            program, ev = self.population[i], self.evals[i]
            if ev.solved or ev.raised:
                return
            self.simulator.evaluate(program)
            state = state_digest(world.facts)
            if state in self._climbed and not local.goes_on:  # a search kept across generations goes on
                continue
            self._climbed[state] = None
            if len(self._climbed) > 100_000:
                self._climbed = {}
            found, climb = local.improve(program, self.settings.local_search, self.settings.max_size, self._out_of_time)
            if climb is None:
                return
            self.local_climbs += 1
            self.local_evaluations += climb.evaluations
            self.evaluations += climb.evaluations
            if found is not None:
                self.local_improvements += 1
                if climb.solved:  # the plan it found, without its redundant actions
                    found = local.shorten(found) or found
                child, cps = self.evaluate(found)
                worst = order[-1]
                self.population[worst], self.evals[worst], self.checkpoints[worst] = found, child, cps
            return

    def _grow(self) -> None:
        """Goal-by-goal growth (:mod:`sinergy.gp.growth`): commit the best program's plan up to its
        best point when it reaches enough more goals; re-open the last segment when the
        population has not improved for ``backtrack`` generations since."""
        growth = self.growth
        if growth is None or self.best is None or self.best[2].solved:
            return
        keys = [key_of(e, len(p)) for e, p in zip(self.evals, self.population)]
        i = min(range(len(keys)), key=keys.__getitem__)
        if self._population_best is None or keys[i] < self._population_best:
            self._population_best = keys[i]
            self._stalled = 0
        else:
            self._stalled += 1
        # a complete search that ran out of states from the committed prefix proves it a dead end
        dead = self.local is not None and self.local.dead_start()
        moved = False if dead else growth.commit(self.simulator.plan(self.population[i]))
        if not moved and (dead or self._stalled >= growth.backtrack_after):
            moved = growth.backtrack()
        if moved:
            self._restart()

    def _restart(self) -> None:
        """Evaluate the population again from the simulator's new start (the cache and the
        checkpoints describe the old one; past the time limit, the worst fitness)."""
        self._cache = {}
        self._cache_bytes = 0
        self._stalled = 0
        self._population_best = None
        self._evaluate_population()

    def _evaluate_population(self) -> None:
        """Evaluate the population; past the time limit, the programs left get the worst fitness."""
        evaluated: list[tuple[Evaluation, list[Checkpoint] | None]] = []
        for p in self.population:
            if evaluated and self._out_of_time():
                evaluated.append((Evaluation(WORST, False, 0), None))
            else:
                evaluated.append(self.evaluate(p))
        self.evals = [e for e, _ in evaluated]
        self.checkpoints = [c for _, c in evaluated]

    def _shorten(self) -> None:
        """Redundant-action elimination on a new best solved program, written back (local search)."""
        assert self.local is not None and self.best is not None
        program = self.best[1]
        if program is self._shortened:
            return
        if self.growth is not None and self.growth.segments:
            self._shorten_grown()
            self._shortened = self.best[1]
            return
        shorter = self.local.shorten(program)
        if shorter is not None:
            self.immigrate([shorter])  # in place of the worst
        self._shortened = self.best[1]  # the shorter program when it is the new best, else this one

    def _shorten_grown(self) -> None:
        """Elimination on the whole plan of a solved program that runs after committed steps:
        the steps kept before the program's become the one committed segment, and the program's
        kept steps, written as a sequence, join the population."""
        assert self.growth is not None and self.local is not None
        suffix, prefix = self._best_suffix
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
        keys = [key_of(e, len(p)) for e, p in zip(self.evals, self.population)]
        order = sorted(range(len(self.population)), key=keys.__getitem__)
        return [list(self.population[i]) for i in order[:count]]

    def immigrate(self, programs: Sequence[Program]) -> None:
        """Replace the worst programs of the population by ``programs`` (evaluated here)."""
        if not programs:
            return
        keys = [key_of(e, len(p)) for e, p in zip(self.evals, self.population)]
        order = sorted(range(len(self.population)), key=keys.__getitem__, reverse=True)
        for i, program in zip(order, programs):
            ev, cps = self.evaluate(list(program))
            self.population[i] = list(program)
            self.evals[i] = ev
            self.checkpoints[i] = cps

    def _breed(
        self,
        population: list[Program],
        evals: list[Evaluation],
        checkpoints: list[list[Checkpoint] | None],
        select: Callable[..., int],
    ) -> tuple[list[Program], list[Evaluation], list[list[Checkpoint] | None]] | None:
        s = self.settings
        rng = self.rng
        keys = [key_of(e, len(p)) for e, p in zip(evals, population)]
        weights = _cumulative_weights(keys) if s.selection == "proportionate" else None
        order = sorted(range(len(population)), key=keys.__getitem__)
        new_pop: list[Program] = [population[i] for i in order[: s.elitism]]
        new_evals: list[Evaluation] = [evals[i] for i in order[: s.elitism]]
        new_cps: list[list[Checkpoint] | None] = [checkpoints[i] for i in order[: s.elitism]]

        def add(child: Program, parent: int, shared: int) -> None:
            if child is population[parent]:
                ev, cps = evals[parent], checkpoints[parent]
            else:
                ev, cps = self.evaluate(child, checkpoints[parent], shared)
            new_pop.append(child)
            new_evals.append(ev)
            new_cps.append(cps)

        while len(new_pop) < s.population:
            if s.mutation_rate and rng.random() < s.mutation_rate:
                i = select(rng, keys, s, weights)
                child, shared = self.mutate(population[i])
                add(child, i, shared)
            elif rng.random() < s.crossover_rate:
                i = select(rng, keys, s, weights)
                j = select(rng, keys, s, weights)
                (c1, s1), (c2, s2) = self.crossover(population[i], population[j])
                add(c1, i, s1)
                if len(new_pop) < s.population:
                    add(c2, j, s2)
            else:
                i = select(rng, keys, s, weights)
                add(population[i], i, len(population[i]))
            if self._deadline is not None and len(new_pop) % 32 == 0 and self._out_of_time():
                return None
        return new_pop, new_evals, new_cps

    # -- checkpoints -------------------------------------------------------------------
    _SCALARS = (
        "generation",
        "evaluations",
        "best",
        "first_solution_generation",
        "first_solution_length",
        "first_solution_seconds",
        "_cache_bytes",
        "_best_suffix",
        "_stalled",
        "_population_best",
        "_shortened",
        "local_climbs",
        "local_improvements",
        "local_evaluations",
    )

    def _marked(self) -> None:
        """A generation ended: with :attr:`marking` on, remember where the run is, unless the
        time limit cut into the generation (its end depends on the clock, not on the seed)."""
        if not self.marking or self._late:
            return
        # shallow: programs are never changed in place, the cache and the climbed states only
        # grow (or are replaced), so their lengths now say what they held
        self._mark = {
            **{name: getattr(self, name) for name in self._SCALARS},
            "population": list(self.population),
            "evals": list(self.evals),
            "history": len(self.history),
            "cache": (self._cache, len(self._cache)),
            "climbed": (self._climbed, len(self._climbed)),
            "rng": self.rng.getstate(),
            "widened": self.local.widened if self.local is not None else 1,
            "led": (self.local.led, self.local.alone) if self.local is not None else (0, 0),
            # the width search kept across generations (sinergy.gp.local._Width): rebuilt on restore
            "width": self.local.width_state() if self.local is not None else None,
            "growth": self.growth.state() if self.growth is not None else None,
            "elapsed": time.perf_counter() - self._start,
        }
        if self.on_mark is not None:
            self.on_mark(self)

    @property
    def mark(self) -> dict[str, Any] | None:
        """The last mark (:meth:`state` of it): the run at the end of its last whole generation."""
        return self._mark

    def state(self, mark: dict[str, Any] | None = None) -> dict[str, Any] | None:
        """The run as it was at the end of its last marked generation (:attr:`marking`), to be
        pickled: everything its future depends on — population, random generator, the cache of
        evaluations (its hits are not counted as evaluations), best so far, first solution,
        local search and growth memories, statistics — but the simulator's checkpoints of
        prefixes, which only save time. None before the first mark. ``mark``: an earlier
        :attr:`mark` of this run, instead of the last."""
        mark = self._mark if mark is None else mark
        if mark is None:
            return None
        cache, n_cache = mark["cache"]
        climbed, n_climbed = mark["climbed"]
        return {
            **mark,
            "history": self.history[: mark["history"]],
            "cache": dict(islice(cache.items(), n_cache)),
            "climbed": dict(islice(climbed.items(), n_climbed)),
        }

    def restore(self, state: dict[str, Any]) -> None:
        """Go on from ``state`` (:meth:`state` of a run of the same encoding and settings, budgets
        aside): the next generation is the one that came after it. The clock counts the time
        before the state as spent (``seconds``); the time limit is the command's deadline (or,
        without one, counts from now)."""
        for name in self._SCALARS:
            setattr(self, name, state[name])
        self.population = list(state["population"])
        self.evals = list(state["evals"])
        self.checkpoints = [None] * len(self.population)
        self.history = list(state["history"])
        self._cache = dict(state["cache"])
        self._climbed = dict(state["climbed"])
        self.rng.setstate(state["rng"])
        if self.local is not None:
            self.local.widened = state["widened"]
            self.local.led, self.local.alone = state.get("led", (0, 0))
            self.local.restore_width(state.get("width"))
        if self.growth is not None and state["growth"] is not None:
            self.growth.restore(state["growth"])
        self._start = time.perf_counter() - state["elapsed"]
        self._deadline = self._the_deadline()
        self._late = False
        self._marked()

    def _the_deadline(self) -> Deadline | None:
        """The command's deadline if it gave one, else ``time_limit`` from now; None: no limit."""
        deadline = self.deadline if self.deadline is not None else Deadline.after(self.settings.time_limit)
        return deadline if deadline.limited else None

    def result(self, stopped: Stop = Stop.INTERRUPTED) -> Result:
        """The best found so far (also usable after an interrupt)."""
        if self.best is None:
            empty = Evaluation(WORST, False, 0)
            return Result(False, [], empty, None, None, self.generation, self.evaluations, 0.0, stopped, self.history)
        _, prog, ev = self.best
        return Result(
            solved=ev.solved,
            program=list(prog),
            evaluation=ev,
            first_solution_generation=self.first_solution_generation,
            first_solution_length=self.first_solution_length,
            generations=self.generation,
            evaluations=self.evaluations,
            seconds=time.perf_counter() - self._start,
            stopped=stopped,
            history=self.history,
            first_solution_seconds=self.first_solution_seconds,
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
            "climbs": self.local_climbs,
            "improvements": self.local_improvements,
            "evaluations": self.local_evaluations,
            "goal_count_alone": self.local.alone,
            "width_searches": self.local.width.searches if self.local.width is not None else 0,
        }
