"""The reference interpreter of PDDL action schemas: a plain walk of the formulas, any World.

:class:`Interpreted` is a schema as an operator body over any :class:`~sinergy.model.World`: the
plain body that validation and the reference simulator run, and the one that says which
precondition fails (:meth:`Interpreted.explain`). The fast body of the same schema is generated
code (:mod:`sinergy.compile.codegen`); ``tests/test_reference.py`` checks that the two agree.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator, Sequence
from typing import Any

from ..model.formulas import (
    And,
    Atom,
    Exists,
    ForAll,
    Formula,
    Not,
    Or,
    Truth,
    Variables,
    Visitor,
    free_variables,
    relevant_variables,
)
from ..model.language import Domain, World
from ..model.schema import EQUALITY, Cost, Effect, EffectForAll, Literal, Schema, When, members

__all__ = ["Interpreted", "atom_text"]


def atom_text(a: Atom, env: dict[str, int], world: World) -> str:
    return "(" + " ".join((a.predicate, *(world.name(env[x]) if x in env else x for x in a.args))) + ")"


class Interpreted:
    """A schema as an operator body for any :class:`World`, walking its formulas (no caching).

    ``types``: per parameter, the object ranges it accepts (several for ``either``).
    """

    def __init__(self, domain: Domain, schema: Schema) -> None:
        self.domain = domain
        self.schema = schema
        self.variables = tuple(v for v, _ in schema.params)
        self.types = tuple(members(domain, t) for _, t in schema.params)
        self.costly = _has_cost(schema.effects)
        self._levels: dict[int, tuple[EffectForAll, list[list[Formula]] | None]] = {}

    def __call__(self, world: World, *objects: int) -> bool:
        env = self._env(world, objects)
        if env is None or not self.holds(world, self.schema.precondition, env):
            return False
        cost = self.cost(world, self.schema.effects, env)
        if cost is None:
            return False
        deletes: list[tuple[Any, tuple[int, ...]]] = []
        adds: list[tuple[Any, tuple[int, ...]]] = []
        self._collect(world, self.schema.effects, env, deletes, adds)
        for p, args in deletes:
            world.delete_fact(p, *args)
        for p, args in adds:
            world.add_fact(p, *args)
        if cost:
            world.add_cost(cost)
        return True

    def _env(self, world: World, objects: Sequence[int]) -> dict[str, int] | None:
        for o, types in zip(objects, self.types):
            if not any(o in world.objects(t) for t in types):
                return None
        return dict(zip(self.variables, objects))

    def _args(self, world: World, a: Atom, env: dict[str, int]) -> tuple[int, ...]:
        return tuple(env[x] if x.startswith("?") else world.object_named(x) for x in a.args)

    def _fits(self, world: World, p: Any, args: Sequence[int]) -> bool:
        return all(o in world.objects(t) for o, t in zip(args, p.params))

    def _domain_of(self, world: World, type_name: str) -> list[int]:
        out: dict[int, None] = {}
        for t in members(self.domain, type_name):
            out.update(dict.fromkeys(world.objects(t)))
        return list(out)

    def _bindings(self, world: World, variables: Sequence[tuple[str, str]], env: dict[str, int]) -> Any:
        domains = [self._domain_of(world, t) for _, t in variables]
        names = [v for v, _ in variables]
        for combo in itertools.product(*domains):
            yield {**env, **dict(zip(names, combo))}

    def _guarded(self, world: World, e: EffectForAll, env: dict[str, int]) -> Iterator[dict[str, int]]:
        """The bindings of ``e``'s variables under which its effects may apply.

        When ``e``'s body is one ``when``, a binding that falsifies a conjunct of its condition
        changes nothing, so each conjunct is tested as soon as the variables it mentions are
        bound, and a partial binding that falsifies it is not extended: on ``(forall (?o ?old)
        (when (and (in ?o ?b) (at ?o ?old)) ...))`` the locations are tried only for the objects
        in the briefcase. The bindings left are the plain ones minus those pruned; the condition
        is still decided whole on each.
        """
        hit = self._levels.get(id(e))
        if hit is None or hit[0] is not e:
            hit = self._levels[id(e)] = (e, _levels(e))
        levels = hit[1]
        if levels is None:
            yield from self._bindings(world, e.variables, env)
            return
        truth = _Truth(self, world)
        domains = [self._domain_of(world, t) for _, t in e.variables]
        names = [v for v, _ in e.variables]
        last = len(names)

        def extend(i: int, b: dict[str, int]) -> Iterator[dict[str, int]]:
            if not all(truth.visit(c, b) for c in levels[i]):
                return
            if i == last:
                yield b
                return
            for o in domains[i]:
                yield from extend(i + 1, {**b, names[i]: o})

        yield from extend(0, dict(env))

    def holds(self, world: World, f: Formula, env: dict[str, int]) -> bool:
        """Whether ``f`` holds in ``world`` with the variables of ``env``."""
        truth = _Truth(self, world)
        return truth.visit(f, env)

    def _collect(
        self,
        world: World,
        items: Sequence[Effect],
        env: dict[str, int],
        deletes: list[tuple[Any, tuple[int, ...]]],
        adds: list[tuple[Any, tuple[int, ...]]],
    ) -> None:
        for e in items:
            match e:
                case Literal(a, positive):
                    p = self.domain.predicates[a.predicate]
                    args = self._args(world, a, env)
                    if self._fits(world, p, args):
                        (adds if positive else deletes).append((p, args))
                case When(condition, inner):
                    if self.holds(world, condition, env):
                        self._collect(world, inner, env, deletes, adds)
                case EffectForAll(_, inner):
                    for b in self._guarded(world, e, env):
                        self._collect(world, inner, b, deletes, adds)

    def cost(self, world: World, items: Sequence[Effect], env: dict[str, int]) -> float | None:
        """The step's cost (0 without ``total-cost`` effects); None when a cost term is undefined."""
        if not self.costly:
            return 0.0
        total = 0.0
        for e in items:
            if isinstance(e, Cost):
                amount = self._number(world, e.amount, env)
                if amount is None:
                    return None
                total += amount
            elif isinstance(e, When) and self.holds(world, e.condition, env):
                inner = self.cost(world, e.effects, env)
                if inner is None:
                    return None
                total += inner
            elif isinstance(e, EffectForAll):
                for b in self._guarded(world, e, env):
                    inner = self.cost(world, e.effects, b)
                    if inner is None:
                        return None
                    total += inner
        return total

    def _number(self, world: World, x: Any, env: dict[str, int]) -> float | None:
        if isinstance(x, int | float):
            return float(x)
        if len(x) == 2:
            name, args = x
            ids = tuple(env[a] if a.startswith("?") else world.object_named(a) for a in args)
            return world.number(name, *ids)
        a, b = self._number(world, x[1], env), self._number(world, x[2], env)
        if a is None or b is None:
            return None
        if x[0] == "+":
            return a + b
        if x[0] == "-":
            return a - b
        if x[0] == "*":
            return a * b
        return a / b if b else None

    def explain(self, world: World, *objects: int) -> str:
        """Why the step does not apply: the first precondition part that fails, in words."""
        env = self._env(world, objects)
        if env is None:
            for o, (var, t) in zip(objects, self.schema.params):
                if not any(o in world.objects(m) for m in members(self.domain, t)):
                    return f"{world.name(o)} is not of type {t.replace('either:', 'either ').replace(':', ' ')} ({var})"
        assert env is not None
        why = self._why(world, self.schema.precondition, env)
        if why is None and self.cost(world, self.schema.effects, env) is None:
            return "its cost is undefined (a function value is missing from :init)"
        return why or "preconditions do not hold"

    def _why(self, world: World, f: Formula, env: dict[str, int]) -> str | None:
        return _Why(self, world).explain(f, env)


def _has_cost(items: Sequence[Effect]) -> bool:
    return any(isinstance(e, Cost) or (isinstance(e, When | EffectForAll) and _has_cost(e.effects)) for e in items)


def _conjuncts(f: Formula) -> list[Formula]:
    return [c for p in f.parts for c in _conjuncts(p)] if isinstance(f, And) else [f]


def _levels(e: EffectForAll) -> list[list[Formula]] | None:
    """For :meth:`Interpreted._guarded`: per number ``i`` of ``e``'s variables bound (in their
    order), the conjuncts of its ``when``'s condition that become decidable with the ``i``-th;
    None when there is nothing to prune by (the body is not one ``when``, or a variable's name is
    written twice, so that a later one rebinds it)."""
    names = [v for v, _ in e.variables]
    if len(e.effects) != 1 or not isinstance(e.effects[0], When) or len(set(names)) != len(names):
        return None
    levels: list[list[Formula]] = [[] for _ in range(len(names) + 1)]
    for c in _conjuncts(e.effects[0].condition):
        free = free_variables(c)
        levels[max((i + 1 for i, v in enumerate(names) if v in free), default=0)].append(c)
    return levels


class _Truth(Truth[dict[str, int]]):
    """Whether a formula holds in one world, variables bound to object ids."""

    def __init__(self, schema: Interpreted, world: World) -> None:
        self.schema = schema
        self.world = world

    def bindings(self, variables: Variables, env: dict[str, int]) -> Iterator[dict[str, int]]:
        return self.schema._bindings(self.world, variables, env)

    def atom(self, f: Atom, env: dict[str, int]) -> bool:
        world, schema = self.world, self.schema
        args = schema._args(world, f, env)
        if f.predicate == EQUALITY:
            return args[0] == args[1]
        p = schema.domain.predicates[f.predicate]
        return schema._fits(world, p, args) and world.is_fact(p, *args)


class _Why(Visitor[str | None, dict[str, int]]):
    """Why a formula that does not hold fails, in words (None when it holds)."""

    def __init__(self, schema: Interpreted, world: World) -> None:
        self.schema = schema
        self.world = world
        self.truth = _Truth(schema, world)

    def explain(self, f: Formula, env: dict[str, int]) -> str | None:
        if self.truth.visit(f, env):
            return None
        return self.visit(f, env)

    def atom(self, f: Atom, env: dict[str, int]) -> str | None:
        return f"precondition {atom_text(f, env, self.world)} is false"

    def negation(self, f: Not, env: dict[str, int]) -> str | None:
        if isinstance(f.body, Atom):
            a = atom_text(f.body, env, self.world)
            return f"precondition (not {a}) is false: {a} holds"
        return "a negated precondition holds" + (f" (line {f.body.line})" if f.body.line else "")

    def conjunction(self, f: And, env: dict[str, int]) -> str | None:
        for part in f.parts:
            why = self.explain(part, env)
            if why is not None:
                return why
        return None

    def disjunction(self, f: Or, env: dict[str, int]) -> str | None:
        return "no alternative of a disjunction holds: " + "; ".join(self.explain(p, env) or "?" for p in f.parts)

    def exists(self, f: Exists, env: dict[str, int]) -> str | None:
        return f"no {' '.join(v for v, _ in f.variables)} satisfies an exists precondition"

    def forall(self, f: ForAll, env: dict[str, int]) -> str | None:
        used, _ = relevant_variables(f)  # it fails: the others have objects
        for b in self.schema._bindings(self.world, used, env):
            if not self.truth.visit(f.body, b):
                where = ", ".join(f"{v} = {self.world.name(b[v])}" for v, _ in used)
                inner = self.explain(f.body, b)
                return f"forall fails for {where}" + (f": {inner}" if inner else "")
        return None
