"""Types inferred at compile time: sharper parameter types for PDDL actions, from the problem.

Untyped STRIPS domains type their parameters with static unary predicates; :func:`refine_types`
reads those object sets off the problem and makes them subtypes, so that ``convert_to`` maps a
``?r`` onto rooms only. What a plan means does not change.
"""

from __future__ import annotations

import dataclasses

from ..model.formulas import conjuncts
from ..model.language import Domain, Type
from ..model.problem import Problem
from .interpret import Interpreted

__all__ = ["refine_types"]


def refine_types(domain: Domain, problem: Problem) -> tuple[Domain, Problem]:
    """Sharper parameter types for PDDL actions, read off the problem's static unary facts.

    Untyped STRIPS domains type their parameters with static unary predicates — ``(room ?r)``,
    ``(ball ?b)`` — so ``convert_to`` would map a terminal onto any object and nearly every call
    would fail its preconditions. Each static unary predicate that is a positive precondition
    of some action parameter defines the set of objects it holds for; the sets that nest or are
    disjoint (a laminar family, largest first) become subtypes of the objects' declared type,
    and each parameter takes the smallest such subtype its preconditions require. Nothing
    changes in what a plan means: the preconditions stay, objects outside the subtype would
    have failed them. Returns a new domain and problem (the arguments are not changed).
    """
    static_init: dict[str, set[str]] = {}
    for fact in problem.init:
        p = domain.predicates.get(fact.predicate)
        if p is not None and p.static and p.arity == 1:
            static_init.setdefault(fact.predicate, set()).add(fact.args[0])
    wanted: dict[tuple[str, str], list[str]] = {}  # (action, parameter) -> predicates
    for op in domain.operators.values():
        body = op.body
        if not isinstance(body, Interpreted):
            continue
        variables = {v for v, _ in body.schema.params}
        for a, positive in conjuncts(body.schema.precondition):
            if positive and a.predicate in static_init and a.args[0] in variables:
                wanted.setdefault((op.name, a.args[0]), []).append(a.predicate)
    if not wanted:
        return domain, problem
    object_type = dict(domain.constants)
    object_type.update(dict(problem.objects))
    accepted: list[tuple[str, frozenset[str]]] = []
    for pred in sorted({p for ps in wanted.values() for p in ps}, key=lambda p: (-len(static_init[p]), p)):
        s = frozenset(o for o in static_init[pred] if o in object_type)
        types = {object_type[o] for o in s}
        if not s or len(types) != 1:
            continue
        (declared,) = types
        if s == {o for o, t in object_type.items() if t == declared}:
            continue  # already the declared type
        if any(s == a for _, a in accepted):
            continue
        if all(not (s & a) or s <= a or a <= s for _, a in accepted):
            accepted.append((pred, s))
    if not accepted:
        return domain, problem
    new_types = dict(domain.types)
    names: dict[str, str] = {}
    for pred, s in accepted:  # largest first: a set's parent is accepted before it
        parents = [q for q, a in accepted if s < a]
        parent = names[min(parents, key=lambda q: len(dict(accepted)[q]))] if parents else object_type[next(iter(s))]
        name = pred if pred not in new_types else f"{pred}-set"
        while name in new_types:
            name += "-set"
        new_types[name] = Type(name, parent)
        names[pred] = name
    sets = dict(accepted)

    def retype(obj: str) -> str:
        inside = [q for q in names if obj in sets[q]]
        return names[min(inside, key=lambda q: len(sets[q]))] if inside else object_type[obj]

    refined = dataclasses.replace(domain, types=new_types)
    refined.constants = {c: retype(c) for c in domain.constants}
    operators = {}
    for op in domain.operators.values():
        params: list[str] = list(op.params)
        body = op.body
        if isinstance(body, Interpreted):
            for i, (var, _) in enumerate(body.schema.params):
                candidates = [q for q in wanted.get((op.name, var), ()) if q in names]
                if candidates:
                    best = names[min(candidates, key=lambda q: len(sets[q]))]
                    if refined.is_subtype(best, params[i]):
                        params[i] = best
        operators[op.name] = dataclasses.replace(op, params=tuple(params))
    refined.operators = operators
    objects = tuple((o, retype(o)) for o, _ in problem.objects)
    return refined, dataclasses.replace(problem, objects=objects)
