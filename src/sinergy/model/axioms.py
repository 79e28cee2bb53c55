"""Derived predicates (PDDL 2.2 axioms): rules, their strata, and their meaning on any World.

A derived predicate is never written by an operator: after every applied step (and in the
initial state) its facts are exactly those its rules derive from the other facts. A rule is
``(:derived (p ?x ...) body)`` — a formula whose free variables are the head's — or, in a Python
domain, a function ``rule(world, *args) -> bool`` (:meth:`Domain.derived
<sinergy.model.language.Domain.derived>`).

**Strata.** Predicates are evaluated in the order of their dependency graph's strongly
connected components (:func:`strata`): a rule may read its own component positively
(recursion, such as ``above`` over ``on``) and any lower component in any polarity. A
component that reads itself through a negation is not stratified and is refused. Python rule
functions are black boxes: they are evaluated in declaration order, one predicate a stratum
(each may read earlier ones in any polarity and itself positively).

**Meaning.** Each stratum, in turn: its facts are cleared, then every rule is applied to
every binding until nothing new is derived (the least fixpoint, as in PDDL 2.2 and Fast
Downward). :func:`close` computes it the plain way, over any :class:`World` (the reference
that validation, the reference simulator and plain simulation run); the compiled task
evaluates the same rules ground (:mod:`sinergy.compile.axioms`), and the tests compare them.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Hashable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, TypeVar

from .formulas import (
    And,
    Atom,
    Exists,
    ForAll,
    Formula,
    Not,
    Or,
    ScopeWalk,
    Truth,
    Variables,
    free_variables,
    nnf,
    relevant_variables,
)

if TYPE_CHECKING:
    from .language import Domain, World

__all__ = ["Axiom", "strata", "dependencies", "polarities", "close", "components", "RuleFunction"]

N = TypeVar("N", bound=Hashable)

RuleFunction = Callable[..., bool]
"""``rule(world, *args) -> bool``: whether the derived fact ``(p *args)`` holds (Python domains)."""


@dataclass(frozen=True, slots=True, eq=False)
class Axiom:
    """One rule of a derived predicate: the head ``(predicate *variables)`` holds where ``body``
    holds (PDDL), or where ``rule(world, *args)`` returns true (Python)."""

    predicate: str
    variables: Variables  # the head's (?var, type), in the predicate's parameter order
    body: Formula | None = None
    rule: RuleFunction | None = None
    line: int | None = None
    source: str | None = None  # "file:line" (PDDL) or where the rule function is defined


class _Reads(ScopeWalk):
    """The predicates a formula reads, each with the polarities it is read in (negation
    normal form: a ``not`` sits on an atom)."""

    def __init__(self) -> None:
        self.found: dict[str, set[bool]] = {}

    def atom(self, f: Atom, env: dict[str, str]) -> None:
        self.found.setdefault(f.predicate, set()).add(True)

    def negation(self, f: Not, env: dict[str, str]) -> None:
        assert isinstance(f.body, Atom)
        self.found.setdefault(f.body.predicate, set()).add(False)


def dependencies(axiom: Axiom) -> dict[str, set[bool]]:
    """The predicates a PDDL rule's body reads, with the polarities (True: positive)."""
    return polarities(axiom.body) if axiom.body is not None else {}


def polarities(formula: Formula) -> dict[str, set[bool]]:
    """The predicates a formula reads, each with the polarities it reads them in, in negation
    normal form (True: positive; ``=`` included)."""
    walk = _Reads()
    walk.walk(nnf(formula))
    return walk.found


def strata(domain: Domain) -> list[list[str]]:
    """The derived predicates in evaluation order, grouped in strata (each a strongly connected
    component of the rules' dependency graph, lower ones first). Raises ``ValueError(predicate,
    axiom)`` for a component that reads itself negatively (not stratified). Python rules: one
    predicate a stratum, in declaration order."""
    derived = [name for name, p in domain.predicates.items() if getattr(p, "derived", False)]
    if any(a.rule is not None for a in domain.axioms):
        return [[name] for name in derived]
    edges: dict[str, dict[str, set[bool]]] = {name: {} for name in derived}
    for axiom in domain.axioms:
        for q, signs in dependencies(axiom).items():
            if q in edges:
                edges[axiom.predicate].setdefault(q, set()).update(signs)
    components = _components(derived, {p: set(qs) for p, qs in edges.items()})
    for component in components:
        inside = set(component)
        for p in component:
            for q, signs in edges[p].items():
                if q in inside and False in signs:
                    culprit = next(a for a in domain.axioms if a.predicate == p and q in dependencies(a))
                    raise ValueError(p, q, culprit)
    return components


def _components(nodes: Sequence[str], edges: dict[str, set[str]]) -> list[list[str]]:
    """Tarjan's strongly connected components of ``edges`` (p -> the predicates p reads), each
    after every component it reads (so: in evaluation order), members in ``nodes`` order."""
    order = {n: i for i, n in enumerate(nodes)}
    found = components(nodes, lambda n: sorted(edges[n], key=order.__getitem__))
    return [sorted(component, key=order.__getitem__) for component in found]


def components(nodes: Iterable[N], children: Callable[[N], Iterable[N]]) -> list[list[N]]:
    """Tarjan's strongly connected components of the graph ``children`` gives, from the roots
    ``nodes`` in turn, iterative (no recursion limit): each component after every component it
    reaches, its members in the order they leave the stack (its root last)."""
    index: dict[N, int] = {}
    low: dict[N, int] = {}
    on_stack: set[N] = set()
    stack: list[N] = []
    out: list[list[N]] = []
    for root in nodes:
        if root in index:
            continue
        work: list[tuple[N, Iterator[N]]] = [(root, iter(children(root)))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, below = work[-1]
            child = next(below, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(children(child))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                out.append(component)
    return out


class _Holds(Truth[dict[str, int]]):
    """A rule body on a world, variables bound to object ids. With ``derived`` (a set), derived
    atoms are read from it and the others from the world once each (remembered for this
    evaluation: the world does not change while the rules are applied); without it, every atom
    is read from the world (Python rules, which read the world themselves)."""

    def __init__(self, domain: Domain, world: World, derived: set[tuple[str, tuple[int, ...]]] | None = None) -> None:
        self.domain = domain
        self.world = world
        self.derived = derived
        self._read: dict[tuple[str, tuple[int, ...]], bool] = {}
        self._objects: dict[str, Sequence[int]] = {}
        self.inside: set[str] = set()  # the derived predicates of the stratum being evaluated
        self.reads: list[tuple[str, tuple[int, ...]]] = []  # their atoms read false since cleared

    def objects(self, type_name: str) -> Sequence[int]:
        found = self._objects.get(type_name)
        if found is None:
            found = self._objects[type_name] = _objects(self.domain, self.world, type_name)
        return found

    def bindings(self, variables: Variables, env: dict[str, int]) -> Iterator[dict[str, int]]:
        names = [v for v, _ in variables]
        for combo in itertools.product(*(self.objects(t) for _, t in variables)):
            yield {**env, **dict(zip(names, combo))}

    def exists(self, f: Exists, env: dict[str, int]) -> bool:
        return self._quantified(f, env, True)

    def forall(self, f: ForAll, env: dict[str, int]) -> bool:
        return self._quantified(f, env, False)

    def _quantified(self, f: Exists | ForAll, env: dict[str, int], some: bool) -> bool:
        """``exists`` (``some``) or ``forall``, the variables bound one at a time: each part of
        the body's conjunction (``exists``) or disjunction (``forall``) is decided as soon as its
        variables are bound, and a partial binding it decides is not extended (a body that
        only some objects satisfy is then not tried on all the others' combinations)."""
        used, unused = relevant_variables(f)
        if unused and not self.inhabited(unused, env):
            return not some
        names = [v for v, _ in used]
        parts = f.body.parts if isinstance(f.body, And if some else Or) else (f.body,)
        levels: list[list[Formula]] = [[] for _ in range(len(names) + 1)]
        for part in parts:
            free = free_variables(part)
            levels[max((i + 1 for i, v in enumerate(names) if v in free), default=0)].append(part)
        domains = [self.objects(t) for _, t in used]
        sources = [self._source(parts, v, {*env, *names[:i]}) if some else None for i, v in enumerate(names)]

        def found(i: int, b: dict[str, int]) -> bool:  # a binding that decides the quantifier
            if not all(self.visit(part, b) == some for part in levels[i]):
                return False
            if i == len(names):
                return True
            return any(found(i + 1, {**b, names[i]: o}) for o in self._values(sources[i], domains[i], b))

        return found(0, env) == some

    def _source(self, parts: Sequence[Formula], v: str, known: set[str]) -> list[tuple[Any, bool, Atom]] | None:
        """Where an ``exists`` variable's values can come from: an atom (a join: two arguments or
        more) of the body's conjunction on a predicate that is not derived, with ``v`` first or
        last and every other argument bound, read by ``world.subjects`` / ``world.values`` (or a
        disjunction each of whose alternatives has one: the union); None: every object of its
        type."""

        def atom_source(f: Formula) -> tuple[Any, bool, Atom] | None:
            for c in f.parts if isinstance(f, And) else (f,):
                if not isinstance(c, Atom) or c.predicate == "=" or len(c.args) < 2 or c.args.count(v) != 1:
                    continue
                p = self.domain.predicates[c.predicate]
                if p.derived or not all(a == v or not a.startswith("?") or a in known for a in c.args):
                    continue
                if c.args[0] == v or c.args[-1] == v:
                    return (p, c.args[0] == v, c)
            return None

        for part in parts:
            if isinstance(part, Or):
                alternatives = [atom_source(alt) for alt in part.parts]
                if alternatives and all(a is not None for a in alternatives):
                    return [a for a in alternatives if a is not None]
            else:
                single = atom_source(part)
                if single is not None:
                    return [single]
        return None

    def _values(
        self, source: list[tuple[Any, bool, Atom]] | None, domain: Sequence[int], b: dict[str, int]
    ) -> Sequence[int]:
        """The objects of ``domain`` a source allows under ``b`` (all of them without one)."""
        if source is None:
            return domain
        world = self.world
        out: set[int] = set()
        for p, first, a in source:
            others = a.args[1:] if first else a.args[:-1]
            rest = [b[x] if x.startswith("?") else world.object_named(x) for x in others]
            if not all(o in self.objects(t) for o, t in zip(rest, p.params[1:] if first else p.params[:-1])):
                continue
            out.update(world.subjects(p, *rest) if first else world.values(p, *rest))
        members = set(domain)
        return [o for o in sorted(out) if o in members]

    def atom(self, f: Atom, env: dict[str, int]) -> bool:
        world = self.world
        args = tuple(env[x] if x.startswith("?") else world.object_named(x) for x in f.args)
        if f.predicate == "=":
            return args[0] == args[1]
        p = self.domain.predicates[f.predicate]
        if not all(o in self.objects(t) for o, t in zip(args, p.params)):
            return False
        if self.derived is None:
            return world.is_fact(p, *args)
        if p.derived:
            key = (p.name, args)
            holds = key in self.derived
            if not holds and p.name in self.inside:
                self.reads.append(key)
            return holds
        key = (p.name, args)
        found = self._read.get(key)
        if found is None:
            found = self._read[key] = world.is_fact(p, *args)
        return found


def _objects(domain: Domain, world: World, type_name: str) -> list[int]:
    """The objects of a type, or of each type of ``either:a:b``."""
    if type_name.startswith("either:"):
        out: dict[int, None] = {}
        for t in dict.fromkeys(type_name.split(":")[1:]):
            out.update(dict.fromkeys(world.objects(t)))
        return list(out)
    return list(world.objects(type_name))


def close(domain: Domain, world: World, layers: Sequence[Sequence[str]] | None = None) -> None:
    """Set ``world``'s derived facts to what the rules derive from its other facts, stratum by
    stratum, from none (the plain fixpoint). PDDL rules: every head binding's body is decided
    once, and decided again only when an atom of its stratum it read false has since been
    derived (nothing else changes during a stratum), into a plain set written to the world at
    the end. Python rules read the world, so they are applied to every binding, pass after
    pass, each derived fact written as soon as found, until a pass derives nothing. A world
    with a ``deriving`` flag (the reference world) has it set meanwhile: it refuses writes of
    derived facts otherwise, i.e. by operators."""
    if not domain.axioms:
        return
    guarded = hasattr(world, "deriving")  # a world that refuses operators' writes of derived facts
    if guarded:
        setattr(world, "deriving", True)  # noqa: B010
    try:
        _close(domain, world, layers)
    finally:
        if guarded:
            setattr(world, "deriving", False)  # noqa: B010


def _close(domain: Domain, world: World, layers: Sequence[Sequence[str]] | None) -> None:
    by_predicate: dict[str, list[Axiom]] = {}
    for axiom in domain.axioms:
        by_predicate.setdefault(axiom.predicate, []).append(axiom)
    if any(a.rule is not None for a in domain.axioms):
        _close_python(domain, world, layers, by_predicate)
        return
    derived: set[tuple[str, tuple[int, ...]]] = set()
    holds = _Holds(domain, world, derived)
    for stratum in strata(domain) if layers is None else layers:
        holds.inside = set(stratum)
        _derive(holds, [(domain.predicates[n], a) for n in stratum for a in by_predicate.get(n, ())])
    for name, p in domain.predicates.items():
        if p.derived:
            for args in itertools.product(*(holds.objects(t) for t in p.params)):
                want, have = (name, args) in derived, world.is_fact(p, *args)
                if want and not have:
                    world.add_fact(p, *args)
                elif have and not want:
                    world.delete_fact(p, *args)


def _derive(holds: _Holds, rules: Sequence[tuple[Any, Axiom]]) -> None:
    """One stratum of PDDL rules into ``holds.derived``: a worklist of (rule, head binding)."""
    derived = holds.derived
    assert derived is not None
    waiting: dict[tuple[str, tuple[int, ...]], list[tuple[Any, Axiom, dict[str, int]]]] = {}
    work: list[tuple[Any, Axiom, dict[str, int]]] = []
    for p, axiom in rules:
        names = [v for v, _ in axiom.variables]
        for args in itertools.product(*(holds.objects(t) for _, t in axiom.variables)):
            if all(o in holds.objects(t) for o, t in zip(args, p.params)):
                work.append((p, axiom, dict(zip(names, args))))
    work.reverse()
    while work:
        p, axiom, env = item = work.pop()
        head = (p.name, tuple(env[v] for v, _ in axiom.variables))
        if head in derived:
            continue
        holds.reads = []
        assert axiom.body is not None
        if holds.visit(axiom.body, env):
            derived.add(head)
            work.extend(waiting.pop(head, ()))
        else:
            for atom in holds.reads:
                waiting.setdefault(atom, []).append(item)


def _close_python(
    domain: Domain, world: World, layers: Sequence[Sequence[str]] | None, by_predicate: dict[str, list[Axiom]]
) -> None:
    holds = _Holds(domain, world)
    for stratum in strata(domain) if layers is None else layers:
        for name in stratum:
            p = domain.predicates[name]
            for args in itertools.product(*(holds.objects(t) for t in p.params)):
                if world.is_fact(p, *args):
                    world.delete_fact(p, *args)
        changed = True
        while changed:
            changed = False
            for name in stratum:
                p = domain.predicates[name]
                for axiom in by_predicate.get(name, ()):
                    for args in itertools.product(*(holds.objects(t) for _, t in axiom.variables)):
                        if not all(o in holds.objects(t) for o, t in zip(args, p.params)) or world.is_fact(p, *args):
                            continue
                        assert axiom.rule is not None
                        if axiom.rule(world, *args):
                            world.add_fact(p, *args)
                            changed = True
