"""The PDDL reader: domain and problem files (problems for Python and PDDL domains alike).

Parsing uses the PDDL grammar of the ``pddl`` package (AI-Planning/pddl, MIT) run by Lark's
LALR parser with positions kept, so every element read carries its line, objects keep their
declaration order, and syntax errors give ``file:line:column`` and what was expected. PDDL is
case-insensitive: the text is lowercased before parsing (names are printed in lowercase).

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
import math
import re
import warnings
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from lark import Lark, Token, Transformer, Tree
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken, VisitError
from pddl.parser import GRAMMAR_FILE

from ...compile.codegen import compile_schema
from ...compile.interpret import Interpreted
from ...errors import InputError, SinergyWarning
from ...model.axioms import Axiom
from ...model.formulas import And, Atom, Exists, Fact, ForAll, Formula, Not, Or
from ...model.language import ROOT_TYPE, Domain
from ...model.problem import Problem
from ...model.schema import (
    Cost,
    Effect,
    EffectForAll,
    Literal,
    Schema,
    When,
    changed_predicates,
    common_ancestor,
    has_cost,
    members,
)
from .check import check_axioms, check_schema, predicates_as_types
from .fast import Number as _Number
from .fast import Unsure, problem_parts

__all__ = [
    "read_problem",
    "parse_problem_text",
    "read_domain",
    "parse_domain_text",
    "build_domain",
    "check_depth",
    "is_pddl_file",
    "MAX_DEPTH",
]

MAX_DEPTH = 64
"""The deepest nesting of a precondition, goal or effect read (each connective, quantifier,
``when`` and ``forall`` effect a level), after the flattening above."""

_TOKEN_NAMES = {
    "LPAR": "'('",
    "RPAR": "')'",
    "NAME": "a name",
    "TYPE_SEP": "'-'",
    "NUMBER": "a number",
}


@functools.cache
def _parser(start: str) -> Lark:
    # LALR with the transformer applied inline: no parse tree is built (about 3x faster)
    transformer = _ProblemTransformer()
    return Lark(GRAMMAR_FILE.read_text(), parser="lalr", start=start, transformer=transformer)


def _expected(tokens: Iterable[Any]) -> str:
    names = sorted({_TOKEN_NAMES.get(str(t), str(t).lower().replace("_", "-")) for t in tokens})
    if len(names) > 6:
        names = names[:6] + ["..."]
    return ", ".join(names)


def _syntax_error(error: UnexpectedInput, file: str | None, text: str) -> InputError:
    line = getattr(error, "line", None)
    column = getattr(error, "column", None)
    if isinstance(error, UnexpectedEOF):
        return InputError(
            f"unexpected end of file (expected {_expected(error.expected)})", file=file, line=text.count("\n") + 1
        )
    if isinstance(error, UnexpectedToken):
        tok = error.token
        found = "end of file" if tok.type == "$END" else repr(str(tok))
        return InputError(
            f"syntax error: unexpected {found} (expected {_expected(error.expected)})",
            file=file,
            line=line,
            column=column,
        )
    if isinstance(error, UnexpectedCharacters):
        lines = text.splitlines()
        word = ""
        if line is not None and column is not None and 0 < line <= len(lines):
            rest = lines[line - 1][column - 1 :]
            word = rest.split()[0] if rest.split() else rest
            word = word.split(")")[0] or word
        expected = f" (expected {_expected(error.allowed)})" if error.allowed else ""
        return InputError(f"syntax error at {word!r}{expected}", file=file, line=line, column=column)
    return InputError(f"syntax error: {error}", file=file, line=line, column=column)


def _number(token: Token) -> float:
    """A number as written (digits, at most one decimal point), finite."""
    text = str(token)
    if text.count(".") > 1:
        raise InputError(f"{text} is not a number", line=token.line, column=token.column)
    value = float(text)
    if not math.isfinite(value):
        raise InputError(
            f"number {text[:12]}... ({len(text)} characters) is too large", line=token.line, column=token.column
        )
    return value


def _is(token: Any, kind: str) -> bool:
    return isinstance(token, Token) and token.type == kind


def _typed_list(items: list[Any]) -> list[tuple[str, str, int | None]]:
    """``a b - t c`` → [(a, t), (b, t), (c, object)] with lines; ``either`` types are kept as
    ``either:t1:t2``."""
    out: list[tuple[str, str, int | None]] = []
    pending: list[tuple[str, int | None]] = []
    i = 0
    while i < len(items):
        item = items[i]
        if _is(item, "TYPE_SEP"):
            type_name = _type_name(items[i + 1])
            out.extend((n, type_name, line) for n, line in pending)
            pending = []
            i += 2
            continue
        pending.append((str(item), getattr(item, "line", None)))
        i += 1
    out.extend((n, ROOT_TYPE, line) for n, line in pending)
    return out


def _type_name(item: Any) -> str:
    if isinstance(item, Tree):  # type_def
        names = [str(c) for c in item.children if isinstance(c, Token) and c.type in ("NAME", "OBJECT")]
        if len(names) == 1:
            return names[0]
        return "either:" + ":".join(names)
    return str(item)


def _spliced(parts: Iterable[Formula], kind: type[And] | type[Or]) -> tuple[Formula, ...]:
    """``parts`` with the parts of each one of the same ``kind`` in its place (its own parts
    are already flat: formulas are built innermost first)."""
    return tuple(q for p in parts for q in (p.parts if isinstance(p, kind) else (p,)))


def _new(inner: Iterable[tuple[str, str]], outer: Iterable[tuple[str, str]]) -> bool:
    """Whether the variables of an inner quantifier are all distinct from the outer ones."""
    return not {v for v, _ in inner} & {v for v, _ in outer}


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


class _ProblemTransformer(Transformer[Any, Any]):
    """Turns the grammar's parse tree into our :class:`Problem` parts (with lines)."""

    def __init__(self) -> None:
        super().__init__(visit_tokens=False)

    # -- goal descriptions ---------------------------------------------------------
    def constant(self, children: list[Any]) -> str:
        return str(children[0])

    def atomic_formula_term(self, children: list[Any]) -> Atom:
        parts = children[1:-1]
        head = parts[0]
        args = tuple(a if isinstance(a, str) and not isinstance(a, Token) else "?" + str(a) for a in parts[1:])
        return Atom("=" if _is(head, "EQUAL_OP") else str(head), args, children[0].line)

    def gd(self, children: list[Any]) -> Formula:
        if len(children) == 1:
            result: Formula = children[0]
            return result
        head = children[1]
        line = children[0].line
        body = [c for c in children[2:-1] if not _is(c, "LPAR") and not _is(c, "RPAR")]
        kind = head.type if isinstance(head, Token) else ""
        if kind == "AND":
            return And(_spliced(body, And), line)
        if kind == "OR":
            return Or(_spliced(body, Or), line)
        if kind == "NOT":
            return body[0].body if isinstance(body[0], Not) else Not(body[0], line)
        if kind == "IMPLY":
            return Or(_spliced([Not(body[0], line), body[1]], Or), line)
        if kind in ("EXISTS", "FORALL"):
            variables = tuple(("?" + n, t) for n, t, _ in children[3])
            inner = children[5]
            quantifier = Exists if kind == "EXISTS" else ForAll
            if isinstance(inner, quantifier) and _new(inner.variables, variables):
                return quantifier((*variables, *inner.variables), inner.body, line)
            return quantifier(variables, inner, line)
        raise InputError("unsupported requirement :numeric-fluents (a numeric comparison is used here)", line=line)

    def typed_list_variable(self, children: list[Any]) -> list[tuple[str, str, int | None]]:
        return _typed_list(children)

    def type_def(self, children: list[Any]) -> Tree[Any]:
        return Tree("type_def", children)

    # -- problem sections --------------------------------------------------------------
    def typed_list_name(self, children: list[Any]) -> list[tuple[str, str, int | None]]:
        return _typed_list(children)

    def problem_def(self, children: list[Any]) -> tuple[str, Any]:
        return "name", str(children[2])

    def problem_domain(self, children: list[Any]) -> tuple[str, Any]:
        return "domain", (str(children[2]), children[2].line)

    def requirements(self, children: list[Any]) -> tuple[str, Any]:
        return "requirements", [(str(c), c.line) for c in children[2:-1]]

    def objects(self, children: list[Any]) -> tuple[str, Any]:
        return "objects", children[2]

    def atomic_formula_name(self, children: list[Any]) -> Fact:
        parts = children[1:-1]
        return Fact(str(parts[0]), tuple(str(a) for a in parts[1:]), children[0].line)

    def literal_name(self, children: list[Any]) -> Any:
        if len(children) == 1:
            return children[0]
        raise InputError(
            "negative literals are not allowed in :init (facts not listed are false)", line=children[0].line
        )

    def basic_function_term(self, children: list[Any]) -> tuple[str, tuple[str, ...]]:
        names = [str(c) for c in children if _is(c, "NAME")]
        return names[0], tuple(names[1:])

    def num_literal(self, children: list[Any]) -> float:
        return _number(children[0])

    def init_el(self, children: list[Any]) -> Any:
        if len(children) == 1:
            return children[0]
        (name, args), value = children[2], children[3]
        return _Number(name, args, value, children[0].line)

    def init(self, children: list[Any]) -> tuple[str, Any]:
        return "init", children[2:-1]

    def goal(self, children: list[Any]) -> tuple[str, Any]:
        return "goal", children[2]

    def metric_f_exp(self, children: list[Any]) -> Any:
        if len(children) == 1:
            item = children[0]
            return f"({' '.join((item[0], *item[1]))})" if isinstance(item, tuple) else str(item)
        return "(" + " ".join(str(c) for c in children[1:-1]) + ")"

    def metric_spec(self, children: list[Any]) -> tuple[str, Any]:
        return "metric", (f"{children[2]} {children[3]}", children[0].line)

    def problem(self, children: list[Any]) -> dict[str, Any]:
        return dict(c for c in children if isinstance(c, tuple))

    # -- domain sections ----------------------------------------------------------------
    def domain_def(self, children: list[Any]) -> tuple[str, Any]:
        return "name", (str(children[2]), children[2].line)

    def types(self, children: list[Any]) -> tuple[str, Any]:
        return "types", children[2]

    def constants(self, children: list[Any]) -> tuple[str, Any]:
        return "constants", children[2]

    def atomic_formula_skeleton(self, children: list[Any]) -> tuple[str, list[Any], int]:
        return str(children[1]), children[2], children[1].line

    atomic_function_skeleton = atomic_formula_skeleton

    def predicates(self, children: list[Any]) -> tuple[str, Any]:
        return "predicates", children[2:-1]

    def f_typed_list_atomic_function_skeleton(self, children: list[Any]) -> list[Any]:
        return [c for c in children if isinstance(c, tuple)]

    def functions(self, children: list[Any]) -> tuple[str, Any]:
        return "functions", children[2]

    def derived_predicates(self, children: list[Any]) -> Axiom:
        name, variables, line = children[2]
        return Axiom(name, tuple(("?" + n, t) for n, t, _ in variables), children[3], line=line)

    def action_parameters(self, children: list[Any]) -> list[Any]:
        return children[1]

    def emptyor_pregd(self, children: list[Any]) -> Formula:
        if len(children) == 2:
            return And((), children[0].line)
        result: Formula = children[0]
        return result

    def action_body_def(self, children: list[Any]) -> tuple[Formula, tuple[Effect, ...]]:
        pre: Formula = And(())
        effects: tuple[Effect, ...] = ()
        for i in range(0, len(children), 2):
            if children[i] is None:
                continue
            if children[i].type == "PRECONDITION":
                pre = children[i + 1]
            else:
                effects = children[i + 1]
        return pre, effects

    def action_def(self, children: list[Any]) -> Schema:
        name = children[2]
        params = tuple(("?" + n, t) for n, t, _ in children[4])
        pre, effects = children[5]
        return Schema(str(name), params, pre, effects, name.line)

    def emptyor_effect(self, children: list[Any]) -> tuple[Effect, ...]:
        if len(children) == 2:
            return ()
        result: tuple[Effect, ...] = children[0]
        return result

    def effect(self, children: list[Any]) -> tuple[Effect, ...]:
        if len(children) == 1:
            return tuple(children[0])
        return tuple(e for c in children[2:-1] for e in c)

    def c_effect(self, children: list[Any]) -> list[Effect]:
        if len(children) == 1:
            return children[0]
        head = children[1]
        line = children[0].line
        if head.type == "FORALL":
            variables = tuple(("?" + n, t) for n, t, _ in children[3])
            inner = children[5]
            if len(inner) == 1 and isinstance(inner[0], EffectForAll) and _new(inner[0].variables, variables):
                return [EffectForAll((*variables, *inner[0].variables), inner[0].effects, line)]
            return [EffectForAll(variables, inner, line)]
        if head.type == "WHEN":
            return [When(children[2], tuple(children[3]), line)]
        raise InputError("unsupported requirement :non-deterministic (oneof effects)", line=line)

    def p_effect(self, children: list[Any]) -> list[Effect]:
        if len(children) == 1:
            item = children[0]
            return [item] if isinstance(item, Cost) else [Literal(item, True)]
        return [Literal(children[2], False)]

    def cond_effect(self, children: list[Any]) -> list[Effect]:
        if len(children) == 1:
            return children[0]
        return [e for c in children[2:-1] for e in c]

    def num_effect(self, children: list[Any]) -> Cost:
        op, head, amount = children[1], children[2], children[3]
        line = children[0].line
        if str(op) != "increase" or head != ("total-cost", ()):
            raise InputError(
                f"unsupported requirement :numeric-fluents ({op} of a numeric fluent; only"
                " (increase (total-cost) ...) is supported)",
                line=line,
            )
        return Cost(amount, line)

    def f_head(self, children: list[Any]) -> tuple[str, tuple[str, ...]]:
        if len(children) == 1:
            return str(children[0]), ()
        args = tuple(a if isinstance(a, str) and not isinstance(a, Token) else "?" + str(a) for a in children[2:-1])
        return str(children[1]), args

    def f_exp(self, children: list[Any]) -> Any:
        if len(children) == 1:
            return children[0]
        op = str(children[1])
        operands = children[2:-1]
        if op == "-" and len(operands) == 1:
            return ("-", 0.0, operands[0])
        result = operands[0]
        for x in operands[1:]:
            result = (op, result, x)
        return result

    def domain(self, children: list[Any]) -> dict[str, Any]:
        parts: dict[str, Any] = {"actions": []}
        parts["axioms"] = []
        for c in children:
            if isinstance(c, Schema):
                parts["actions"].append(c)
            elif isinstance(c, Axiom):
                parts["axioms"].append(c)
            elif isinstance(c, tuple):
                parts[c[0]] = c[1]
        return parts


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
    """The parts of a lowercased domain or problem text; every error an :class:`InputError` at
    its place in ``file``."""
    try:
        parts: dict[str, Any] = _parser(start).parse(lowered)  # type: ignore[assignment]
    except UnexpectedInput as error:
        raise _syntax_error(error, file, lowered) from None
    except VisitError as error:
        inner = error.orig_exc
        if isinstance(inner, InputError):
            raise inner.located(file) if file else inner from None
        raise InputError(f"cannot read {start}: {inner}", file=file) from None
    except InputError as error:
        raise error.located(file) if file else error from None
    return parts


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
    return _build_domain(_parse("domain", lowered, file), file)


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
