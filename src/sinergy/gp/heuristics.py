"""Domain-independent fitness for PDDL domains: h_add and h_FF on the delete relaxation.

``--fitness goals`` (the default) counts unsatisfied goal atoms and needs nothing but the
lifted task. ``--fitness hadd`` and ``--fitness hff`` estimate how far the final state of a
program is from the goal by the classical relaxed-plan heuristics (Bonet & Geffner's h_add,
Hoffmann & Nebel's h_FF). They need the *relaxed* task ground, so it is built once, and kept
small:

* only bindings that satisfy the schema's static preconditions are enumerated (parameter by
  parameter, each static atom tested as soon as its variables are bound, and a parameter that a
  static atom holds read from the task's index of static facts);
* only actions reachable from the initial state under the delete relaxation are kept;
* only actions relevant to the goal (backwards from the goal atoms) are kept;
* preconditions are relaxed to the positive atoms they need, static atoms decided exactly and
  quantifiers expanded (negated dynamic atoms are assumed satisfiable; a disjunction needs
  what all its possible alternatives need), each conditional effect being a unit of its own
  with its condition's needs added to the action's.

The GP search itself still runs lifted; the relaxed task is only the heuristic's. It is
refused (with the number reached) past :data:`MAX_UNITS` units — use ``--fitness goals``
there. Costs are unit costs: the heuristics estimate plan length.
"""

from __future__ import annotations

import dataclasses
import heapq
import itertools
import warnings
from collections.abc import Iterable, Iterator, Sequence
from typing import Any

from ..compile.axioms import relaxed_axiom_units  # [axioms]
from ..compile.interpret import Interpreted
from ..compile.task import GoalSet, Task
from ..compile.world import FastWorld
from ..errors import InputError, SinergyWarning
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
from .fitness import FITNESS, Fitness, GoalEvaluator

__all__ = ["MAX_UNITS", "HeuristicEvaluator", "RelaxedTask", "fitness_of"]

MAX_UNITS = 300_000
"""The most relaxed action units (ground actions and conditional effects) h_add / h_FF build."""

MAX_BINDINGS = 3_000_000
"""The most statically consistent bindings enumerated while grounding the relaxation."""

_INF = float("inf")


class _TooLarge(Exception):
    pass


class RelaxedTask:
    """The delete relaxation of a task, ground on the reachable, relevant part.

    ``units``: (action index, precondition fact ids, added fact ids). ``actions``: the ground
    actions' text (for inspection and tests).
    """

    def __init__(self, task: Task, *, max_units: int = MAX_UNITS) -> None:
        self.task = task
        self.domain = task.domain
        self.actions: list[str] = []
        self.units: list[tuple[int, tuple[int, ...], tuple[int, ...]]] = []
        self._bindings = 0
        self._max_units = max_units
        self._relaxer = _Relax(self)
        try:
            for op in task.operators:
                body = op.body
                if not isinstance(body, Interpreted):
                    raise InputError(
                        f"--fitness hadd/hff needs a PDDL domain (operator {op.name} of {self.domain.name}"
                        " is Python code)"
                    )
                self._ground(body.schema)
            # [axioms] derived predicates (sinergy.compile.axioms): each ground rule a unit of
            # cost 0 with action index -1, never counted as an action of a relaxed plan
            for pre, adds in relaxed_axiom_units(task):
                self._unit(-1, pre, adds)
        except _TooLarge:
            raise InputError(
                f"--fitness hadd/hff: the relaxed task of {task.problem.name} passes {max_units:,} units"
                f" ({self._bindings:,} bindings enumerated); use --fitness goals"
            ) from None
        self._prune(task)
        self._index()

    # -- grounding ------------------------------------------------------------------------
    def _domain_of(self, type_name: str) -> list[int]:
        out: dict[int, None] = {}
        for t in members(self.domain, type_name):
            out.update(dict.fromkeys(self.task.objects(t)))
        return list(out)

    def _id(self, arg: str, env: dict[str, int]) -> int:
        return env[arg] if arg.startswith("?") else self.task.object_id[arg]

    def _fid(self, a: Atom, env: dict[str, int]) -> int | None:
        """The fact id of a bound atom, or None when an argument is outside the predicate's type."""
        p = self.domain.predicates[a.predicate]
        args = tuple(self._id(x, env) for x in a.args)
        for o, t in zip(args, p.params):
            lo, hi = self.task.type_range[t]
            if not lo <= o < hi:
                return None
        return self.task.fact_id(p, args)

    def _static_true(self, a: Atom, env: dict[str, int]) -> bool:
        if a.predicate == EQUALITY:
            return self._id(a.args[0], env) == self._id(a.args[1], env)
        fid = self._fid(a, env)
        return fid is not None and fid in self.task.static_facts

    def _is_static(self, a: Atom) -> bool:
        return a.predicate == EQUALITY or self.domain.predicates[a.predicate].static

    def _ground(self, schema: Schema) -> None:
        precondition = nnf(schema.precondition, True)
        effects = _adding(schema.effects)
        static = [(a, pos) for a, pos in conjuncts(precondition) if self._is_static(a)]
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
                self._instance(schema, precondition, effects, env)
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

    def _instance(self, schema: Schema, precondition: Formula, effects: Sequence[Any], env: dict[str, int]) -> None:
        pre = self._relax(precondition, env)
        if pre is None:
            return
        index = len(self.actions)
        names = self.task.names
        self.actions.append("(" + " ".join((schema.name, *(names[env[v]] for v, _ in schema.params))) + ")")
        adds: list[int] = []
        self._effects(effects, dict(env), tuple(pre), adds, index)
        if adds:
            self._unit(index, tuple(pre), tuple(adds))

    def _relax(self, f: Formula, env: dict[str, int]) -> frozenset[int] | None:
        """The positive dynamic atoms a formula (in negation normal form) needs under the delete
        relaxation, static atoms decided exactly: ``None`` when it can never hold (:class:`_Relax`)."""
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
        self.units.append((index, tuple(sorted(set(pre))), tuple(sorted(set(adds)))))
        if len(self.units) > self._max_units:
            raise _TooLarge

    def _effects(
        self, items: Sequence[Any], env: dict[str, int], pre: tuple[int, ...], adds: list[int], index: int
    ) -> None:
        for e in items:
            match e:
                case Literal(a, True):
                    fid = self._fid(a, env)
                    if fid is not None:
                        adds.append(fid)
                case When(condition, inner):
                    extra = self._relax(nnf(condition, True), env)
                    if extra is not None:
                        own: list[int] = []
                        self._effects(inner, env, pre + tuple(extra), own, index)
                        if own:
                            self._unit(index, pre + tuple(extra), tuple(own))
                case EffectForAll(variables, inner):
                    for scope in self._quantified(variables, env):
                        self._effects(inner, scope, pre, adds, index)

    # -- pruning ---------------------------------------------------------------------------------
    def _prune(self, task: Task) -> None:
        """Keep the units reachable from the initial state, then those relevant to the goal."""
        reached = {f for f, b in enumerate(task.init) if b}
        waiting: dict[int, list[int]] = {}
        missing = []
        for u, (_, pre, _) in enumerate(self.units):
            left = [f for f in pre if f not in reached]
            missing.append(len(left))
            for f in left:
                waiting.setdefault(f, []).append(u)
        queue = [u for u, m in enumerate(missing) if m == 0]
        alive = set()
        while queue:
            u = queue.pop()
            alive.add(u)
            for f in self.units[u][2]:
                if f not in reached:
                    reached.add(f)
                    for v in waiting.get(f, ()):
                        missing[v] -= 1
                        if missing[v] == 0:
                            queue.append(v)
        achievers: dict[int, list[int]] = {}
        for u in alive:
            for f in self.units[u][2]:
                achievers.setdefault(f, []).append(u)
        relevant = set(_goal_facts(task.goal))
        stack = list(relevant)
        keep: set[int] = set()
        while stack:
            for u in achievers.get(stack.pop(), ()):
                if u not in keep:
                    keep.add(u)
                    for f in self.units[u][1]:
                        if f not in relevant:
                            relevant.add(f)
                            stack.append(f)
        self.units = [self.units[u] for u in sorted(keep)]

    def _index(self) -> None:
        self.n_pre = [len(pre) for _, pre, _ in self.units]
        self.consumers: dict[int, list[int]] = {}
        for u, (_, pre, _) in enumerate(self.units):
            for f in pre:
                self.consumers.setdefault(f, []).append(u)
        self.free = [u for u, n in enumerate(self.n_pre) if n == 0]
        # the hot loop's tables, indexed by fact id and by unit (lists, not dicts)
        n_facts = len(self.task.init)
        self._consumers: list[tuple[int, ...]] = [()] * n_facts
        for f, us in self.consumers.items():
            self._consumers[f] = tuple(us)
        self._consumed = list(self.consumers)  # the facts some unit needs, in the order first needed
        self._adds = [adds for _, _, adds in self.units]
        self._pres = [pre for _, pre, _ in self.units]
        self._action = [a for a, _, _ in self.units]
        self._base = [0.0 if a < 0 else 1.0 for a in self._action]  # [axioms] a rule's unit costs 0

    # -- the heuristics ----------------------------------------------------------------------
    def h_add(
        self, facts: bytearray | bytes, goals: Sequence[int], *, ff: bool = False, helpful: set[int] | None = None
    ) -> float:
        """h_add (or, ``ff``, the size of the h_add relaxed plan: h_FF) of ``goals`` from ``facts``;
        ``inf`` when some goal is unreachable under the relaxation.

        ``helpful`` (with ``ff``): receives the facts the relaxed plan needs that an action
        applicable in ``facts`` reaches (its first layer; Hoffmann & Nebel's helpful actions are
        the actions that add one of them).

        Dijkstra over facts from those of ``facts``: a unit's cost is the sum of its
        preconditions' costs plus one, a fact's the cheapest unit adding it (written out in one
        loop, without helper calls: it is the run's hot loop under ``--fitness hff``)."""
        open_goals = [g for g in goals if not facts[g]]
        if not open_goals:
            return 0.0
        n_facts = len(self._consumers)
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
            for g in adds_of[u]:
                if not facts[g] and cost[g] > base[u]:
                    cost[g] = base[u]
                    best[g] = u
                    push(heap, (base[u], g))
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
        if remaining:
            return _INF
        if not ff:
            return sum(cost[g] for g in open_goals)
        pres, action = self._pres, self._action
        chosen: set[int] = set()
        stack = list(open_goals)
        seen = bytearray(n_facts)
        while stack:
            f = stack.pop()
            if seen[f] or facts[f]:
                continue
            seen[f] = 1
            u = best[f]
            if action[u] >= 0:  # [axioms] a derived fact's rule is not an action
                chosen.add(action[u])
            stack.extend(pres[u])
            if helpful is not None and all(facts[g] for g in pres[u]):
                helpful.add(f)
        return float(len(chosen))


class _Relax(Visitor[frozenset[int] | None, dict[str, int]]):
    """What a precondition in negation normal form needs under the delete relaxation: the
    positive dynamic atoms, static atoms decided exactly (``None``: it can never hold). Negative
    dynamic literals are assumed satisfiable; a disjunction needs what all its possible
    alternatives need; quantifiers are expanded over their objects."""

    def __init__(self, relaxed: RelaxedTask) -> None:
        self.relaxed = relaxed

    def atom(self, f: Atom, env: dict[str, int]) -> frozenset[int] | None:
        r = self.relaxed
        if r._is_static(f):
            return frozenset() if r._static_true(f, env) else None
        fid = r._fid(f, env)
        return None if fid is None else frozenset((fid,))

    def negation(self, f: Not, env: dict[str, int]) -> frozenset[int] | None:
        assert isinstance(f.body, Atom), "relaxed in negation normal form"
        if self.relaxed._is_static(f.body):
            return None if self.relaxed._static_true(f.body, env) else frozenset()
        return frozenset()

    def _all(self, parts: Iterable[tuple[Formula, dict[str, int]]]) -> frozenset[int] | None:
        need: set[int] = set()
        for part, env in parts:
            got = self.visit(part, env)
            if got is None:
                return None
            need |= got
        return frozenset(need)

    @staticmethod
    def _any(alternatives: Iterator[frozenset[int] | None]) -> frozenset[int] | None:
        result: frozenset[int] | None = None
        for alt in alternatives:
            if alt is None:
                continue
            result = alt if result is None else result & alt
            if not result:
                return result
        return result

    def conjunction(self, f: And, env: dict[str, int]) -> frozenset[int] | None:
        return self._all((p, env) for p in f.parts)

    def _inhabited(self, variables: Variables) -> bool:
        return all(self.relaxed._domain_of(t) for _, t in variables)

    def forall(self, f: ForAll, env: dict[str, int]) -> frozenset[int] | None:
        used, unused = relevant_variables(f)
        if not self._inhabited(unused):
            return frozenset()
        return self._all((f.body, b) for b in self.relaxed._quantified(used, env))

    def disjunction(self, f: Or, env: dict[str, int]) -> frozenset[int] | None:
        return self._any(self.visit(p, env) for p in f.parts)

    def exists(self, f: Exists, env: dict[str, int]) -> frozenset[int] | None:
        used, unused = relevant_variables(f)
        if not self._inhabited(unused):
            return None
        return self._any(self.visit(f.body, b) for b in self.relaxed._quantified(used, env))


def _adding(effects: Sequence[Any]) -> tuple[Any, ...]:
    """A schema's effects as the delete relaxation sees them: those that add an atom, the
    delete-only (and cost) parts dropped, once per schema. A delete-only effect is not ground:
    bp-adl's ``(forall (?o - obj ?old - location) (when … (not (at ?o ?old))))`` made 625,000
    bindings per briefcase at 50 objects (relaxed task built in 23.4 s, now 1.9 s)."""
    out: list[Any] = []
    for e in effects:
        match e:
            case Literal(_, True):
                out.append(e)
            case When(_, inner) | EffectForAll(_, inner):
                kept = _adding(inner)
                if kept:
                    out.append(dataclasses.replace(e, effects=kept))
    return tuple(out)


def _goal_facts(goal: GoalSet) -> Iterator[int]:
    for _, _, fids in goal.groups:
        yield from fids
    for choice in goal.choices:
        for alt in choice:
            yield from _goal_facts(alt)


class HeuristicEvaluator:
    """Fitness by h_add or h_FF of the goal from the final state (0 exactly when every goal holds).

    Same interface as :class:`~sinergy.gp.fitness.GoalEvaluator`: the exact goal test decides
    ``solved``; negative goals count one each; a disjunction counts its best alternative.
    """

    def __init__(self, task: Task, kind: str, exact: Fitness) -> None:
        if kind not in ("hadd", "hff"):
            raise InputError(f"unknown fitness {kind!r} (known: {', '.join(FITNESS)})")
        self.relaxed = RelaxedTask(task)
        self.ff = kind == "hff"
        self.exact = exact
        self.goal = task.goal
        self.penalty = float(len(self.relaxed.actions) + 1)  # an unreachable goal atom

    def _h(self, facts: bytearray, goal: GoalSet) -> float:
        positive = [f for _, _, fids in goal.groups for f in fids]
        h = self.relaxed.h_add(facts, positive, ff=self.ff)
        if h == _INF:  # some goal atom is unreachable: the reachable ones' estimates, a penalty for the others
            each = [self.relaxed.h_add(facts, [g], ff=self.ff) for g in positive if not facts[g]]
            h = sum(x if x != _INF else self.penalty for x in each)
        h += sum(1 for _, fid in goal.negative if facts[fid]) + goal.constant_false * self.penalty
        for choice in goal.choices:
            h += min((self._h(facts, alt) for alt in choice), default=self.penalty)
        return h

    def evaluate(self, world: FastWorld) -> tuple[float, bool]:
        _, solved = self.exact.evaluate(world)
        if solved:
            return 0.0, True
        return max(1.0, self._h(world.facts, self.goal)), False

    def helpful(self, world: FastWorld) -> set[int]:
        """The facts of h_FF's relaxed plan (for the positive goal atoms) that one applicable
        action reaches: an action adding one of them is *helpful* (:mod:`sinergy.gp.local`).
        Empty under h_add, and when the relaxation reaches no open goal."""
        out: set[int] = set()
        if self.ff:
            positive = [f for _, _, fids in self.goal.groups for f in fids]
            self.relaxed.h_add(world.facts, positive, ff=True, helpful=out)
        return out


def fitness_of(task: Task, kind: str = "goals") -> Fitness:
    """The fitness ``kind`` (:data:`FITNESS`) of ``task``'s goal. ``auto``: h_FF for a PDDL
    domain (the goals' own, with a warning, when its relaxed task is too large), the goals' own
    for a Python domain."""
    exact = GoalEvaluator(task.goal)
    if kind == "auto":
        if not all(isinstance(op.body, Interpreted) for op in task.operators):
            return exact
        try:
            return HeuristicEvaluator(task, "hff", exact)
        except InputError as error:
            why = str(error).removeprefix("--fitness hadd/hff: ").replace("; use --fitness goals", "")
            warnings.warn(f"no h_FF fitness: {why}; the goals' own fitness instead", SinergyWarning, stacklevel=2)
            return exact
    if kind == "goals":
        return exact
    if kind not in FITNESS:
        raise InputError(f"unknown fitness {kind!r} (known: {', '.join(FITNESS)})")
    return HeuristicEvaluator(task, kind, exact)
