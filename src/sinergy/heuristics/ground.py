"""The ground delete relaxation of a PDDL task, and h_add, h_max and h_FF on it.

``--fitness goals`` counts unsatisfied goal atoms and needs nothing but the lifted task.
``--fitness hadd``, ``hff`` and ``hmax`` estimate how far the final state of a program is from
the goal by the classical relaxed-plan heuristics (Bonet & Geffner's h_add and h_max, Hoffmann &
Nebel's h_FF). They need the *relaxed* task ground, so it is built once, and kept small:

* only bindings that satisfy the schema's static preconditions are enumerated (parameter by
  parameter, each static atom tested as soon as its variables are bound, and a parameter that a
  static atom holds read from the task's index of static facts); a STRIPS schema's by a function
  written for it (:class:`_Flat`: nested loops on object ids, each fact id an expression), the
  others binding by binding (:meth:`RelaxedTask._bind`, the reference the tests compare it to);
* only actions reachable from the initial state under the delete relaxation are kept;
* only actions relevant to the goal (backwards from the goal atoms) are kept;
* preconditions are relaxed to the positive atoms they need, static atoms decided exactly and
  quantifiers expanded (negated dynamic atoms are assumed satisfiable, except those of negative
  goals and derived predicates: not- facts, :class:`_Negations`); a disjunction or an
  existential is relaxed exactly, each of its ways a unit of its own (:class:`_Relax`, up to
  :data:`MAX_ALTERNATIVES` ways), so that a goal the relaxation cannot reach is h = ∞: a dead
  end; each conditional effect is a unit of its own with its condition's needs added to the
  action's.

The relaxed task is handed once, as flat int arrays (:class:`_Tables`), to the compiled core
(:mod:`sinergy.heuristics._relaxed`, C, built by ``pip install``) or, where it was not built,
to :class:`Reference`, the pure-Python implementation it is tested against: the same values,
supporters, helpful facts and relaxed plans. The GP search itself still runs lifted; the
relaxed task is only the heuristic's. It is refused (with the number reached) past
:data:`MAX_UNITS` units (:data:`MAX_MEMORY` while it is built) — ``auto`` then turns to a lifted
relaxation where there is one, else to the goals' own fitness. Costs are unit costs: the heuristics
estimate plan length.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import gc
import heapq
import itertools
import math
import sys
import warnings
from array import array
from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import Any

from ..compile.interpret import Interpreted
from ..compile.task import GoalSet, Task
from ..errors import InputError, SinergyWarning
from ..model.axioms import polarities
from ..model.formulas import (
    And,
    Atom,
    Exists,
    ForAll,
    Formula,
    Not,
    Or,
    Variables,
    Visitor,
    conjuncts,
    nnf,
    relevant_variables,
)
from ..model.schema import EQUALITY, EffectForAll, Literal, Schema, When, members

__all__ = [
    "ADD",
    "FF",
    "MAX",
    "MAX_ALTERNATIVES",
    "MAX_MEMORY",
    "MAX_UNITS",
    "RULE",
    "Reference",
    "RelaxedTask",
    "compiled_core",
]

MAX_MEMORY = 512 * 2**20
"""The most memory (bytes) the ground relaxed task may take while it is built: a memory figure,
not a unit count, as units differ in size; past it, ``auto`` turns to a lifted relaxation (or the
goals' own fitness) instead."""

BYTES_PER_UNIT = 900
"""A unit's memory at the build's peak, measured with tracemalloc (rnp-8: 78,666 units, 893 bytes
each; grid prob02: 4,500 units, 660 bytes each; 1,220 and 1,140 when the units stayed Python
tuples after the build); once built, some 300 bytes a unit stay, 65-76 of them the compiled
core's."""

MAX_UNITS = MAX_MEMORY // BYTES_PER_UNIT
"""The most relaxed action units (ground actions and conditional effects) h_add / h_FF build:
:data:`MAX_MEMORY` at :data:`BYTES_PER_UNIT` (596,523; 300,000 before the compiled core)."""

MAX_BINDINGS = 3_000_000
"""The most statically consistent bindings enumerated while grounding the relaxation."""

MAX_ALTERNATIVES = 64
"""The most ways (disjunctive normal form) a precondition is relaxed into; past it, a formula needs
what all its ways need (the relaxation before disjunctions were exact)."""

_INF = float("inf")

RULE = -1
"""The action index of a derived predicate's rule's unit: a unit of cost 0 that is no action."""

Alternatives = tuple[frozenset[int], ...]
"""The ways a formula can hold under the delete relaxation, each the dynamic atoms it needs."""

_Layout = tuple[int, tuple[tuple[int, str | None, int, int, int], ...]]
"""An atom's fact id as ``base + Σ object · stride`` (:meth:`RelaxedTask._layout`)."""

_ALWAYS: Alternatives = (frozenset(),)
_NEVER: Alternatives = ()

_core: list[Callable[..., Any] | None] = []  # the compiled core's class once looked for (None: not built)


def _compiled_build() -> Callable[..., Any] | None:
    """The compiled core's ``build`` (the pruning and layout of :meth:`RelaxedTask._prune` and
    :meth:`RelaxedTask._index`), or None where the core is not built."""
    core = compiled_core()
    return None if core is None else getattr(sys.modules[core.__module__], "build", None)


def compiled_core() -> Callable[..., Any] | None:
    """The compiled core's class (:mod:`sinergy.heuristics._relaxed`), or None when the
    extension was not built (an install without a C compiler), which is said once, with a
    :class:`~sinergy.errors.SinergyWarning`: the heuristics then run in Python, some 10-50 times
    slower."""
    if not _core:
        try:
            from ._relaxed import Core
        except ImportError:
            warnings.warn(
                "sinergy's compiled heuristics (sinergy.heuristics._relaxed) are not built: h_add / h_FF"
                " run in pure Python, much slower (reinstall with a C compiler: pip install .)",
                SinergyWarning,
                stacklevel=3,
            )
            _core.append(None)
        else:
            _core.append(Core)
    return _core[0]


_SHARED = "_shared_relaxation"
"""The task's attribute :meth:`RelaxedTask.shared` keeps its relaxations (or refusals) in."""


class _TooLarge(Exception):
    pass


@contextlib.contextmanager
def _no_collection() -> Iterator[None]:
    """Python's cycle collector paused: the build allocates a few tuples per action (rnp-5:
    some 400,000) and makes no cycles to speak of, yet each allocation threshold crossed had the
    collector walk the whole heap of a large task (a fifth of rnp-5's build)."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


class RelaxedTask:
    """The delete relaxation of a task, ground on the reachable, relevant part.

    ``units``: (action index, precondition fact ids, added fact ids); an action has a unit for
    each way its precondition holds and each conditional effect, a derived predicate's rule a
    unit of action :data:`RULE` (-1). ``actions``: the ground
    actions' text (for inspection and tests). ``core``: what computes the heuristics (the
    compiled core, or :attr:`reference` when it is not built or ``compiled`` is False).
    """

    preferred_operators = True
    """:meth:`h_add` fills ``actions``: the relaxed plan's actions applicable in the state."""

    @classmethod
    def shared(cls, task: Task) -> RelaxedTask:
        """The relaxation of ``task`` with the defaults, built once per task (or its refusal,
        raised again).

        Every island of a portfolio and every simulator of a run evaluate the same task, and each
        built its own: on rnp-5 the grounding (then 2.3 s) was done twice before the first step, and a
        refused one enumerated its bindings up to the cap each time. Evaluating with a relaxation
        changes nothing in it, so sharing one changes no value; islands in other processes
        inherit it forked, or build their own."""
        # kept on the task, so that it goes with it (it refers to the task), by the limits and
        # core it was built with (tests change them)
        held: dict[tuple[Any, ...], RelaxedTask | InputError] = vars(task).setdefault(_SHARED, {})
        key = (MAX_BINDINGS, MAX_ALTERNATIVES, MAX_MEMORY, BYTES_PER_UNIT, compiled_core())
        found = held.get(key)
        if found is None:
            try:
                found = cls(task)
            except InputError as error:
                found = error
            held[key] = found
        if isinstance(found, InputError):
            raise found
        return found

    def __init__(
        self,
        task: Task,
        *,
        max_units: int | None = None,
        max_memory: int = MAX_MEMORY,
        compiled: bool = True,
        fast: bool = True,
    ) -> None:
        self.task = task
        self._compiled = compiled  # False: always the Python reference (benchmarks, tests)
        self._fast = fast  # False: every schema ground binding by binding (the reference of _Flat)
        self.domain = task.domain
        self.actions: list[str] = []
        # the units as grounded, until they are laid out in flat arrays (_index)
        self._units: list[tuple[int, tuple[int, ...], tuple[int, ...]]] = []
        self._bindings = 0
        self._layouts: dict[Atom, _Layout] = {}
        max_units = max_units if max_units is not None else max_memory // BYTES_PER_UNIT
        self._max_units = max_units
        self._relaxer = _Relax(self)
        self._neg = _Negations(task)
        # the not- facts of the negative goals, first (their ids do not depend on the actions)
        self._negated_goals = {fid: self._neg.id(fid) for fid in _negative_goal_facts(task.goal)}
        with _no_collection():
            self._build(task, max_units)

    def _build(self, task: Task, max_units: int) -> None:
        """Ground, prune and lay out the relaxation (or refuse it past ``max_units``)."""
        try:
            for op in task.operators:
                body = op.body
                if not isinstance(body, Interpreted):
                    raise InputError(
                        f"--fitness hadd/hff needs a PDDL domain (operator {op.name} of {self.domain.name}"
                        " is Python code)"
                    )
                self._ground(body.schema)
            self._derived(task)
        except _TooLarge:
            raise InputError(
                f"--fitness hadd/hff: the relaxed task of {task.problem.name} passes {max_units:,} units"
                f" ({max_units * BYTES_PER_UNIT / 2**20:,.0f} MB)"
                f" ({self._bindings:,} bindings enumerated); use --fitness goals"
            ) from None
        build = _compiled_build() if self._compiled else None
        if build is None:  # the reference: in Python
            self._prune(task)
            self._index()
            return
        n_facts = len(task.init) + len(self._neg.facts)
        goals = [*_goal_facts(task.goal), *self._negated_goals.values()]
        tables = _Tables(n_facts, len(self.actions), empty=True)
        parts = build(self._units, n_facts, self._neg.extend(task.init), goals)
        for name, data in zip(_Tables.LAID_OUT, parts, strict=True):
            getattr(tables, name).frombytes(data)
        self._units = []
        self._set_tables(tables)

    # -- grounding ------------------------------------------------------------------------
    def _derived(self, task: Task) -> None:
        """The derived predicates' ground rules (:meth:`sinergy.compile.axioms.GroundAxioms.rules`),
        each a unit of action :data:`RULE` (no action): it costs 0, as in Fast Downward, so h_add
        and h_max count only actions, a relaxed plan follows a rule's body but never counts the
        rule, and a fact a rule reaches is never helpful by itself (FD's and LAMA's preferred
        operators are actions only). A negative literal needs its atom's not- fact
        (:class:`_Negations`); then the negated rules of the derived facts whose not- facts
        are needed (:meth:`_negated_rules`)."""
        ground = getattr(task, "axioms", None)
        if ground is None:
            return
        neg = self._neg
        rules: dict[int, list[tuple[tuple[tuple[int, bool], ...], bool]]] = {}
        for head, lits, cyclic in ground.rules():
            self._unit(RULE, tuple(f if positive else neg.id(f) for f, positive in lits), (head,))
            rules.setdefault(head, []).append((lits, cyclic))
        self._negated_rules(task, rules)

    def _negated_rules(self, task: Task, rules: dict[int, list[tuple[tuple[tuple[int, bool], ...], bool]]]) -> None:
        """The rules of the not- facts of derived (and auxiliary) facts, as FD's translator negates
        axioms: ``not-f`` holds where every rule of ``f`` fails, a rule failing where one of its
        literals does (``not-f <- fail_1 & ... & fail_k``, ``fail_i <- not-l`` for each literal
        ``l`` of rule ``i``: its atom's not- fact, or a negative literal's atom). A cyclic rule
        (one that reads ``f`` back through the stratum's recursion) is assumed to fail — the
        least fixpoint may leave ``f`` false though its body would hold on the facts derived —
        as FD assumes a negated derived atom of a cycle reachable; a derived fact without rules
        gets a not- fact at no cost, one with a rule of empty body none (it always holds).
        Over-approximations, so a not- fact the relaxation cannot reach is false in every state
        reachable. Needed facts' rules are negated as needed: one fact's may need others'."""
        neg = self._neg
        derived = [
            (lay.offset, lay.offset + lay.size) for lay in task.layouts if getattr(lay.predicate, "derived", False)
        ]
        ground = getattr(task, "axioms", None)
        first_aux = ground.first_aux if ground is not None else len(task.init)
        k = 0
        while k < len(neg.facts):  # grows as the negated rules need not- facts of others
            f, k = neg.facts[k], k + 1
            if f < 0 or not (f >= first_aux or any(lo <= f < hi for lo, hi in derived)):
                continue
            bodies = [lits for lits, cyclic in rules.get(f, ()) if not cyclic]
            if any(not lits for lits in bodies):
                continue  # a rule that always holds: f never fails
            fails = []
            for lits in bodies:
                ways = [neg.id(g) if positive else g for g, positive in lits]
                if len(ways) == 1:
                    fails.append(ways[0])
                    continue
                fail = neg.fresh()
                for way in ways:
                    self._unit(RULE, (way,), (fail,))
                fails.append(fail)
            self._unit(RULE, tuple(fails), (neg.of[f],))

    def _domain_of(self, type_name: str) -> list[int]:
        out: dict[int, None] = {}
        for t in members(self.domain, type_name):
            out.update(dict.fromkeys(self.task.objects(t)))
        return list(out)

    def _id(self, arg: str, env: dict[str, int]) -> int:
        return env[arg] if arg.startswith("?") else self.task.object_id[arg]

    def _fid(self, a: Atom, env: dict[str, int]) -> int | None:
        """The fact id of a bound atom, or None when an argument is outside the predicate's type.

        Each atom is laid out once (:meth:`_layout`): grounding asks some 600,000 times on rnp-8."""
        code = self._layouts.get(a)
        if code is None:
            code = self._layouts[a] = self._layout(a)
        fid, terms = code
        for stride, var, o, lo, hi in terms:
            if var is not None:
                o = env[var]
            if not lo <= o < hi:
                return None
            fid += o * stride
        return fid

    def _layout(self, a: Atom) -> _Layout:
        """An atom's fact id as ``base + Σ object · stride``: (base, per argument (stride, its
        variable or None, its object when constant, the predicate's type range))."""
        p = self.domain.predicates[a.predicate]
        layout = self.task.layouts[p.index]
        terms = []
        for x, t, stride in zip(a.args, p.params, layout.strides):
            lo, hi = self.task.type_range[t]
            var = x if x.startswith("?") else None
            terms.append((stride, var, 0 if var else self.task.object_id[x], lo, hi))
        return layout.base, tuple(terms)

    def _static_true(self, a: Atom, env: dict[str, int]) -> bool:
        if a.predicate == EQUALITY:
            return self._id(a.args[0], env) == self._id(a.args[1], env)
        fid = self._fid(a, env)
        return fid is not None and fid in self.task.static_facts

    def _is_static(self, a: Atom) -> bool:
        return a.predicate == EQUALITY or self.domain.predicates[a.predicate].static

    def _ground(self, schema: Schema) -> None:
        precondition = nnf(schema.precondition, True)
        negated = self._neg.predicates
        effects = _adding(schema.effects, negated)
        static = [(a, pos) for a, pos in conjuncts(precondition) if self._is_static(a)]
        # a conjunction of literals (STRIPS) needs its positive dynamic atoms, its static ones
        # being tested while binding: no relaxation to walk per binding (a third of rnp-8's build)
        literals = (
            [self._layout(a) for a, pos in conjuncts(precondition) if pos and not self._is_static(a)]
            if _literals_only(precondition)
            and not any(not pos and a.predicate in negated for a, pos in conjuncts(precondition))
            else None
        )
        # bind the parameters in an order that tests static literals early: next, the one that
        # completes the most static literals, then the one with the fewest objects
        sizes = {v: len(self._domain_of(t)) for v, t in schema.params}
        order: list[str] = []
        while len(order) < len(sizes):
            bound = set(order)

            def completes(v: str, bound: set[str] = bound) -> int:
                return sum(
                    1
                    for a, _ in static
                    if v in a.args and all(x in bound or x == v for x in a.args if x.startswith("?"))
                )

            order.append(min((v for v in sizes if v not in bound), key=lambda v: (-completes(v), sizes[v])))
        types = dict(schema.params)
        variables = order
        domains = [self._domain_of(types[v]) for v in order]
        # each static literal is tested at the first parameter position binding all its variables
        position = {v: i for i, v in enumerate(variables)}
        checks: list[list[tuple[Atom, bool]]] = [[] for _ in variables]
        always: list[tuple[Atom, bool]] = []
        for a, pos in static:
            needed = [position[x] for x in a.args if x.startswith("?") and x in position]
            (checks[max(needed)] if needed else always).append((a, pos))
        if any(self._static_true(a, {}) != pos for a, pos in always):
            return
        # a positive static atom that holds a parameter once, its other arguments bound before it,
        # produces that parameter's values from the task's static index (not every object tried)
        index = self.task.static_index
        producers: list[tuple[dict[tuple[int, ...], list[int]], list[str], set[int]] | None] = []
        for i, v in enumerate(variables):
            found = None
            for a, pos in checks[i]:
                if pos and a.predicate != EQUALITY and a.args.count(v) == 1:
                    j = a.args.index(v)
                    found = (index.get(a.predicate, j), [x for k, x in enumerate(a.args) if k != j], set(domains[i]))
                    break
            producers.append(found)
        flat = literals is not None and all(isinstance(e, Literal) for e in effects) and len(variables) <= _MAX_NESTED
        if self._fast and flat and math.prod(map(len, domains)) >= _FLAT_FROM:
            _Flat(self, schema, variables, domains, checks, producers).ground(precondition, effects)
            return
        self._bind(schema, precondition, effects, literals, variables, domains, checks, producers)

    def _bind(
        self,
        schema: Schema,
        precondition: Formula,
        effects: Sequence[Any],
        literals: list[_Layout] | None,
        variables: list[str],
        domains: list[list[int]],
        checks: list[list[tuple[Atom, bool]]],
        producers: list[tuple[dict[tuple[int, ...], list[int]], list[str], set[int]] | None],
    ) -> None:
        """Every statically consistent binding of ``variables`` (depth first, in their order),
        each an action (:meth:`_instance`): the reference :class:`_Flat` is tested against."""
        env: dict[str, int] = {}

        def values(i: int) -> Sequence[int]:
            producer = producers[i]
            if producer is None:
                return domains[i]
            table, others, allowed = producer
            key = tuple(self._id(x, env) for x in others)
            return [o for o in table.get(key, ()) if o in allowed]

        def bind(i: int) -> None:
            if i == len(variables):
                self._instance(schema, precondition, effects, env, literals)
                return
            for o in values(i):
                env[variables[i]] = o
                self._bindings += 1
                if self._bindings > MAX_BINDINGS:
                    raise _TooLarge
                if all(self._static_true(a, env) == pos for a, pos in checks[i]):
                    bind(i + 1)
            env.pop(variables[i], None)

        bind(0)

    def _instance(
        self,
        schema: Schema,
        precondition: Formula,
        effects: Sequence[Any],
        env: dict[str, int],
        literals: list[_Layout] | None,
    ) -> None:
        if literals is None:
            alternatives = self._relax(precondition, env)
            if not alternatives:
                return
        else:  # a conjunction of literals whose static ones hold (bind tested them): as _fid does
            need = []
            for fid, terms in literals:
                for stride, var, o, lo, hi in terms:
                    if var is not None:
                        o = env[var]
                    if not lo <= o < hi:
                        return
                    fid += o * stride
                need.append(fid)
            alternatives = (frozenset(need),)
        index = len(self.actions)
        names = self.task.names
        self.actions.append("(" + " ".join((schema.name, *(names[env[v]] for v, _ in schema.params))) + ")")
        adds: list[int] = []
        conditional: list[tuple[Alternatives, list[int]]] = []
        self._effects(effects, dict(env), adds, conditional)
        for pre in alternatives:  # one unit (and one per conditional effect) for each way to apply it
            for extras, own in conditional:
                for extra in extras:
                    self._unit(index, tuple(pre | extra), tuple(own))
            if adds:
                self._unit(index, tuple(pre), tuple(adds))

    def _relax(self, f: Formula, env: dict[str, int]) -> Alternatives:
        """The ways a formula (in negation normal form) can hold under the delete relaxation, each
        the positive dynamic atoms it needs, static atoms decided exactly: none when it can never
        hold (:class:`_Relax`)."""
        return self._relaxer.visit(f, env)

    def _quantified(self, variables: Variables, env: dict[str, int]) -> Iterator[dict[str, int]]:
        """Every binding of a quantifier's ``variables``, counted against :data:`MAX_BINDINGS`
        by the variables bound (a quantifier over many variables is as large as a ground action
        set)."""
        domains = [[(v, o) for o in self._domain_of(t)] for v, t in variables]
        for combo in itertools.product(*domains):
            self._bindings += max(1, len(variables))  # a binding costs as much as it binds
            if self._bindings > MAX_BINDINGS:
                raise _TooLarge
            yield {**env, **dict(combo)}

    def _unit(self, index: int, pre: tuple[int, ...], adds: tuple[int, ...]) -> None:
        self._units.append((index, tuple(sorted(set(pre))), tuple(sorted(set(adds)))))
        if len(self._units) > self._max_units:
            raise _TooLarge

    def _effects(
        self,
        items: Sequence[Any],
        env: dict[str, int],
        adds: list[int],
        conditional: list[tuple[Alternatives, list[int]]],
    ) -> None:
        """The atoms ``items`` add (into ``adds``) and their conditional effects (into
        ``conditional``: the ways their condition holds, and what they add), a nested
        conditional effect before the one holding it (the units' order breaks h_FF's ties)."""
        for e in items:
            match e:
                case Literal(a, True):
                    fid = self._fid(a, env)
                    if fid is not None:
                        adds.append(fid)
                case Literal(a, False):  # kept by _adding where a not- fact may be needed
                    fid = self._fid(a, env)
                    if fid is not None:
                        adds.append(self._neg.id(fid))
                case When(condition, inner):
                    extras = self._relax(nnf(condition, True), env)
                    if extras:
                        own: list[int] = []
                        nested: list[tuple[Alternatives, list[int]]] = []
                        self._effects(inner, env, own, nested)
                        conditional.extend((_both(extras, more), their) for more, their in nested)
                        if own:
                            conditional.append((extras, own))
                case EffectForAll(variables, inner):
                    for scope in self._quantified(variables, env):
                        self._effects(inner, scope, adds, conditional)

    # -- pruning ---------------------------------------------------------------------------------
    def _prune(self, task: Task) -> None:
        """Keep the units reachable from the initial state, then those relevant to the goal (facts
        as flags and lists, not sets and dicts: a third of rnp-5's build went here). With
        :meth:`_index`, the reference of the compiled core's ``build`` (the same tables; on rnp-8
        these two were 0.4 s, half the build)."""
        units = self._units
        reached = bytearray(self._neg.extend(task.init))
        waiting: list[list[int]] = [[] for _ in reached]
        missing = [0] * len(units)
        queue = []
        for u, (_, pre, _) in enumerate(units):
            m = 0
            for f in pre:
                if not reached[f]:
                    m += 1
                    waiting[f].append(u)
            missing[u] = m
            if not m:
                queue.append(u)
        achievers: list[list[int]] = [[] for _ in reached]
        while queue:
            u = queue.pop()
            for f in units[u][2]:
                achievers[f].append(u)
                if not reached[f]:
                    reached[f] = 1
                    for v in waiting[f]:
                        missing[v] -= 1
                        if not missing[v]:
                            queue.append(v)
        relevant = bytearray(len(reached))
        stack = [*_goal_facts(task.goal), *self._negated_goals.values()]
        for f in stack:
            relevant[f] = 1
        keep = bytearray(len(units))
        while stack:
            for u in achievers[stack.pop()]:
                if not keep[u]:
                    keep[u] = 1
                    for f in units[u][1]:
                        if not relevant[f]:
                            relevant[f] = 1
                            stack.append(f)
        self._units = [unit for unit, kept in zip(units, keep) if kept]

    def _index(self) -> None:
        """The tables the heuristics run on, as flat arrays (CSR): each unit's preconditions and
        adds, each fact's consumers; handed once to the compiled core (when built) or to the
        Python reference."""
        n_facts = len(self.task.init) + len(self._neg.facts)
        consumers: dict[int, list[int]] = {}
        for u, (_, pre, _) in enumerate(self._units):
            for f in pre:
                consumers.setdefault(f, []).append(u)
        tables = _Tables(n_facts, len(self.actions))
        for a, pre, adds in self._units:
            tables.action.append(a)
            tables.pre.extend(pre)
            tables.pre_start.append(len(tables.pre))
            tables.add.extend(adds)
            tables.add_start.append(len(tables.add))
        for f in range(n_facts):
            tables.consumer.extend(consumers.get(f, ()))
            tables.consumer_start.append(len(tables.consumer))
        tables.free.extend(u for u, (_, pre, _) in enumerate(self._units) if not pre)
        tables.consumed.extend(consumers)  # the facts some unit needs, in the order first needed
        self._units = []  # the tables hold them now (units reads them back)
        self._set_tables(tables)

    def _set_tables(self, tables: _Tables) -> None:
        self.tables = tables
        core = compiled_core() if self._compiled else None
        self.core: Reference | Any = core(*tables.arguments()) if core is not None else self.reference

    @functools.cached_property
    def reference(self) -> Reference:
        """The pure-Python implementation (built when first asked for where the core runs)."""
        return Reference(self.tables)

    @property
    def units(self) -> list[tuple[int, tuple[int, ...], tuple[int, ...]]]:
        """The units: (action index, precondition fact ids, added fact ids), read from the tables."""
        t = self.tables
        return [
            (a, tuple(t.pre[t.pre_start[u] : t.pre_start[u + 1]]), tuple(t.add[t.add_start[u] : t.add_start[u + 1]]))
            for u, a in enumerate(t.action)
        ]

    # -- the heuristics ----------------------------------------------------------------------
    def h_add(
        self,
        facts: bytearray | bytes,
        goals: Sequence[int],
        *,
        ff: bool = False,
        helpful: set[int] | None = None,
        actions: set[tuple[int, tuple[int, ...]]] | None = None,
    ) -> float:
        """h_add (or, ``ff``, the size of the h_add relaxed plan: h_FF) of ``goals`` from ``facts``;
        ``inf`` when some goal is unreachable under the relaxation.

        ``helpful`` (with ``ff``): receives the facts the relaxed plan needs that an action
        applicable in ``facts`` reaches (its first layer; Hoffmann & Nebel's helpful actions are
        the actions that add one of them), never a fact a derived predicate's rule reaches (as
        FD's and LAMA's preferred operators, which are actions only). Computed by the compiled
        core when it is built, else by :class:`Reference` (the same values, supporters and
        relaxed plans). ``actions`` (with ``ff``): receives the relaxed plan's actions applicable
        in ``facts`` under the relaxation — FD's preferred operators — as (index into the task's
        operators, object ids), :meth:`helpful_actions`."""
        if ff and actions is not None:
            plan: set[int] = set()
            h = self.h_ff(facts, goals, helpful, plan)
            if plan and h != math.inf:
                actions.update(self.helpful_actions(facts, plan))
            return h
        if not self._neg.facts:
            return self.core.evaluate(facts, goals, FF if ff else ADD, helpful, None)
        found: set[int] | None = set() if helpful is not None else None
        h = self.core.evaluate(self._neg.extend(facts), goals, FF if ff else ADD, found, None)
        if helpful is not None and found:  # a not- fact is no fact of the state: not helpful by itself
            helpful.update(f for f in found if f < self._neg.first)
        return h

    def helpful_actions(self, facts: bytes | bytearray, plan: Iterable[int]) -> list[tuple[int, tuple[int, ...]]]:
        """Of the relaxed plan's actions ``plan`` (indexes into :attr:`actions`), those with a unit
        whose relaxed precondition holds in ``facts`` (FD's preferred operators: the successors
        they lead to are a few of the state's, where the children holding a helpful fact can be
        a third of them or nearly all — blocksworld-large-simple p-500, agricola-large), each as
        (index into the task's operators, object ids): the key a search matches its steps by.
        The test is the core's (:meth:`Reference.applicable`): on rnp-6 a relaxed plan has some 200
        actions a state, and testing them in Python cost half as much as the h_FF that found them."""
        return [self._action_key(a) for a in self.core.applicable(self._neg.extend(facts), plan)]

    def _action_key(self, a: int) -> tuple[int, tuple[int, ...]]:
        """Action ``a`` as (index into the task's operators, object ids), from its text (ground
        actions are kept as text only; the few of a relaxed plan are parsed as needed)."""
        found = self._keys.get(a)
        if found is None:
            name, *objects = self.actions[a][1:-1].split(" ")
            ids = self.task.object_id
            found = self._keys[a] = (self._schema_index[name], tuple(ids[o] for o in objects))
        return found

    @functools.cached_property
    def _keys(self) -> dict[int, tuple[int, tuple[int, ...]]]:
        return {}

    @functools.cached_property
    def _schema_index(self) -> dict[str, int]:
        """A PDDL schema's name -> its operator's index in the task."""
        return {op.body.schema.name: i for i, op in enumerate(self.task.operators) if isinstance(op.body, Interpreted)}

    def state(self, facts: bytes | bytearray) -> bytes | bytearray:
        """A state of the task as the relaxation's: its facts followed by its not- facts' (the
        states :attr:`core` evaluates; the task's own when there are none)."""
        return self._neg.extend(facts)

    def negated(self, goal: GoalSet) -> dict[int, int]:
        """The negative goals of ``goal`` (its own, not its disjunctions') that the relaxation
        sees as not- facts: fact id -> its not- fact's id, a goal the heuristics take like any
        other (:class:`_Negations`). Empty for a goal of another task."""
        return {fid: n for _, fid in goal.negative if (n := self._negated_goals.get(fid)) is not None}

    def h_max(self, facts: bytearray | bytes, goals: Sequence[int]) -> float:
        """h_max of ``goals`` from ``facts`` (the costliest goal's cost, a unit's cost being its
        costliest precondition's plus its base cost, 1 for an action and 0 for a rule): admissible;
        ``inf`` exactly when h_add is."""
        return self.core.evaluate(self._neg.extend(facts), goals, MAX, None, None)

    def h_ff(
        self,
        facts: bytearray | bytes,
        goals: Sequence[int],
        helpful: set[int] | None = None,
        plan: set[int] | None = None,
    ) -> float:
        """h_FF, as :meth:`h_add` with ``ff``; ``plan`` receives the relaxed plan's actions (indexes
        into :attr:`actions`)."""
        if not self._neg.facts:
            return self.core.evaluate(facts, goals, FF, helpful, plan)
        found: set[int] | None = set() if helpful is not None else None
        h = self.core.evaluate(self._neg.extend(facts), goals, FF, found, plan)
        if helpful is not None and found:
            helpful.update(f for f in found if f < self._neg.first)
        return h


ADD, MAX, FF = 0, 1, 2
"""What :meth:`Reference.evaluate` (and the compiled core's) computes: h_add, h_max, h_FF."""


class _Tables:
    """A relaxed task as flat int arrays: unit ``u``'s preconditions are
    ``pre[pre_start[u]:pre_start[u + 1]]``, its adds likewise, fact ``f``'s consumers (the units
    needing it, in unit order) ``consumer[consumer_start[f]:consumer_start[f + 1]]``; ``free``:
    the units needing nothing; ``consumed``: the facts some unit needs, in the order first needed
    (the order the facts of a state are taken in, which breaks h_FF's ties). ``action[u]`` is an
    index into the ``n_actions`` actions, or :data:`RULE` (-1) for a derived predicate's rule: a
    unit's base cost (:meth:`base`) is 1 for an action's, 0 for a rule's."""

    LAID_OUT = ("action", "pre_start", "pre", "add_start", "add", "consumer_start", "consumer", "free", "consumed")
    """The arrays, in the order the compiled core's ``build`` gives them."""

    def __init__(self, n_facts: int, n_actions: int, *, empty: bool = False) -> None:
        self.n_facts = n_facts
        self.n_actions = n_actions
        start = [] if empty else [0]  # empty: every array to be read in (the starts' 0 with them)
        self.action = array("i")
        self.pre, self.pre_start = array("i"), array("i", start)
        self.add, self.add_start = array("i"), array("i", start)
        self.consumer, self.consumer_start = array("i"), array("i", start)
        self.free = array("i")
        self.consumed = array("i")

    def arguments(self) -> tuple[Any, ...]:
        """The compiled core's constructor arguments."""
        return (
            self.n_facts, self.n_actions, self.action, self.pre_start, self.pre, self.add_start, self.add,
            self.consumer_start, self.consumer, self.free, self.consumed,
        )  # fmt: skip

    def base(self) -> list[float]:
        """Each unit's own cost, added to its preconditions' (the compiled core derives the same
        flat array from ``action``): 1 for an action's unit, 0 for a rule's."""
        return [0.0 if a == RULE else 1.0 for a in self.action]

    def nbytes(self) -> int:
        """The arrays' size in bytes."""
        arrays = (self.action, self.pre, self.pre_start, self.add, self.add_start, self.consumer)
        return sum(a.itemsize * len(a) for a in (*arrays, self.consumer_start, self.free, self.consumed))


class Reference:
    """The heuristics in pure Python over :class:`_Tables`: the reference the compiled core
    (:mod:`sinergy.heuristics._relaxed`) is tested against, and the fallback where it is not built.

    Dijkstra over facts from those of the state: a unit's cost is the sum (h_max: the maximum)
    of its preconditions' costs plus its base cost (1 for an action, 0 for a derived
    predicate's rule), a fact's the cheapest unit adding it. Ties are broken the same way in
    both: the next fact settled is always the least (cost, fact id) queued, a fact's supporter
    the first unit to reach it at its cost (units reached in the order their last precondition
    is settled, each fact's consumers in unit order; the state's facts first, in
    :attr:`_Tables.consumed` order, after the units needing nothing). A rule reaches facts at
    the very cost being settled, maybe of a smaller id than the fact just settled: that one is
    then the next (the core takes it from a heap beside its bucket of that cost)."""

    def __init__(self, tables: _Tables) -> None:
        self.n_facts = tables.n_facts
        self.n_actions = tables.n_actions
        starts, pre, add = tables.pre_start, tables.pre, tables.add
        n_units = len(tables.action)
        self._pres = [tuple(pre[starts[u] : starts[u + 1]]) for u in range(n_units)]
        self._adds = [tuple(add[tables.add_start[u] : tables.add_start[u + 1]]) for u in range(n_units)]
        cs, c = tables.consumer_start, tables.consumer
        self._consumers = [tuple(c[cs[f] : cs[f + 1]]) for f in range(tables.n_facts)]
        self.n_pre = [len(p) for p in self._pres]
        self.free = list(tables.free)
        self._consumed = list(tables.consumed)
        self._action = list(tables.action)
        self._base = tables.base()

    @functools.cached_property
    def _units_of(self) -> list[list[int]]:
        """Each action's units, in unit order (a rule's are no action's)."""
        out: list[list[int]] = [[] for _ in range(self.n_actions)]
        for u, a in enumerate(self._action):
            if a != RULE:
                out[a].append(u)
        return out

    def applicable(self, facts: bytearray | bytes, actions: Iterable[int]) -> list[int]:
        """Those of ``actions`` (indexes into the actions, kept in their order) with a unit whose
        preconditions all hold in ``facts``."""
        pres, units_of = self._pres, self._units_of
        return [a for a in actions if any(all(facts[g] for g in pres[u]) for u in units_of[a])]

    def evaluate(
        self,
        facts: bytearray | bytes,
        goals: Sequence[int],
        kind: int = ADD,
        helpful: set[int] | None = None,
        plan: set[int] | None = None,
    ) -> float:
        """h_add, h_max or h_FF (``kind``) of ``goals`` from ``facts``; ``inf`` when some goal is
        unreachable. Under h_FF, ``helpful`` receives the relaxed plan's facts that an action
        applicable in ``facts`` reaches, ``plan`` its actions."""
        open_goals = [g for g in goals if not facts[g]]
        if not open_goals:
            return 0.0
        found = self._max(facts, open_goals) if kind == MAX else self._add(facts, open_goals)
        if found is None:
            return _INF
        cost, best = found
        if kind == ADD:
            return sum(cost[g] for g in open_goals)
        if kind == MAX:
            return max(cost[g] for g in open_goals)
        pres, action = self._pres, self._action
        chosen: set[int] = set()
        stack = list(open_goals)
        seen = bytearray(self.n_facts)
        while stack:
            f = stack.pop()
            if seen[f] or facts[f]:
                continue
            seen[f] = 1
            u = best[f]
            stack.extend(pres[u])  # a rule's body too, though the rule is not counted
            if action[u] == RULE:
                continue
            chosen.add(action[u])
            if helpful is not None and all(facts[g] for g in pres[u]):
                helpful.add(f)
        if plan is not None:
            plan |= chosen
        return float(len(chosen))

    def _add(self, facts: bytearray | bytes, open_goals: list[int]) -> tuple[list[float], list[int]] | None:
        """The h_add costs and best supporters of the facts, up to the last open goal settled
        (None when one is unreachable): written out in one loop, without helper calls (it is
        the run's hot loop under ``--fitness hff`` where the core is not built)."""
        n_facts = self.n_facts
        cost = [_INF] * n_facts
        best = [-1] * n_facts  # fact -> the unit that reached it cheapest
        heap: list[tuple[float, int]] = []
        push, pop = heapq.heappush, heapq.heappop
        left = self.n_pre[:]
        adds_of = self._adds
        consumers = self._consumers
        unit_cost = [0.0] * len(left)
        base = self._base
        for u in self.free:
            cu = base[u]
            for g in adds_of[u]:
                if not facts[g] and cu < cost[g]:
                    cost[g] = cu
                    best[g] = u
                    push(heap, (cu, g))
        for f in self._consumed:
            if facts[f]:
                for u in consumers[f]:
                    left[u] -= 1
                    if left[u] == 0:
                        cu = unit_cost[u] + base[u]
                        for g in adds_of[u]:
                            if not facts[g] and cu < cost[g]:
                                cost[g] = cu
                                best[g] = u
                                push(heap, (cu, g))
        wanted = bytearray(n_facts)
        for g in open_goals:
            wanted[g] = 1
        remaining = sum(wanted)
        done = bytearray(n_facts)
        while heap and remaining:
            c, f = pop(heap)
            if done[f] or c > cost[f]:
                continue
            done[f] = 1
            if wanted[f]:
                remaining -= 1
            for u in consumers[f]:
                left[u] -= 1
                unit_cost[u] += c
                if left[u] == 0:
                    cu = unit_cost[u] + base[u]
                    for g in adds_of[u]:
                        if not facts[g] and cu < cost[g]:
                            cost[g] = cu
                            best[g] = u
                            push(heap, (cu, g))
        return None if remaining else (cost, best)

    def _max(self, facts: bytearray | bytes, open_goals: list[int]) -> tuple[list[float], list[int]] | None:
        """:meth:`_add` with a unit's cost its costliest precondition's plus its base cost."""
        cost = [_INF] * self.n_facts
        best = [-1] * self.n_facts
        heap: list[tuple[float, int]] = []
        left = self.n_pre[:]
        unit_cost = [0.0] * len(left)

        def reached(u: int) -> None:
            cu = unit_cost[u] + self._base[u]
            for g in self._adds[u]:
                if not facts[g] and cu < cost[g]:
                    cost[g], best[g] = cu, u
                    heapq.heappush(heap, (cu, g))

        for u in self.free:
            reached(u)
        for f in self._consumed:
            if facts[f]:
                for u in self._consumers[f]:
                    left[u] -= 1
                    if left[u] == 0:
                        reached(u)
        wanted = set(open_goals)
        done = bytearray(self.n_facts)
        while heap and wanted:
            c, f = heapq.heappop(heap)
            if done[f] or c > cost[f]:
                continue
            done[f] = 1
            wanted.discard(f)
            for u in self._consumers[f]:
                left[u] -= 1
                unit_cost[u] = max(unit_cost[u], c)
                if left[u] == 0:
                    reached(u)
        return None if wanted else (cost, best)


_FLAT_FROM = 500
"""The fewest bindings (its parameters' domains' product) a schema is ground by :class:`_Flat`
for: writing and compiling its function costs about a millisecond, binding by binding some 5 µs
a binding."""

_MAX_NESTED = 16
"""The most parameters :class:`_Flat` nests loops for (Python refuses past 20 nested blocks)."""

_Code = tuple[int, tuple[tuple[int, int], ...], tuple[tuple[int, int, int], ...]]
"""An atom's fact id over a binding tuple: (base with its constants' part, (slot, stride) per
variable argument, (slot, lo, hi) per argument whose domain may leave the predicate's type)."""


class _Flat:
    """The grounding of a schema whose precondition is a conjunction of literals and whose
    effects are literals (STRIPS, the bulk of the relaxed tasks built), on tuples of object ids:
    :meth:`RelaxedTask._bind` with a dict per binding, a call per static test and per atom, a
    relaxation per action did the same work in 0.9 s on rnp-5 (78,800 actions). The bindings are
    extended a parameter at a time for a chunk of partial bindings (a join: a parameter a static
    atom holds read from the task's static index), each atom's fact id laid out once as slots and
    strides (:data:`_Code`) with the range tests its parameters' domains make needless dropped.
    The same bindings in the same order, so the same actions, units and not- facts."""

    def __init__(
        self,
        relaxed: RelaxedTask,
        schema: Schema,
        variables: list[str],
        domains: list[list[int]],
        checks: list[list[tuple[Atom, bool]]],
        producers: list[tuple[dict[tuple[int, ...], list[int]], list[str], set[int]] | None],
    ) -> None:
        self.relaxed = relaxed
        self.schema = schema
        self.orders: tuple[list[int] | None, list[int] | None] = (None, None)  # ground() sets them
        self.slot = {v: i for i, v in enumerate(variables)}
        self.domains = domains
        ids = relaxed.task.object_id
        # per parameter: its static tests (sign, code: None when a constant leaves its type),
        # its equalities (slot or -1, constant; twice; sign), its producer (table, key, allowed)
        self.tests: list[list[tuple[bool, _Code | None]]] = []
        self.equal: list[list[tuple[int, int, int, int, bool]]] = []
        for level in checks:
            self.tests.append([(pos, self.code(a)) for a, pos in level if a.predicate != EQUALITY])
            self.equal.append(
                [
                    (*self._term(a.args[0], ids), *self._term(a.args[1], ids), pos)
                    for a, pos in level
                    if a.predicate == EQUALITY
                ]
            )
        self.producers = [
            None if p is None else (p[0], tuple(self._term(x, ids) for x in p[1]), p[2]) for p in producers
        ]

    def _term(self, arg: str, ids: dict[str, int]) -> tuple[int, int]:
        return (self.slot[arg], 0) if arg.startswith("?") else (-1, ids[arg])

    def code(self, a: Atom) -> _Code | None:
        """``a``'s fact id over a binding (:data:`_Code`), None when a constant argument is outside
        the predicate's type (the atom never has one)."""
        base, terms = self.relaxed._layout(a)
        sums, ranges = [], []
        for stride, var, o, lo, hi in terms:
            if var is None:
                if not lo <= o < hi:
                    return None
                base += o * stride
                continue
            s = self.slot[var]
            sums.append((s, stride))
            domain = self.domains[s]
            if domain and not (lo <= min(domain) and max(domain) < hi):
                ranges.append((s, lo, hi))
        return base, tuple(sums), tuple(ranges)

    def ground(self, precondition: Formula, effects: Sequence[Any]) -> None:
        """The schema's actions and units (``effects``: literals only), by a function written for
        the schema (:meth:`source`)."""
        r = self.relaxed
        atoms = [a for a, pos in conjuncts(precondition) if pos and not r._is_static(a)]
        codes = [self.code(a) for a in atoms]
        needs = [c for c in codes if c is not None]
        if len(needs) < len(codes):
            return  # a constant outside its type: no binding has the fact (as _instance returns)
        adding = [(e, c) for e in effects if (c := self.code(e.atom)) is not None]
        adds = [(c, not e.positive) for e, c in adding]
        self.orders = (_order(r, atoms), _order(r, [e.atom for e, _ in adding], [not e.positive for e, _ in adding]))
        namespace: dict[str, Any] = {"TooLarge": _TooLarge, "MAX_BINDINGS": MAX_BINDINGS}
        source = self.source(needs, adds, namespace)
        exec(compile(source, f"<relaxed grounding: {self.schema.name}>", "exec"), namespace)
        namespace["ground"](r, r._units, r.actions, r._neg.id, r.task.names, r.task.static_facts, r._max_units)

    def source(self, needs: list[_Code], adds: list[tuple[_Code, bool]], namespace: dict[str, Any]) -> str:
        """The text of ``ground(...)``: a loop per parameter in binding order (its values its
        domain's, or its producer's from the static index), its static tests inline, the
        innermost an action and its unit; ``namespace`` receives the tables it reads."""
        lines = [
            "def ground(r, units, actions, neg_id, names, static, max_units):",
            "    bindings = r._bindings",
        ]
        pad = "    "
        for i, (domain, producer) in enumerate(zip(self.domains, self.producers)):
            if producer is None:
                namespace[f"D{i}"] = domain
                lines.append(f"{pad}vals{i} = D{i}")
            else:
                table, key, allowed = producer
                namespace[f"P{i}"], namespace[f"A{i}"] = table, allowed
                k = "".join((f"v{s}" if s >= 0 else str(c)) + ", " for s, c in key)
                if _within(table, allowed):  # every value the table gives is allowed: its lists as they are
                    lines.append(f"{pad}vals{i} = P{i}.get(({k}), ())")
                else:
                    lines.append(f"{pad}vals{i} = [o for o in P{i}.get(({k}), ()) if o in A{i}]")
            lines += [
                f"{pad}bindings += len(vals{i})",
                f"{pad}if bindings > MAX_BINDINGS:",
                f"{pad}    r._bindings = bindings",
                f"{pad}    raise TooLarge",
                f"{pad}for v{i} in vals{i}:",
            ]
            pad += "    "
            tests = [_held(c, "static", pos) for pos, c in self.tests[i]]
            tests += [
                f"({_arg(sa, ca)} {'==' if pos else '!='} {_arg(sb, cb)})" for sa, ca, sb, cb, pos in self.equal[i]
            ]
            if tests:
                lines += [f"{pad}if not ({' and '.join(tests)}):", f"{pad}    continue"]
        lines += self._leaf(needs, adds, pad)
        lines.append("    r._bindings = bindings")
        return "\n".join(lines) + "\n"

    def _leaf(self, needs: list[_Code], adds: list[tuple[_Code, bool]], pad: str) -> list[str]:
        """The innermost loop's body: the action's text, its unit (as :meth:`RelaxedTask._instance`
        and :meth:`RelaxedTask._unit` make them)."""
        lines = []
        ranges = [t for c in needs for t in _ranges(c)]
        if ranges:
            lines += [f"{pad}if not ({' and '.join(ranges)}):", f"{pad}    continue"]
        text = " + ' ' + ".join(f"names[v{self.slot[v]}]" for v, _ in self.schema.params)
        head = repr(f"({self.schema.name}" + (" " if self.schema.params else ""))
        lines += [f"{pad}index = len(actions)", f"{pad}actions.append({head} + {text or repr('')} + ')')"]
        if not adds:
            return lines
        pre_order, add_order = self.orders
        pre = "{" + "".join(_expr(c) + ", " for c in needs) + "}" if needs else "()"
        pre_tuple = _sorted([_expr(c) for c in needs], pre_order) if needs else "()"
        if not any(_ranges(c) for c, _ in adds):  # every add a fact: no list to fill
            values = [f"neg_id({_expr(c)})" if negative else _expr(c) for c, negative in adds]
            return [
                *lines,
                f"{pad}units.append((index, {pre_tuple}, {_sorted(values, add_order)}))",
                f"{pad}if len(units) > max_units:",
                f"{pad}    r._bindings = bindings",
                f"{pad}    raise TooLarge",
            ]
        lines.append(f"{pad}added = []")
        for c, negative in adds:
            value = f"neg_id({_expr(c)})" if negative else _expr(c)
            cond = _ranges(c)
            if cond:
                lines += [f"{pad}if {' and '.join(cond)}:", f"{pad}    added.append({value})"]
            else:
                lines.append(f"{pad}added.append({value})")
        lines += [
            f"{pad}if added:",
            f"{pad}    units.append((index, tuple(sorted({pre})), tuple(sorted(set(added)))))",
            f"{pad}    if len(units) > max_units:",
            f"{pad}        r._bindings = bindings",
            f"{pad}        raise TooLarge",
        ]
        return lines


def _order(r: RelaxedTask, atoms: Sequence[Atom], negative: Sequence[bool] = ()) -> list[int] | None:
    """Where each of ``atoms``' fact ids falls in a sorted unit, known before any binding: their
    predicates' first fact ids (a not- fact's after every fact: ``negative``), when each atom is
    of another predicate (their ids then in disjoint ranges) and at most one is a not- fact;
    else None (the unit's facts sorted as bound)."""
    signs = list(negative) or [False] * len(atoms)
    if sum(signs) > 1:
        return None
    domain, layouts = r.domain, r.task.layouts
    keys = [
        len(r.task.init) if neg else layouts[domain.predicates[a.predicate].index].offset
        for a, neg in zip(atoms, signs, strict=True)
    ]
    names = [a.predicate for a, neg in zip(atoms, signs, strict=True) if not neg]
    return keys if len(set(names)) == len(names) else None


def _sorted(exprs: Sequence[str], order: list[int] | None) -> str:
    """The expression of the sorted tuple of the distinct values of ``exprs``: written in
    ``order`` (:func:`_order`) where that is known, the values then distinct; else sorted as bound."""
    if order is None:
        return "tuple(sorted({" + "".join(e + ", " for e in exprs) + "}))"
    return "(" + "".join(e + ", " for _, e in sorted(zip(order, exprs), key=lambda pair: pair[0])) + ")"


def _within(table: dict[tuple[int, ...], list[int]], allowed: set[int]) -> bool:
    """Whether every value of a static index's ``table`` is in ``allowed`` (a parameter's
    objects): then a binding loop reads the table's lists without filtering each (rnp's
    neighbour tables, read 20,000 times per push schema)."""
    return all(allowed.issuperset(values) for values in table.values())


def _arg(slot: int, constant: int) -> str:
    return f"v{slot}" if slot >= 0 else str(constant)


def _expr(code: _Code) -> str:
    """A fact id's expression (:data:`_Code`) over the loop variables ``v0``, ``v1``, ..."""
    base, sums, _ = code
    terms = [f"v{s}" if stride == 1 else f"v{s} * {stride}" for s, stride in sums]
    return " + ".join(([str(base)] if base or not terms else []) + terms)


def _ranges(code: _Code) -> list[str]:
    """The tests that the arguments of a fact (:data:`_Code`) are inside their types."""
    return [f"{lo} <= v{s} < {hi}" for s, lo, hi in code[2]]


def _held(code: _Code | None, facts: str, positive: bool) -> str:
    """The test that a static atom holds (``positive``) or not, an atom outside its types not."""
    if code is None:
        return "False" if positive else "True"
    test = " and ".join((*_ranges(code), f"{_expr(code)} in {facts}"))
    return f"({test})" if positive else f"not ({test})"


class _Relax(Visitor[Alternatives, dict[str, int]]):
    """The ways a precondition in negation normal form can hold under the delete relaxation (its
    disjunctive normal form): each the positive dynamic atoms it needs, static atoms decided
    exactly (no way at all: it can never hold). Negative dynamic literals are assumed
    satisfiable; quantifiers are expanded over their objects; a disjunction (and an existential)
    is each of its alternatives, a conjunction each combination of its parts' ways. Ways that
    need a superset of another's are dropped (they never cost less), and past
    :data:`MAX_ALTERNATIVES` ways the formula needs only what all of them need (an
    over-approximation: the relaxation then no longer sees every dead end)."""

    def __init__(self, relaxed: RelaxedTask) -> None:
        self.relaxed = relaxed

    def atom(self, f: Atom, env: dict[str, int]) -> Alternatives:
        r = self.relaxed
        if r._is_static(f):
            return _ALWAYS if r._static_true(f, env) else _NEVER
        fid = r._fid(f, env)
        return _NEVER if fid is None else (frozenset((fid,)),)

    def negation(self, f: Not, env: dict[str, int]) -> Alternatives:
        assert isinstance(f.body, Atom), "relaxed in negation normal form"
        r = self.relaxed
        if r._is_static(f.body):
            return _NEVER if r._static_true(f.body, env) else _ALWAYS
        if f.body.predicate in r._neg.predicates:
            fid = r._fid(f.body, env)
            return _ALWAYS if fid is None else (frozenset((r._neg.id(fid),)),)
        return _ALWAYS

    def _all(self, parts: Iterable[tuple[Formula, dict[str, int]]]) -> Alternatives:
        ways = _ALWAYS
        for part, env in parts:
            ways = _both(ways, self.visit(part, env))
            if not ways:
                return _NEVER
        return ways

    def conjunction(self, f: And, env: dict[str, int]) -> Alternatives:
        return self._all((p, env) for p in f.parts)

    def _inhabited(self, variables: Variables) -> bool:
        return all(self.relaxed._domain_of(t) for _, t in variables)

    def forall(self, f: ForAll, env: dict[str, int]) -> Alternatives:
        used, unused = relevant_variables(f)
        if not self._inhabited(unused):
            return _ALWAYS
        return self._all((f.body, b) for b in self.relaxed._quantified(used, env))

    def disjunction(self, f: Or, env: dict[str, int]) -> Alternatives:
        return _either(self.visit(p, env) for p in f.parts)

    def exists(self, f: Exists, env: dict[str, int]) -> Alternatives:
        used, unused = relevant_variables(f)
        if not self._inhabited(unused):
            return _NEVER
        return _either(self.visit(f.body, b) for b in self.relaxed._quantified(used, env))


def _literals_only(f: Formula) -> bool:
    """Whether ``f`` (in negation normal form) is a conjunction of literals."""
    if isinstance(f, And):
        return all(_literals_only(p) for p in f.parts)
    return isinstance(f, Atom) or (isinstance(f, Not) and isinstance(f.body, Atom))


def _minimal(ways: Iterable[frozenset[int]]) -> Alternatives:
    """``ways`` without repeats and without those needing a superset of another's, in the order
    first seen; past :data:`MAX_ALTERNATIVES`, the one way needing what all of them need."""
    seen = list(dict.fromkeys(ways))
    if len(seen) <= 1:
        return tuple(seen)
    kept: set[frozenset[int]] = set()
    for way in sorted(seen, key=len):  # a way is kept unless a smaller one is kept
        if not any(other <= way for other in kept):
            kept.add(way)
    if len(kept) > MAX_ALTERNATIVES:
        return (frozenset.intersection(*kept),)
    return tuple(way for way in seen if way in kept)


def _either(alternatives: Iterable[Alternatives]) -> Alternatives:
    """The ways of a disjunction of formulas with those ways."""
    return _minimal(way for ways in alternatives for way in ways)


def _both(a: Alternatives, b: Alternatives) -> Alternatives:
    """The ways of a conjunction of two formulas with ways ``a`` and ``b``."""
    if len(a) == 1 and len(b) == 1:  # the common case, a conjunction of atoms: no search
        return (a[0] | b[0],)
    return _minimal(x | y for x in a for y in b)


def _adding(effects: Sequence[Any], negated: frozenset[str] = frozenset()) -> tuple[Any, ...]:
    """A schema's effects as the delete relaxation sees them: those that add an atom, or delete
    one of a predicate in ``negated`` (whose not- facts the relaxation may need), the other
    delete-only (and cost) parts dropped, once per schema. A delete-only effect is not ground:
    bp-adl's ``(forall (?o - obj ?old - location) (when … (not (at ?o ?old))))`` made 625,000
    bindings per briefcase at 50 objects (relaxed task built in 23.4 s, now 1.9 s)."""
    out: list[Any] = []
    for e in effects:
        match e:
            case Literal(a, positive) if positive or a.predicate in negated:
                out.append(e)
            case When(_, inner) | EffectForAll(_, inner):
                kept = _adding(inner, negated)
                if kept:
                    out.append(dataclasses.replace(e, effects=kept))
    return tuple(out)


def _goal_facts(goal: GoalSet) -> Iterator[int]:
    for _, _, fids in goal.groups:
        yield from fids
    for choice in goal.choices:
        for alt in choice:
            yield from _goal_facts(alt)


def _negative_goal_facts(goal: GoalSet) -> Iterator[int]:
    """The facts ``goal`` (and its disjunctions' alternatives) wants false."""
    for _, fid in goal.negative:
        yield fid
    for choice in goal.choices:
        for alt in choice:
            yield from _negative_goal_facts(alt)


_FLIP = bytes.maketrans(b"\x00\x01", b"\x01\x00")


class _Negations:
    """The relaxed task's *not-* facts, as Fast Downward's translator compiles negative
    conditions: a negative literal on a dynamic atom (a negative goal, a negative precondition
    or condition, a negative literal of a derived predicate's rule) needs the atom's not- fact,
    which holds in a state where the atom does not, an action that deletes the atom adds it (the
    delete relaxation of a binary variable's other value), and a derived atom's is reached by
    the negated rules (:meth:`RelaxedTask._negated_rules`). Before them, negative dynamic
    literals were assumed to hold: psr-large p03's goal ``(forall (?b) (not (affected ?b)))``
    left h = 0 at a state that is no goal.

    The not- facts are numbered after the task's facts (``first`` on), as they are first needed;
    ``facts[k]``: the fact the ``k``-th negates, -1 for a negated rule's failure (no state's
    fact: reached by rules only). ``predicates``: those whose atoms may need one (so that only
    their deletes are ground)."""

    def __init__(self, task: Task) -> None:
        self.first = len(task.init)
        self.of: dict[int, int] = {}
        self.facts: list[int] = []
        self.predicates = _negated_predicates(task)
        self._picks: list[int] = []

    def id(self, fid: int) -> int:
        """The not- fact of fact ``fid`` (a new id the first time)."""
        found = self.of.get(fid)
        if found is None:
            found = self.of[fid] = self.first + len(self.facts)
            self.facts.append(fid)
            self._picks.append(fid)
        return found

    def fresh(self) -> int:
        """A new fact of the relaxation alone (a negated rule's failure): false in every state."""
        self.facts.append(-1)
        self._picks.append(self.first)  # the sentinel ``extend`` puts there: 1, flipped to 0
        return self.first + len(self.facts) - 1

    def extend(self, facts: bytes | bytearray) -> bytes | bytearray:
        """A state's facts followed by its not- facts' (each its fact's negation; failures 0)."""
        if not self.facts:
            return facts
        ext = bytes(facts) + b"\x01"
        return ext[:-1] + bytes(map(ext.__getitem__, self._picks)).translate(_FLIP)


def _negated_predicates(task: Task) -> frozenset[str]:
    """The dynamic predicates whose atoms may need a not- fact: those the goal or a rule reads
    negatively, the derived ones an action's precondition or condition reads negatively, and those
    a rule of such a derived predicate reads positively (its negated rules need their not- facts),
    to a fixpoint. A negative precondition on another predicate is still assumed to hold (as
    before: the relaxation of domains without derived predicates or negative goals is unchanged)."""
    domain = task.domain
    formulas: list[Formula] = [task.problem.goal, *(a.body for a in domain.axioms if a.body is not None)]

    def conditions(effects: Sequence[Any]) -> Iterator[Formula]:
        for e in effects:
            if isinstance(e, When):
                yield e.condition
                yield from conditions(e.effects)
            elif isinstance(e, EffectForAll):
                yield from conditions(e.effects)

    for op in task.operators:
        schema = getattr(op.body, "schema", None)
        if schema is not None:
            formulas.append(schema.precondition)
            formulas.extend(conditions(schema.effects))
    derived = {name for name, p in domain.predicates.items() if getattr(p, "derived", False)}
    out = {p for p, signs in polarities(task.problem.goal).items() if False in signs}
    for f in formulas:
        out.update(p for p, signs in polarities(f).items() if False in signs and p in derived)
    for a in domain.axioms:  # a rule's negative literal is its not- fact, whatever the predicate
        if a.body is not None:
            out.update(p for p, signs in polarities(a.body).items() if False in signs)
    rules: dict[str, set[str]] = {}
    for a in domain.axioms:
        if a.body is not None:
            rules.setdefault(a.predicate, set()).update(p for p, signs in polarities(a.body).items() if True in signs)
    stack = list(out)
    while stack:
        for q in rules.get(stack.pop(), ()):
            if q not in out:
                out.add(q)
                stack.append(q)
    return frozenset(p for p in out if p != EQUALITY and p in domain.predicates and not domain.predicates[p].static)
