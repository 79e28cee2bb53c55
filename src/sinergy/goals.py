"""Goal formulas of a problem: conjunctions of facts, with quantifiers over concepts.

Arguments are object names or variables (``?x``) bound by an enclosing quantifier.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Atom", "Not", "And", "Or", "Exists", "ForAll", "Formula"]


@dataclass(frozen=True, slots=True)
class Atom:
    predicate: str
    args: tuple[str, ...]
    line: int | None = None

    def __str__(self) -> str:
        return "(" + " ".join((self.predicate, *self.args)) + ")"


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
    variables: tuple[tuple[str, str], ...]  # (?var, type)
    body: Formula
    line: int | None = None


@dataclass(frozen=True, slots=True)
class ForAll:
    variables: tuple[tuple[str, str], ...]
    body: Formula
    line: int | None = None


Formula = Atom | Not | And | Or | Exists | ForAll
