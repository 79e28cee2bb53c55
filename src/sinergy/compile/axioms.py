"""Derived predicates, ground: the rules of a compiled task as propagation over fact ids.

The rules of :mod:`sinergy.model.axioms` are ground once per task (the way Fast Downward's
translator grounds axioms, but without its reachability analysis): each head binding's body, in
negation normal form, with static atoms and equalities decided and quantifiers expanded over
their objects, becomes rules ``head <- l1 & ... & lk`` over literals on state fact ids. A
disjunction inside a conjunction gets an *auxiliary fact* of its own (one slot appended to the
state after the predicates' facts, shared by every rule that needs the same disjunction), as
FD's translator introduces new derived predicates; so nothing is expanded to a normal form.
Static conjuncts are tested while a quantifier's variables are bound, one at a time, so a
``(con ?z side1 ?y ?sy)`` prunes the bindings of ``?z`` before the rest of the body is ground.

:class:`GroundAxioms` evaluates them after every applied step (:meth:`GroundAxioms.close`):
stratum by stratum (the strongly connected components of the dependency graph, lower first),
the stratum's facts cleared, then counter-based forward chaining (a rule fires once its
literals on other strata hold, and its positive literals inside the stratum have all been
derived). Both are kept from one evaluation to the next: a stratum none of whose inputs
changed since the last evaluation keeps its facts (inputs compared as one big integer per
stratum: a C-speed test), and each rule's count of literals on other strata that fail is
updated from the facts that changed only, so an evaluation touches the rules that can fire,
not all of them. The plain meaning
(:func:`sinergy.model.axioms.close`) is the reference it is tested against.

:meth:`GroundAxioms.rules` gives the same rules to the delete relaxation (h_add, h_FF), each
with whether it is cyclic (reads its head back through the stratum's recursion), so that the
relaxation can negate them (:mod:`sinergy.heuristics.ground`); :func:`relaxed_axiom_units` gives
them as plain units ``body's positive literals -> head``, negative literals dropped.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator, Sequence
from typing import TYPE_CHECKING, Any

from ..errors import InputError
from ..model.axioms import Axiom, components, strata
from ..model.formulas import And, Atom, Exists, ForAll, Formula, Not, Or, free_variables, nnf, relevant_variables
from ..model.schema import EQUALITY, members

if TYPE_CHECKING:
    from .task import Task

__all__ = ["GroundAxioms", "ground_axioms", "relaxed_axiom_units", "MAX_AXIOM_NODES"]

MAX_AXIOM_NODES = 4_000_000
"""The most ground literals the rules of a task's derived predicates may take; past it the task
is refused (at compile time, with the number)."""

# ground formula nodes: True, False, a literal (fid, positive), ("and", parts), ("or", parts)
Node = Any
_TRUE: Node = True
_FALSE: Node = False


_AtomCode = tuple[bool | None, int, tuple[tuple[int, str | None, int, int, int], ...]]
_Producer = list[tuple[str, int, tuple[str, ...]]] | None
_Plan = tuple[list[list[Formula]], list[list[int]], list[_Producer], list[set[int]]]


class _TooMany(Exception):
    pass


class _Grounder:
    """Grounds rule bodies of one task into nodes (simplified: static atoms decided)."""

    def __init__(self, task: Task) -> None:
        self.task = task
        self.domain = task.domain
        self.size = 0
        self._order: dict[int, tuple[Formula, tuple[Formula, ...]]] = {}
        self._atoms: dict[int, tuple[Atom, _AtomCode]] = {}
        self._objects: dict[str, list[int]] = {}
        self._plans: dict[tuple[Any, ...], tuple[Formula, _Plan]] = {}

    def objects(self, type_name: str) -> list[int]:
        found = self._objects.get(type_name)
        if found is None:
            out: dict[int, None] = {}
            for t in members(self.domain, type_name):
                out.update(dict.fromkeys(self.task.objects(t)))
            found = self._objects[type_name] = list(out)
        return found

    def _code(self, a: Atom) -> _AtomCode:
        """An atom's fact id as ``base + Σ object · stride`` (as the relaxation's grounding lays
        atoms out): (static, or None for an equality; base; per argument (stride, its variable
        or None, its object when constant, its type's id range)), worked out once per atom: a
        large task asks for some 600,000 literals."""
        task = self.task
        if a.predicate == EQUALITY:
            return None, 0, tuple((0, x if x[0] == "?" else None, task.object_id.get(x, -1), 0, 0) for x in a.args)
        p = self.domain.predicates[a.predicate]
        lay = task.layout(p)
        terms = []
        for x, t, stride in zip(a.args, p.params, lay.strides):
            lo, hi = task.type_range[t]
            var = x if x[0] == "?" else None
            terms.append((stride, var, 0 if var else task.object_id[x], lo, hi))
        return p.static, lay.base, tuple(terms)

    def literal(self, a: Atom, env: dict[str, int], positive: bool) -> Node:
        found = self._atoms.get(id(a))
        if found is None or found[0] is not a:
            found = self._atoms[id(a)] = (a, self._code(a))
        static, fid, terms = found[1]
        if static is None:  # an equality
            (_, v, o, _, _), (_, w, q, _, _) = terms
            same = (env[v] if v is not None else o) == (env[w] if w is not None else q)
            return _TRUE if same == positive else _FALSE
        for stride, var, o, lo, hi in terms:
            if var is not None:
                o = env[var]
            if not lo <= o < hi:  # outside the predicate's type: the atom is false
                return _FALSE if positive else _TRUE
            fid += o * stride
        if static:
            return _TRUE if (fid in self.task.static_facts) == positive else _FALSE
        self.size += 1
        if self.size > MAX_AXIOM_NODES:
            raise _TooMany
        return (fid, positive)

    def _ordered(self, f: And | Or) -> tuple[Formula, ...]:
        """``f``'s parts, static literals first, then compound ones, dynamic literals last: a
        part decided false (true under ``or``) ends the grounding of the rest, and dynamic
        literals are the ones that cost."""
        found = self._order.get(id(f))
        if found is None or found[0] is not f:

            def rank(part: Formula) -> int:
                if self._is_static(part):
                    return 0
                return 2 if isinstance(part, Atom | Not) and isinstance(getattr(part, "body", part), Atom) else 1

            found = self._order[id(f)] = (f, tuple(sorted(f.parts, key=rank)))
        return found[1]

    def ground(self, f: Formula, env: dict[str, int]) -> Node:
        match f:
            case Atom():
                return self.literal(f, env, True)
            case Not(Atom() as a):
                return self.literal(a, env, False)
            case And():
                return _junction("and", (self.ground(p, env) for p in self._ordered(f)))
            case Or():
                return _junction("or", (self.ground(p, env) for p in self._ordered(f)))
            case Exists():
                used, unused = relevant_variables(f)
                if not all(self.objects(t) for _, t in unused):
                    return _FALSE
                return _junction("or", (self.ground(f.body, b) for b in self.bindings(used, f.body, env, True)))
            case ForAll():
                used, unused = relevant_variables(f)
                if not all(self.objects(t) for _, t in unused):
                    return _TRUE
                return _junction("and", (self.ground(f.body, b) for b in self.bindings(used, f.body, env, False)))
        raise AssertionError(f"not in negation normal form: {f!r}")  # pragma: no cover

    def bindings(
        self, variables: Sequence[tuple[str, str]], body: Formula, env: dict[str, int], conjunctive: bool
    ) -> Iterator[dict[str, int]]:
        """The bindings of ``variables`` extending ``env``, pruned by static parts of ``body``:
        under ``exists`` (``conjunctive``) a binding that falsifies a static conjunct of the body
        is skipped; under ``forall`` one that makes a static disjunct true (its instance is true)."""
        names = [v for v, _ in variables]
        if len(set(names)) != len(names):
            yield from self._plain(variables, env)
            return
        key = (id(body), tuple(variables), frozenset(env), conjunctive)
        found = self._plans.get(key)
        if found is None or found[0] is not body:
            found = self._plans[key] = (body, self._plan(variables, body, set(env), conjunctive))
        levels, domains, producers, members = found[1]
        want = _TRUE if conjunctive else _FALSE

        def values(i: int, b: dict[str, int]) -> Sequence[int]:
            alternatives = producers[i]
            if alternatives is None:
                return domains[i]
            out: set[int] = set()
            ids = self.task.object_id
            for predicate, position, args in alternatives:
                key = tuple(b[a] if a[0] == "?" else ids[a] for k, a in enumerate(args) if k != position)
                out.update(self.task.static_index.get(predicate, position).get(key, ()))
            return sorted(out & members[i])

        def extend(i: int, b: dict[str, int]) -> Iterator[dict[str, int]]:
            if any(self.ground(c, b) is not want for c in levels[i]):
                return
            if i == len(names):
                yield b
                return
            for o in values(i, b):
                yield from extend(i + 1, {**b, names[i]: o})

        yield from extend(0, dict(env))

    def _plan(self, variables: Sequence[tuple[str, str]], body: Formula, bound: set[str], conjunctive: bool) -> _Plan:
        """How :meth:`bindings` binds ``variables`` (the same for every binding of the variables
        bound before, ``bound``, so worked out once: psr-large's ``upstream`` asks 190,000
        times): the static parts of ``body`` tested after each variable, the variables' objects,
        where their values come from (:meth:`_producers`), and the objects as sets."""
        names = [v for v, _ in variables]
        parts = _top(body, And if conjunctive else Or)
        levels: list[list[Formula]] = [[] for _ in range(len(names) + 1)]
        for c in parts:
            if self._is_static(c):
                free = free_variables(c)
                levels[max((i + 1 for i, v in enumerate(names) if v in free), default=0)].append(c)
        domains = [self.objects(t) for _, t in variables]
        producers: list[_Producer] = self._producers(parts, names, bound) if conjunctive else [None] * len(names)
        return levels, domains, producers, [set(d) for d in domains]

    def _producers(
        self, parts: Sequence[Formula], names: Sequence[str], bound: set[str]
    ) -> list[list[tuple[str, int, tuple[str, ...]]] | None]:
        """Per variable of an ``exists`` (in binding order), where its values can come from: a
        static atom of the body's conjunction with the variable once and every other argument
        bound before it, or a disjunction each of whose alternatives has one (the union of
        theirs); the values are read from the task's index of static facts. None: every object
        of its type."""
        out: list[list[tuple[str, int, tuple[str, ...]]] | None] = []
        for i, v in enumerate(names):
            known = bound | set(names[:i])

            def producer(f: Formula, v: str = v, known: set[str] = known) -> tuple[str, int, tuple[str, ...]] | None:
                for c in _top(f, And):
                    if (
                        isinstance(c, Atom)
                        and self._is_static(c)
                        and c.predicate != EQUALITY
                        and c.args.count(v) == 1
                        and all(a == v or a[0] != "?" or a in known for a in c.args)
                    ):
                        return (c.predicate, c.args.index(v), c.args)
                return None

            found: list[tuple[str, int, tuple[str, ...]]] | None = None
            for part in parts:
                if isinstance(part, Or):
                    alternatives = [producer(alt) for alt in part.parts]
                    if all(a is not None for a in alternatives):
                        found = [a for a in alternatives if a is not None]
                        break
                else:
                    single = producer(part)
                    if single is not None:
                        found = [single]
                        break
            out.append(found)
        return out

    def _plain(self, variables: Sequence[tuple[str, str]], env: dict[str, int]) -> Iterator[dict[str, int]]:
        names = [v for v, _ in variables]
        for combo in itertools.product(*(self.objects(t) for _, t in variables)):
            yield {**env, **dict(zip(names, combo))}

    def _is_static(self, f: Formula) -> bool:
        """Whether ``f`` is a literal on a static predicate or an equality."""
        if isinstance(f, Not):
            f = f.body
        return isinstance(f, Atom) and (f.predicate == EQUALITY or self.domain.predicates[f.predicate].static)


def _top(f: Formula, kind: type[And] | type[Or]) -> tuple[Formula, ...]:
    return f.parts if isinstance(f, kind) else (f,)


def _junction(kind: str, parts: Iterator[Node]) -> Node:
    """The simplified conjunction (``kind`` "and") or disjunction ("or") of ground nodes, the
    duals of each other: a part equal to the absorbing constant (false under "and", true under
    "or") decides it at once, the neutral one is dropped, nested parts of the same kind are
    flattened, repeats dropped; no parts left is the neutral constant."""
    absorbing, neutral = (_FALSE, _TRUE) if kind == "and" else (_TRUE, _FALSE)
    out: list[Node] = []
    for p in parts:
        if p is absorbing:
            return absorbing
        if p is neutral:
            continue
        if isinstance(p, tuple) and p[0] == kind:
            out.extend(p[1])
        else:
            out.append(p)
    if not out:
        return neutral
    return out[0] if len(out) == 1 else (kind, tuple(dict.fromkeys(out)))


class _Stratum:
    """The ground rules of one stratum and what :meth:`GroundAxioms.close` needs of them."""

    def __init__(self) -> None:
        self.rules: list[tuple[int, list[tuple[int, bool]]]] = []  # (head, literals)
        self.nodes: set[int] = set()  # the heads: derived facts and auxiliary ones
        self.ranges: list[tuple[int, int]] = []  # the slots of its facts, to clear or restore

    def finish(self, n_facts: int) -> None:
        """The evaluation tables: per rule its head, its literals on other strata (watched:
        ``miss[r]`` counts those that do not hold, kept up to date from the facts that change)
        and the count of its positive literals inside; per fact inside, the rules waiting on it."""
        self.heads = [h for h, _ in self.rules]
        self.literals: list[tuple[tuple[int, ...], tuple[int, ...]]] = []  # outside (positive, negative)
        self.inside: list[int] = []
        self.watchers: dict[int, list[int]] = {}
        self.watch_pos: dict[int, list[int]] = {}
        self.watch_neg: dict[int, list[int]] = {}
        inputs = bytearray(n_facts)
        for r, (_, lits) in enumerate(self.rules):
            pos = tuple(f for f, s in lits if s and f not in self.nodes)
            neg = tuple(f for f, s in lits if not s)
            assert not any(f in self.nodes for f in neg), "stratified: negation only on lower strata"
            inner = [f for f, s in lits if s and f in self.nodes]
            self.literals.append((pos, neg))
            self.inside.append(len(inner))
            for f in inner:
                self.watchers.setdefault(f, []).append(r)
            for f in pos:
                self.watch_pos.setdefault(f, []).append(r)
                inputs[f] = 1
            for f in neg:
                self.watch_neg.setdefault(f, []).append(r)
                inputs[f] = 1
        self.input_mask = int.from_bytes(inputs, "little")
        self.miss = [0] * len(self.rules)
        self.ready: set[int] = set()  # the rules with miss 0
        # no rule reads a fact of the stratum: a head holds exactly where one of its rules is
        # ready, so each head's count of ready rules and the facts are kept with miss
        self.acyclic = not any(self.inside)
        self.support: dict[int, int] = {}
        self.values = bytearray(n_facts if self.acyclic else 0)

    def sync(self, facts: bytearray, changed: bytes | None) -> None:
        """``miss`` for ``facts``: from scratch (``changed`` None), or from the last state synced
        given ``changed``, a byte per fact set where the two differ."""
        if self.acyclic:
            self._sync_acyclic(facts, changed)
            return
        miss, ready = self.miss, self.ready
        if changed is None:
            for r, (pos, neg) in enumerate(self.literals):
                miss[r] = sum(1 for f in pos if not facts[f]) + sum(1 for f in neg if facts[f])
            ready.clear()
            ready.update(r for r, m in enumerate(miss) if not m)
            return
        watch_pos, watch_neg = self.watch_pos, self.watch_neg
        f = changed.find(1)
        while f >= 0:
            step = -1 if facts[f] else 1  # a positive literal on f now holds (-1) or not (+1)
            for r in watch_pos.get(f, ()):
                miss[r] += step
                if miss[r]:
                    ready.discard(r)
                else:
                    ready.add(r)
            for r in watch_neg.get(f, ()):
                miss[r] -= step
                if miss[r]:
                    ready.discard(r)
                else:
                    ready.add(r)
            f = changed.find(1, f + 1)

    def _sync_acyclic(self, facts: bytearray, changed: bytes | None) -> None:
        """:meth:`sync` for an acyclic stratum: ``support`` (a head's ready rules) and ``values``
        (the stratum's facts for the inputs synced) follow ``miss``, so that evaluating the
        stratum is a copy of ``values`` (optical-telegraphs: 480 rules, a few change a step)."""
        miss, heads, support, values = self.miss, self.heads, self.support, self.values
        if changed is None:
            support.clear()
            values[:] = bytes(len(values))
            for r, (pos, neg) in enumerate(self.literals):
                miss[r] = m = sum(1 for f in pos if not facts[f]) + sum(1 for f in neg if facts[f])
                if not m:
                    h = heads[r]
                    support[h] = support.get(h, 0) + 1
                    values[h] = 1
            return
        watch_pos, watch_neg = self.watch_pos, self.watch_neg
        f = changed.find(1)
        while f >= 0:
            step = -1 if facts[f] else 1  # a positive literal on f now holds (-1) or not (+1)
            for rules, delta in ((watch_pos.get(f, ()), step), (watch_neg.get(f, ()), -step)):
                for r in rules:
                    before = miss[r]
                    miss[r] = m = before + delta
                    if not m:  # the rule is ready now
                        h = heads[r]
                        n = support.get(h, 0)
                        support[h] = n + 1
                        if not n:
                            values[h] = 1
                    elif not before:  # it was ready
                        h = heads[r]
                        n = support[h] - 1
                        support[h] = n
                        if not n:
                            values[h] = 0
            f = changed.find(1, f + 1)


class GroundAxioms:
    """The ground rules of a task's derived predicates (see the module's text).

    ``n_aux``: the auxiliary facts the rules need, numbered from ``first_aux`` on (the task
    appends them to its state); ``strata``: the rules by stratum, in evaluation order."""

    def __init__(self, task: Task) -> None:
        self.first_aux = task.n_facts
        self.n_aux = 0
        self.strata: list[_Stratum] = []
        self._aux: dict[Node, int] = {}
        grounder = _Grounder(task)
        by_predicate: dict[str, list[Axiom]] = {}
        for axiom in task.domain.axioms:
            by_predicate.setdefault(axiom.predicate, []).append(axiom)
        try:
            for names in strata(task.domain):
                stratum = _Stratum()
                for name in names:
                    p = task.domain.predicates[name]
                    lay = task.layout(p)
                    stratum.ranges.append((lay.offset, lay.offset + lay.size))
                    for axiom in by_predicate.get(name, ()):
                        self._ground(task, grounder, stratum, p, axiom)
                for name in names:
                    lay = task.layout(task.domain.predicates[name])
                    stratum.nodes.update(range(lay.offset, lay.offset + lay.size))
                stratum.nodes.update(h for h, _ in stratum.rules)
                self.strata.append(stratum)
        except _TooMany:
            raise InputError(
                f"the derived predicates of {task.problem.name} ground to more than {MAX_AXIOM_NODES:,} literals",
                file=task.domain.source,
            ) from None
        n_facts = self.first_aux + self.n_aux
        for stratum in self.strata:
            aux = sorted(h for h in stratum.nodes if h >= self.first_aux)
            if aux:
                stratum.ranges.append((aux[0], aux[-1] + 1))
            stratum.finish(n_facts)
        self._last: bytes | None = None
        self._last_int = 0
        self.evaluations = 0  # strata evaluated (for measurements)
        self.skipped = 0  # strata kept because none of their inputs changed

    def _ground(self, task: Task, grounder: _Grounder, stratum: _Stratum, p: Any, axiom: Axiom) -> None:
        assert axiom.body is not None
        body = nnf(axiom.body)
        for env in grounder.bindings(axiom.variables, body, {}, True):
            args = tuple(env[v] for v, _ in axiom.variables)
            if not all(task.type_range[t][0] <= o < task.type_range[t][1] for o, t in zip(args, p.params)):
                continue
            self._rules(stratum, task.fact_id(p, args), grounder.ground(body, env))

    def _rules(self, stratum: _Stratum, head: int, node: Node) -> None:
        """The rules making ``head`` hold where ``node`` does."""
        if node is _FALSE:
            return
        if node is _TRUE:
            stratum.rules.append((head, []))
        elif isinstance(node[0], int):
            stratum.rules.append((head, [node]))
        elif node[0] == "or":
            for part in node[1]:
                self._rules(stratum, head, part)
        else:  # and: literals, and disjunctions through an auxiliary fact each
            stratum.rules.append((head, [self._literal(stratum, part) for part in node[1]]))

    def _literal(self, stratum: _Stratum, node: Node) -> tuple[int, bool]:
        if isinstance(node[0], int):
            return (node[0], node[1])
        found = self._aux.get(node)
        if found is None:
            found = self._aux[node] = self.first_aux + self.n_aux
            self.n_aux += 1
            stratum.nodes.add(found)
            self._rules(stratum, found, node)
        return (found, True)

    def close(self, facts: bytearray) -> None:
        """Set the derived and auxiliary facts of ``facts`` (a state of the task) to what the
        rules derive from the others."""
        last = self._last
        n = len(facts)
        for stratum in self.strata:
            if last is None:
                stratum.sync(facts, None)
            else:
                changed = (int.from_bytes(facts, "little") ^ self._last_int) & stratum.input_mask
                if not changed:
                    for a, b in stratum.ranges:
                        facts[a:b] = last[a:b]
                    self.skipped += 1
                    continue
                stratum.sync(facts, changed.to_bytes(n, "little"))
            self.evaluations += 1
            if stratum.acyclic:
                values = stratum.values
                for a, b in stratum.ranges:
                    facts[a:b] = values[a:b]
            else:
                _fixpoint(stratum, facts)
        self._last = bytes(facts)
        self._last_int = int.from_bytes(self._last, "little")

    def relaxed_units(self) -> list[tuple[tuple[int, ...], tuple[int, ...]]]:
        """The rules as relaxed units: (positive literals, (head,))."""
        out: list[tuple[tuple[int, ...], tuple[int, ...]]] = []
        for stratum in self.strata:
            for head, lits in stratum.rules:
                out.append((tuple(sorted({f for f, s in lits if s})), (head,)))
        return out

    def rules(self) -> Iterator[tuple[int, tuple[tuple[int, bool], ...], bool]]:
        """Every ground rule as (head, literals (fact id, positive), cyclic), stratum by stratum:
        ``cyclic`` when a positive literal's fact depends on the head again through the rules of
        the stratum (the two are in one strongly connected component of the ground dependency
        graph), so that the rule cannot say by itself when the head is false: the relaxation's
        negated rules skip it (:mod:`sinergy.heuristics.ground`)."""
        for stratum in self.strata:
            component = _ground_components(stratum) if any(stratum.inside) else {}
            for head, lits in stratum.rules:
                c = component.get(head)
                cyclic = c is not None and any(s and component.get(f) == c for f, s in lits)
                yield head, tuple(lits), cyclic


def _ground_components(stratum: _Stratum) -> dict[int, int]:
    """The strongly connected components of a stratum's ground dependency graph (a head on the
    facts of the stratum its rules read positively): fact -> component number, for the facts in
    a component of more than one fact or reading itself (Tarjan's, iterative)."""
    edges: dict[int, list[int]] = {}
    for head, lits in stratum.rules:
        inner = [f for f, s in lits if s and f in stratum.nodes]
        if inner:
            edges.setdefault(head, []).extend(inner)
    out: dict[int, int] = {}
    for component in components(edges, lambda n: edges.get(n, ())):
        root = component[-1]
        if len(component) > 1 or root in edges.get(root, ()):
            for member in component:
                out[member] = root
    return out


def _fixpoint(stratum: _Stratum, facts: bytearray) -> None:
    """One stratum's facts, from scratch: cleared, then forward chaining from the rules whose
    literals on other strata hold (``stratum.ready``) to the fixpoint."""
    for a, b in stratum.ranges:
        facts[a:b] = bytes(b - a)
    heads, miss = stratum.heads, stratum.miss
    left = stratum.inside[:]
    queue = [heads[r] for r in stratum.ready if not left[r]]
    watchers = stratum.watchers
    while queue:
        f = queue.pop()
        if facts[f]:
            continue
        facts[f] = 1
        for r in watchers.get(f, ()):
            left[r] -= 1
            if not left[r] and not miss[r]:
                queue.append(heads[r])


def ground_axioms(task: Task) -> GroundAxioms | None:
    """The ground rules of ``task``'s derived predicates; None when it has none or when they
    are Python rule functions (those run as they are, :func:`sinergy.model.axioms.close`)."""
    axioms = task.domain.axioms
    if not axioms or any(a.rule is not None for a in axioms):
        return None
    return GroundAxioms(task)


def relaxed_axiom_units(task: Task) -> list[tuple[tuple[int, ...], tuple[int, ...]]]:
    """The delete relaxation's units of ``task``'s derived predicates: (precondition fact ids,
    added fact ids), one per ground rule, negative literals dropped (see the module's text).
    Empty without derived predicates (or with Python rule functions, which are not ground)."""
    ground = getattr(task, "axioms", None)
    return ground.relaxed_units() if ground is not None else []
