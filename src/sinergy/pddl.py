"""The PDDL front end: problem files (for Python and PDDL domains alike).

Parsing uses the PDDL grammar of the ``pddl`` package (AI-Planning/pddl, MIT) run by Lark's
LALR parser with positions kept, so every element read carries its line, objects keep their
declaration order, and syntax errors give ``file:line:column`` and what was expected. PDDL is
case-insensitive: the text is lowercased before parsing (names are printed in lowercase).
"""

from __future__ import annotations

import functools
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from lark import Lark, Token, Transformer, Tree
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken, VisitError
from pddl.parser import GRAMMAR_FILE

from .errors import InputError
from .goals import And, Atom, Exists, ForAll, Formula, Not, Or
from .language import ROOT_TYPE, Domain
from .problem import Fact, Problem

__all__ = ["read_problem", "parse_problem_text"]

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
            return And(tuple(body), line)
        if kind == "OR":
            return Or(tuple(body), line)
        if kind == "NOT":
            return Not(body[0], line)
        if kind == "IMPLY":
            return Or((Not(body[0], line), body[1]), line)
        if kind in ("EXISTS", "FORALL"):
            variables = tuple(("?" + n, t) for n, t, _ in children[3])
            inner = children[5]
            return (Exists if kind == "EXISTS" else ForAll)(variables, inner, line)
        raise InputError("numeric comparisons are not supported in goals", line=line)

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
        return "requirements", [str(c) for c in children[2:-1]]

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

    def init_el(self, children: list[Any]) -> Any:
        if len(children) == 1:
            return children[0]
        return ("numeric", children[0].line)

    def init(self, children: list[Any]) -> tuple[str, Any]:
        return "init", children[2:-1]

    def goal(self, children: list[Any]) -> tuple[str, Any]:
        return "goal", children[2]

    def metric_spec(self, children: list[Any]) -> tuple[str, Any]:
        return "metric", " ".join(str(t) for t in Tree("m", children).scan_values(lambda v: isinstance(v, Token)))

    def problem(self, children: list[Any]) -> dict[str, Any]:
        return dict(c for c in children if isinstance(c, tuple))


def parse_problem_text(text: str, *, file: str | None = None) -> Problem:
    """Parse the text of a PDDL problem (syntax only; :func:`~sinergy.problem.check_problem`
    checks it against a domain)."""
    lowered = text.lower()
    try:
        parts: dict[str, Any] = _parser("problem").parse(lowered)  # type: ignore[assignment]
    except UnexpectedInput as error:
        raise _syntax_error(error, file, lowered) from None
    except VisitError as error:
        inner = error.orig_exc
        if isinstance(inner, InputError):
            raise inner.located(file) if file else inner from None
        raise InputError(f"cannot read problem: {inner}", file=file) from None
    except InputError as error:
        raise error.located(file) if file else error from None
    objects = parts.get("objects", [])
    init: list[Fact] = []
    for el in parts["init"]:
        if isinstance(el, Fact):  # numeric initialisations, e.g. (= (total-cost) 0), are left out
            init.append(el)
    domain_name, domain_line = parts["domain"]
    metric = parts.get("metric")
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
    )


def read_problem(path: Path | str, domain: Domain | None = None) -> Problem:
    """Read a PDDL problem file; errors name the file and line."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as error:
        raise InputError(f"cannot read problem file: {error.strerror}", file=str(path)) from None
    except UnicodeDecodeError:
        raise InputError("cannot read problem file: not a text file", file=str(path)) from None
    problem = parse_problem_text(text, file=str(path))
    del domain
    return problem
