"""The Lark reader of PDDL: the ``pddl`` package's grammar (AI-Planning/pddl, MIT) run by Lark's
LALR parser with positions kept, every element read carrying its line, and syntax errors given as
``file:line:column`` with what was expected.

:mod:`.parser` imports it only when :mod:`.fast` is not sure of a text (and for every error): it
is the reference the fast reader is tested against.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterable
from typing import Any

from lark import Lark, Token, Transformer, Tree
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken, VisitError

from ...errors import InputError
from ...model.axioms import Axiom
from ...model.formulas import And, Atom, Exists, Fact, ForAll, Formula, Not, Or
from ...model.language import ROOT_TYPE
from ...model.schema import Cost, Effect, EffectForAll, Literal, Schema, When
from .fast import Number

__all__ = ["parse"]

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
    from pddl.parser import GRAMMAR_FILE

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
        return Number(name, args, value, children[0].line)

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


def parse(start: str, lowered: str, file: str | None) -> dict[str, Any]:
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
