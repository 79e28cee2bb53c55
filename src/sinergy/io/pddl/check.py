"""Checks and rewrites of PDDL action schemas as read, before they become operators.

:func:`check_schema` checks every name of a schema against its domain (predicates, arities,
variables, types, constants, functions) and raises an :class:`~sinergy.errors.InputError` with
the line at the first problem; :func:`predicates_as_types` reads the old IPC idiom of a unary
predicate used as a type.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from ...errors import InputError
from ...model.axioms import Axiom, strata
from ...model.formulas import And, Atom, Exists, ForAll, Formula, Not, Or, Rewrite, ScopeWalk, Variables
from ...model.language import Domain
from ...model.schema import EQUALITY, Cost, Effect, EffectForAll, Literal, Schema, When, members

__all__ = ["check_schema", "check_axioms", "predicates_as_types"]


def check_schema(
    domain: Domain, schema: Schema, file: str | None, numeric: dict[str, int], what: str = "action"
) -> None:
    """Check every name in ``schema`` against ``domain``: predicates, arities, variables, types,
    constants; raise an :class:`InputError` at the first problem, with its line. ``what`` names
    the schema in messages (``action``; ``derived predicate`` for a rule read as a schema
    without effects); an action's effect on a derived predicate is refused."""

    def fail(message: str, line: int | None) -> InputError:
        return InputError(f"{what} {schema.name}: {message}", file=file, line=line or schema.line)

    def check_type(type_name: str, line: int | None) -> None:
        for t in members(domain, type_name):
            if t not in domain.types:
                raise fail(f"unknown type {t}", line)

    def atom(a: Atom, scope: dict[str, str]) -> None:
        for arg in a.args:
            if arg.startswith("?"):
                if arg not in scope:
                    raise fail(f"unbound variable {arg} in {a}", a.line)
            elif arg not in domain.constants:
                raise fail(f"unknown constant {arg} in {a} (declare it in :constants)", a.line)
        if a.predicate == EQUALITY:
            if len(a.args) != 2:
                raise fail(f"= takes 2 arguments, got {len(a.args)}", a.line)
            return
        p = domain.predicates.get(a.predicate)
        if p is None:
            raise fail(f"undefined predicate {a.predicate} in {a}", a.line)
        if len(a.args) != p.arity:
            raise fail(f"predicate {a.predicate} takes {p.arity} argument(s), got {len(a.args)}: {a}", a.line)

    class Names(ScopeWalk):
        def atom(self, f: Atom, scope: dict[str, str]) -> None:
            atom(f, scope)

        def quantified(self, variables: Variables, line: int | None) -> None:
            for _, t in variables:
                check_type(t, line)

    formula = Names().walk

    def effects(items: Sequence[Effect], scope: dict[str, str]) -> None:
        for e in items:
            match e:
                case Literal(a, _):
                    atom(a, scope)
                    if a.predicate == EQUALITY:
                        raise fail("= cannot be an effect", a.line)
                    if getattr(domain.predicates[a.predicate], "derived", False):
                        raise fail(
                            f"changes the derived predicate {a.predicate} in {a} (a derived predicate holds"
                            " exactly where its rules derive it; no action may set or delete it)",
                            a.line,
                        )
                case When(condition, inner):
                    formula(condition, scope)
                    effects(inner, scope)
                case EffectForAll(variables, inner, line):
                    for _, t in variables:
                        check_type(t, line)
                    effects(inner, {**scope, **dict(variables)})
                case Cost(amount, line):
                    expression(amount, scope, line)

    def expression(x: Any, scope: dict[str, str], line: int | None) -> None:
        if isinstance(x, int | float):
            return
        if len(x) == 2:
            name, args = x
            if name not in numeric:
                raise fail(f"undefined function {name}", line)
            if len(args) != numeric[name]:
                raise fail(f"function {name} takes {numeric[name]} argument(s), got {len(args)}", line)
            for arg in args:
                if arg.startswith("?") and arg not in scope:
                    raise fail(f"unbound variable {arg} in ({name} ...)", line)
                if not arg.startswith("?") and arg not in domain.constants:
                    raise fail(f"unknown constant {arg} in ({name} ...)", line)
            return
        expression(x[1], scope, line)
        expression(x[2], scope, line)

    seen: set[str] = set()
    for var, t in schema.params:
        if var in seen:
            raise fail(f"parameter {var} is declared twice", schema.line)
        seen.add(var)
        check_type(t, schema.line)
    scope = dict(schema.params)
    formula(schema.precondition, scope)
    effects(schema.effects, scope)


def predicates_as_types(domain: Domain, schema: Schema) -> tuple[Schema, list[str]]:
    """Read the old IPC idiom of a unary predicate used as a type (``(exists (?p - vip) ...)``,
    miconic's original ADL domain) as the predicate's argument type plus the predicate:
    ``exists`` gets ``(and (vip ?p) ...)``, ``forall`` and effect ``forall`` get
    ``(imply (vip ?p) ...)``, a parameter gets ``(vip ?p)`` in the precondition. Returns the
    schema and the names read so (empty when nothing changed)."""
    used: list[str] = []

    def as_type(type_name: str) -> str | None:
        if type_name in domain.types or type_name.startswith("either:"):
            return None
        p = domain.predicates.get(type_name)
        if p is None or p.arity != 1:
            return None
        used.append(type_name)
        return p.params[0]

    def split(variables: Variables, line: int | None) -> tuple[Variables, list[Atom]]:
        out, guards = [], []
        for var, t in variables:
            base = as_type(t)
            out.append((var, base or t))
            if base is not None:
                guards.append(Atom(t, (var,), line))
        return tuple(out), guards

    class AsTypes(Rewrite[None]):
        def exists(self, f: Exists, _: None) -> Formula:
            vs, guards = split(f.variables, f.line)
            inner = self.visit(f.body, None)
            return Exists(vs, And((*guards, inner), f.line) if guards else inner, f.line)

        def forall(self, f: ForAll, _: None) -> Formula:
            vs, guards = split(f.variables, f.line)
            inner = self.visit(f.body, None)
            return ForAll(vs, Or((*(Not(g, f.line) for g in guards), inner), f.line) if guards else inner, f.line)

    def formula(f: Formula) -> Formula:
        return AsTypes().visit(f, None)

    def effects(items: tuple[Effect, ...]) -> tuple[Effect, ...]:
        out: list[Effect] = []
        for e in items:
            match e:
                case When(condition, inner, line):
                    out.append(When(formula(condition), effects(inner), line))
                case EffectForAll(variables, inner, line):
                    vs, guards = split(variables, line)
                    body = effects(inner)
                    out.append(
                        EffectForAll(vs, (When(And(tuple(guards), line), body, line),) if guards else body, line)
                    )
                case _:
                    out.append(e)
        return tuple(out)

    params, guards = split(schema.params, schema.line)
    pre = formula(schema.precondition)
    if guards:
        pre = And((*guards, pre), schema.line)
    result = Schema(schema.name, params, pre, effects(schema.effects), schema.line)
    return result, sorted(set(used))


def check_axioms(domain: Domain, axioms: Sequence[Axiom], file: str | None) -> None:
    """Check each rule of a derived predicate like an action's precondition (names, arities,
    variables: the body's free variables must be the head's), its head against the predicate's
    declaration, then the rules' stratification; raise an :class:`InputError` with the line."""
    for axiom in axioms:
        p = domain.predicates[axiom.predicate]
        if len(axiom.variables) != p.arity:
            raise InputError(
                f"derived predicate {axiom.predicate} takes {p.arity} argument(s), its rule has {len(axiom.variables)}",
                file=file,
                line=axiom.line,
            )
        assert axiom.body is not None
        schema = Schema(axiom.predicate, axiom.variables, axiom.body, (), axiom.line)
        check_schema(domain, schema, file, {}, what="derived predicate")
    try:
        strata(domain)
    except ValueError as error:
        p, q, culprit = error.args
        how = "itself under a negation" if p == q else f"{q} under a negation, and {q} depends on {p}"
        raise InputError(
            f"derived predicate {p} is not stratified: its rule reads {how} (a rule may negate only"
            " predicates that do not depend on its own)",
            file=file,
            line=culprit.line,
        ) from None
