"""h_add, h_max and h_FF on the delete relaxation, computed lifted: no ground relaxed task.

Corrêa, Francès, Pommerening and Helmert (ICAPS 2021, "Delete-relaxation heuristics for lifted
classical planning"; Powerlifted's ``datalog/`` is their implementation): every action schema
becomes Datalog rules, and each state's heuristic is the weighted least fixpoint of those rules
over the state's true facts, evaluated cheapest fact first (Dijkstra over facts: a derived fact
costs its cheapest rule instance, an instance the sum — h_max: the maximum — of its body facts'
costs plus one). Nothing is ground beforehand, so no task is refused for its size; memory grows
with the facts a state's relaxation reaches, not with the task's ground actions.

**Rules.** A schema's precondition, in negation normal form, is relaxed (a negative dynamic
literal holds: deletes are ignored) and put in disjunctive normal form, one rule per alternative:
an ``or`` is exact (not the atoms common to its alternatives), an ``exists`` gives the rule more
body variables. Static atoms are joined against the problem's static facts, ``=`` and negated
static atoms are checks on bound variables. Each adding effect group is a rule of its own: a
``when`` adds its condition to the body, a ``forall`` effect its variables. A ``forall`` in a
precondition or condition cannot be a join; it is ground **per rule instance** when an instance
is reached, lazily and remembered (its static atoms decided for the instance's objects, its
dynamic atoms become more facts the instance waits for). Inside such a ground ``forall`` a
disjunction of dynamic facts needs what all its alternatives need (the facts common to them), a
sound relaxation: it never makes a reachable fact unreachable. An alternative count past
:data:`MAX_ALTERNATIVES` is treated the same way.

**Joins** (Powerlifted's join trees). A rule's body atoms are ordered greedily (a dynamic atom
first, then atoms sharing bound variables, checks as soon as their variables are bound) and cut
into stages: each stage joins the previous stage's intermediate facts with one dynamic atom,
extends the binding through static tables, and *projects* onto the variables still needed, an
intermediate fact of its own. So logistics' ``drive`` (``at ?t ?from``, ``in-city ?from ?c``,
``in-city ?to ?c``) reaches ``(?t ?c)`` once per city instead of once per pair of locations.
Projection keeps h_add and h_max exact (the projected variable appears in no later atom, so the
minimum over it distributes). A first atom that its stage only tests is joined directly (no
copy of its facts), and no copy is made where only tests follow. Each stage is generated Python
code (nested loops over dictionaries keyed by the bound arguments, static tests before a loop),
compiled once per task and set of goal predicates: only the rules whose heads the goals need
(backwards through rule bodies, by predicate) are generated.

**Less work per state.** The state's facts are filed first; then only the stages they start
themselves run for them (a join's other side is reached later and finds them). Once every goal
has a cost, the largest, ``B``, bounds them all: a fact costing ``B`` or more is never needed, so
it is not pushed, and a join's loop stops there (reached facts are filed cheapest first). On
blocksworld with 1,100 blocks this cut h_add from 4 s to 0.04 s a state.

**h_FF.** Every derived fact remembers its best achiever (stage, binding, the two facts joined);
the relaxed plan follows them back through the intermediate facts to the ground action (all its
parameters) and its ground precondition. Costs equal the ground relaxation's
(:class:`sinergy.gp.heuristics.RelaxedTask`) wherever that one is exact: a fact shared by two
body atoms counts once, as in a ground precondition set.
"""

from __future__ import annotations

import bisect
import heapq
import itertools
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

from ..compile.interpret import Interpreted
from ..compile.task import Task
from ..errors import InputError
from ..model.formulas import And, Atom, Exists, ForAll, Formula, Not, Or, free_variables, nnf, relevant_variables
from ..model.schema import EQUALITY, EffectForAll, Literal, When, members

__all__ = ["LiftedRelaxation", "MAX_ALTERNATIVES"]

MAX_ALTERNATIVES = 64
"""The most disjunctive-normal-form alternatives one rule body is split into; a formula that
would give more is relaxed as a ground ``forall`` is (the facts common to its alternatives)."""

_INF = float("inf")

Arg = str | int  # a variable ("?x") or an object id
Leaf = tuple[Any, ...]


@dataclass
class _Rule:
    """One rule: an action schema's alternative and effect group."""

    schema: int
    name: str
    params: tuple[str, ...]
    types: dict[str, str]
    dynamic: list[tuple[str, tuple[Arg, ...]]]
    static: list[tuple[str, tuple[Arg, ...]]]
    checks: list[Leaf]  # ("eq"|"neq", a, b) and ("neg", predicate, args)
    residual: list[tuple[Formula, dict[str, Arg]]]  # ground foralls, with the rule's renaming
    heads: list[tuple[str, tuple[Arg, ...]]]


@dataclass
class _Stage:
    rule: _Rule
    rid: int
    left: tuple[int, tuple[str, ...]] | None  # intermediate relation id and its variables
    right: tuple[str, tuple[Arg, ...]] | None  # a dynamic atom
    left_atom: tuple[str, tuple[Arg, ...]] | None = None  # or, instead of ``left``, a dynamic atom
    statics: list[tuple[str, tuple[Arg, ...]]] = field(default_factory=list)
    out: tuple[int, tuple[str, ...]] | None = None  # intermediate produced, None: the rule's heads
    dupes: list[tuple[Arg, ...]] = field(default_factory=list)  # earlier atoms of right's predicate
    variables: tuple[str, ...] = ()  # the binding recorded for h_FF (set by the generator)
    sid: int = 0
    params: tuple[int, ...] | None = None  # final stage: each action parameter's place in the binding


def _subst(f: Formula, m: dict[str, str]) -> Formula:
    if not m:
        return f
    if isinstance(f, Atom):
        return Atom(f.predicate, tuple(m.get(a, a) for a in f.args), f.line)
    if isinstance(f, Not):
        return Not(_subst(f.body, m), f.line)
    if isinstance(f, And | Or):
        return type(f)(tuple(_subst(p, m) for p in f.parts), f.line)
    inner = {k: v for k, v in m.items() if k not in {x for x, _ in f.variables}}
    return type(f)(f.variables, _subst(f.body, inner), f.line)


def _subst_effects(items: Sequence[Any], m: dict[str, str]) -> list[Any]:
    out: list[Any] = []
    for e in items:
        if isinstance(e, Literal):
            if e.positive:
                out.append(Literal(_subst(e.atom, m), True))  # type: ignore[arg-type]
        elif isinstance(e, When):
            out.append(When(_subst(e.condition, m), tuple(_subst_effects(e.effects, m)), e.line))
        elif isinstance(e, EffectForAll):
            inner = {k: v for k, v in m.items() if k not in {x for x, _ in e.variables}}
            out.append(EffectForAll(e.variables, tuple(_subst_effects(e.effects, inner)), e.line))
    return out


class _Compiler:
    """A task's action schemas as rules (see the module docstring)."""

    def __init__(self, task: Task) -> None:
        self.task = task
        self.domain = task.domain
        self._fresh = itertools.count()
        self.rules: list[_Rule] = []
        for index, op in enumerate(task.operators):
            body = op.body
            if not isinstance(body, Interpreted):
                raise InputError(
                    f"the lifted relaxation needs a PDDL domain (operator {op.name} of {self.domain.name}"
                    " is Python code)"
                )
            self._schema(index, body.schema)

    def ranges(self, type_name: str) -> list[tuple[int, int]]:
        spans = sorted(self.task.type_range[t] for t in members(self.domain, type_name))
        out: list[tuple[int, int]] = []
        for lo, hi in spans:
            if lo >= hi:
                continue
            if out and lo <= out[-1][1]:
                out[-1] = (out[-1][0], max(hi, out[-1][1]))
            else:
                out.append((lo, hi))
        return out

    def is_static(self, predicate: str) -> bool:
        return predicate == EQUALITY or self.domain.predicates[predicate].static

    def _arg(self, a: str) -> Arg:
        return a if a.startswith("?") else self.task.object_id[a]

    def _var(self, v: str) -> str:
        return f"{v}#{next(self._fresh)}"

    def _trivial(self, f: Formula) -> bool:
        """Whether ``f`` holds in every relaxed state whatever the binding (only negated dynamic atoms)."""
        if isinstance(f, Not):
            return isinstance(f.body, Atom) and not self.is_static(f.body.predicate)
        if isinstance(f, And):
            return all(self._trivial(p) for p in f.parts)
        if isinstance(f, Or):
            return any(self._trivial(p) for p in f.parts)
        if isinstance(f, ForAll):
            return self._trivial(f.body)
        return False

    def dnf(self, f: Formula, renaming: dict[str, Arg]) -> list[tuple[Leaf, ...]]:
        """The relaxed alternatives of ``f`` (negation normal form), each a tuple of leaves."""
        if isinstance(f, Atom):
            args = tuple(self._arg(a) for a in f.args)
            if f.predicate == EQUALITY:
                return [(("eq", *args),)]
            return [(("atom", f.predicate, args),)]
        if isinstance(f, Not):
            a = f.body
            assert isinstance(a, Atom), "negation normal form"
            args = tuple(self._arg(x) for x in a.args)
            if a.predicate == EQUALITY:
                return [(("neq", *args),)]
            return [(("neg", a.predicate, args),)] if self.is_static(a.predicate) else [()]
        if isinstance(f, And):
            out: list[tuple[Leaf, ...]] = [()]
            for part in f.parts:
                alternatives = self.dnf(part, renaming)
                out = [x + y for x in out for y in alternatives]
                if len(out) > MAX_ALTERNATIVES:
                    return [(("res", f),)]
            return out
        if isinstance(f, Or):
            out = [alt for part in f.parts for alt in self.dnf(part, renaming)]
            return out if len(out) <= MAX_ALTERNATIVES else [(("res", f),)]
        if isinstance(f, Exists):
            used, unused = relevant_variables(f)
            if any(not self.ranges(t) for _, t in unused):
                return []
            m = {v: self._var(v) for v, _ in used}
            body = _subst(f.body, m)
            head = tuple(("var", m[v], t) for v, t in used)
            return [head + alt for alt in self.dnf(body, renaming)]
        assert isinstance(f, ForAll)
        return [()] if self._trivial(f.body) else [(("res", f),)]

    def _groups(
        self, items: Sequence[Any], variables: tuple[tuple[str, str], ...], conditions: tuple[Formula, ...]
    ) -> Iterator[tuple[tuple[tuple[str, str], ...], tuple[Formula, ...], list[Atom]]]:
        heads = [e.atom for e in items if isinstance(e, Literal) and e.positive]
        if heads:
            yield variables, conditions, heads
        for e in items:
            if isinstance(e, When):
                yield from self._groups(e.effects, variables, (*conditions, e.condition))
            elif isinstance(e, EffectForAll):
                m = {v: self._var(v) for v, _ in e.variables}
                inner = _subst_effects(e.effects, m)
                yield from self._groups(inner, variables + tuple((m[v], t) for v, t in e.variables), conditions)

    def _schema(self, index: int, schema: Any) -> None:
        params = tuple(v for v, _ in schema.params)
        if any(not self.ranges(t) for _, t in schema.params):
            return  # no ground action at all
        for variables, conditions, heads in self._groups(_subst_effects(schema.effects, {}), (), ()):
            if any(not self.ranges(t) for _, t in variables):
                continue
            body = nnf(And((schema.precondition, *conditions)))
            for alternative in self.dnf(body, {}):
                rule = self._rule(index, schema, params, dict(schema.params) | dict(variables), alternative, heads)
                if rule is not None:
                    self.rules.append(rule)

    def _rule(
        self,
        index: int,
        schema: Any,
        params: tuple[str, ...],
        types: dict[str, str],
        leaves: tuple[Leaf, ...],
        heads: list[Atom],
    ) -> _Rule | None:
        types = dict(types)
        rule = _Rule(index, schema.name, params, types, [], [], [], [], [])
        for leaf in leaves:
            kind = leaf[0]
            if kind == "var":
                types[leaf[1]] = leaf[2]
            elif kind == "atom":
                target = rule.static if self.is_static(leaf[1]) else rule.dynamic
                if (leaf[1], leaf[2]) not in target:
                    target.append((leaf[1], leaf[2]))
            elif kind == "res":
                rule.residual.append((leaf[1], {}))
            elif kind in ("eq", "neq") and isinstance(leaf[1], int) and isinstance(leaf[2], int):
                if (leaf[1] == leaf[2]) != (kind == "eq"):
                    return None
            elif leaf not in rule.checks:
                rule.checks.append(leaf)
        for a in heads:
            rule.heads.append((a.predicate, tuple(self._arg(x) for x in a.args)))
        return rule


def _predicates(f: Formula) -> set[str]:
    if isinstance(f, Atom):
        return {f.predicate}
    if isinstance(f, Not | Exists | ForAll):
        return _predicates(f.body)
    return set().union(*(_predicates(p) for p in f.parts))


def _vars(args: Sequence[Arg]) -> set[str]:
    return {a for a in args if isinstance(a, str)}


def _check_vars(c: Leaf) -> set[str]:
    return _vars(c[1:]) if c[0] in ("eq", "neq") else _vars(c[2])


def _residual_vars(rule: _Rule) -> set[str]:
    out: set[str] = set()
    for f, _ in rule.residual:
        out |= free_variables(f)
    return out


def _order(rule: _Rule) -> list[tuple[bool, str, tuple[Arg, ...]]]:
    """The rule's body atoms (dynamic?, predicate, args) in join order: the dynamic atom with the
    most variables first; then, by preference, atoms whose variables are all bound (checks),
    static atoms sharing a bound variable, dynamic ones sharing one, and the rest."""
    atoms = [(True, p, a) for p, a in rule.dynamic] + [(False, p, a) for p, a in rule.static]
    if not atoms:
        return []
    dyn = [x for x in atoms if x[0]]
    first = max(dyn, key=lambda x: len(_vars(x[2]))) if dyn else atoms[0]
    order = [first]
    left = [x for x in atoms if x is not first]
    bound = _vars(first[2])
    while left:

        def score(x: tuple[bool, str, tuple[Arg, ...]], bound: set[str] = bound) -> tuple[int, int]:
            vs = _vars(x[2])
            shared = len(vs & bound)
            if vs <= bound:
                return (0 if not x[0] else 1, 0)
            if shared:
                return (2 if not x[0] else 3, -shared)
            return (4 if not x[0] else 5, 0)

        nxt = min(left, key=score)
        left.remove(nxt)
        order.append(nxt)
        bound |= _vars(nxt[2])
    return order


def _plan(rule: _Rule, rid: int, relations: list[int]) -> list[_Stage]:
    """The rule's stages: a new stage before each dynamic atom after the first, and after an
    atom that leaves a bound variable no later step needs (projected away). ``relations``: the
    arities of the intermediate relations so far (appended to)."""
    order = _order(rule)
    keep_all = bool(rule.residual)
    final_needs = {v for _, args in rule.heads for v in _vars(args)} | _residual_vars(rule)
    check_vars = [_check_vars(c) for c in rule.checks]

    def needed_after(i: int, bound: set[str]) -> set[str]:
        need = set(final_needs)
        later = set()
        for x in order[i + 1 :]:
            later |= _vars(x[2])
        need |= later
        for vs in check_vars:
            if not vs <= bound:  # checked later: its variables are kept
                need |= vs
        # an earlier dynamic atom of the same predicate as a later one: kept to count a shared fact once
        for x in order[: i + 1]:
            if x[0] and any(y[0] and y[1] == x[1] for y in order[i + 1 :]):
                need |= _vars(x[2])
        return need

    stages: list[_Stage] = []
    stage = _Stage(rule, rid, None, None)
    bound: set[str] = set()
    seen_dynamic: list[tuple[str, tuple[Arg, ...]]] = []
    for i, (dynamic, p, args) in enumerate(order):
        if dynamic:
            first = stage.right
            if (
                stage.left is None
                and stage.left_atom is None
                and first is not None
                and all(_vars(a) <= _vars(first[1]) for _, a in stage.statics)
            ):
                # the first atom only filtered (no variable added, none projected away): the
                # join reads that atom's facts themselves, no intermediate copy of them
                stage = _Stage(rule, rid, None, None, left_atom=first, statics=stage.statics)
            elif stage.right is not None or stage.statics or (stage.left is None and i > 0):
                stage = _close(stage, stages, relations, tuple(sorted(bound)), rid)
            stage.right = (p, args)
            stage.dupes = [a for q, a in seen_dynamic if q == p]
            seen_dynamic.append((p, args))
        else:
            stage.statics.append((p, args))
        bound |= _vars(args)
        # projected only where a later atom binds more variables (a mere test needs no copy)
        if not keep_all and any(not _vars(x[2]) <= bound for x in order[i + 1 :]):
            kept = bound & needed_after(i, bound)
            if kept != bound:
                bound = kept
                stage = _close(stage, stages, relations, tuple(sorted(bound)), rid)
    stages.append(stage)
    return stages


def _close(stage: _Stage, stages: list[_Stage], relations: list[int], variables: tuple[str, ...], rid: int) -> _Stage:
    rel = len(relations)
    relations.append(len(variables))
    stage.out = (rel, variables)
    stages.append(stage)
    return _Stage(stage.rule, rid, (rel, variables), None)


class LiftedRelaxation:
    """The delete relaxation of ``task`` as rules evaluated per state (module docstring).

    ``actions``: kept for the interface of :class:`sinergy.gp.heuristics.RelaxedTask` (empty:
    nothing is ground)."""

    preferred_operators = True
    """:meth:`h_add` fills ``actions``: the relaxed plan's actions applicable in the state."""

    def __init__(self, task: Task) -> None:
        if task.domain.axioms:  # its rules would not derive them: every derived goal a false dead end
            raise InputError(f"the lifted relaxation has no rules for {task.domain.name}'s derived predicates")
        self.task = task
        self.actions: list[str] = []
        compiler = _Compiler(task)
        self._compiler = compiler
        self.rules = compiler.rules
        arities: list[int] = []
        self.stages: list[_Stage] = []
        for rid, rule in enumerate(self.rules):
            for st in _plan(rule, rid, arities):
                st.sid = len(self.stages)
                self.stages.append(st)
        self.n_objects = max(1, len(task.names))
        self.n_facts = task.n_facts
        self.rel_offset: list[int] = []
        offset = self.n_facts
        for k in arities:
            self.rel_offset.append(offset)
            offset += self.n_objects**k
        self._handler_of = {p.name: p.index for p in task.domain.predicates.values()}
        self._final_stage = {st.rid: st.sid for st in self.stages if st.out is None}
        self._arities = arities
        dynamic = sorted(
            (lay.offset, lay.predicate.name) for lay in task.layouts if not lay.predicate.static and lay.size
        )
        self._offsets = [o for o, _ in dynamic]
        self._offset_names = [n for _, n in dynamic]
        self._programs: dict[frozenset[str], Any] = {}
        self._by_goals: dict[tuple[int, ...], Any] = {}
        self.sources: dict[str, str] = {}  # the last generated code, by mode (for inspection)
        self._decoded: dict[int, tuple[int, ...]] = {}
        self._residual_memo: dict[tuple[int, tuple[int, ...]], frozenset[int] | None] = {}
        self._instances: dict[tuple[int, tuple[int, ...]], tuple[Any, ...]] = {}
        # stop once every fact left costs B - 1 or more (:meth:`_evaluate`); False: pop the heap
        # down to the last open goal, as before (the reference the tests and benchmarks compare)
        self.stop_early = True

    # -- the rules a goal needs -----------------------------------------------------------------
    def _program(self, goals: Sequence[int]) -> Any:
        """The generated code (factories, readers) of the rules relevant to ``goals``: those with
        a head of a predicate the goals' predicates need, backwards through rule bodies (a
        predicate-level relevance analysis: the ground relaxation prunes its units the same way,
        fact by fact), built once per set of goal predicates."""
        key = tuple(goals)
        found = self._by_goals.get(key)
        if found is not None:
            return found
        wanted = {self._offset_names[bisect.bisect_right(self._offsets, g) - 1] for g in goals}
        relevant = set(wanted)
        while True:
            more = set(relevant)
            for rule in self.rules:
                if any(p in relevant for p, _ in rule.heads):
                    more.update(p for p, _ in rule.dynamic)
                    for f, _ in rule.residual:
                        more.update(_predicates(f))
            if more == relevant:
                break
            relevant = more
        preds = frozenset(relevant)
        program = self._programs.get(preds)
        if program is None:
            keep = {rid for rid, rule in enumerate(self.rules) if any(p in preds for p, _ in rule.heads)}
            program = self._programs[preds] = _Generator(self, self._arities, keep, preds).build()
            for st in self.stages:  # where a final stage's binding holds each parameter, if it does
                if st.out is None and all(p in st.variables for p in st.rule.params):
                    st.params = tuple(st.variables.index(p) for p in st.rule.params)
        if len(self._by_goals) > 256:
            self._by_goals.clear()
        self._by_goals[key] = program
        return program

    # -- evaluation ---------------------------------------------------------------------------
    def _true_facts(
        self, facts: bytes | bytearray, readers: list[tuple[int, Any, int, int]]
    ) -> Iterator[tuple[int, tuple[int, ...], int]]:
        decoded = self._decoded
        find = facts.find
        for handler_index, predicate, start, end in readers:
            k = find(1, start, end)
            while k >= 0:
                args = decoded.get(k)
                if args is None:
                    args = decoded[k] = self.task.fact_args(predicate, k)
                yield handler_index, args, k
                k = find(1, k + 1, end)

    def _evaluate(
        self, facts: bytes | bytearray, goals: Sequence[int], mode: str
    ) -> tuple[float, dict[int, float], dict[int, Any], list[int]]:
        open_goals = [g for g in goals if not facts[g]]
        if not open_goals:
            return 0.0, {}, {}, []
        cost: dict[int, float] = {}
        best: dict[int, Any] = {}
        heap: list[tuple[float, int, int, tuple[int, ...]]] = []
        done: set[int] = set()
        waiting: dict[int, list[list[Any]]] = {}
        fire = self._residual_firing(facts, cost, heap, best, done, waiting, mode)
        factories, readers = self._program(goals)
        make = factories[mode]
        # bound[0]: B - 1 once every open goal has a cost, B the largest then (see _Generator)
        bound = [_INF]
        handlers, start, filers, starters = make(facts, cost, heap, best, fire, frozenset(open_goals), done, bound)
        true = list(self._true_facts(facts, readers))
        for h, args, fid in true:
            filers[h](args, fid, 0.0)
        start()
        for h, args, fid in true:
            starters[h](args, fid, 0.0)
        wanted = set(open_goals)
        remaining = len(wanted)
        pop = heapq.heappop
        stop = bound if self.stop_early else [_INF]
        while heap:
            c, f, h, a = pop(heap)
            if c >= stop[0]:
                # every fact left costs B - 1 or more, so all it derives costs B or more: no goal
                # (each costs B at most) can improve, and the goals' costs and achievers are final
                # (on logistics with 1,000 locations, ~4,000 unloads of other packages at the
                # goal's cost were popped and handled for nothing)
                remaining = 0
                break
            if f in done:
                continue
            done.add(f)
            if f in wanted:
                remaining -= 1
                if not remaining:
                    break
            if waiting:
                entries = waiting.pop(f, None)
                if entries:
                    for entry in entries:
                        entry[0] -= 1
                        if entry[0] == 0:
                            fire(entry[1], entry[2], False)
            handlers[h](a, f, c)
        if remaining:
            return _INF, cost, best, open_goals
        if mode == "max":
            return max(cost[g] for g in open_goals), cost, best, open_goals
        return sum(cost[g] for g in open_goals), cost, best, open_goals

    def h_add(
        self,
        facts: bytes | bytearray,
        goals: Sequence[int],
        *,
        ff: bool = False,
        helpful: set[int] | None = None,
        actions: set[tuple[int, tuple[int, ...]]] | None = None,
    ) -> float:
        """h_add of ``goals`` from ``facts`` (or, ``ff``, the number of distinct ground actions of
        the relaxed plan its best achievers give: h_FF); ``inf`` when a goal is unreachable.
        ``helpful`` (with ``ff``) receives the relaxed plan's facts that an action applicable in
        ``facts`` adds; ``actions`` (with ``ff``) those actions themselves — the relaxed plan's
        actions whose relaxed precondition holds in ``facts``, FD's preferred operators — as
        (index into the task's operators, object ids)."""
        h, _, best, open_goals = self._evaluate(facts, goals, "add")
        if not ff or h == _INF or not open_goals:
            return h
        chosen = set()
        for key, pres, f in self._relaxed_plan(facts, best, open_goals):
            chosen.add(key)
            if (helpful is not None or actions is not None) and all(facts[g] for g in pres):
                if helpful is not None:
                    helpful.add(f)
                if actions is not None:
                    actions.add(key)
        return float(len(chosen))

    def h_max(self, facts: bytes | bytearray, goals: Sequence[int]) -> float:
        """h_max of ``goals`` from ``facts`` (``inf``: some goal is unreachable, a dead end)."""
        return self._evaluate(facts, goals, "max")[0]

    def relaxed_plan(
        self, facts: bytes | bytearray, goals: Sequence[int]
    ) -> list[tuple[str, tuple[int, ...], int]] | None:
        """The h_FF relaxed plan as (ground action, its ground precondition facts, the fact it is
        the best achiever of), goals first; None when a goal is unreachable (for tests and
        inspection)."""
        h, _, best, open_goals = self._evaluate(facts, goals, "add")
        if h == _INF:
            return None
        return [(self.action_name(key), pres, f) for key, pres, f in self._relaxed_plan(facts, best, open_goals)]

    def action_name(self, key: tuple[int, tuple[int, ...]]) -> str:
        names = self.task.names
        op = self.task.operators[key[0]]
        schema = op.body.schema  # type: ignore[attr-defined]
        return "(" + " ".join((schema.name, *(names[o] for o in key[1]))) + ")"

    def _relaxed_plan(
        self, facts: bytes | bytearray, best: dict[int, Any], goals: Sequence[int]
    ) -> Iterator[tuple[tuple[int, tuple[int, ...]], tuple[int, ...], int]]:
        stack = list(goals)
        seen: set[int] = set()
        while stack:
            f = stack.pop()
            if f in seen or facts[f]:
                continue
            seen.add(f)
            key, pres = self._achiever(best, f)
            stack.extend(pres)
            yield key, pres, f

    def _achiever(self, best: dict[int, Any], f: int) -> tuple[tuple[int, tuple[int, ...]], tuple[int, ...]]:
        """The ground action and precondition facts of the rule instance that reached ``f`` best,
        its binding gathered back through the intermediate facts it joined."""
        sid, values, left, right = best[f]
        stage = self.stages[sid]
        if stage.params is not None and left != -2:  # the final stage binds every parameter
            key = (stage.rule.schema, tuple(map(values.__getitem__, stage.params)))
            if left == -1:
                return key, (right,) if right >= 0 else ()
            found = [right] if right >= 0 else []
            while left >= 0:
                if stage.left_atom is not None:  # left: the atom's own fact
                    found.append(left)
                    break
                sid, _, left, right = best[left]
                stage = self.stages[sid]
                if right >= 0:
                    found.append(right)
            return key, tuple(dict.fromkeys(found))
        binding = dict(zip(stage.variables, values))
        if left == -2:  # a rule with ground foralls: the instance's whole precondition recorded
            pres = list(right)
        else:
            pres = [right] if right >= 0 else []
            at = stage
            while left >= 0:
                if at.left_atom is not None:
                    pres.append(left)
                    break
                sid, values, left, right = best[left]
                at = self.stages[sid]
                binding.update(zip(at.variables, values))
                if right >= 0:
                    pres.append(right)
        rule = stage.rule
        params = tuple(binding[p] if p in binding else self._any_object(rule, p) for p in rule.params)
        return (rule.schema, params), tuple(dict.fromkeys(pres))

    def _any_object(self, rule: _Rule, variable: str) -> int:
        return self._compiler.ranges(rule.types[variable])[0][0]

    # -- ground foralls ----------------------------------------------------------------------
    def residual_needs(self, sid: int, values: tuple[int, ...]) -> frozenset[int] | None:
        """The dynamic facts the ground foralls of the rule whose final stage is ``sid`` need for
        the instance ``values`` (that stage's variables); None: they can never hold."""
        key = (sid, values)
        if key in self._residual_memo:
            return self._residual_memo[key]
        stage = self.stages[sid]
        rule = stage.rule
        env = dict(zip(stage.variables, values))
        need: set[int] = set()
        result: frozenset[int] | None = frozenset()
        for f, _ in rule.residual:
            got = _Needs(self, env).visit(f)
            if got is None:
                result = None
                break
            need |= got
        if result is not None:
            result = frozenset(need)
        if len(self._residual_memo) > 1_000_000:
            self._residual_memo.clear()
        self._residual_memo[key] = result
        return result

    def _residual_firing(
        self,
        facts: bytes | bytearray,
        cost: dict[int, float],
        heap: list[Any],
        best: dict[int, Any],
        done: set[int],
        waiting: dict[int, list[list[Any]]],
        mode: str,
    ) -> Callable[[int, tuple[int, ...], bool], None]:
        """``fire(sid, values, first)``: an instance of a rule with ground foralls (its final
        stage ``sid``), reached through its joins: it fires now if the foralls' facts are all
        reached, else (``first``) when the last one is."""
        push = heapq.heappush

        instances = self._instances

        def fire(sid: int, values: tuple[int, ...], first: bool) -> None:
            found = instances.get((sid, values))
            if found is None:
                found = instances[(sid, values)] = self._instance(sid, values)
            if not found:
                return  # the foralls never hold
            res, need, heads = found
            if first:  # wait for the foralls' facts not reached yet
                missing = [g for g in res if not facts[g] and g not in done]
                if missing:
                    entry = [len(missing), sid, values]
                    for g in missing:
                        waiting.setdefault(g, []).append(entry)
                    return
            costs = [0.0 if facts[g] else cost[g] for g in need]
            cu = (max(costs, default=0.0) if mode == "max" else sum(costs)) + 1.0
            for h, handler, args in heads:
                if not facts[h] and cu < cost.get(h, _INF):
                    cost[h] = cu
                    push(heap, (cu, h, handler, args))
                    best[h] = (sid, values, -2, need)

        return fire

    def _instance(self, sid: int, values: tuple[int, ...]) -> tuple[Any, ...]:
        """A ground-forall rule's instance, ground once: the foralls' facts, the whole
        precondition, the heads (id, handler, arguments); ``()`` when the foralls never hold."""
        if len(self._instances) > 1_000_000:
            self._instances.clear()
        res = self.residual_needs(sid, values)
        if res is None:
            return ()
        stage = self.stages[sid]
        rule = stage.rule
        env = dict(zip(stage.variables, values))
        body = [self._fid_of(p, args, env) for p, args in rule.dynamic]
        need = tuple(dict.fromkeys([b for b in body if b is not None] + sorted(res)))
        heads = []
        for p, args in rule.heads:
            h = self._fid_of(p, args, env)
            if h is not None:
                heads.append((h, self._handler_of[p], tuple(env[a] if isinstance(a, str) else a for a in args)))
        return res, need, heads

    def _fid_of(self, predicate: str, args: tuple[Arg, ...], env: dict[str, int]) -> int | None:
        p = self.task.domain.predicates[predicate]
        ids = tuple(env[a] if isinstance(a, str) else a for a in args)
        for o, t in zip(ids, p.params):
            if not any(lo <= o < hi for lo, hi in self._compiler.ranges(t)):
                return None
        return self.task.fact_id(p, ids)


class _Needs:
    """What a ground forall (or a relaxed-as-forall formula) needs for one binding: the dynamic
    facts, static atoms decided; None: it never holds. Negated dynamic atoms hold; a disjunction
    (an exists) needs what all its possible alternatives need."""

    def __init__(self, relaxation: LiftedRelaxation, env: dict[str, int]) -> None:
        self.r = relaxation
        self.task = relaxation.task
        self.env = env

    def _ids(self, args: tuple[str, ...], env: dict[str, int]) -> tuple[int, ...]:
        oid = self.task.object_id
        return tuple(env[a] if a.startswith("?") else oid[a] for a in args)

    def _static_true(self, a: Atom, env: dict[str, int]) -> bool:
        ids = self._ids(a.args, env)
        if a.predicate == EQUALITY:
            return ids[0] == ids[1]
        fid = self.r._fid_of(a.predicate, ids, {})
        return fid is not None and fid in self.task.static_facts

    def visit(self, f: Formula, env: dict[str, int] | None = None) -> frozenset[int] | None:
        env = self.env if env is None else env
        c = self.r._compiler
        if isinstance(f, Atom):
            if c.is_static(f.predicate):
                return frozenset() if self._static_true(f, env) else None
            fid = self.r._fid_of(f.predicate, self._ids(f.args, env), {})
            return None if fid is None else frozenset((fid,))
        if isinstance(f, Not):
            assert isinstance(f.body, Atom)
            if c.is_static(f.body.predicate):
                return None if self._static_true(f.body, env) else frozenset()
            return frozenset()
        if isinstance(f, And):
            return self._all((p, env) for p in f.parts)
        if isinstance(f, Or):
            return self._any(self.visit(p, env) for p in f.parts)
        used, unused = relevant_variables(f)
        inhabited = all(c.ranges(t) for _, t in unused)
        if isinstance(f, ForAll):
            if not inhabited:
                return frozenset()
            return self._all((f.body, b) for b in self._bindings(used, env))
        if not inhabited:
            return None
        return self._any(self.visit(f.body, b) for b in self._bindings(used, env))

    def _bindings(self, variables: Sequence[tuple[str, str]], env: dict[str, int]) -> Iterator[dict[str, int]]:
        c = self.r._compiler
        domains = [[(v, o) for lo, hi in c.ranges(t) for o in range(lo, hi)] for v, t in variables]
        for combo in itertools.product(*domains):
            yield {**env, **dict(combo)}

    def _all(self, parts: Iterator[tuple[Formula, dict[str, int]]]) -> frozenset[int] | None:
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


def _subset(inner: list[tuple[int, int]], outer: list[tuple[int, int]]) -> bool:
    """Whether the ids of the spans ``inner`` all lie in the spans ``outer``."""
    return all(any(lo2 <= lo and hi <= hi2 for lo2, hi2 in outer) for lo, hi in inner)


class _Block:
    """Python source under construction: nested ``if``/``for`` lines, each one level deeper."""

    def __init__(self, depth: int) -> None:
        self.lines: list[str] = []
        self.depth = depth

    def add(self, line: str) -> None:
        self.lines.append("    " * self.depth + line)

    def open(self, line: str) -> None:
        self.add(line)
        self.depth += 1


class _Generator:
    """The stages as Python source: one handler per relation (a dynamic predicate, an
    intermediate relation), called when one of its facts is reached at its final cost, which
    files the fact in the relation's indexes and runs every stage it triggers; and ``start``, the
    rules without dynamic atoms. Compiled once, for h_add (achievers recorded) and for h_max."""

    def __init__(self, relaxation: LiftedRelaxation, arities: list[int], keep: set[int], heads: frozenset[str]) -> None:
        self.r = relaxation
        self.keep = keep  # the rules generated
        self.heads = heads  # the head predicates pushed
        self.mode = "add"  # the factory being generated: "add" (achievers recorded) or "max"
        self.task = relaxation.task
        self.c = relaxation._compiler
        self.arities = arities
        self.n_preds = len(self.task.domain.predicates)
        self.globals: dict[str, Any] = {"push": heapq.heappush, "INF": _INF}
        self._constants: dict[Any, str] = {}
        self.indexes: dict[tuple[str, Any, tuple[int, ...]], int] = {}  # (kind, relation, key) -> id
        self._static_sets: dict[str, set[tuple[int, ...]]] = {}
        ids = self.task.object_id
        for fact in self.task.static_init:
            self._static_sets.setdefault(fact.predicate, set()).add(tuple(ids[a] for a in fact.args))
        self._gensym = itertools.count()

    # -- helpers -------------------------------------------------------------------------------
    def constant(self, key: Any, make: Callable[[], Any]) -> str:
        name = self._constants.get(key)
        if name is None:
            name = self._constants[key] = f"K{len(self._constants)}"
            self.globals[name] = make()
        return name

    def static_set(self, predicate: str) -> str:
        return self.constant(("set", predicate), lambda: frozenset(self._static_sets.get(predicate, ())))

    def member(self, predicate: str, values: list[str]) -> str:
        """A static atom's test: ``(x, y) in K`` (a unary predicate's set holds the ids themselves)."""
        if len(values) == 1:
            name = self.constant(
                ("set1", predicate), lambda: frozenset(a for (a,) in self._static_sets.get(predicate, ()))
            )
            return f"{values[0]} in {name}"
        return f"{self.tup(values)} in {self.static_set(predicate)}"

    def static_table(self, predicate: str, key: tuple[int, ...]) -> str:
        def make() -> dict[tuple[int, ...], list[tuple[int, ...]]]:
            table: dict[tuple[int, ...], list[tuple[int, ...]]] = {}
            for args in sorted(self._static_sets.get(predicate, ())):
                k = tuple(args[i] for i in key)
                table.setdefault(k, []).append(tuple(x for i, x in enumerate(args) if i not in key))
            return table

        return self.constant(("table", predicate, key), make)

    def index(self, kind: str, relation: Any, key: tuple[int, ...]) -> str:
        found = self.indexes.setdefault((kind, relation, key), len(self.indexes))
        return f"I{found}"

    def in_type(self, name: str, variable_type: str) -> str:
        spans = self.c.ranges(variable_type)
        return " or ".join(f"{lo} <= {name} < {hi}" for lo, hi in spans) or "False"

    def within(self, variable_type: str, ranges: list[tuple[int, int]]) -> bool:
        return _subset(self.c.ranges(variable_type), ranges)

    def param_ranges(self, predicate: str) -> list[list[tuple[int, int]]]:
        return [self.c.ranges(t) for t in self.task.domain.predicates[predicate].params]

    @staticmethod
    def tup(items: Sequence[str]) -> str:
        return "(" + "".join(f"{x}, " for x in items) + ")" if len(items) != 1 else f"({items[0]},)"

    # -- one stage, triggered one way ----------------------------------------------------------
    def bind(
        self,
        b: _Block,
        names: dict[str, str],
        rule: _Rule,
        args: Sequence[Arg],
        sources: Sequence[str],
        spans: Sequence[list[tuple[int, int]]],
    ) -> None:
        """Bind or test ``args`` (of an atom whose positions hold objects of ``spans``) against
        the expressions ``sources``: the first occurrence of a variable binds it (tested against
        its type where the position's is wider), a later one or a constant is tested."""
        for pos, (arg, src) in enumerate(zip(args, sources)):
            if isinstance(arg, int):
                b.open(f"if {src} == {arg}:")
            elif arg in names:
                b.open(f"if {src} == {names[arg]}:")
            else:
                name = names[arg] = f"v{next(self._gensym)}"
                b.add(f"{name} = {src}")
                if not _subset(spans[pos], self.c.ranges(rule.types[arg])):
                    b.open(f"if {self.in_type(name, rule.types[arg])}:")

    def value(self, names: dict[str, str], a: Arg) -> str:
        return str(a) if isinstance(a, int) else names[a]

    def checks(self, b: _Block, names: dict[str, str], rule: _Rule, pending: list[Leaf]) -> None:
        for c in list(pending):
            if not _check_vars(c) <= set(names):
                continue
            pending.remove(c)
            if c[0] == "eq":
                b.open(f"if {self.value(names, c[1])} == {self.value(names, c[2])}:")
            elif c[0] == "neq":
                b.open(f"if {self.value(names, c[1])} != {self.value(names, c[2])}:")
            else:
                b.open(f"if not {self.member(c[1], [self.value(names, a) for a in c[2]])}:")

    def tests(self, b: _Block, names: dict[str, str], stage: _Stage, pending: list[Leaf], tested: set[int]) -> None:
        """The checks and the static atoms (membership tests) whose variables are all bound, as
        early as that (before a join's loop: most facts a trigger reaches fail a type-like test)."""
        self.checks(b, names, stage.rule, pending)
        for n, (p, args) in enumerate(stage.statics):
            if n not in tested and _vars(args) <= set(names):
                tested.add(n)
                b.open(f"if {self.member(p, [self.value(names, a) for a in args])}:")

    def statics(self, b: _Block, names: dict[str, str], stage: _Stage, pending: list[Leaf], tested: set[int]) -> None:
        rule = stage.rule
        for n, (p, args) in enumerate(stage.statics):
            if n in tested:
                continue
            key = tuple(i for i, a in enumerate(args) if isinstance(a, int) or a in names)
            if len(key) == len(args):
                b.open(f"if {self.member(p, [self.value(names, a) for a in args])}:")
            else:
                free = [i for i in range(len(args)) if i not in key]
                loop = [f"s{next(self._gensym)}" for _ in free]
                table = self.static_table(p, key)
                b.open(
                    f"for {self.tup(loop)} in {table}.get({self.tup([self.value(names, args[i]) for i in key])}, ()):"
                )
                # a free position bound twice in one atom: the first binds, the second tests
                spans = self.param_ranges(p)
                self.bind(b, names, rule, [args[i] for i in free], loop, [spans[i] for i in free])
            self.checks(b, names, rule, pending)

    def block(self, stage: _Stage, trigger: str, mode: str, depth: int) -> list[str]:
        """The code a stage runs when ``trigger`` ("right", "left", "start") reaches a fact ``a``
        (arguments ``a0``…) with id ``f`` and cost ``c``."""
        rule = stage.rule
        b = _Block(depth)
        names: dict[str, str] = {}
        before = set(stage.left[1]) if stage.left is not None else None
        pending = [c for c in rule.checks if before is None or not _check_vars(c) <= before]
        left_id, right_id, cost = "-1", "-1", "0.0"
        tested: set[int] = set()
        if trigger == "right":
            assert stage.right is not None
            p, args = stage.right
            self.bind(b, names, rule, args, [f"a{i}" for i in range(len(args))], self.param_ranges(p))
            self.tests(b, names, stage, pending, tested)
            right_id, cost = "f", "c"
            if stage.left_atom is not None:
                self.probe(b, names, rule, stage.left_atom)
                left_id, cost = "g", self._join("d", "c", stage, names, mode)
            elif stage.left is not None:
                rel, lv = stage.left
                key = tuple(i for i, v in enumerate(lv) if v in names)
                free = [v for v in lv if v not in names]
                loop = [f"w{next(self._gensym)}" for _ in free]
                b.open(
                    f"for {self.tup([*loop, 'g', 'd'])} in {self.index('rel', rel, key)}.get("
                    f"{self.tup([names[lv[i]] for i in key])}, ()):"
                )
                names.update(zip(free, loop))
                left_id, cost = "g", self._join("d", "c", stage, names, mode)
        elif trigger == "left":
            if stage.left_atom is not None:
                p, args = stage.left_atom
                self.bind(b, names, rule, args, [f"a{i}" for i in range(len(args))], self.param_ranges(p))
            else:
                assert stage.left is not None
                for i, v in enumerate(stage.left[1]):
                    names[v] = f"a{i}"
            self.tests(b, names, stage, pending, tested)
            left_id, cost = "f", "c"
            if stage.right is not None:
                self.probe(b, names, rule, stage.right)
                right_id, cost = "g", self._join("c", "d", stage, names, mode)
        b.add(f"cu = {cost}")
        if "g" in (left_id, right_id) and not stage.dupes:
            # a reached relation's facts are filed in the order they are reached, cheapest first:
            # past B here, every later one is too, and nothing it gives is pushed
            b.add("if cu >= B1: break" if stage.out is not None else "if cu + 1.0 >= B: break")
        self.checks(b, names, rule, pending)
        self.statics(b, names, stage, pending, tested)
        self.output(b, names, stage, pending, left_id, right_id, mode)
        return b.lines

    def probe(self, b: _Block, names: dict[str, str], rule: _Rule, atom: tuple[str, tuple[Arg, ...]]) -> None:
        """Loop over the reached facts of a dynamic atom (``g``: id, ``d``: cost) that agree with
        the bound variables, binding the others."""
        p, args = atom
        key = tuple(i for i, a in enumerate(args) if isinstance(a, int) or a in names)
        free = [i for i in range(len(args)) if i not in key]
        loop = [f"w{next(self._gensym)}" for _ in free]
        b.open(
            f"for {self.tup([*loop, 'g', 'd'])} in {self.index('pred', p, key)}.get("
            f"{self.tup([self.value(names, args[i]) for i in key])}, ()):"
        )
        spans = self.param_ranges(p)
        self.bind(b, names, rule, [args[i] for i in free], loop, [spans[i] for i in free])

    def _join(self, left_cost: str, right_cost: str, stage: _Stage, names: dict[str, str], mode: str) -> str:
        if mode == "max":
            return f"{left_cost} if {left_cost} > {right_cost} else {right_cost}"
        if not stage.dupes:
            return f"{left_cost} + {right_cost}"
        assert stage.right is not None
        same = " or ".join(
            "("
            + " and ".join(f"{self.value(names, x)} == {self.value(names, y)}" for x, y in zip(d, stage.right[1]))
            + ")"
            for d in stage.dupes
        )
        return f"{left_cost} + (0.0 if {same or 'True'} else {right_cost})"

    def output(
        self, b: _Block, names: dict[str, str], stage: _Stage, pending: list[Leaf], left: str, right: str, mode: str
    ) -> None:
        if stage.out is not None:
            rel, ov = stage.out
            stage.variables = tuple(sorted(names))
            n = self.r.n_objects
            k = len(ov)
            terms = [f"{names[v]} * {n ** (k - 1 - i)}" for i, v in enumerate(ov)]
            b.add(f"i = {' + '.join([str(self.r.rel_offset[rel]), *terms])}")
            b.open("if cu < B1 and cu < cost_get(i, INF):")
            b.add("cost[i] = cu")
            if mode == "add":
                b.add(f"best[i] = ({stage.sid}, {self.tup([names[v] for v in stage.variables])}, {left}, {right})")
            # at the cost being popped, the fact is final (nothing cheaper is left): handled now,
            # not through the heap
            b.open("if cu == c:")
            b.add("done_add(i)")
            b.add(f"h{self.n_preds + rel}({self.tup([names[v] for v in ov])}, i, cu)")
            b.depth -= 1
            b.open("else:")
            b.add(f"push(heap, (cu, i, {self.n_preds + rel}, {self.tup([names[v] for v in ov])}))")
            return
        self.final(b, names, stage, pending, left, right)

    def final(
        self, b: _Block, names: dict[str, str], stage: _Stage, pending: list[Leaf], left: str, right: str
    ) -> None:
        """A rule's last stage: the variables no atom bound, over their types; the last checks;
        then the heads pushed at the instance's cost plus one (or, with ground foralls, ``fire``)."""
        rule = stage.rule
        wanted = {v for _, args in rule.heads for v in _vars(args)} | _residual_vars(rule)
        for c in pending:
            wanted |= _check_vars(c)
        for v in sorted(wanted - set(names)):
            name = names[v] = f"e{next(self._gensym)}"
            spans = self.c.ranges(rule.types[v])
            if len(spans) == 1:
                source = f"range({spans[0][0]}, {spans[0][1]})"
            else:
                objects = tuple(o for lo, hi in spans for o in range(lo, hi))
                source = self.constant(("span", objects), lambda objects=objects: objects)  # type: ignore[misc]
            b.open(f"for {name} in {source}:")
            self.checks(b, names, rule, pending)
        self.checks(b, names, rule, pending)
        assert not pending, pending
        stage.variables = tuple(sorted(names))
        values = self.tup([names[v] for v in stage.variables])
        if rule.residual:
            b.add(f"fire({stage.sid}, {values}, True)")
            return
        b.add("cw = cu + 1.0")
        for p, args in rule.heads:
            if p in self.heads:
                self.head(b, names, rule, p, args, f"best[h] = ({stage.sid}, {values}, {left}, {right})")

    def head(self, b: _Block, names: dict[str, str], rule: _Rule, p: str, args: tuple[Arg, ...], record: str) -> None:
        """Push the head ``(p args)`` at cost ``cw`` if that improves it (an argument whose variable's
        type is wider than the predicate's position tested first)."""
        depth = b.depth
        for a, allowed in zip(args, self.param_ranges(p)):
            if isinstance(a, str) and not self.within(rule.types[a], allowed):
                b.open("if " + " or ".join(f"{lo} <= {names[a]} < {hi}" for lo, hi in allowed) + ":")
        lay = self.task.layout(self.task.domain.predicates[p])
        terms = [f"{self.value(names, a)} * {s}" for a, s in zip(args, lay.strides)]
        b.add(f"h = {' + '.join([str(lay.base), *terms])}")
        b.open("if (cw < B1 or (cw < B and h in wanted)) and not facts[h] and cw < cost_get(h, INF):")
        b.add("cost[h] = cw")
        b.add("if h in wanted: rebound(h)")
        pushed = self.tup([self.value(names, a) for a in args])
        b.add(f"push(heap, (cw, h, {self.task.domain.predicates[p].index}, {pushed}))")
        if self.mode == "add":
            b.add(record)
        b.depth = depth

    # -- the whole ------------------------------------------------------------------------------
    def build(self) -> tuple[dict[str, Callable[..., Any]], list[tuple[int, Any, int, int]]]:
        triggers: dict[int, list[tuple[_Stage, str]]] = {}
        starts: list[_Stage] = []
        for st in self.r.stages:
            if st.rid not in self.keep:
                continue
            if st.right is not None:
                triggers.setdefault(self.task.domain.predicates[st.right[0]].index, []).append((st, "right"))
            if st.left is not None:
                triggers.setdefault(self.n_preds + st.left[0], []).append((st, "left"))
            if st.left_atom is not None:
                triggers.setdefault(self.task.domain.predicates[st.left_atom[0]].index, []).append((st, "left"))
            if st.right is None and st.left is None and st.left_atom is None:
                starts.append(st)
        factories = {mode: self._factory(mode, triggers, starts) for mode in ("add", "max")}
        readers = []
        for p in self.task.domain.predicates.values():
            if not p.static and p.index in triggers:
                lay = self.task.layout(p)
                readers.append((p.index, p, lay.offset, lay.offset + lay.size))
        return factories, readers

    def _factory(
        self, mode: str, triggers: dict[int, list[tuple[_Stage, str]]], starts: list[_Stage]
    ) -> Callable[..., Any]:
        self.mode = mode
        handlers: list[str] = []  # a fact reached at its cost, popped
        filers: list[str] = []  # a fact of the state, filed in its indexes
        starters: list[str] = []  # the same fact then, the stages it starts
        body: list[str] = []
        blocks: dict[int, list[str]] = {}
        # a fact of the state: filed first (all of them), then only the stages it starts itself
        # or as a join's first atom run for it — a join's other side comes later and finds it
        state_blocks: dict[int, list[str]] = {}
        for h, uses in sorted(triggers.items()):
            lines: list[str] = []
            for st, trigger in uses:
                code = self.block(st, trigger, mode, 2)
                lines += code
                alone = st.left is None and st.left_atom is None
                if alone or (trigger == "left" and st.left_atom is not None):
                    state_blocks.setdefault(h, []).extend(code)
            blocks[h] = lines
        start_lines: list[str] = ["        c = 0.0"]
        for st in starts:
            start_lines += self.block(st, "start", mode, 2)
        # the indexes each relation's reached facts are filed in (known once the blocks exist)
        arity = {}
        for p in self.task.domain.predicates.values():
            arity[p.index] = p.arity
        for rel, k in enumerate(self.arities):
            arity[self.n_preds + rel] = k
        for h in range(self.n_preds + len(self.arities)):
            inserts: list[str] = []
            for (kind, relation, key), n in self.indexes.items():
                hid = self.task.domain.predicates[relation].index if kind == "pred" else self.n_preds + relation
                if hid != h:
                    continue
                rest = [f"a{i}" for i in range(arity[h]) if i not in key]
                at = self.tup([f"a{i}" for i in key])
                entry = self.tup([*rest, "f", "c"])
                inserts += [
                    f"        t = I{n}.get({at})",
                    "        if t is None:",
                    f"            I{n}[{at}] = [{entry}]",
                    "        else:",
                    f"            t.append({entry})",
                ]
            unpack = [f"        {self.tup([f'a{i}' for i in range(arity[h])])} = a"] if arity[h] else []
            for prefix, names, lines in (("h", handlers, inserts + blocks.get(h, [])), ("f", filers, inserts),
                                         ("s", starters, state_blocks.get(h, []))):  # fmt: skip
                if not lines:
                    names.append("NOOP")
                    continue
                name = f"{prefix}{h}"
                names.append(name)
                body += [f"    def {name}(a, f, c):", *unpack, *lines, "        return"]
        # B: an upper bound on every open goal's cost once each has one (the largest tentative
        # cost when the last one got one; costs only fall, so each goal's stays at most B). A
        # goal improves only below B; anything derived from a fact costing x costs x + 1 or
        # more, so a fact that is not a goal is needed only below B1 = B - 1 (an intermediate
        # fact too): the others are not pushed
        head = [
            "def make(facts, cost, heap, best, fire, wanted, done, bound):",
            "    cost_get = cost.get",
            "    done_add = done.add",
            "    B = B1 = INF",
            "    known = set()",
            "    def rebound(h):",
            "        nonlocal B, B1",
            "        if h not in known:",
            "            known.add(h)",
            "            if len(known) == len(wanted):",
            "                B = max([cost_get(g, INF) for g in wanted])",
            "                B1 = B - 1.0",
            "                bound[0] = B1",
        ]
        head += [f"    I{n} = {{}}" for n in self.indexes.values()]
        source = "\n".join(
            [*head, *body, "    def start():", *start_lines, "        return",
             f"    return [{', '.join(handlers)}], start, [{', '.join(filers)}], [{', '.join(starters)}]", ""]
        )  # fmt: skip
        namespace = dict(self.globals)
        namespace["NOOP"] = lambda a, f, c: None
        exec(compile(source, f"<lifted relaxation: {mode}>", "exec"), namespace)
        self.r.sources[mode] = source
        make: Callable[..., Any] = namespace["make"]
        return make
