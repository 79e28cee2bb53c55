"""The PDDL reader: domain and problem files (problems for Python and PDDL domains alike).

Parsing uses the PDDL grammar of the ``pddl`` package (AI-Planning/pddl, MIT) run by Lark's
LALR parser with positions kept (:mod:`.grammar`), so every element read carries its line, objects
keep their declaration order, and syntax errors give ``file:line:column`` and what was expected.
Well-formed texts in the common part of the grammar are read without Lark, by hand
(:mod:`.fast`, tested to give the same): Lark's import and tables cost every process time, and
its parsing is slow on large problems (``docs/measurements.md``). PDDL is case-insensitive: the text is
lowercased before parsing (names are printed in lowercase).

Nesting is read flat where that means the same: ``(and a (and b c))`` as ``(and a b c)`` (and
``or`` alike), ``(not (not a))`` as ``a``, ``(exists (?x) (exists (?y) f))`` as ``(exists (?x ?y)
f)`` (``forall`` and ``forall`` effects alike, where the inner variables are new). What stays
nested deeper than :data:`MAX_DEPTH` levels (alternating connectives and quantifiers) is refused
with its line: no IPC domain nests a tenth as deep, and every reader of formulas walks them
recursively.
"""

from __future__ import annotations

import dataclasses
import functools
import re
import warnings
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from ...compile.codegen import compile_schema
from ...compile.interpret import Interpreted
from ...errors import InputError, SinergyWarning
from ...model.axioms import Axiom
from ...model.formulas import And, Exists, Fact, ForAll, Formula, Not, Or
from ...model.language import ROOT_TYPE, Domain
from ...model.problem import Problem
from ...model.schema import (
    Effect,
    EffectForAll,
    Schema,
    When,
    changed_predicates,
    common_ancestor,
    has_cost,
    members,
)
from .check import check_axioms, check_schema, predicates_as_types
from .fast import Number as _Number
from .fast import Unsure, domain_parts, problem_parts

__all__ = [
    "read_problem",
    "parse_problem_text",
    "read_domain",
    "parse_domain_text",
    "build_domain",
    "check_depth",
    "domain_for",
    "is_pddl_file",
    "MAX_DEPTH",
]

MAX_DEPTH = 64
"""The deepest nesting of a precondition, goal or effect read (each connective, quantifier,
``when`` and ``forall`` effect a level), after the flattening above."""


def _too_deep(items: Iterable[Formula | Effect]) -> int | None | bool:
    """The line of the first connective, quantifier, ``when`` or ``forall`` effect in ``items``
    (formulas or effects) inside :data:`MAX_DEPTH` others (True when it has no line), or None;
    walked without recursion."""
    stack: list[tuple[Any, int]] = [(item, 0) for item in items]
    while stack:
        node, outside = stack.pop()
        match node:
            case And(parts) | Or(parts):
                children: tuple[Any, ...] = parts
            case Not(body) | Exists(_, body) | ForAll(_, body):
                children = (body,)
            case When(condition, effects):
                children = (condition, *effects)
            case EffectForAll(_, effects):
                children = effects
            case _:  # an atom, a literal, a cost
                continue
        if outside + 1 > MAX_DEPTH:
            line: int | None = node.line
            return True if line is None else line
        stack.extend((c, outside + 1) for c in children)
    return None


def check_depth(items: Iterable[Formula | Effect], what: str, file: str | None, line: int | None) -> None:
    """Refuse ``what`` (formulas or effects) when nested deeper than :data:`MAX_DEPTH` levels."""
    found = _too_deep(items)
    if found is not None:
        raise InputError(
            f"{what} is nested more than {MAX_DEPTH} levels deep (sinergy reads at most {MAX_DEPTH}:"
            " connectives, quantifiers, when and forall effects)",
            file=file,
            line=line if found is True else found,
        )


def parse_problem_text(text: str, *, file: str | None = None) -> Problem:
    """Parse the text of a PDDL problem (syntax only; :func:`~sinergy.model.problem.check_problem`
    checks it against a domain)."""
    lowered = text.lower()
    try:  # the common case, without Lark (:mod:`.fast`); anything else, and every error, is Lark's
        parts = problem_parts(lowered)
    except (Unsure, RecursionError):
        parts = _parse("problem", lowered, file)
    objects = parts.get("objects", [])
    init = [el for el in parts["init"] if isinstance(el, Fact)]
    numbers = [el for el in parts["init"] if isinstance(el, _Number)]
    domain_name, domain_line = parts["domain"]
    check_depth([parts["goal"]], "the goal", file, domain_line)
    metric, metric_line = parts.get("metric") or (None, None)
    if metric is not None and metric != "minimize (total-cost)":
        raise InputError(f"unsupported metric {metric} (only minimize (total-cost))", file=file, line=metric_line)
    return Problem(
        name=parts["name"],
        domain_name=domain_name,
        objects=tuple((n, t) for n, t, _ in objects),
        init=tuple(init),
        goal=parts["goal"],
        source=file,
        object_lines=tuple(line for _, _, line in objects),
        domain_line=domain_line,
        metric=metric,
        numbers=tuple((n.name, n.args, n.value) for n in numbers),
        number_lines=tuple(n.line for n in numbers),
    )


def _parse(start: str, lowered: str, file: str | None) -> dict[str, Any]:
    """The parts of a lowercased domain or problem text read by Lark (:mod:`.grammar`, imported
    only here: Lark and its tables cost a process time, and :mod:`.fast` reads the common
    case); every error an :class:`InputError` at its place in ``file``."""
    from .grammar import parse

    return parse(start, lowered, file)


def _read_text(path: Path, what: str) -> str:
    try:
        return path.read_text(encoding="utf-8-sig")
    except OSError as error:
        raise InputError(f"cannot read {what} file: {error.strerror}", file=str(path)) from None
    except UnicodeDecodeError:
        raise InputError(f"cannot read {what} file: not a text file", file=str(path)) from None


def read_problem(path: Path | str, domain: Domain | None = None) -> Problem:
    """Read a PDDL problem file; errors name the file and line."""
    path = Path(path)
    problem = parse_problem_text(_read_text(path, "problem"), file=str(path))
    del domain
    return problem


# -- domains ------------------------------------------------------------------------------------

SUPPORTED_REQUIREMENTS = frozenset(
    {
        ":strips",
        ":typing",
        ":negative-preconditions",
        ":disjunctive-preconditions",
        ":equality",
        ":existential-preconditions",
        ":universal-preconditions",
        ":quantified-preconditions",
        ":conditional-effects",
        ":adl",
        ":action-costs",
        ":derived-predicates",
    }
)
"""PDDL requirements sinergy plans with; any other is refused before parsing."""

_REQUIREMENTS = re.compile(r"\(\s*:requirements((?:\s+:[a-z0-9_\-]+)*)\s*\)")
_SECTIONS = {":durative-action": ":durative-actions"}


def _check_requirements(text: str, file: str | None) -> None:
    """Refuse unsupported requirements up front, naming each and its line."""
    for m in _REQUIREMENTS.finditer(text):
        for key in re.finditer(r":[a-z0-9_\-]+", m.group(1)):
            if key.group(0) not in SUPPORTED_REQUIREMENTS:
                line = text.count("\n", 0, m.start(1) + key.start()) + 1
                supported = ", ".join(sorted(SUPPORTED_REQUIREMENTS))
                raise InputError(
                    f"unsupported requirement {key.group(0)} (sinergy supports {supported})",
                    file=file,
                    line=line,
                )
    for section, requirement in _SECTIONS.items():
        used = re.search(r"\(\s*" + re.escape(section) + r"[\s(]", text)
        if used:
            line = text.count("\n", 0, used.start()) + 1
            raise InputError(f"unsupported requirement {requirement} ({section} is used here)", file=file, line=line)


def parse_domain_text(text: str, *, file: str | None = None) -> Domain:
    """Parse and check the text of a PDDL domain; the result plans like a Python domain."""
    lowered = _strip_comments(text.lower())
    _check_requirements(lowered, file)
    try:  # as for problems: the common case without Lark
        parts = domain_parts(lowered)
    except (Unsure, RecursionError):
        parts = _parse("domain", lowered, file)
    return _build_domain(parts, file)


def _strip_comments(text: str) -> str:
    """Comments blanked out (same length, so lines and columns stay), for the requirement scan."""
    return re.sub(r";[^\n]*", lambda m: " " * len(m.group(0)), text)


def _build_domain(parts: dict[str, Any], file: str | None) -> Domain:
    name, _ = parts["name"]
    return build_domain(
        name,
        types=parts.get("types") or [],
        constants=parts.get("constants") or [],
        predicates=parts.get("predicates") or [],
        functions=parts.get("functions") or [],
        actions=parts["actions"],
        axioms=parts.get("axioms") or [],
        file=file,
    )


def _one_parent_each(types: Declared, fail: Any, file: str | None) -> dict[str, tuple[str, int | None]]:
    """Each declared type's parent and line (a parent never declared: a type under object).

    A type declared more than once (storage's ``area``, under ``object`` and again under
    ``surface``) is read as Fast Downward's translator reads it: a subtype of every parent named
    (its ``set_supertypes`` takes the transitive closure of all the declarations). When one of
    them descends from all the others, that is one type under the most specific parent, and a
    :class:`SinergyWarning` says so once, with the line; parents that are not on one chain
    would need a type with two parents, and are refused."""
    parents: dict[str, list[tuple[str, int | None]]] = {}
    for type_name, parent, line in types:
        if type_name != ROOT_TYPE:
            parents.setdefault(type_name, []).append((parent, line))
    for named in list(parents.values()):
        for parent, line in named:
            if parent != ROOT_TYPE and parent not in parents:
                parents[parent] = [(ROOT_TYPE, line)]
    chosen: dict[str, tuple[str, int | None]] = {}

    def ancestors(type_name: str, path: tuple[str, ...]) -> set[str]:
        out: set[str] = set()
        start = type_name
        while type_name != ROOT_TYPE:
            type_name = choose(type_name, path)
            if type_name in out or type_name == start:
                raise fail(f"type {type_name} descends from itself", chosen[type_name][1])
            out.add(type_name)
        return out

    def choose(type_name: str, path: tuple[str, ...]) -> str:
        if type_name in chosen:
            return chosen[type_name][0]
        named = parents[type_name]
        distinct = list(dict.fromkeys(p for p, _ in named))
        for parent, line in named:
            if parent == type_name or parent in path:
                raise fail(f"type {type_name} descends from itself", line)
        pick = distinct[0]
        if len(distinct) > 1:
            above = {p: ancestors(p, (*path, type_name)) for p in distinct}
            best = [p for p in distinct if all(q == p or q in above[p] for q in distinct)]
            if not best:
                raise fail(
                    f"type {type_name} is declared under {' and '.join(distinct)}, which are not on one chain"
                    " (sinergy's types form a tree: a type has one parent)",
                    named[1][1],
                )
            pick = best[0]
        if len(named) > 1:
            where = f"{file}:{named[1][1]}: " if file else ""
            lines = ", ".join(str(line) for _, line in named)
            warnings.warn(
                f"{where}type {type_name} is declared {len(named)} times (under {', '.join(p for p, _ in named)};"
                f" lines {lines}): read as Fast Downward reads it, a subtype of every parent named, i.e. of {pick}",
                SinergyWarning,
                stacklevel=4,
            )
        chosen[type_name] = (pick, named[0][1])
        return pick

    for type_name in parents:
        choose(type_name, ())
    return chosen


Declared = Sequence[tuple[str, str, int | None]]
"""Typed names as declared, in order: ``(name, type, line)`` (a type ``either:a:b`` for ``(either a b)``)."""


def build_domain(
    name: str,
    *,
    types: Declared,
    constants: Declared,
    predicates: Sequence[tuple[str, Declared, int | None]],
    actions: Sequence[Schema],
    functions: Sequence[tuple[str, Declared, int | None]] = (),
    axioms: Sequence[Axiom] = (),
    file: str | None = None,
) -> Domain:
    """The :class:`Domain` of a PDDL domain's parts, checked: ``types`` as ``(type, parent,
    line)`` in any order (a parent never declared is a type under ``object``), ``constants``,
    ``predicates`` as ``(name, parameters, line)``, ``functions`` alike (``total-cost`` is
    implied), ``actions`` as :class:`Schema` s, ``axioms`` the rules of derived predicates
    (:class:`~sinergy.model.axioms.Axiom`, each predicate declared in ``predicates``). The PDDL
    reader builds its domains here, and so does every other front end that has a domain's parts
    (:mod:`sinergy.io.from_up`): checks, static predicates, compiled bodies and the connectives
    are the same whoever read them."""
    domain = Domain(name, source=file)

    def fail(message: str, line: int | None) -> InputError:
        return InputError(message, file=file, line=line)

    # types: declared in any order; a parent never declared is a type under object
    declared = _one_parent_each(types, fail, file)

    def add(type_name: str, path: tuple[str, ...]) -> None:
        if type_name == ROOT_TYPE or type_name in domain.types:
            return
        parent, line = declared[type_name]
        if parent in path:
            raise fail(f"type {type_name} descends from itself", line)
        add(parent, (*path, type_name))
        domain.add_type(type_name, parent)

    for type_name in declared:
        add(type_name, ())

    def known_type(type_name: str, line: int | None, what: str) -> str:
        for t in members(domain, type_name):
            if t not in domain.types:
                raise fail(f"{what}: unknown type {t}", line)
        return common_ancestor(domain, members(domain, type_name))

    for const, type_name, line in constants:
        if const in domain.constants:
            raise fail(f"constant {const} is declared twice", line)
        domain.constants[const] = known_type(type_name, line, f"constant {const}")

    schemas = actions
    changed: set[str] = set()
    for schema in schemas:
        changed |= changed_predicates(schema.effects)
    derived = {a.predicate for a in axioms}
    for pred, variables, line in predicates:
        if pred in domain.predicates:
            raise fail(f"predicate {pred} is declared twice", line)
        params = tuple(known_type(t, line, f"predicate {pred}") for _, t, _ in variables)
        domain.predicate(pred, *params, static=pred not in changed and pred not in derived)
    _add_axioms(domain, axioms, known_type, file)
    for fname, variables, line in functions:
        if fname == "total-cost":
            continue
        domain.functions[fname] = tuple(known_type(t, line, f"function {fname}") for _, t, _ in variables)
    arities = {f: len(ts) for f, ts in domain.functions.items()}
    for original in schemas:
        check_depth([original.precondition, *original.effects], f"action {original.name}", file, original.line)
        schema, as_types = predicates_as_types(domain, original)
        if as_types:
            where = f"{file}:{schema.line}: " if file else ""
            warnings.warn(
                f"{where}action {schema.name}: predicate(s) {', '.join(as_types)} used as types;"
                " read as their argument type with the predicate as a condition",
                SinergyWarning,
                stacklevel=2,
            )
        if schema.name in domain.operators:
            raise fail(f"action {schema.name} is declared twice", schema.line)
        check_schema(domain, schema, file, arities)
        body = Interpreted(domain, schema)
        params = tuple(known_type(t, schema.line, f"action {schema.name}") for _, t in schema.params)
        domain.add_operator(
            schema.name,
            params,
            body,
            source=f"{file}:{schema.line}" if file else None,
            compile=functools.partial(compile_schema, schema=schema),
            explain=body.explain,
        )
        domain.costs = domain.costs or has_cost(schema.effects)
    if not domain.operators:
        raise fail(f"domain {name} defines no action", None)
    if any(op.arity <= 1 for op in domain.operators.values()):
        # a 0-ary action is a GP leaf, and a chain of unary ones holds a single leaf: without a
        # connective a program could contain only one of them (movie: rewind, then reset)
        domain.connectives = ("prog2",)
    return domain


def _add_axioms(domain: Domain, axioms: Sequence[Axiom], known_type: Any, file: str | None) -> None:
    """The rules of the derived predicates, checked (names, types, stratification), with
    their sources; a derived predicate must be declared in ``:predicates``."""
    for axiom in axioms:
        p = domain.predicates.get(axiom.predicate)
        if p is None:
            raise InputError(
                f"derived predicate {axiom.predicate} is not declared in :predicates", file=file, line=axiom.line
            )
        domain.predicates[axiom.predicate] = dataclasses.replace(p, derived=True)
        for _, t in axiom.variables:
            known_type(t, axiom.line, f"derived predicate {axiom.predicate}")
        assert axiom.body is not None
        check_depth([axiom.body], f"derived predicate {axiom.predicate}", file, axiom.line)
        source = f"{file}:{axiom.line}" if file else None
        domain.axioms.append(dataclasses.replace(axiom, source=source))
    check_axioms(domain, domain.axioms, file)


def read_domain(path: Path | str) -> Domain:
    """Read a PDDL domain file; errors name the file, line and column."""
    path = Path(path)
    return parse_domain_text(_read_text(path, "domain"), file=str(path))


def domain_for(problem: Path) -> Path | None:
    """The domain file Fast Downward pairs with ``problem`` when given none (its driver's rule:
    ``domain.pddl``, ``<problem>-domain.pddl``, ``<first three letters>-domain.pddl``,
    ``domain_<problem>``, ``domain-<problem>`` beside it), or None."""
    for name in (
        "domain.pddl",
        problem.stem + "-domain" + problem.suffix,
        problem.name[:3] + "-domain.pddl",
        "domain_" + problem.name,
        "domain-" + problem.name,
    ):
        if (problem.parent / name).exists():
            return problem.parent / name
    return None


def is_pddl_file(path: Path) -> bool:
    """Whether ``path`` is a PDDL file (by suffix, or by a text starting with ``(define``)."""
    if path.suffix.lower() == ".pddl":
        return True
    try:
        with path.open(encoding="utf-8-sig") as f:
            head = f.read(4096)
    except (OSError, UnicodeDecodeError):
        return False
    return bool(re.match(r"\s*(;[^\n]*\n\s*)*\(\s*define\b", head, re.IGNORECASE))
