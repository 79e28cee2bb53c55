"""Formulas: goals, preconditions and conditions, and the one traversal every reader of them shares.

Arguments are object names or variables (``?x``) bound by an enclosing quantifier. An
:class:`Atom` whose arguments are all names is a ground fact (:data:`Fact`), as in a problem's
``:init``.

Every walk over formulas — checking names and types, interpreting, generating code, grounding
the relaxation, counting goals, rewriting to negation normal form — is a :class:`Visitor`: it
gives the cases it handles (``atom``, ``negation``, ``conjunction``, ``disjunction``, ``exists``,
``forall``) and :meth:`Visitor.visit` dispatches. Three bases hold the shared cases:

* :class:`Truth` decides a formula: ``not``/``and``/``or`` and the quantifiers over
  :meth:`Truth.bindings` are given; a subclass says only what an atom is worth;
* :class:`ScopeWalk` visits every atom with the types of the variables in scope (checks, free
  variables);
* :class:`Rewrite` rebuilds a formula, each case by default rebuilding its parts (:func:`nnf`).

>>> f = Not(And((Atom("at", ("?o", "l1")), Exists((("?b", "briefcase"),), Atom("in", ("?o", "?b"))))))
>>> print(show(nnf(f)))
(or (not (at ?o l1)) (forall (?b - briefcase) (not (in ?o ?b))))
>>> sorted(free_variables(f))
['?o']
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

__all__ = [
    "Atom",
    "Fact",
    "Not",
    "And",
    "Or",
    "Exists",
    "ForAll",
    "Formula",
    "Variables",
    "Visitor",
    "Truth",
    "ScopeWalk",
    "Rewrite",
    "nnf",
    "conjuncts",
    "free_variables",
    "relevant_variables",
    "split_variables",
    "show",
]

Variables = tuple[tuple[str, str], ...]
"""Quantified variables: ``(("?var", "type"), ...)``."""


@dataclass(frozen=True, slots=True)
class Atom:
    predicate: str
    args: tuple[str, ...]
    line: int | None = None

    def __str__(self) -> str:
        return "(" + " ".join((self.predicate, *self.args)) + ")"


Fact = Atom
"""A ground atom ``(predicate name ...)`` by name, with the line it was written on."""


@dataclass(frozen=True, slots=True)
class Not:
    body: Formula
    line: int | None = None


@dataclass(frozen=True, slots=True)
class And:
    parts: tuple[Formula, ...]
    line: int | None = None


@dataclass(frozen=True, slots=True)
class Or:
    parts: tuple[Formula, ...]
    line: int | None = None


@dataclass(frozen=True, slots=True)
class Exists:
    variables: Variables  # (?var, type)
    body: Formula
    line: int | None = None


@dataclass(frozen=True, slots=True)
class ForAll:
    variables: Variables
    body: Formula
    line: int | None = None


Formula = Atom | Not | And | Or | Exists | ForAll

R = TypeVar("R")
E = TypeVar("E")

_CASES = {Atom: "atom", Not: "negation", And: "conjunction", Or: "disjunction", Exists: "exists", ForAll: "forall"}


class Visitor(Generic[R, E]):
    """A walk over formulas returning ``R``, carrying a context ``E`` (variable bindings, a
    scope, a polarity). ``visit`` dispatches on the formula's class to the case method; a case a
    visitor does not give raises (the formula is of a shape it does not expect)."""

    def visit(self, f: Formula, env: E) -> R:
        method: Callable[[Any, E], R] = getattr(self, _CASES[type(f)])
        return method(f, env)

    def _unexpected(self, f: Formula) -> R:
        raise AssertionError(f"{type(self).__name__}: unexpected formula {f!r}")

    def atom(self, f: Atom, env: E) -> R:
        return self._unexpected(f)

    def negation(self, f: Not, env: E) -> R:
        return self._unexpected(f)

    def conjunction(self, f: And, env: E) -> R:
        return self._unexpected(f)

    def disjunction(self, f: Or, env: E) -> R:
        return self._unexpected(f)

    def exists(self, f: Exists, env: E) -> R:
        return self._unexpected(f)

    def forall(self, f: ForAll, env: E) -> R:
        return self._unexpected(f)


class Truth(Visitor[bool, E]):
    """Decides a formula in some state: a subclass gives :meth:`atom` and :meth:`bindings`
    (the contexts a quantifier's variables extend ``env`` to)."""

    def bindings(self, variables: Variables, env: E) -> Iterable[E]:
        raise NotImplementedError

    def holds(self, f: Formula, env: E) -> bool:
        return self.visit(f, env)

    def negation(self, f: Not, env: E) -> bool:
        return not self.visit(f.body, env)

    def conjunction(self, f: And, env: E) -> bool:
        return all(self.visit(p, env) for p in f.parts)

    def disjunction(self, f: Or, env: E) -> bool:
        return any(self.visit(p, env) for p in f.parts)

    def inhabited(self, variables: Variables, env: E) -> bool:
        """Whether every one of ``variables`` has some object to be bound to."""
        return all(any(True for _ in self.bindings((v,), env)) for v in variables)

    def exists(self, f: Exists, env: E) -> bool:
        used, unused = relevant_variables(f)
        if unused and not self.inhabited(unused, env):
            return False
        return any(self.visit(f.body, b) for b in self.bindings(used, env))

    def forall(self, f: ForAll, env: E) -> bool:
        used, unused = relevant_variables(f)
        if unused and not self.inhabited(unused, env):
            return True
        return all(self.visit(f.body, b) for b in self.bindings(used, env))


class ScopeWalk(Visitor[None, dict[str, str]]):
    """Visits every atom with the variables in scope (``?var -> type``); a quantifier first
    calls :meth:`quantified` on its variables (to check their types), then walks its body with
    them in scope."""

    def walk(self, f: Formula, scope: dict[str, str] | None = None) -> None:
        self.visit(f, {} if scope is None else scope)

    def quantified(self, variables: Variables, line: int | None) -> None:
        """A quantifier's variables (by default nothing is checked)."""

    def negation(self, f: Not, env: dict[str, str]) -> None:
        self.visit(f.body, env)

    def conjunction(self, f: And | Or, env: dict[str, str]) -> None:
        for part in f.parts:
            self.visit(part, env)

    disjunction = conjunction

    def exists(self, f: Exists | ForAll, env: dict[str, str]) -> None:
        self.quantified(f.variables, f.line)
        self.visit(f.body, {**env, **dict(f.variables)})

    forall = exists


class Rewrite(Visitor[Formula, E]):
    """Rebuilds a formula: by default each case rebuilds itself from its rewritten parts (an atom
    stays as it is)."""

    def atom(self, f: Atom, env: E) -> Formula:
        return f

    def negation(self, f: Not, env: E) -> Formula:
        return Not(self.visit(f.body, env), f.line)

    def conjunction(self, f: And, env: E) -> Formula:
        return And(tuple(self.visit(p, env) for p in f.parts), f.line)

    def disjunction(self, f: Or, env: E) -> Formula:
        return Or(tuple(self.visit(p, env) for p in f.parts), f.line)

    def exists(self, f: Exists, env: E) -> Formula:
        return Exists(f.variables, self.visit(f.body, env), f.line)

    def forall(self, f: ForAll, env: E) -> Formula:
        return ForAll(f.variables, self.visit(f.body, env), f.line)


class _NNF(Rewrite[bool]):
    """Negation normal form; the context is the polarity (False: under an odd number of nots)."""

    def atom(self, f: Atom, positive: bool) -> Formula:
        return f if positive else Not(f, f.line)

    def negation(self, f: Not, positive: bool) -> Formula:
        return self.visit(f.body, not positive)

    def conjunction(self, f: And, positive: bool) -> Formula:
        inner = tuple(self.visit(p, positive) for p in f.parts)
        return And(inner, f.line) if positive else Or(inner, f.line)

    def disjunction(self, f: Or, positive: bool) -> Formula:
        inner = tuple(self.visit(p, positive) for p in f.parts)
        return Or(inner, f.line) if positive else And(inner, f.line)

    def exists(self, f: Exists, positive: bool) -> Formula:
        body = self.visit(f.body, positive)
        return Exists(f.variables, body, f.line) if positive else ForAll(f.variables, body, f.line)

    def forall(self, f: ForAll, positive: bool) -> Formula:
        body = self.visit(f.body, positive)
        return ForAll(f.variables, body, f.line) if positive else Exists(f.variables, body, f.line)


_nnf = _NNF()


def nnf(formula: Formula, positive: bool = True) -> Formula:
    """Negation normal form (negations only directly on atoms) of ``formula``, or of its
    negation when ``positive`` is false."""
    return _nnf.visit(formula, positive)


def conjuncts(f: Formula) -> list[tuple[Atom, bool]]:
    """The literals of a formula's top-level conjunction, with their sign."""
    if isinstance(f, And):
        return [lit for part in f.parts for lit in conjuncts(part)]
    if isinstance(f, Atom):
        return [(f, True)]
    if isinstance(f, Not) and isinstance(f.body, Atom):
        return [(f.body, False)]
    return []


class _FreeVariables(ScopeWalk):
    def __init__(self) -> None:
        self.found: set[str] = set()

    def atom(self, f: Atom, scope: dict[str, str]) -> None:
        self.found.update(a for a in f.args if a.startswith("?") and a not in scope)


def free_variables(f: Formula) -> set[str]:
    """The variables a formula mentions and does not quantify itself."""
    walk = _FreeVariables()
    walk.walk(f)
    return walk.found


def split_variables(variables: Variables, body: Formula) -> tuple[Variables, Variables]:
    """A quantifier's variables that its body mentions, and the others (of a name written
    twice, the first is among the others: the last one binds the body). Only the first decide
    the body's value; the others decide only whether there is a binding at all, i.e. whether
    each has an object to be bound to. So ``(exists (?x ?y) (p ?x))`` is ``(exists (?x) (p
    ?x))`` wherever ``?y``'s type has an object, and false where it has none.

    >>> split_variables((("?x", "t"), ("?y", "u"), ("?x", "t")), Atom("p", ("?x",)))
    ((('?x', 't'),), (('?x', 't'), ('?y', 'u')))
    """
    free = free_variables(body)
    last = {v: i for i, (v, _) in enumerate(variables)}
    used = tuple(x for i, x in enumerate(variables) if x[0] in free and last[x[0]] == i)
    unused = tuple(x for i, x in enumerate(variables) if not (x[0] in free and last[x[0]] == i))
    return used, unused


_RELEVANT: dict[int, tuple[Formula, Variables, Variables]] = {}


def relevant_variables(f: Exists | ForAll) -> tuple[Variables, Variables]:
    """:func:`split_variables` of a quantifier, remembered (a quantifier is decided over and
    over; each remembered formula is kept alive by the table, so its id is not reused)."""
    hit = _RELEVANT.get(id(f))
    if hit is not None and hit[0] is f:
        return hit[1], hit[2]
    used, unused = split_variables(f.variables, f.body)
    if len(_RELEVANT) >= 4096:
        _RELEVANT.clear()
    _RELEVANT[id(f)] = (f, used, unused)
    return used, unused


class _Show(Visitor[str, None]):
    def atom(self, f: Atom, _: None) -> str:
        return str(f)

    def negation(self, f: Not, _: None) -> str:
        return f"(not {self.visit(f.body, None)})"

    def conjunction(self, f: And, _: None) -> str:
        return "(and" + "".join(" " + self.visit(p, None) for p in f.parts) + ")"

    def disjunction(self, f: Or, _: None) -> str:
        return "(or" + "".join(" " + self.visit(p, None) for p in f.parts) + ")"

    def exists(self, f: Exists | ForAll, env: None) -> str:
        head = "exists" if isinstance(f, Exists) else "forall"
        variables = " ".join(f"{v} - {t}" for v, t in f.variables)
        return f"({head} ({variables}) {self.visit(f.body, None)})"

    forall = exists


def show(f: Formula) -> str:
    """A formula as PDDL text."""
    return _Show().visit(f, None)
