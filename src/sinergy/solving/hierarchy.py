"""Hierarchical planning operators: levels of abstraction (the paper's Section 7).

A hierarchical domain is an ordinary :class:`~sinergy.Domain` — its lowest level, whose plans are
the output — with levels of abstraction above it. Each level is a domain of its own (its own
concepts, predicates and operators, in the same Python language) plus two kinds of function:

* ``abstract(world, problem) -> Problem``: this level's problem in the situation the level
  below is in: ``world`` is the level below in its current state (the :class:`~sinergy.World`
  API), ``problem`` the level below's problem (its objects and its goal, by name).
* one ``refine`` per operator, ``refine(world, problem, *args) -> refinement(s)``: how one
  fully instantiated step of this level (its arguments by name) becomes work for the level
  below, in the state the previous steps left (``world``, read only; ``problem``, the level
  below's problem, for its goal): a :class:`Goal` that GP solves at
  the level below (with only some of its operators, if given), or :class:`Steps` of the level
  below run as they are, or a list of these, in order.

The paper's BRNP (:mod:`sinergy.domains.brnp`)::

    hierarchy = Hierarchy(domain, "navigation", operators=NAVIGATION)   # the lowest level
    delivery = hierarchy.level("delivery", delivery_domain, abstract=delivery_problem)

    @delivery.refine("move-to")
    def _(world, problem, robot, place):   # (move-to r c3-4) -> the goal (at r c3-4)
        return Goal(("at", robot, place))   # solved with the navigation operators

    @delivery.refine("put-in")
    def _(world, problem, obj, robot):
        return Steps(("put-in", obj))

Solving (:func:`solve_hierarchy`) keeps one world, the lowest level's, and a lowest-level plan
that is always a valid prefix from the initial state:

1. plan at the top level with GP, on the abstraction of the current state;
2. execute that plan step by step, in plan order: refine the step; solve a :class:`Goal` with
   GP at the level below from the state the previous steps left, then execute each step of
   that plan the same way (down to the lowest level, where a step is applied to the world);
   apply :class:`Steps` as they are;
3. a refinement *fails* when its GP does not reach the goal within its budget, or a step does
   not apply. The level above then **re-plans** from the current state (a fresh seed). A failed
   lowest-level GP still leaves its best plan applied when that plan brought the world closer to
   the refined goal (a lower fitness), so that a retry starts nearer; a level re-plans at most
   ``max_replans`` times, and the level above it re-plans in turn when that is exhausted (the
   top level, which has no level above, runs its GP again when it finds no plan);
4. the complete lowest-level plan is validated from the initial state on the reference world
   (:func:`sinergy.check.validate.validate_plan`) before it is reported as a solution.

Every GP run gets the settings of its level (the defaults, the level's recommendations, then the
caller's overrides), a seed derived from the run's seed and its number (the same seed gives the
identical solve), and what is left of the total evaluation budget and time limit.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from ..check.validate import validate_plan
from ..compile.task import Task
from ..compile.world import FastWorld
from ..errors import DomainError, InputError
from ..gp.binding import PAPER_BINDING
from ..gp.encoding import make_encoding
from ..gp.fitness import GoalEvaluator
from ..gp.run import Result, Stop
from ..gp.settings import layered
from ..gp.simulator import Simulator
from ..model.formulas import And, Atom, Formula, Not
from ..model.language import Domain, World
from ..model.plan import Action
from ..model.problem import Problem
from ..parallel.context import Context
from ..parallel.island import island_seed
from ..parallel.islands import evolve
from .eliminate import eliminate
from .load import load

__all__ = [
    "Goal",
    "Hierarchy",
    "HierarchySolution",
    "Outcome",
    "Level",
    "LevelPlan",
    "Segment",
    "Steps",
    "eliminate",
    "solve_hierarchy",
]


class Outcome(StrEnum):
    """How a hierarchical solve ended (``stopped`` in its summary and ``--json``)."""

    SOLVED = "solved"
    FAILED = "failed"  # a refinement failed for good (re-plans exhausted), or the plan did not validate
    EVALUATIONS = "evaluations"
    TIME_LIMIT = "time-limit"
    INTERRUPTED = "interrupted"


@dataclass(frozen=True, slots=True, init=False)
class Goal:
    """A refinement: reach these atoms at the level below, by GP.

    ``Goal(("at", "r", "c3-4"))``; several atoms are a conjunction, and ``("not", "block",
    "c5-5")`` asks that a fact does not hold. ``operators``: the level below's operators that
    may solve it (default: the level's own operator set). ``prefer``: operators to try alone
    first, in a shorter run (a fifth of the level's generations, at least 50 if it has as many), e.g. moves
    without pushes that cannot wall anything in; if that run does not reach the goal,
    ``operators`` are used."""

    atoms: tuple[tuple[str, ...], ...]
    operators: tuple[str, ...] | None
    prefer: tuple[str, ...] | None

    def __init__(
        self, *atoms: Sequence[str], operators: Iterable[str] | None = None, prefer: Iterable[str] | None = None
    ) -> None:
        if not atoms:
            raise DomainError("a refined Goal needs at least one atom")
        object.__setattr__(self, "atoms", tuple(tuple(a) for a in atoms))
        object.__setattr__(self, "operators", None if operators is None else tuple(operators))
        object.__setattr__(self, "prefer", None if prefer is None else tuple(prefer))

    def formula(self) -> Formula:
        parts: list[Formula] = []
        for a in self.atoms:
            if a[0] == "not":
                parts.append(Not(Atom(a[1], tuple(a[2:]))))
            else:
                parts.append(Atom(a[0], tuple(a[1:])))
        return And(tuple(parts))

    def __str__(self) -> str:
        return " ".join(
            "(not (" + " ".join(a[1:]) + "))" if a[0] == "not" else "(" + " ".join(a) + ")" for a in self.atoms
        )


@dataclass(frozen=True, slots=True, init=False)
class Steps:
    """A refinement: these steps of the level below, as they are: ``Steps(("put-in", "o1"))``."""

    actions: tuple[Action, ...]

    def __init__(self, *actions: Sequence[str]) -> None:
        object.__setattr__(self, "actions", tuple((a[0], tuple(a[1:])) for a in actions))


Refinement = Goal | Steps
Refiner = Callable[..., Refinement | Sequence[Refinement]]
Abstraction = Callable[[World, Problem], Problem]


@dataclass(eq=False)
class Level:
    """One level of abstraction: its domain, how its problem is abstracted from the level
    below, how each of its operators refines, and the GP settings its runs use."""

    name: str
    domain: Domain
    abstract: Abstraction | None = None  # None for the lowest level
    refinements: dict[str, Refiner] = field(default_factory=dict)
    settings: dict[str, Any] = field(default_factory=dict)
    operators: tuple[str, ...] | None = None  # the operators GP plans with at this level (None: all)
    encoding: str | None = None
    # the argument binding of this level's GP runs (sinergy.gp.binding); the paper's by default,
    # which the committed BRNP results (benchmarks/results/hierarchy.md) measured
    binding: str = PAPER_BINDING

    def refine(self, operator: str) -> Callable[[Refiner], Refiner]:
        """Decorator: ``@level.refine("move-to")`` on ``f(world, problem, *args) -> refinement(s)``."""
        if operator not in self.domain.operators:
            raise DomainError(f"level {self.name}: domain {self.domain.name} has no operator {operator}")

        def register(function: Refiner) -> Refiner:
            self.refinements[operator] = function
            return function

        return register


class Hierarchy:
    """A lowest-level domain with levels of abstraction above it (``levels[0]`` the top).

    ``Hierarchy(domain, "navigation", operators=..., settings=...)`` attaches itself to
    ``domain`` (``domain.hierarchy``): ``sinergy solve`` then plans hierarchically, ``--flat``
    with plain GP on ``domain``. ``operators`` and ``settings`` are the lowest level's for the
    goals refined into it (the flat run uses ``domain.settings``)."""

    def __init__(
        self,
        domain: Domain,
        name: str,
        *,
        operators: Iterable[str] | None = None,
        settings: dict[str, Any] | None = None,
        encoding: str | None = None,
    ) -> None:
        ops = None if operators is None else tuple(operators)
        for op in ops or ():
            if op not in domain.operators:
                raise DomainError(f"level {name}: domain {domain.name} has no operator {op}")
        self.base = Level(name, domain, settings=dict(settings or {}), operators=ops, encoding=encoding)
        self.levels: list[Level] = [self.base]
        domain.hierarchy = self

    def level(
        self,
        name: str,
        domain: Domain,
        *,
        abstract: Abstraction,
        settings: dict[str, Any] | None = None,
        encoding: str | None = None,
    ) -> Level:
        """Add a level above the current top one; its problems come from ``abstract``."""
        if any(lv.name == name for lv in self.levels):
            raise DomainError(f"hierarchy: level {name} is declared twice")
        level = Level(name, domain, abstract, settings=dict(settings or {}), encoding=encoding)
        self.levels.insert(0, level)
        return level

    def check(self) -> None:
        """Every operator of every level above the lowest has a refinement."""
        if len(self.levels) < 2:
            raise DomainError(f"hierarchy of {self.base.domain.name} declares no level above {self.base.name}")
        for level in self.levels[:-1]:
            missing = [op for op in level.domain.operators if op not in level.refinements]
            if missing:
                raise DomainError(f"level {level.name}: no refinement for operator(s) {', '.join(missing)}")

    @property
    def names(self) -> list[str]:
        return [lv.name for lv in self.levels]


@dataclass(frozen=True, slots=True)
class Segment:
    """The lowest-level steps ``plan[start:end]`` that refine one step of level ``level``
    (0 the top), taken from that level's plan number ``attempt`` (0 the first; a re-plan adds
    one). ``done`` is false for a step whose refinement failed (its steps stay in the plan)."""

    level: int
    step: str
    start: int
    end: int
    attempt: int
    done: bool = True


@dataclass(frozen=True, slots=True)
class LevelPlan:
    """One plan made at a level above the lowest: where it started in the lowest-level plan."""

    level: int
    attempt: int
    at: int  # len(lowest-level plan) when it was made
    actions: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class HierarchySolution:
    """The outcome of :func:`solve_hierarchy`."""

    plan: list[Action]  # the lowest-level plan
    confirmed: bool  # validated from the initial state: every step applies, every goal holds
    reason: str | None
    cost: float
    levels: tuple[str, ...]
    plans: tuple[LevelPlan, ...]
    segments: tuple[Segment, ...]
    # plans made again, over all levels: after a failed refinement, or (the top level) after its
    # GP found no plan
    replans: int
    failures: int  # GP runs that missed their goal, and steps that did not apply
    runs: int  # GP runs
    evaluations: int
    seconds: float
    stopped: Outcome

    def to_json(self) -> dict[str, Any]:
        return {
            "levels": list(self.levels),
            "replans": self.replans,
            "failed_refinements": self.failures,
            "gp_runs": self.runs,
            "evaluations": self.evaluations,
            "seconds": round(self.seconds, 4),
            "stopped": self.stopped,
            "level_plans": [dataclasses.asdict(p) | {"actions": list(p.actions)} for p in self.plans],
            "segments": [dataclasses.asdict(s) for s in self.segments],
        }


class _Failure(Exception):
    """A refinement failed (its GP did not reach the goal, or a step did not apply)."""


class _OutOfBudget(Exception):
    """The evaluation budget or the time limit is spent, or the solve was interrupted."""

    def __init__(self, why: Outcome) -> None:
        super().__init__(why)
        self.why = why


def _text(action: Action) -> str:
    return "(" + " ".join((action[0], *action[1])) + ")"


@dataclass(frozen=True, slots=True)
class _Options:
    """What a hierarchical solve is asked for, beside its context (:func:`solve_hierarchy`)."""

    overrides: dict[str, Any]  # GP settings over every level's
    seed: int
    evaluations: int | None  # the whole solve's budget
    max_replans: int
    on_run: Callable[[str, Result], None] | None
    eliminate: bool


class _Solver:
    def __init__(self, hierarchy: Hierarchy, task: Task, options: _Options, context: Context) -> None:
        hierarchy.check()
        self.levels = hierarchy.levels
        self.lowest = len(self.levels) - 1
        self.task = task
        self.world = task.world()
        self.options = options
        self.context = context  # the solve's: its deadline every GP run's, its workers theirs at most
        self.plan: list[Action] = []
        self.plans: list[LevelPlan] = []
        self.segments: list[Segment] = []
        self.attempts = [0] * len(self.levels)  # plans made so far per level
        self.replans = 0
        self.failures = 0
        self.runs = 0
        self.evaluations = 0
        base_ops = task.domain.operators
        self._ops = {name: (op, task.body(op)) for name, op in base_ops.items()}

    # -- the levels' views of the current state ------------------------------------------
    def view(self, j: int) -> tuple[Task, World]:
        """Level ``j``'s task in the current state (towards its own goal), and a world there."""
        if j == self.lowest:
            return self.task, self._copy(self.task, self.world.facts)
        below_task, below_world = self.view(j + 1)
        level = self.levels[j]
        assert level.abstract is not None
        try:
            problem = level.abstract(below_world, below_task.problem)
        except DomainError:
            raise
        except Exception as error:
            raise DomainError(f"level {level.name}: abstract raised {type(error).__name__}: {error}") from error
        task = load(level.domain, problem, infer_types=False).task
        return task, task.world()

    @staticmethod
    def _copy(task: Task, facts: bytes | bytearray) -> FastWorld:
        world = task.world()
        world.reset(facts)
        return world

    # -- planning and executing ------------------------------------------------------------
    def achieve(self, j: int, goal: Goal | None) -> None:
        """Plan at level ``j`` towards ``goal`` (None: the level's own goal, from its
        abstraction) and execute the plan; re-plan when a step's refinement fails."""
        tries = 0
        while True:
            if j == self.lowest:
                assert goal is not None
                task = self.task.derive(self.world.facts, goal.formula(), name=f"{self.task.problem.name}:{goal}")
            else:
                task, _ = self.view(j)
                if goal is not None:
                    task = task.derive(task.init, goal.formula(), name=f"{task.problem.name}:{goal}")
            try:
                start_fitness, holds = GoalEvaluator(task.goal).evaluate(task.world())
            except DomainError:
                raise
            except Exception as error:
                raise DomainError(
                    f"level {self.levels[j].name}: a fitness function raised {type(error).__name__}: {error}"
                ) from error
            if holds:
                return
            if tries > self.options.max_replans:
                raise _Failure(f"level {self.levels[j].name}: {tries - 1} re-plans did not reach {goal or 'the goal'}")
            replanning = tries > 0
            tries += 1
            operators = goal.operators if goal is not None and goal.operators is not None else self.levels[j].operators
            solved = False
            if goal is not None and goal.prefer is not None and tries == 1:
                actions, solved, fitness = self.gp(j, task, goal.prefer, short=True)
            if not solved:
                actions, solved, fitness = self.gp(j, task, operators)
            self.replans += replanning  # counted once its GP ran (not when the budget ended first)
            if not solved:
                self.failures += 1
                if j == self.lowest and fitness < start_fitness:
                    for action in actions:  # the best partial plan: the retry starts nearer
                        self.apply(action)
                if j == 0:  # no level above to re-plan: the top tries again, with a fresh seed
                    continue
                raise _Failure(f"level {self.levels[j].name}: GP did not reach {goal or 'the goal'}")
            attempt = self.attempts[j]
            self.attempts[j] += 1
            if j < self.lowest:
                self.plans.append(LevelPlan(j, attempt, len(self.plan), tuple(map(_text, actions))))
            try:
                for action in actions:
                    self.execute(j, action, attempt)
            except _Failure:
                if j == self.lowest:
                    raise
            # the plan ran to its end, or a refinement failed: the loop checks the goal in the
            # new state and re-plans from there if it does not hold

    def execute(self, j: int, action: Action, attempt: int) -> None:
        """Execute one step of level ``j`` in the world (refining it down to the lowest level)."""
        if j == self.lowest:
            self.apply(action)
            return
        level = self.levels[j]
        refine = level.refinements[action[0]]
        start = len(self.plan)
        below_task, below = self.view(j + 1)
        try:
            refined = refine(below, below_task.problem, *action[1])
        except DomainError:
            raise
        except Exception as error:
            raise DomainError(
                f"level {level.name}: refinement of {_text(action)} raised {type(error).__name__}: {error}"
            ) from error
        refinements = [refined] if isinstance(refined, Goal | Steps) else list(refined)
        try:
            for r in refinements:
                if isinstance(r, Goal):
                    self.achieve(j + 1, r)
                elif isinstance(r, Steps):
                    for a in r.actions:
                        self.execute(j + 1, a, self.attempts[j + 1])
                else:
                    raise DomainError(
                        f"level {level.name}: refinement of {_text(action)} returned {r!r}, not a Goal or Steps"
                    )
        except _Failure:
            self.segments.append(Segment(j, _text(action), start, len(self.plan), attempt, done=False))
            raise
        self.segments.append(Segment(j, _text(action), start, len(self.plan), attempt))

    def apply(self, action: Action) -> None:
        """Apply a lowest-level step to the world; a step that does not apply is a failure."""
        name, args = action
        found = self._ops.get(name)
        if found is None:
            raise DomainError(f"a refinement asked for {_text(action)}: the lowest level has no operator {name}")
        op, body = found
        ids = self.task.object_id
        try:
            objects = [ids[a] for a in args]
        except KeyError as error:
            raise DomainError(f"a refinement asked for {_text(action)}: unknown object {error.args[0]}") from None
        if len(objects) != op.arity:
            raise DomainError(f"a refinement asked for {_text(action)}: {name} takes {op.arity} argument(s)")
        if body(self.world, *objects) is not True:
            self.failures += 1
            raise _Failure(f"{_text(action)} does not apply")
        self.plan.append((name, tuple(args)))

    def gp(
        self, j: int, task: Task, operators: Sequence[str] | None, *, short: bool = False
    ) -> tuple[list[Action], bool, float]:
        """One GP run at level ``j``: its plan, whether it reaches the goal, its fitness
        (``short``: a fifth of the level's generations, at least 50)."""
        level = self.levels[j]
        options = self.options
        left = None if options.evaluations is None else options.evaluations - self.evaluations
        if left is not None and left <= 0:
            raise _OutOfBudget(Outcome.EVALUATIONS)
        if self.context.deadline is not None and self.context.deadline.passed():
            raise _OutOfBudget(Outcome.TIME_LIMIT)
        layers = ({"islands": 1}, level.domain.settings, level.settings, options.overrides)
        where = f"level {level.name}"
        base = layered(*layers, where=where)
        budget = base.evaluations
        short_cap = None  # a fifth of the level's generations, at least 50 (50 without a cap)
        if short:
            short_cap = 50 if base.generations is None else min(base.generations, max(50, base.generations // 5))
        if left is not None:
            budget = left if budget is None else min(budget, left)
        # the run's deadline: the solve's, or the level's own time limit from now if that is sooner
        context = self.context.within(base.time_limit)
        seconds = None if context.deadline is None else context.deadline.left()
        if seconds == 0:
            raise _OutOfBudget(Outcome.TIME_LIMIT)
        settings = layered(
            *layers,
            where=where,
            evaluations=budget,
            time_limit=seconds,
            seed=island_seed(options.seed, self.runs),
            generations=short_cap,
        )
        encoding = make_encoding(task, level.encoding, operators=operators, binding=level.binding)
        self.runs += 1
        result = evolve(encoding, settings, context.derive(workers=min(context.workers, settings.islands)))
        self.evaluations += result.evaluations
        if options.on_run is not None:
            options.on_run(level.name, result)
        if result.stopped == Stop.INTERRUPTED:
            raise _OutOfBudget(Outcome.INTERRUPTED)
        actions = Simulator(encoding).actions(result.program) if result.program else []
        if result.solved and options.eliminate:
            actions = eliminate(task, actions)
        return actions, result.solved, result.evaluation.fitness


def solve_hierarchy(
    task: Task,
    *,
    settings: dict[str, Any] | None = None,
    seed: int = 0,
    evaluations: int | None = None,
    time_limit: float | None = None,
    max_replans: int = 5,
    workers: int | None = None,
    on_run: Callable[[str, Result], None] | None = None,
    eliminate: bool = True,
    context: Context | None = None,
) -> HierarchySolution:
    """Solve ``task`` (a problem of a hierarchical domain's lowest level) level by level.

    ``settings``: GP settings for every run, over each level's recommendations (e.g.
    ``{"population": 50}``); ``evaluations`` and ``time_limit``: the whole solve's budget (the
    time limit from this call); ``max_replans``: re-plans per level and goal before the failure
    goes up a level; ``workers``: processes for levels whose settings have several islands;
    ``on_run(level, result)`` is called after every GP run; ``eliminate``: shorten every plan
    GP finds with :func:`eliminate` before executing it. ``context``: the command's
    (:class:`~sinergy.parallel.context.Context`): its deadline ends the solve (and
    ``time_limit`` if that is sooner), its workers are the default of ``workers``; each GP run
    gets it, with as many workers as its islands at most (and its hooks, if it has any, for
    that run). Ctrl-C ends the solve with the plan so far."""
    hierarchy = task.domain.hierarchy
    if not isinstance(hierarchy, Hierarchy):  # None, or not the solver's levels
        raise InputError(f"domain {task.domain.name} has no levels of abstraction")
    context = (Context() if context is None else context).within(time_limit)
    if workers is not None:
        context = context.derive(workers=workers)
    options = _Options(dict(settings or {}), seed, evaluations, max_replans, on_run, eliminate)
    solver = _Solver(hierarchy, task, options, context)
    start = time.perf_counter()
    stopped = Outcome.SOLVED
    try:
        solver.achieve(0, None)
    except _Failure:
        stopped = Outcome.FAILED
    except _OutOfBudget as out:
        stopped = out.why
    except KeyboardInterrupt:
        stopped = Outcome.INTERRUPTED
    check = validate_plan(task, solver.plan)
    return HierarchySolution(
        plan=list(solver.plan),
        confirmed=check.valid,
        reason=check.reason,
        cost=check.cost,
        levels=tuple(hierarchy.names),
        plans=tuple(solver.plans),
        segments=tuple(sorted(solver.segments, key=lambda s: (s.start, s.level))),
        replans=solver.replans,
        failures=solver.failures,
        runs=solver.runs,
        evaluations=solver.evaluations,
        seconds=time.perf_counter() - start,
        stopped=stopped if check.valid or stopped != Outcome.SOLVED else Outcome.FAILED,
    )
