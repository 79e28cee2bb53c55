"""A fast reader of well-formed PDDL domains and problems: the common case without Lark.

Lark's LALR parser (:mod:`.grammar`) is slow a token, and importing it and building its tables
costs every process: the 100 × 100 robot-navigation problems (250,000 tokens) took longer to
read than to plan for (``docs/measurements.md``). This
reader splits the lowercased text with one regular expression and descends it by hand, building
exactly what :class:`.grammar._ProblemTransformer` builds (the same formulas, effects, schemas,
facts and lines; the tests compare the two on every shared domain and problem).

It reads only what it is sure of: on anything else — a token that is not a plain name, number
or parenthesis, a keyword where a name should be, a section out of place, a negative or
numeric expression, nesting past :data:`_MAX_NESTING` — it gives up (:class:`Unsure`) and the
Lark reader reads the text instead, so that every error message, and every reading of a
corner of the grammar, stays the Lark reader's.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ...model.axioms import Axiom
from ...model.formulas import And, Atom, Exists, Fact, ForAll, Formula, Not, Or
from ...model.schema import Cost, Effect, EffectForAll, Literal, Schema, When

__all__ = ["Number", "Unsure", "domain_parts", "problem_parts"]

_TOKENS = re.compile(r"[()]|[^\s();]+")
_NAME = re.compile(r"[a-z][a-z0-9\-_]*\Z")
_NUMBER = re.compile(r"[0-9]+(?:\.[0-9]+)?\Z")
_MAX_NESTING = 200  # deeper goals go to Lark (whose reading is not recursive); the parser refuses past 64

# every keyword of the grammar a problem could meet: never read as a name here (Lark's lexer
# gives keywords priority over names; which wins where is Lark's to say)
_KEYWORDS = frozenset(
    (
        "define",
        "domain",
        "problem",
        "and",
        "or",
        "not",
        "imply",
        "exists",
        "forall",
        "when",
        "either",
        "object",
        "oneof",
        "assign",
        "scale-up",
        "scale-down",
        "increase",
        "decrease",
        "maximize",
        "minimize",
        "number",
    )
)
_REQUIREMENTS = frozenset(
    (
        ":strips",
        ":typing",
        ":equality",
        ":non-deterministic",
        ":negative-preconditions",
        ":disjunctive-preconditions",
        ":derived-predicates",
        ":conditional-effects",
        ":existential-preconditions",
        ":universal-preconditions",
        ":quantified-preconditions",
        ":adl",
        ":numeric-fluents",
        ":fluents",
        ":action-costs",
    )
)


@dataclass(frozen=True, slots=True)
class Number:
    """``(= (f args...) value)`` in :init."""

    name: str
    args: tuple[str, ...]
    value: float
    line: int | None


class Unsure(Exception):
    """The text is not in the part of the grammar this reader reads: Lark reads it."""


class _Tokens:
    """The text's tokens (names, numbers, parentheses) with their lines, read front to back."""

    __slots__ = ("words", "lines", "i", "names")

    def __init__(self, text: str) -> None:
        words: list[str] = []
        lines: list[int] = []
        find = _TOKENS.findall
        for number, line in enumerate(text.split("\n"), 1):
            if ";" in line:
                line = line.partition(";")[0]
            found = find(line)
            if found:
                words += found
                lines += [number] * len(found)
        self.words = words
        self.lines = lines
        self.i = 0
        self.names: set[str] = set()  # the words already found to be names

    def next(self) -> str:
        i = self.i
        if i >= len(self.words):
            raise Unsure
        self.i = i + 1
        return self.words[i]

    def peek(self) -> str | None:
        return self.words[self.i] if self.i < len(self.words) else None

    def line(self) -> int:
        """The line of the token :meth:`next` gave last."""
        return self.lines[self.i - 1]

    def expect(self, word: str) -> int:
        if self.next() != word:
            raise Unsure
        return self.line()

    def name(self) -> str:
        return self.is_name(self.next())

    def is_name(self, w: str) -> str:
        """``w``, a name (not a keyword), else :class:`Unsure`."""
        if w not in self.names:
            if w in _KEYWORDS or not _NAME.match(w):
                raise Unsure
            self.names.add(w)
        return w


def problem_parts(text: str) -> dict[str, Any]:
    """The parts :func:`.parser._parse` gives for the lowercased problem ``text`` (name, domain,
    requirements, objects, init, goal, metric), or :class:`Unsure`."""
    t = _Tokens(text)
    parts: dict[str, Any] = {}
    t.expect("(")
    t.expect("define")
    t.expect("(")
    t.expect("problem")
    parts["name"] = t.name()
    t.expect(")")
    t.expect("(")
    t.expect(":domain")
    parts["domain"] = (t.name(), t.line())
    t.expect(")")
    t.expect("(")
    section = t.next()
    if section == ":requirements":
        parts["requirements"] = _requirements(t)
        t.expect("(")
        section = t.next()
    if section == ":objects":
        parts["objects"] = _typed_names(t)
        t.expect("(")
        section = t.next()
    if section != ":init":
        raise Unsure
    parts["init"] = _init(t)
    t.expect("(")
    t.expect(":goal")
    parts["goal"] = _gd(t, 0)
    t.expect(")")
    if t.peek() == "(":
        t.next()
        line = t.line()
        t.expect(":metric")
        direction = t.next()
        if direction not in ("minimize", "maximize"):
            raise Unsure
        parts["metric"] = (f"{direction} {_metric_function(t)}", line)
        t.expect(")")
    t.expect(")")
    if t.peek() is not None:
        raise Unsure
    return parts


def _requirements(t: _Tokens) -> list[tuple[str, int]]:
    out = []
    while t.peek() != ")":
        key = t.next()
        if key not in _REQUIREMENTS:
            raise Unsure
        out.append((key, t.line()))
    t.next()
    if not out:
        raise Unsure
    return out


def _typed_names(t: _Tokens) -> list[tuple[str, str, int | None]]:
    """``a b - t c )`` → [(a, t, line), (b, t, line), (c, object, line)], the ``)`` read."""

    def name(t: _Tokens) -> tuple[str, int | None]:
        return t.name(), t.lines[t.i - 1]

    return _typed_list(t, name, _primitive)


def _typed_list(
    t: _Tokens, item: Callable[[_Tokens], tuple[str, int | None]], type_of: Callable[[_Tokens], str]
) -> list[tuple[str, str, int | None]]:
    """A typed list up to its ``)`` (read): the items ``item`` reads, each typed by the ``- T``
    (read by ``type_of``) after it, or ``object``."""
    out: list[tuple[str, str, int | None]] = []
    pending: list[tuple[str, int | None]] = []
    while True:
        w = t.peek()
        if w == ")":
            t.next()
            break
        if w == "-":
            t.next()
            if not pending:
                raise Unsure
            type_name = type_of(t)
            out.extend((n, type_name, line) for n, line in pending)
            pending = []
            continue
        pending.append(item(t))
    out.extend((n, "object", line) for n, line in pending)
    return out


def _init(t: _Tokens) -> list[Fact | Number]:
    """The facts and numbers (``(= (f a) 1)``) of ``(:init ...)`` (its ``(:init`` read), the
    closing ``)`` read; negative literals go to Lark (which refuses them). The hot loop of a
    large problem (50,000 facts in rnp-8): a fact is the words up to the next ``)``."""
    out: list[Fact | Number] = []
    words, lines, names, is_name = t.words, t.lines, t.names, t.is_name
    i = t.i
    try:
        while True:
            w = words[i]
            if w == ")":
                t.i = i + 1
                return out
            if w != "(":
                raise Unsure
            line = lines[i]
            j = words.index(")", i + 1)
            fact = words[i + 1 : j]
            if fact and fact[0] == "=":
                t.i = i + 2
                out.append(_number_fact(t, line))
                i = t.i
                continue
            if not fact:
                raise Unsure
            for w in fact:
                if w not in names:
                    is_name(w)  # "(" (a nested literal) and keywords are no names
            out.append(Fact(fact[0], tuple(fact[1:]), line))
            i = j + 1
    except (IndexError, ValueError):  # the text ends first
        raise Unsure from None


def _number_fact(t: _Tokens, line: int) -> Number:
    """``(= (f a b) 1.5)`` or ``(= f 1.5)``, its ``(=`` read."""
    if t.peek() == "(":
        t.next()
        names = [t.name()]
        while t.peek() != ")":
            names.append(t.name())
        t.next()
    else:
        names = [t.name()]
    value = _number(t.next())
    t.expect(")")
    return Number(names[0], tuple(names[1:]), value, line)


def _term(t: _Tokens) -> str | None:
    """A goal atom's argument (a constant, or ``?x`` as ``?x``), or None at its ``)``."""
    w = t.next()
    if w == ")":
        return None
    if w[0] == "?":
        name = w[1:]
        # "? x": Lark reads it; so do we
        return "?" + (t.is_name(name) if name else t.name())
    return t.is_name(w)


def _gd(t: _Tokens, depth: int) -> Formula:
    """A goal description, its ``(`` not yet read."""
    if depth > _MAX_NESTING:
        raise Unsure
    t.expect("(")
    line = t.line()
    head = t.next()
    if head == "and" or head == "or":
        body = []
        while t.peek() != ")":
            body.append(_gd(t, depth + 1))
        t.next()
        kind = And if head == "and" else Or
        return kind(tuple(q for p in body for q in (p.parts if isinstance(p, kind) else (p,))), line)
    if head == "not":
        inner = _gd(t, depth + 1)
        t.expect(")")
        return inner.body if isinstance(inner, Not) else Not(inner, line)
    if head == "imply":
        a = _gd(t, depth + 1)
        b = _gd(t, depth + 1)
        t.expect(")")
        return Or((Not(a, line), *(b.parts if isinstance(b, Or) else (b,))), line)
    if head == "exists" or head == "forall":
        t.expect("(")
        variables = tuple(("?" + n, ty) for n, ty, _ in _typed_variables(t))
        inner = _gd(t, depth + 1)
        t.expect(")")
        quantifier = Exists if head == "exists" else ForAll
        if isinstance(inner, quantifier) and not {v for v, _ in inner.variables} & {v for v, _ in variables}:
            return quantifier((*variables, *inner.variables), inner.body, line)
        return quantifier(variables, inner, line)
    if head == "=":
        return _equality(t, line)
    t.is_name(head)
    args = []
    while (arg := _term(t)) is not None:
        args.append(arg)
    return Atom(head, tuple(args), line)


def _equality(t: _Tokens, line: int) -> Atom:
    """``(= a b)`` of two constants or variables (anything else, a numeric comparison, is Lark's)."""
    a, b = _term(t), _term(t)
    if a is None or b is None or t.next() != ")":
        raise Unsure
    return Atom("=", (a, b), line)


def _primitive(t: _Tokens) -> str:
    """A type's name (``object`` too)."""
    w = t.next()
    return w if w == "object" else t.is_name(w)


def _type(t: _Tokens) -> str:
    """A variable's type: a name, or ``(either a b)`` as ``either:a:b`` (``(either a)`` as ``a``)."""
    if t.peek() != "(":
        return _primitive(t)
    t.next()
    t.expect("either")
    names = [_primitive(t)]
    while t.peek() != ")":
        names.append(_primitive(t))
    t.next()
    return names[0] if len(names) == 1 else "either:" + ":".join(names)


def _typed_variables(t: _Tokens) -> list[tuple[str, str, int | None]]:
    """``?x ?y - t ?z - (either a b) )``, the ``)`` read."""

    def variable(t: _Tokens) -> tuple[str, int | None]:
        term = _term(t)
        if term is None or term[0] != "?":
            raise Unsure
        return term[1:], t.line()

    return _typed_list(t, variable, _type)


def _metric_function(t: _Tokens) -> str:
    """``(f a b)`` or ``f`` as the Lark reader writes it: ``(f a b)``; other expressions are Lark's."""
    w = t.next()
    if w != "(":
        return f"({t.is_name(w)})"
    names = [t.name()]
    while t.peek() != ")":
        names.append(t.name())
    t.next()
    return f"({' '.join(names)})"


def _number(text: str) -> float:
    """A plain number (digits, at most one decimal point) that is finite, else :class:`Unsure`."""
    if not _NUMBER.match(text):
        raise Unsure
    value = float(text)
    if not math.isfinite(value):
        raise Unsure
    return value


# -- domains -------------------------------------------------------------------------------------

_DOMAIN_SECTIONS = (":requirements", ":types", ":constants", ":predicates", ":functions")


def domain_parts(text: str) -> dict[str, Any]:
    """The parts :func:`.parser._parse` gives for the lowercased, comment-blanked domain
    ``text`` (name, requirements, types, constants, predicates, functions, actions, axioms),
    or :class:`Unsure`."""
    t = _Tokens(text)
    parts: dict[str, Any] = {"actions": [], "axioms": []}
    t.expect("(")
    t.expect("define")
    t.expect("(")
    t.expect("domain")
    parts["name"] = (t.name(), t.line())
    t.expect(")")
    done = -1  # the sections come in their order, each at most once
    while t.peek() == "(":
        t.next()
        section = t.next()
        if section in _DOMAIN_SECTIONS:
            k = _DOMAIN_SECTIONS.index(section)
            if k <= done:
                raise Unsure
            done = k
            parts[section[1:]] = _section(t, section)
        elif section == ":action":
            done = len(_DOMAIN_SECTIONS)
            parts["actions"].append(_action(t))
        elif section == ":derived":
            done = len(_DOMAIN_SECTIONS)
            name, variables, line = _skeleton(t)
            body = _gd(t, 0)
            t.expect(")")
            parts["axioms"].append(Axiom(name, tuple(("?" + n, ty) for n, ty, _ in variables), body, line=line))
        else:
            raise Unsure
    t.expect(")")
    if t.peek() is not None:
        raise Unsure
    return parts


def _section(t: _Tokens, section: str) -> Any:
    """One of :data:`_DOMAIN_SECTIONS`, its ``(:section`` read, its ``)`` read."""
    if section == ":requirements":
        return _requirements(t)
    if section in (":types", ":constants"):
        return _typed_names(t)
    if section == ":predicates":
        out = []
        while t.peek() != ")":
            out.append(_skeleton(t))
        t.next()
        if not out:
            raise Unsure
        return out
    functions: list[tuple[str, list[tuple[str, str, int | None]], int]] = []
    typed = 0  # skeletons before the last "- number"
    while t.peek() != ")":
        if t.peek() == "-":
            t.next()
            if len(functions) == typed or t.next() != "number":
                raise Unsure
            typed = len(functions)
            continue
        functions.append(_skeleton(t))
    t.next()
    if not functions:
        raise Unsure
    return functions


def _skeleton(t: _Tokens) -> tuple[str, list[tuple[str, str, int | None]], int]:
    """``(name ?x - t ...)``: (name, typed variables, the name's line)."""
    t.expect("(")
    name = t.name()
    line = t.line()
    return name, _typed_variables(t), line


def _action(t: _Tokens) -> Schema:
    """``(:action name :parameters (...) :precondition gd :effect effect)``, its ``(:action`` read."""
    name = t.name()
    line = t.line()
    t.expect(":parameters")
    t.expect("(")
    params = tuple(("?" + n, ty) for n, ty, _ in _typed_variables(t))
    precondition: Formula = And(())
    effects: tuple[Effect, ...] = ()
    if t.peek() == ":precondition":
        t.next()
        if t.words[t.i : t.i + 2] == ["(", ")"]:
            t.next()
            precondition = And((), t.line())
            t.next()
        else:
            precondition = _gd(t, 0)
    if t.peek() == ":effect":
        t.next()
        if t.words[t.i : t.i + 2] == ["(", ")"]:
            t.next()
            t.next()
        else:
            effects = _effect(t, 0)
    t.expect(")")
    return Schema(name, params, precondition, effects, line)


def _head(t: _Tokens) -> str | None:
    """The word after the next one when the next one is ``(``: what the form there is."""
    i = t.i
    return t.words[i + 1] if i + 1 < len(t.words) and t.words[i] == "(" else None


def _effect(t: _Tokens, depth: int) -> tuple[Effect, ...]:
    """``(and c_effect*)`` or one c_effect, its ``(`` not yet read."""
    if depth > _MAX_NESTING:
        raise Unsure
    if _head(t) == "and":
        t.next()
        t.next()
        out: list[Effect] = []
        while t.peek() != ")":
            out += _c_effect(t, depth + 1)
        t.next()
        return tuple(out)
    return tuple(_c_effect(t, depth))


def _c_effect(t: _Tokens, depth: int) -> list[Effect]:
    """``(forall (...) effect)``, ``(when gd cond_effect)`` or a literal or cost, its ``(`` not yet read."""
    if depth > _MAX_NESTING:
        raise Unsure
    head = _head(t)
    if head == "forall":
        t.next()
        line = t.line()
        t.next()
        t.expect("(")
        variables = tuple(("?" + n, ty) for n, ty, _ in _typed_variables(t))
        inner = _effect(t, depth + 1)
        t.expect(")")
        if (
            len(inner) == 1
            and isinstance(inner[0], EffectForAll)
            and not {v for v, _ in inner[0].variables} & {v for v, _ in variables}
        ):
            return [EffectForAll((*variables, *inner[0].variables), inner[0].effects, line)]
        return [EffectForAll(variables, inner, line)]
    if head == "when":
        t.next()
        line = t.line()
        t.next()
        condition = _gd(t, depth + 1)
        if _head(t) == "and":
            t.next()
            t.next()
            effects: list[Effect] = []
            while t.peek() != ")":
                effects += _p_effect(t)
            t.next()
        else:
            effects = _p_effect(t)
        t.expect(")")
        return [When(condition, tuple(effects), line)]
    return _p_effect(t)


def _p_effect(t: _Tokens) -> list[Effect]:
    """``(not atom)``, ``atom`` or ``(increase (total-cost) amount)``, its ``(`` not yet read."""
    head = _head(t)
    if head == "not":
        t.next()
        t.next()
        atom = _effect_atom(t)
        t.expect(")")
        return [Literal(atom, False)]
    if head == "increase":
        t.next()
        line = t.line()
        t.next()
        if _f_head(t) != ("total-cost", ()):
            raise Unsure
        amount = _amount(t)
        t.expect(")")
        return [Cost(amount, line)]
    return [Literal(_effect_atom(t), True)]


def _effect_atom(t: _Tokens) -> Atom:
    atom = _gd(t, 0)
    if not isinstance(atom, Atom) or atom.predicate == "=":
        raise Unsure
    return atom


def _f_head(t: _Tokens) -> tuple[str, tuple[str, ...]]:
    """``f`` or ``(f a ?x)``: (f, (a, ?x))."""
    if t.peek() != "(":
        return t.name(), ()
    t.next()
    name = t.name()
    args = []
    while (arg := _term(t)) is not None:
        args.append(arg)
    return name, tuple(args)


def _amount(t: _Tokens) -> Any:
    """A cost's amount: a number, or a function term (anything else is Lark's)."""
    w = t.peek()
    if w is not None and w[0].isdigit():
        return _number(t.next())
    return _f_head(t)
