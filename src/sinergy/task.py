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
import operator as _operator
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from .errors import DomainError, InputError
from .goals import And, Atom, Exists, ForAll, Formula, Not, Or
from .language import ROOT_TYPE, Domain, Object, Operator, Predicate, Process, World
from .problem import Fact, Problem, check_problem

__all__ = ["Task", "FastWorld", "GoalSet", "compile_task", "nnf", "with_processes", "MAX_STATE_BYTES"]

MAX_STATE_BYTES = 1 << 28
"""A task whose changeable facts need more bytes than this is refused at compile time."""


def _fid_function(base: int, strides: Sequence[int]) -> Callable[..., int]:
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

    def size(self) -> int:
        return sum(len(g[1]) for g in self.groups) + len(self.negative) + len(self.choices) + self.constant_false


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
        for fact in problem.init:
            p = domain.predicates[fact.predicate]
            ids = tuple(self.object_id[a] for a in fact.args)
            fid = self.fact_id(p, ids)
            if p.static:
                static.add(fid)
                if ids:
                    static_args.add((p.index, ids))
            else:
                init[fid] = 1
        self.init = bytes(init)
        self.static_facts = frozenset(static)
        # (predicate, all arguments but the last) -> the last arguments, in id order
        self.static_values: dict[tuple[int, tuple[int, ...]], list[int]] = {}
        for index, ids in sorted(static_args):
            self.static_values.setdefault((index, ids[:-1]), []).append(ids[-1])
        self.goal = self._compile_goal(problem.goal)
        self.operators = list(domain.operators.values())
        # static numeric function values, by function: argument ids -> value
        self.numbers: dict[str, dict[tuple[int, ...], float]] = {name: {} for name in domain.functions}
        for name, args, value in problem.numbers:
            if name in self.numbers:
                self.numbers[name][tuple(self.object_id[a] for a in args)] = value
        self.has_costs = domain.costs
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
        self.bodies: list[Callable[..., bool]] = [
            with_processes(op.compile(self) if op.compile else op.body, fast_runs) for op in self.operators
        ]
        # the plain bodies (for validation, the reference simulator and plain simulation)
        self.plain_bodies: list[Callable[..., bool]] = [with_processes(op.body, plain_runs) for op in self.operators]

    @functools.cached_property
    def static_init(self) -> tuple[Fact, ...]:
        """The problem's facts of static predicates (computed once, shared by derived tasks)."""
        return tuple(f for f in self.problem.init if self.domain.predicates[f.predicate].static)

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

        def visit(type_name: str) -> None:
            lo = len(self.names)
            for name in own[type_name]:
                self.names.append(name)
                self.object_type.append(type_name)
            for child in children[type_name]:
                visit(child)
            self.type_range[type_name] = (lo, len(self.names))

        visit(ROOT_TYPE)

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
            self.layouts.append(Layout(p, base, tuple(strides), offset, size, ranges, _fid_function(base, strides)))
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

    def fact_text(self, predicate: Predicate, args: Sequence[int]) -> str:
        return "(" + " ".join((predicate.name, *(self.names[a] for a in args))) + ")"

    # -- goals ------------------------------------------------------------------------
    def _compile_goal(self, formula: Formula) -> GoalSet:
        return self._conjunction(nnf(formula, True), {})

    def _conjunction(self, formula: Formula, env: dict[str, int]) -> GoalSet:
        goal = GoalSet([], [], [])
        by_predicate: dict[int, tuple[Predicate, list[tuple[int, ...]], list[int]]] = {}

        def add(f: Formula, env: dict[str, int]) -> None:
            match f:
                case And(parts):
                    for part in parts:
                        add(part, env)
                case ForAll(variables, body):
                    for binding in self._bindings(variables):
                        add(body, {**env, **binding})
                case Atom("=", args):
                    x, y = (env[a] if a.startswith("?") else self.object_id[a] for a in args)
                    goal.constant_false += x != y
                case Not(Atom("=", args)):
                    x, y = (env[a] if a.startswith("?") else self.object_id[a] for a in args)
                    goal.constant_false += x == y
                case Atom(predicate, args):
                    p = self.domain.predicates[predicate]
                    ids = tuple(env[a] if a.startswith("?") else self.object_id[a] for a in args)
                    fid = self.fact_id(p, ids)
                    if p.static:
                        goal.constant_false += fid not in self.static_facts
                        return
                    entry = by_predicate.setdefault(p.index, (p, [], []))
                    entry[1].append(ids)
                    entry[2].append(fid)
                case Not(Atom(predicate, args)):
                    p = self.domain.predicates[predicate]
                    ids = tuple(env[a] if a.startswith("?") else self.object_id[a] for a in args)
                    fid = self.fact_id(p, ids)
                    if p.static:
                        goal.constant_false += fid in self.static_facts
                        return
                    goal.negative.append((p, fid))
                case Or(parts):
                    goal.choices.append([self._conjunction(part, env) for part in parts])
                case Exists(variables, body):
                    goal.choices.append(
                        [self._conjunction(body, {**env, **binding}) for binding in self._bindings(variables)]
                    )
                case _:  # pragma: no cover - _nnf leaves no other shape
                    raise AssertionError(f"unexpected goal formula {f!r}")

        add(formula, env)
        goal.groups = [by_predicate[k] for k in sorted(by_predicate)]
        return goal

    def _bindings(self, variables: tuple[tuple[str, str], ...]) -> list[dict[str, int]]:
        result: list[dict[str, int]] = [{}]
        for var, type_name in variables:
            result = [{**b, var: o} for b in result for o in self.objects(type_name)]
        return result

    def world(self) -> FastWorld:
        """A fresh world over this task, in the initial state."""
        return FastWorld(self)


def nnf(formula: Formula, positive: bool) -> Formula:
    """Negation normal form: negations only directly on atoms."""
    match formula:
        case Atom():
            return formula if positive else Not(formula, formula.line)
        case Not(body):
            return nnf(body, not positive)
        case And(parts, line):
            inner = tuple(nnf(p, positive) for p in parts)
            return And(inner, line) if positive else Or(inner, line)
        case Or(parts, line):
            inner = tuple(nnf(p, positive) for p in parts)
            return Or(inner, line) if positive else And(inner, line)
        case Exists(variables, body, line):
            return Exists(variables, nnf(body, True), line) if positive else ForAll(variables, nnf(body, False), line)
        case ForAll(variables, body, line):
            return ForAll(variables, nnf(body, True), line) if positive else Exists(variables, nnf(body, False), line)
    raise AssertionError(f"unexpected goal formula {formula!r}")  # pragma: no cover


class FastWorld(World):
    """The integer-coded world: one ``bytearray`` of changeable facts, reused across runs.

    ``changes`` counts the facts written since the last :meth:`reset`; the simulator uses it
    to catch an operator that changed the world and then reported its preconditions failed.
    """

    __slots__ = (
        "facts",
        "changes",
        "task",
        "_fid",
        "_static",
        "_lo_last",
        "_n_last",
        "_first",
        "_static_values",
        "_objects",
        "cost",
    )

    def __init__(self, task: Task) -> None:
        self.task = task
        self.facts = bytearray(task.init)
        self.changes = 0
        self._fid = [lay.fid for lay in task.layouts]
        self._static = [lay.predicate.static for lay in task.layouts]
        self._lo_last = [lay.ranges[-1][0] if lay.ranges else 0 for lay in task.layouts]
        self._n_last = [lay.ranges[-1][1] if lay.ranges else 0 for lay in task.layouts]
        self._first = [
            (lay.ranges[0][0], lay.ranges[0][1], lay.strides[0]) if lay.ranges else (0, 0, 0) for lay in task.layouts
        ]
        self._static_values = task.static_values
        self._objects: dict[type[Object] | str, range] = {}
        self.cost = 0.0

    def reset(self, state: bytes | bytearray | None = None, cost: float = 0.0) -> None:
        """Back to the initial state (or to ``state``, after a plan costing ``cost``)."""
        self.facts[:] = self.task.init if state is None else state
        self.changes = 0
        self.cost = cost

    def is_fact(self, predicate: Predicate, *args: int) -> bool:
        i = predicate.index
        if self._static[i]:
            return self._fid[i](*args) in self.task.static_facts
        return self.facts[self._fid[i](*args)] == 1

    def add_fact(self, predicate: Predicate, *args: int) -> None:
        i = predicate.index
        if self._static[i]:
            raise DomainError(f"predicate {predicate.name} is static and cannot be changed")
        self.facts[self._fid[i](*args)] = 1
        self.changes += 1

    def delete_fact(self, predicate: Predicate, *args: int) -> None:
        i = predicate.index
        if self._static[i]:
            raise DomainError(f"predicate {predicate.name} is static and cannot be changed")
        self.facts[self._fid[i](*args)] = 0
        self.changes += 1

    def value(self, predicate: Predicate, *args: int) -> int | None:
        i = predicate.index
        if self._static[i]:
            found = self._static_values.get((i, args))
            return found[0] if found else None
        lo = self._lo_last[i]
        start = self._fid[i](*args, lo)
        j = self.facts.find(1, start, start + self._n_last[i])
        return None if j < 0 else j - start + lo

    def values(self, predicate: Predicate, *args: int) -> list[int]:
        i = predicate.index
        if self._static[i]:
            return list(self._static_values.get((i, args), ()))
        lo = self._lo_last[i]
        start = self._fid[i](*args, lo)
        row = self.facts[start : start + self._n_last[i]]
        return [lo + k for k, b in enumerate(row) if b]

    def subjects(self, predicate: Predicate, *rest: int) -> list[int]:
        i = predicate.index
        lo, n, stride = self._first[i]
        if self._static[i]:
            fid = self._fid[i]
            facts = self.task.static_facts
            return [x for x in range(lo, lo + n) if fid(x, *rest) in facts]
        start = self._fid[i](lo, *rest)
        state = self.facts
        if n <= 8:  # few candidates (the robots of a grid): look at each
            return [lo + k for k in range(n) if state[start + k * stride]]
        column = state[start : start + n * stride : stride]
        out = []
        k = column.find(1)
        while k >= 0:
            out.append(lo + k)
            k = column.find(1, k + 1)
        return out

    def objects(self, concept: type[Object] | str) -> range:
        found = self._objects.get(concept)
        if found is None:
            found = self._objects[concept] = self.task.objects(concept)
        return found

    def name(self, obj: int) -> str:
        return self.task.names[obj]

    def object_named(self, name: str) -> int:
        return self.task.object_id[name]

    def number(self, function: str, *args: int) -> float | None:
        return self.task.numbers.get(function, {}).get(args)

    def add_cost(self, amount: float) -> None:
        self.cost += amount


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


def goal_counter(fids: Sequence[int]) -> Callable[[bytearray], int]:
    """A function counting how many of ``fids`` are not set in a state (C-speed)."""
    if not fids:
        return lambda facts: 0
    if len(fids) == 1:
        f0 = fids[0]
        return lambda facts: 1 - facts[f0]
    getter: Any = _operator.itemgetter(*fids)
    n = len(fids)
    return lambda facts: n - sum(getter(facts))


def compile_task(domain: Domain, problem: Problem, *, check: bool = True, infer_types: bool = True) -> Task:
    """Check ``problem`` against ``domain`` and compile both into a :class:`Task`.

    ``infer_types``: PDDL actions get the sharper parameter types that static unary
    preconditions imply (:func:`sinergy.schemas.refine_types`); ``task.domain`` is then the
    refined copy."""
    domain.validate()
    if check:
        check_problem(domain, problem)
    if infer_types:
        from .schemas import refine_types

        domain, problem = refine_types(domain, problem)
    return Task(domain, problem)
