"""The library API: solve a planning problem from a script.

:func:`solve` takes a domain (a built-in name, a file, or a :class:`~sinergy.Domain`) and a
problem (a built-in instance, a file, PDDL text, or a :class:`~sinergy.Problem`) and returns a
:class:`Result`: the best plan as actions, its cost, whether it solves the problem (re-simulated
from the initial state), the run's statistics and every improvement found on the way. Bad input
raises :class:`~sinergy.InputError` (``file``, ``line`` and ``message`` as attributes; ``str()``
is the command line's one line); nothing is printed, warnings go through :mod:`warnings`.

The run is anytime: ``callback=`` is called with each :class:`Improvement` (a solution strictly
better than the one before: lower cost, or as cheap and shorter) as it is found, and
:func:`anytime` gives the same improvements as an iterator, the run advancing as it is read.

>>> result = solve("briefcase", "fig3", seed=1, generations=30)
>>> result.solved, result.cost == len(result.plan)
(True, True)
>>> all(b.cost < a.cost or b.length < a.length for a, b in zip(result.improvements, result.improvements[1:]))
True
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from collections.abc import Callable, Generator, Iterable, Iterator
from dataclasses import dataclass
from typing import Any

from .check.validate import validate_plan
from .deadline import Deadline
from .errors import InputError
from .gp.encoding import Encoding
from .gp.programs import Program
from .gp.run import Driver, GenerationStats, Run, Stop
from .gp.settings import Settings, layered
from .gp.simulator import Evaluation, Simulator
from .io.pddl import parse_problem_text
from .model.language import Domain
from .model.plan import Action, format_plan
from .model.problem import Problem
from .parallel.context import Context
from .solving.checkpoint import DEFAULT_EVERY, Checkpoints, check_path, read
from .solving.load import Loaded, load
from .solving.planner import Solution, solution_of
from .solving.planner import solve as run_solve

__all__ = ["Anytime", "Improvement", "Result", "Stats", "Tracker", "anytime", "prepare", "solve"]

_OPTIONS = frozenset({"encoding", "binding", "workers", "checkpoint", "checkpoint_every", "resume"})


@dataclass(frozen=True, slots=True)
class Improvement:
    """A solution found during the run, strictly better than the one reported before it."""

    plan: tuple[Action, ...]
    cost: float  # the plan's action cost (its length under unit costs)
    generation: int
    evaluations: int  # the run's evaluations when it was reported
    seconds: float  # since the run started

    @property
    def length(self) -> int:
        return len(self.plan)

    def to_json(self) -> dict[str, Any]:
        return {
            "seconds": round(self.seconds, 6),
            "generation": self.generation,
            "evaluations": self.evaluations,
            "length": self.length,
            "cost": self.cost,
        }


@dataclass(frozen=True, slots=True)
class Stats:
    """What the run did."""

    generations: int
    evaluations: int
    seconds: float
    stopped: str  # generations, evaluations, time-limit, first-solution, interrupted
    first_solution_generation: int | None
    first_solution_seconds: float | None
    encoding: str | None
    binding: str


@dataclass(frozen=True, slots=True)
class Result:
    """The outcome of :func:`solve`. ``plan`` is the best plan found, as ``(operator, arguments)``
    actions; ``solved`` says it was re-simulated from the initial state and reaches every goal
    (``reason`` says why not, when not)."""

    solved: bool
    plan: tuple[Action, ...]
    cost: float
    reason: str | None
    stats: Stats
    improvements: tuple[Improvement, ...]
    settings: Settings
    has_costs: bool  # whether the problem has action costs (else cost is the plan's length)

    @property
    def length(self) -> int:
        return len(self.plan)

    def plan_text(self) -> str:
        """The plan in IPC format, one ``(operator arg …)`` a line, then its cost."""
        return format_plan(self.plan, self.cost if self.has_costs else None)


class Tracker:
    """Turns the run's new best programs into :class:`Improvement` s: only solutions that pass
    re-simulation from the initial state, each strictly better (cost, then length) than the
    last; ``callback`` is told of each (the command line's ``--anytime`` writes it to a file)."""

    def __init__(self, encoding: Encoding, callback: Callable[[Improvement], None] | None) -> None:
        self.encoding = encoding
        self.callback = callback
        self.simulator: Simulator | None = None
        self.found: list[Improvement] = []
        self.start = time.perf_counter()
        self.evaluations = 0

    def generation(self, stats: GenerationStats) -> None:
        self.evaluations = stats.evaluations

    def best(self, program: Program, evaluation: Evaluation, generation: int) -> None:
        if not evaluation.solved:
            return
        if self.simulator is None:
            self.simulator = Simulator(self.encoding)
        self.offer(self.simulator.actions(program), generation)

    def offer(self, actions: Iterable[Action], generation: int) -> Improvement | None:
        """A plan found at ``generation``: its :class:`Improvement` if it is a solution on
        re-simulation and strictly better than the last one (else None)."""
        plan = tuple(actions)
        check = validate_plan(self.encoding.task, plan)
        if not check.valid:
            return None
        if self.found and (check.cost, len(plan)) >= (self.found[-1].cost, self.found[-1].length):
            return None
        found = Improvement(plan, check.cost, generation, self.evaluations, time.perf_counter() - self.start)
        self.found.append(found)
        if self.callback is not None:
            self.callback(found)
        return found


def prepare(
    domain: str | os.PathLike[str] | Domain, problem: str | os.PathLike[str] | Problem, **options: Any
) -> tuple[Loaded, Settings, int]:
    """The loaded task, the settings and the worker count :func:`solve` runs with (see there)."""
    _check_arguments(domain, problem)
    given = {k: v for k, v in options.items() if k not in _OPTIONS and k != "settings"}
    if "time_limit" in given:
        given["time_limit"] = time_limit(given["time_limit"])
    if isinstance(domain, os.PathLike):
        domain = os.fspath(domain)
    if isinstance(problem, os.PathLike):
        problem = os.fspath(problem)
    elif isinstance(problem, str) and "(" in problem:
        problem = parse_problem_text(problem, file="<problem text>")
    workers = options.get("workers")
    workers = 1 if workers is None else workers
    if not isinstance(workers, int) or workers < 1:
        raise InputError(f"workers must be a whole number of at least 1, not {workers!r}")
    loaded = load(domain, problem, encoding=options.get("encoding"), binding=options.get("binding"))
    base = options.get("settings")
    if base is not None:
        if not isinstance(base, Settings):
            raise InputError(f"settings must be a sinergy.Settings, not {type(base).__name__}")
        settings = layered(dataclasses.asdict(base), given)
        if settings.time_limit is not None and time_limit(settings.time_limit) is None:  # inf: no limit
            settings = layered(dataclasses.asdict(settings) | {"time_limit": None}, where="settings")
    else:
        settings = layered(loaded.task.domain.settings, {"islands": workers}, given, time_decides=True)
    return loaded, settings, workers


MAX_SECONDS = 1e9
"""The longest finite time limit (about 31 years): a larger one is surely a mistake."""


def time_limit(value: Any) -> float | None:
    """A ``time_limit`` setting checked: None or ``math.inf``, no limit (None); else a positive
    number of seconds up to :data:`MAX_SECONDS` (an :class:`~sinergy.InputError` if not)."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"time_limit must be a number of seconds, not {value!r}")
    if math.isinf(value) and value > 0:
        return None
    if not 0 < value <= MAX_SECONDS:  # nan too
        raise InputError(f"time_limit must be a positive number of seconds (at most 1e9, or inf), not {value!r}")
    return float(value)


def _check_arguments(domain: Any, problem: Any) -> None:
    """``domain`` and ``problem`` of the kinds :func:`solve` takes: else a :class:`TypeError`
    saying which kinds (not an ``AttributeError`` from deep inside the loading)."""
    if not isinstance(domain, str | os.PathLike | Domain):
        raise TypeError(f"domain must be a built-in name, a file path or a sinergy.Domain, not {type(domain).__name__}")
    if not isinstance(problem, str | os.PathLike | Problem):
        raise TypeError(
            f"problem must be a built-in instance, a file path, PDDL text or a sinergy.Problem,"
            f" not {type(problem).__name__}"
        )
    for name, value in (("domain", domain), ("problem", problem)):
        if isinstance(value, os.PathLike) and not isinstance(os.fspath(value), str):
            raise TypeError(f"{name} must be a text path, not {type(os.fspath(value)).__name__}")


def _result(loaded: Loaded, settings: Settings, solution: Solution, found: list[Improvement]) -> Result:
    run = solution.result
    encoding = loaded.encoding
    stats = Stats(
        generations=run.generations,
        evaluations=run.evaluations,
        seconds=run.seconds,
        stopped=str(run.stopped),
        first_solution_generation=run.first_solution_generation,
        first_solution_seconds=run.first_solution_seconds,
        encoding=encoding.name,
        binding=encoding.binding,
    )
    plan, cost, solved, reason = tuple(solution.plan), solution.cost, solution.confirmed, solution.reason
    if found and (not solved or (found[-1].cost, found[-1].length) < (cost, len(plan))):
        # islands read at the final epoch may have passed a better plan seen an epoch later
        plan, cost, solved, reason = found[-1].plan, found[-1].cost, True, None
    return Result(
        solved=solved,
        plan=plan,
        cost=cost,
        reason=reason,
        stats=stats,
        improvements=tuple(found),
        settings=settings,
        has_costs=encoding.task.has_costs,
    )


def solve(
    domain: str | os.PathLike[str] | Domain,
    problem: str | os.PathLike[str] | Problem,
    *,
    callback: Callable[[Improvement], None] | None = None,
    **settings: Any,
) -> Result:
    """Solve ``problem`` of ``domain`` and return the best plan found (a :class:`Result`).

    ``domain``: a built-in name (``briefcase``, ``robot``, …), a PDDL or Python domain file, or a
    :class:`~sinergy.Domain`. ``problem``: a built-in instance (``BP-3``, ``RNP-8``, …), a file,
    the text of a PDDL problem, or a :class:`~sinergy.Problem`. ``settings``: any field of
    :class:`~sinergy.Settings` (``seed``, ``population``, ``generations``, ``time_limit``,
    ``stop_at_first``, …; the domain's recommendations, then these, over the defaults; a time
    limit without a generation cap lets the run use its time), or ``settings=`` a whole
    :class:`~sinergy.Settings`; and ``encoding``, ``binding``, ``workers`` (processes, one island
    each). ``callback`` is called with each :class:`Improvement` as it is found. Raises
    :class:`~sinergy.InputError` on bad input, an unknown setting or a bad value.

    Checkpoints (:mod:`sinergy.solving.checkpoint`): ``checkpoint=PATH`` writes the run's state
    there every ``checkpoint_every`` generations (50) and when the run ends; ``resume=PATH`` goes
    on from such a file, to the result the run would have given uninterrupted (same problem
    and settings; the budgets may differ, ``improvements`` are those found after the resume).
    """
    started = time.monotonic()  # the time limit counts from the call: reading and compiling too
    checkpoint, every, resume = (settings.pop(k, None) for k in ("checkpoint", "checkpoint_every", "resume"))
    loaded, config, workers = prepare(domain, problem, **settings)
    checkpoints = None
    if checkpoint is not None or resume is not None:
        if checkpoint is not None:
            check_path(os.fspath(checkpoint))
        checkpoints = Checkpoints(
            None if checkpoint is None else os.fspath(checkpoint),
            DEFAULT_EVERY if every is None else every,
            None if resume is None else read(os.fspath(resume)),
        )
    tracker = Tracker(loaded.encoding, callback)
    context = Context(
        workers=workers,
        deadline=Deadline.after(config.time_limit, started),
        checkpoints=checkpoints,
        on_generation=tracker.generation,
        on_best=tracker.best,
    )
    return _result(loaded, config, run_solve(loaded.encoding, config, context), tracker.found)


class Anytime:
    """The improvements of a run, as an iterator (see :func:`anytime`); :attr:`result` is the
    run's :class:`Result` once the iteration has ended (None before). Leaving the loop early
    (``break``) ends the run there: :attr:`result` is then the best found so far."""

    def __init__(self, loaded: Loaded, settings: Settings, deadline: Deadline | None = None) -> None:
        self.loaded = loaded
        self.settings = settings
        self.deadline = deadline  # the call's (anytime); None: settings.time_limit from the first iteration
        self.result: Result | None = None
        self._iterator = self._run()

    def __iter__(self) -> Iterator[Improvement]:
        return self._iterator

    def __next__(self) -> Improvement:
        return next(self._iterator)

    def close(self) -> None:
        """End the run where it is (the best so far becomes :attr:`result`)."""
        self._iterator.close()

    def _run(self) -> Generator[Improvement, None, None]:
        encoding = self.loaded.encoding
        run = Run(encoding, self.settings, deadline=self.deadline)
        tracker = Tracker(encoding, None)
        driver = Driver(run, on_generation=tracker.generation, on_best=tracker.best)
        stopped: Stop | None = None  # what the result says: interrupted while the reader holds an improvement
        try:
            tracker.start = time.perf_counter()
            told = 0
            for _ in driver.generations():  # one generation at a time, as the iteration is read
                yield from tracker.found[told:]  # the improvement the generation brought, if any
                told = len(tracker.found)
            driver.tell_best()  # a generation the time limit cut short may have found a better plan
            yield from tracker.found[told:]
            stopped = driver.stopped
        except KeyboardInterrupt:
            stopped = Stop.INTERRUPTED
        finally:
            self.result = _result(
                self.loaded,
                self.settings,
                solution_of(encoding, run.result(stopped or Stop.INTERRUPTED), self.deadline),
                tracker.found,
            )


def anytime(
    domain: str | os.PathLike[str] | Domain, problem: str | os.PathLike[str] | Problem, **settings: Any
) -> Anytime:
    """The improvements of a run of :func:`solve` (same arguments, one island in this process:
    ``workers`` must be 1), as an iterator: each :class:`Improvement` as soon as the generation
    that found it is done; the run advances only while it is read.

    A ``time_limit`` counts from this call, as :func:`solve`'s does (and ``sinergy solve``'s from
    the command's start): reading and compiling the problem count, and so does the time before
    the first improvement is asked for and while the loop's body runs — the limit is the
    caller's time, not the run's; the run ends at it, however much of it was spent reading.

    >>> run = anytime("briefcase", "fig3", seed=1, generations=30)
    >>> lengths = [found.length for found in run]
    >>> lengths == sorted(lengths, reverse=True) and run.result.length == lengths[-1]
    True
    """
    started = time.monotonic()  # the time limit counts from the call
    loaded, config, workers = prepare(domain, problem, **settings)
    if workers != 1 or config.islands != 1:
        raise InputError("anytime() runs one island in this process: use solve(..., callback=...) for several")
    return Anytime(loaded, config, Deadline.after(config.time_limit, started))
