"""PDDL action schemas, as read: typed parameters, a precondition formula and effects.

A :class:`Schema` is one ``(:action ...)``: a precondition (a :mod:`~sinergy.model.formulas`
formula) and effects — literals, ``forall``, ``when``, ``(increase (total-cost) ...)``. The PDDL
reader (:mod:`sinergy.io.pddl`) checks it; :mod:`sinergy.compile` runs it, by the interpreter
(:class:`~sinergy.compile.interpret.Interpreted`) and by generated code
(:func:`~sinergy.compile.codegen.compile_schema`).

Semantics (PDDL): the precondition and every ``when`` condition are evaluated in the state
before the step; then all deletes are applied, then all adds (an atom both deleted and added
holds after). An operator whose precondition fails changes nothing. A variable whose type is
wider than a predicate's parameter type never names a fact of it outside that type: the atom
is false there and such an effect does nothing.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from .formulas import Atom, Formula

if TYPE_CHECKING:
    from .language import Domain

__all__ = [
    "EQUALITY",
    "Literal",
    "When",
    "EffectForAll",
    "Cost",
    "Effect",
    "NumExpr",
    "Schema",
    "members",
    "common_ancestor",
    "has_cost",
    "changed_predicates",
]

EQUALITY = "="


@dataclass(frozen=True, slots=True)
class Literal:
    atom: Atom
    positive: bool


@dataclass(frozen=True, slots=True)
class When:
    condition: Formula
    effects: tuple[Effect, ...]
    line: int | None = None


@dataclass(frozen=True, slots=True)
class EffectForAll:
    variables: tuple[tuple[str, str], ...]
    effects: tuple[Effect, ...]
    line: int | None = None


NumExpr = float | tuple[str, tuple[str, ...]] | tuple[str, "NumExpr", "NumExpr"]
"""A cost expression: a number; ``("f", (args...))`` a static function term; or ``(op, a, b)``
with ``op`` one of ``+ - * /``."""


@dataclass(frozen=True, slots=True)
class Cost:
    """``(increase (total-cost) amount)``."""

    amount: Any  # NumExpr
    line: int | None = None


Effect = Literal | When | EffectForAll | Cost


@dataclass(frozen=True, slots=True)
class Schema:
    name: str
    params: tuple[tuple[str, str], ...]  # (?var, type or "either:a:b")
    precondition: Formula
    effects: tuple[Effect, ...]
    line: int | None = None


def members(domain: Domain, type_name: str) -> tuple[str, ...]:
    """The types an ``either:a:b`` type stands for (a plain type stands for itself)."""
    if type_name.startswith("either:"):
        return tuple(dict.fromkeys(type_name.split(":")[1:]))
    return (type_name,)


def common_ancestor(domain: Domain, names: Sequence[str]) -> str:
    """The most specific type every one of ``names`` descends from."""
    chains = []
    for name in names:
        chain = []
        current: str | None = name
        while current is not None:
            chain.append(current)
            current = domain.types[current].parent
        chains.append(chain)
    for candidate in chains[0]:
        if all(candidate in c for c in chains[1:]):
            return candidate
    return chains[0][-1]  # pragma: no cover - every chain ends at the root


def has_cost(items: Sequence[Effect]) -> bool:
    for e in items:
        if isinstance(e, Cost):
            return True
        if isinstance(e, When | EffectForAll) and has_cost(e.effects):
            return True
    return False


def changed_predicates(items: Sequence[Effect]) -> set[str]:
    """The predicates some effect of ``items`` writes."""
    out: set[str] = set()
    for e in items:
        if isinstance(e, Literal):
            out.add(e.atom.predicate)
        elif isinstance(e, When | EffectForAll):
            out |= changed_predicates(e.effects)
    return out
