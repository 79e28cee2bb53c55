"""Compile a domain and a problem into an integer-coded task, built once per run.

* **Objects** are numbered so that the instances of every concept (its subconcepts'
  included) form one contiguous range ``[lo, hi)``: concepts are visited depth-first, each
  one's own objects in declaration order before its subconcepts'.
* **Facts** are numbered per predicate in mixed radix over the argument concepts' ranges:
  ``fid = base + Σ args[i] * stride[i]`` with plain object ids, so a fact id is a few integer
  operations. The state is a ``bytearray`` with one byte per fact of the predicates that
  can change; static predicates live in a read-only set. Nothing is grounded: the size of
  the state is the number of possible facts, never the number of ground actions.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

from ..errors import InputError
from ..model.axioms import close, strata
from ..model.formulas import (
    And,
    Atom,
    Exists,
    Fact,
    ForAll,
    Formula,
    Not,
    Or,
    Variables,
    Visitor,
    nnf,
    relevant_variables,
)
from ..model.language import ROOT_TYPE, Domain, Object, Operator, Predicate, Process
from ..model.problem import Problem, check_problem
from ..model.schema import Cost, Effect, EffectForAll, When
from .axioms import ground_axioms
from .interpret import Interpreted
from .types import refine_types
from .world import Body, FastWorld

__all__ = [
    "Task",
    "Layout",
    "GoalSet",
    "StaticIndex",
    "compile_task",
    "with_processes",
    "MAX_STATE_BYTES",
    "MAX_GOAL_BINDINGS",
]

MAX_STATE_BYTES = 1 << 28
"""A task whose changeable facts need more bytes than this is refused at compile time."""

MAX_GOAL_BINDINGS = 1 << 20
"""The most bindings a goal's quantifiers may expand to (goals are compiled ground); a goal
that needs more is refused at compile time."""


def _fid_function(base: int, strides: Sequence[int], name: str) -> Callable[..., int]:
    """The fact id of predicate ``name``'s arguments; named after it, so that a call with the wrong
    number of them (``w.is_fact(at, t)`` for ``(at t loc)``) says which predicate it was."""
    f = _fid_lambda(base, strides)
    f.__name__ = f.__qualname__ = name
    return f


def _fid_lambda(base: int, strides: Sequence[int]) -> Callable[..., int]:
    k = len(strides)
    if k == 0:
        return lambda: base
    if k == 1:
        return lambda a: base + a
    if k == 2:
        s0 = strides[0]
        return lambda a, b: base + a * s0 + b
    if k == 3:
        s0, s1 = strides[0], strides[1]
        return lambda a, b, c: base + a * s0 + b * s1 + c
    ss = tuple(strides)
    return lambda *args: base + sum(a * s for a, s in zip(args, ss, strict=True))


@dataclass(frozen=True, slots=True)
class Layout:
    """Where the facts of one predicate live: ``fid(args) = base + Σ args[i]*strides[i]``."""

    predicate: Predicate
    base: int
    strides: tuple[int, ...]
    offset: int  # first fid of this predicate
    size: int  # number of possible facts
    ranges: tuple[tuple[int, int], ...]  # (lo, count) of each argument concept
    fid: Callable[..., int]


@dataclass(slots=True)
class GoalSet:
    """A conjunction of goals, compiled.

    ``groups``: per predicate, the goal facts' argument tuples and fact ids (positive goals);
    ``negative``: facts that must not hold; ``choices``: disjunctions (``exists``/``or``),
    each a list of alternative :class:`GoalSet`; ``constant_false``: a goal on a static fact
    that does not hold (never satisfiable).
    """

    groups: list[tuple[Predicate, list[tuple[int, ...]], list[int]]]
    negative: list[tuple[Predicate, int]]
    choices: list[list[GoalSet]]
    constant_false: int = 0


class StaticIndex:
    """The static facts of each predicate by the arguments other than one position:
    ``get(predicate, position)[other args]`` is the sorted ids at that position (each table built
    the first time it is asked for; the successor generator and the relaxed grounding read them)."""

    def __init__(self, task: Task) -> None:
        self._facts: dict[str, list[tuple[int, ...]]] = {}
        self._index: dict[tuple[str, int], dict[tuple[int, ...], list[int]]] = {}
        ids = task.object_id
        for fact in task.static_init:
            self._facts.setdefault(fact.predicate, []).append(tuple(ids[a] for a in fact.args))

    def rows(self, predicate: str) -> list[tuple[int, ...]]:
        """The static facts of ``predicate``, as object ids (in the problem's order)."""
        return self._facts.get(predicate, [])

    def by_predicate(self) -> dict[str, list[tuple[int, ...]]]:
        """Every static predicate's :meth:`rows` (the index's own table: not to be changed)."""
        return self._facts

    def fan_out(self, predicate: str, position: int) -> int:
        """The most static facts of ``predicate`` that agree on every argument but ``position``."""
        return max(map(len, self.get(predicate, position).values()), default=0)

    def get(self, predicate: str, position: int) -> dict[tuple[int, ...], list[int]]:
        key = (predicate, position)
        found = self._index.get(key)
        if found is None:
            found = {}
            for args in self._facts.get(predicate, ()):
                found.setdefault(args[:position] + args[position + 1 :], []).append(args[position])
            for values in found.values():
                values.sort()
            self._index[key] = found
        return found


class Task:
    """A domain and a problem, integer-coded. Built by :func:`compile_task`."""

    def __init__(self, domain: Domain, problem: Problem) -> None:
        self.domain = domain
        self.problem = problem
        self.names: list[str] = []
        self.object_type: list[str] = []
        self.type_range: dict[str, tuple[int, int]] = {}
        self._number_objects()
        self.object_id: dict[str, int] = {n: i for i, n in enumerate(self.names)}
        self.layouts: list[Layout] = []
        self.n_facts = 0
        self._static_offset = 0
        self._lay_out_facts()
        init = bytearray(self.n_facts)
        static: set[int] = set()
        static_args: set[tuple[int, tuple[int, ...]]] = set()
        # the fact ids inline, each predicate's layout looked up once (rnp-5 has 50,000 facts)
        object_id = self.object_id
        known: dict[str, tuple[bool, int, int, tuple[int, ...]]] = {}
        for fact in problem.init:
            entry = known.get(fact.predicate)
            if entry is None:
                p = domain.predicates[fact.predicate]
                lay = self.layouts[p.index]
                entry = known[fact.predicate] = (p.static, p.index, lay.base, lay.strides)
            is_static, index, fid, strides = entry
            ids = tuple([object_id[a] for a in fact.args])
            for a, stride in zip(ids, strides):
                fid += a * stride
            if is_static:
                static.add(fid)
                if ids:
                    static_args.add((index, ids))
            else:
                init[fid] = 1
        self.static_facts = frozenset(static)
        # derived predicates: ground rules appending their auxiliary facts to the state, and the
        # initial state closed under them (sinergy.compile.axioms)
        self.axioms = ground_axioms(self) if domain.axioms else None
        if self.axioms is not None:
            self.n_facts += self.axioms.n_aux
            init.extend(bytes(self.axioms.n_aux))
        self.init = bytes(init)
        # (predicate, all arguments but the last) -> the last arguments, in id order
        # (looked up by key only: each list sorted, not the 40,000 facts of a grid)
        self.static_values: dict[tuple[int, tuple[int, ...]], list[int]] = {}
        for index, ids in static_args:
            self.static_values.setdefault((index, ids[:-1]), []).append(ids[-1])
        for values in self.static_values.values():
            values.sort()
        self.goal = self._compile_goal(problem.goal)
        self.operators = list(domain.operators.values())
        # static numeric function values, by function: argument ids -> value
        self.numbers: dict[str, dict[tuple[int, ...], float]] = {name: {} for name in domain.functions}
        for name, args, value in problem.numbers:
            if name in self.numbers:
                self.numbers[name][tuple(self.object_id[a] for a in args)] = value
        self.has_costs = domain.costs
        if self.has_costs:
            _check_costs(self)
        # the processes active on this task, in declaration order: (process, its fast body);
        # a process whose compile gives None does nothing here and is left out
        self.processes: list[tuple[Process, Callable[[Any], None]]] = []
        for process in domain.processes.values():
            fast = process.compile(self) if process.compile else process.body
            if fast is not None:
                self.processes.append((process, fast))
        # the operator bodies over this task's FastWorld: compiled where the domain says how,
        # followed by the active processes after every applied step
        fast_runs = [fast for _, fast in self.processes]
        plain_runs = [process.body for process, _ in self.processes]
        if domain.axioms:  # derived facts follow every applied step (after the processes)
            fast_axioms, plain_axioms = self._axiom_runs()
            fast_runs.append(fast_axioms)
            plain_runs.append(plain_axioms)
            world = FastWorld(self)
            fast_axioms(world)
            self.init = bytes(world.facts)
        self.bodies: list[Body] = [
            with_processes(op.compile(self) if op.compile else op.body, fast_runs) for op in self.operators
        ]
        # the plain bodies (for validation, the reference simulator and plain simulation)
        self.plain_bodies: list[Body] = [with_processes(op.body, plain_runs) for op in self.operators]

    def _axiom_runs(self) -> tuple[Callable[[Any], None], Callable[[Any], None]]:
        """The fast and the plain evaluation of the derived predicates after a step: the ground
        rules on the state's bytes (Python rule functions: called on the FastWorld), and the
        plain naive fixpoint of :func:`sinergy.model.axioms.close` on any world."""
        domain = self.domain
        layers = strata(domain)
        ground = self.axioms

        def plain(world: Any) -> None:
            close(domain, world, layers)

        if ground is None:
            return plain, plain

        def fast(world: Any) -> None:
            ground.close(world.facts)

        return fast, plain

    @functools.cached_property
    def static_init(self) -> tuple[Fact, ...]:
        """The problem's facts of static predicates (computed once, shared by derived tasks)."""
        return tuple(f for f in self.problem.init if self.domain.predicates[f.predicate].static)

    @functools.cached_property
    def static_index(self) -> StaticIndex:
        """The static facts indexed by all arguments but one (computed once, shared by derived tasks)."""
        return StaticIndex(self)

    def derive(self, state: bytes | bytearray, goal: Formula, name: str | None = None) -> Task:
        """This task from another state and towards another goal (a refined goal of a
        hierarchical domain): the objects, static facts and compiled operator bodies are
        shared, nothing is compiled again. ``state`` is a state of this task (``world.facts``);
        ``goal`` a formula over its objects (checked like a problem's goal)."""
        names = self.names
        changing = tuple(Fact(p.name, tuple(names[a] for a in args)) for p, args in self.state_facts(state))
        init = self.static_init + changing
        problem = dataclasses.replace(self.problem, name=name or self.problem.name, goal=goal, init=init)
        check_problem(self.domain, dataclasses.replace(problem, init=()), warn=False)  # the goal
        task = copy.copy(self)
        task.problem = problem
        task.init = bytes(state)
        task.goal = task._compile_goal(goal)
        return task

    def state_facts(self, state: bytes | bytearray) -> list[tuple[Predicate, tuple[int, ...]]]:
        """The changeable facts that hold in ``state``, as (predicate, object ids)."""
        out = []
        for lay in self.layouts:
            if lay.predicate.static:
                continue
            start = lay.offset
            k = state.find(1, start, start + lay.size)
            while k >= 0:
                out.append((lay.predicate, self.fact_args(lay.predicate, k)))
                k = state.find(1, k + 1, start + lay.size)
        return out

    def body(self, op: Operator) -> Callable[..., bool]:
        """The body of ``op`` to run on this task's :class:`FastWorld` (compiled for PDDL),
        with the task's active processes after an applied step."""
        if op.index < len(self.operators) and self.operators[op.index] is op:
            return self.bodies[op.index]
        return op.body

    def plain_body(self, op: Operator) -> Callable[..., bool]:
        """The plain body of ``op`` (runs on any :class:`World`), with the plain bodies of the
        task's active processes after an applied step."""
        if op.index < len(self.operators) and self.operators[op.index] is op:
            return self.plain_bodies[op.index]
        return op.body

    # -- objects ----------------------------------------------------------------------
    def _number_objects(self) -> None:
        children: dict[str, list[str]] = {t: [] for t in self.domain.types}
        for t in self.domain.types.values():
            if t.parent is not None:
                children[t.parent].append(t.name)
        own: dict[str, list[str]] = {t: [] for t in self.domain.types}
        for name, type_name in (*self.domain.constants.items(), *self.problem.objects):
            own[type_name].append(name)

        # depth first, a type's own objects before its subtypes' (each type's objects contiguous),
        # with a stack of its own: a chain of 990 types would pass Python's recursion limit
        todo: list[tuple[str, int]] = [(ROOT_TYPE, -1)]  # (type, lo): lo -1 on the way in
        while todo:
            type_name, lo = todo.pop()
            if lo >= 0:  # on the way out: its subtypes are numbered
                self.type_range[type_name] = (lo, len(self.names))
                continue
            todo.append((type_name, len(self.names)))
            for name in own[type_name]:
                self.names.append(name)
                self.object_type.append(type_name)
            todo.extend((child, -1) for child in reversed(children[type_name]))

    def objects(self, concept: type[Object] | str) -> range:
        """The ids of a concept's instances."""
        lo, hi = self.type_range[self.domain.type_name(concept)]
        return range(lo, hi)

    def count(self, type_name: str) -> int:
        lo, hi = self.type_range[type_name]
        return hi - lo

    # -- facts ------------------------------------------------------------------------
    def _lay_out_facts(self) -> None:
        dynamic_next = 0
        static_next = 0
        for p in self.domain.predicates.values():
            ranges = tuple((self.type_range[t][0], self.count(t)) for t in p.params)
            strides = [1] * len(ranges)
            for i in range(len(ranges) - 2, -1, -1):
                strides[i] = strides[i + 1] * ranges[i + 1][1]
            size = 1
            for _, n in ranges:
                size *= n
            offset = static_next if p.static else dynamic_next
            base = offset - sum(lo * s for (lo, _), s in zip(ranges, strides))
            self.layouts.append(
                Layout(p, base, tuple(strides), offset, size, ranges, _fid_function(base, strides, p.name))
            )
            if p.static:
                static_next += size
            else:
                dynamic_next += size
        if dynamic_next > MAX_STATE_BYTES:
            big = max((lay for lay in self.layouts if not lay.predicate.static), key=lambda lay: lay.size)
            raise InputError(
                f"the state would need {dynamic_next} facts ({big.predicate.name} alone {big.size}); "
                "declare predicates that operators never change as static"
            )
        self.n_facts = dynamic_next

    def layout(self, predicate: Predicate) -> Layout:
        """Where ``predicate``'s facts live in the state (dynamic) or the static table: fact
        ``(p a1 … ak)`` has id ``base + Σ ai·strides[i]``, so the facts of a fixed ``a1 … ak-1``
        are the contiguous ids from ``fid(a1, …, ak-1, lo)`` (``lo`` the last type's first id)."""
        return self.layouts[predicate.index]

    def fact_id(self, predicate: Predicate, args: Sequence[int]) -> int:
        lay = self.layouts[predicate.index]
        return lay.base + sum(a * s for a, s in zip(args, lay.strides))

    def fact_args(self, predicate: Predicate, fid: int) -> tuple[int, ...]:
        lay = self.layouts[predicate.index]
        rest = fid - lay.offset
        args = []
        for (lo, _), s in zip(lay.ranges, lay.strides):
            q, rest = divmod(rest, s)
            args.append(lo + q)
        return tuple(args)

    # -- goals ------------------------------------------------------------------------
    def _compile_goal(self, formula: Formula) -> GoalSet:
        return _GoalCompiler(self, [MAX_GOAL_BINDINGS]).compile(nnf(formula), {})

    def bindings(self, variables: Variables) -> list[dict[str, int]]:
        """Every binding of ``variables`` to objects of their types."""
        result: list[dict[str, int]] = [{}]
        for var, type_name in variables:
            result = [{**b, var: o} for b in result for o in self.objects(type_name)]
        return result

    def world(self) -> FastWorld:
        """A fresh world over this task, in the initial state."""
        return FastWorld(self)


def _check_costs(task: Task) -> None:
    """Refuse a PDDL action whose cost can be negative with this problem's function values
    (a negative cost makes longer plans cheaper): each cost term is bounded from the smallest
    and largest value each function takes."""
    ranges = {name: (min(v.values()), max(v.values())) for name, v in task.numbers.items() if v}

    def bounds(x: Any) -> tuple[float, float] | None:  # None: never defined (the action never applies)
        if isinstance(x, int | float):
            return float(x), float(x)
        if len(x) == 2:
            return ranges.get(x[0])
        a, b = bounds(x[1]), bounds(x[2])
        if a is None or b is None:
            return None
        if x[0] == "+":
            return a[0] + b[0], a[1] + b[1]
        if x[0] == "-":
            return a[0] - b[1], a[1] - b[0]
        if x[0] == "*":
            products = [p for p in (a[0] * b[0], a[0] * b[1], a[1] * b[0], a[1] * b[1]) if not math.isnan(p)]
            return (min(products), max(products)) if products else (-math.inf, math.inf)
        # a quotient has the sign of its operands (a zero divisor makes the action inapplicable)
        if (a[0] >= 0 and b[0] >= 0) or (a[1] <= 0 and b[1] <= 0):
            return 0.0, math.inf
        return -math.inf, math.inf

    def costs(items: Sequence[Effect]) -> Iterator[Cost]:
        for e in items:
            if isinstance(e, Cost):
                yield e
            elif isinstance(e, When | EffectForAll):
                yield from costs(e.effects)

    for op in task.operators:
        if not isinstance(op.body, Interpreted):
            continue
        schema = op.body.schema
        for cost in costs(schema.effects):
            found = bounds(cost.amount)
            if found is not None and found[0] < 0:
                where = f" with the function values of {task.problem.source or task.problem.name}"
                raise InputError(
                    f"action {schema.name}: its cost can be negative (as low as {found[0]:g}"
                    f"{where if _has_terms(cost.amount) else ''}); action costs must be at least 0",
                    file=task.domain.source,
                    line=cost.line,
                )


def _has_terms(x: Any) -> bool:
    """Whether a cost expression has a function term."""
    if isinstance(x, int | float):
        return False
    return len(x) == 2 or _has_terms(x[1]) or _has_terms(x[2])


def with_processes(body: Callable[..., bool], processes: Sequence[Callable[[Any], None]]) -> Callable[..., bool]:
    """``body`` followed, when it returns ``True`` (applied), by ``processes`` in order; its
    return value is passed on untouched (so the simulator still sees a non-bool or a ``False``
    that changed the world). Without processes, ``body`` itself."""
    if not processes:
        return body
    if len(processes) == 1:
        (only,) = processes

        def then_one(world: Any, *args: Any) -> Any:
            r = body(world, *args)
            if r is True:
                only(world)
            return r

        return then_one
    runs = tuple(processes)

    def then_all(world: Any, *args: Any) -> Any:
        r = body(world, *args)
        if r is True:
            for run in runs:
                run(world)
        return r

    return then_all


def compile_task(domain: Domain, problem: Problem, *, check: bool = True, infer_types: bool = True) -> Task:
    """Check ``problem`` against ``domain`` and compile both into a :class:`Task`.

    ``infer_types``: PDDL actions get the sharper parameter types that static unary
    preconditions imply (:func:`sinergy.compile.types.refine_types`); ``task.domain`` is then the
    refined copy."""
    domain.validate()
    if check:
        check_problem(domain, problem)
    if infer_types:
        domain, problem = refine_types(domain, problem)
    return Task(domain, problem)


class _GoalCompiler(Visitor[None, dict[str, int]]):
    """A goal in negation normal form, compiled into one :class:`GoalSet`: conjunctions and
    universal quantifiers are flattened into groups of fact ids, disjunctions and existentials
    become choices (each alternative a :class:`GoalSet` of its own)."""

    def __init__(self, task: Task, budget: list[int]) -> None:
        self.task = task
        self.budget = budget  # bindings left (shared by the alternatives' compilers)
        self.goal = GoalSet([], [], [])
        self.by_predicate: dict[int, tuple[Predicate, list[tuple[int, ...]], list[int]]] = {}

    def compile(self, formula: Formula, env: dict[str, int]) -> GoalSet:
        self.visit(formula, env)
        self.goal.groups = [self.by_predicate[k] for k in sorted(self.by_predicate)]
        return self.goal

    def _ids(self, args: tuple[str, ...], env: dict[str, int]) -> tuple[int, ...]:
        return tuple(env[a] if a.startswith("?") else self.task.object_id[a] for a in args)

    def atom(self, f: Atom, env: dict[str, int]) -> None:
        self._literal(f, env, True)

    def negation(self, f: Not, env: dict[str, int]) -> None:
        assert isinstance(f.body, Atom), "goals are compiled in negation normal form"
        self._literal(f.body, env, False)

    def _literal(self, a: Atom, env: dict[str, int], positive: bool) -> None:
        task, goal = self.task, self.goal
        ids = self._ids(a.args, env)
        if a.predicate == "=":
            goal.constant_false += (ids[0] != ids[1]) if positive else (ids[0] == ids[1])
            return
        p = task.domain.predicates[a.predicate]
        fid = task.fact_id(p, ids)
        if p.static:
            goal.constant_false += (fid not in task.static_facts) if positive else (fid in task.static_facts)
        elif positive:
            entry = self.by_predicate.setdefault(p.index, (p, [], []))
            entry[1].append(ids)
            entry[2].append(fid)
        else:
            goal.negative.append((p, fid))

    def conjunction(self, f: And, env: dict[str, int]) -> None:
        for part in f.parts:
            self.visit(part, env)

    def _bindings(self, f: Exists | ForAll) -> list[dict[str, int]] | None:
        """The bindings of the variables ``f``'s body mentions (None: another one has no
        object, so there is no binding at all); counted against :data:`MAX_GOAL_BINDINGS`."""
        used, unused = relevant_variables(f)
        if any(self.task.count(t) == 0 for _, t in unused):
            return None
        size = 1
        for _, t in used:
            size *= self.task.count(t)
        self.budget[0] -= size
        if self.budget[0] < 0:
            raise InputError(
                f"the goal's quantifiers expand to more than {MAX_GOAL_BINDINGS:,} bindings (goals are"
                " compiled ground)",
                file=self.task.problem.source,
                line=f.line,
            )
        return self.task.bindings(used)

    def forall(self, f: ForAll, env: dict[str, int]) -> None:
        for binding in self._bindings(f) or ():
            self.visit(f.body, {**env, **binding})

    def disjunction(self, f: Or, env: dict[str, int]) -> None:
        self.goal.choices.append([_GoalCompiler(self.task, self.budget).compile(part, env) for part in f.parts])

    def exists(self, f: Exists, env: dict[str, int]) -> None:
        self.goal.choices.append(
            [_GoalCompiler(self.task, self.budget).compile(f.body, {**env, **b}) for b in self._bindings(f) or ()]
        )
