"""Problems: the instances of each concept, the initial state and the goal.

A :class:`Problem` is what a PDDL problem file says, by name; :func:`check_problem` checks it
against a domain (every name known, every argument of the right type) and reports the first
inconsistency as an :class:`~sinergy.errors.InputError` naming the file and line.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

from ..errors import InputError, SinergyWarning
from .formulas import Atom, Fact, Formula, ScopeWalk, Variables
from .language import ROOT_TYPE, Domain

__all__ = ["Fact", "Problem", "check_problem"]


@dataclass(frozen=True, slots=True)
class Problem:
    name: str
    domain_name: str
    objects: tuple[tuple[str, str], ...]  # (name, type) in declaration order
    init: tuple[Fact, ...]
    goal: Formula
    source: str | None = None
    object_lines: tuple[int | None, ...] = ()
    domain_line: int | None = None
    metric: str | None = None  # "minimize (total-cost)" where given
    numbers: tuple[tuple[str, tuple[str, ...], float], ...] = ()  # (= (f args...) value) of :init
    number_lines: tuple[int | None, ...] = ()


def check_problem(domain: Domain, problem: Problem, *, warn: bool = True) -> None:
    """Check names and types of ``problem`` against ``domain``; raise the first error found.

    A domain name that differs from the domain's only warns (a :class:`SinergyWarning`): most PDDL files
    name their domain variants (``briefcase-adl``) and the built-in domain reads them as is.
    """
    src = problem.source

    def fail(message: str, line: int | None) -> InputError:
        return InputError(message, file=src, line=line)

    if warn and problem.domain_name and problem.domain_name != domain.name:
        where = f"{src}:{problem.domain_line}: " if src else ""
        warnings.warn(
            f"{where}problem is for domain {problem.domain_name}, solving it with domain {domain.name}",
            SinergyWarning,
            stacklevel=2,
        )
    object_type: dict[str, str] = dict(domain.constants)
    for i, (name, type_name) in enumerate(problem.objects):
        line = problem.object_lines[i] if i < len(problem.object_lines) else None
        if type_name not in domain.types:
            known = ", ".join(t for t in domain.types if t != ROOT_TYPE)
            raise fail(f"object {name} has unknown type {type_name} (domain {domain.name} has: {known})", line)
        if name in object_type:
            raise fail(f"object {name} is declared twice", line)
        object_type[name] = type_name

    def check_atom(predicate: str, args: tuple[str, ...], line: int | None, scope: dict[str, str]) -> None:
        if predicate == "=":  # equality, in goals
            if len(args) != 2:
                raise fail(f"= takes 2 arguments, got {len(args)}", line)
            for arg in args:
                if arg not in object_type and arg not in scope:
                    raise fail(f"undefined object {arg} in (= {' '.join(args)})", line)
            return
        p = domain.predicates.get(predicate)
        if p is None:
            raise fail(f"undefined predicate {predicate}", line)
        if len(args) != p.arity:
            raise fail(
                f"predicate {predicate} takes {p.arity} argument(s), got {len(args)}: ({predicate} {' '.join(args)})",
                line,
            )
        for arg, want in zip(args, p.params):
            if arg.startswith("?"):
                if arg not in scope:
                    raise fail(f"unbound variable {arg} in ({predicate} {' '.join(args)})", line)
                have = scope[arg]
            elif arg in object_type:
                have = object_type[arg]
            else:
                raise fail(f"undefined object {arg} in ({predicate} {' '.join(args)})", line)
            if not domain.is_subtype(have, want):
                raise fail(
                    f"object {arg} is of type {have}, but predicate {predicate} wants a {want} there:"
                    f" ({predicate} {' '.join(args)})",
                    line,
                )

    for fact in problem.init:
        check_atom(fact.predicate, fact.args, fact.line, {})
    for i, (function, args, _) in enumerate(problem.numbers):
        line = problem.number_lines[i] if i < len(problem.number_lines) else None
        if function == "total-cost" and not args:
            continue
        if function not in domain.functions:
            raise fail(f"undefined function {function}", line)
        params = domain.functions[function]
        if len(args) != len(params):
            raise fail(f"function {function} takes {len(params)} argument(s), got {len(args)}", line)
        for arg, want in zip(args, params):
            if arg not in object_type:
                raise fail(f"undefined object {arg} in ({function} {' '.join(args)})", line)
            if not domain.is_subtype(object_type[arg], want):
                raise fail(f"object {arg} is of type {object_type[arg]}, but function {function} wants a {want}", line)

    class Goal(ScopeWalk):
        def atom(self, f: Atom, scope: dict[str, str]) -> None:
            check_atom(f.predicate, f.args, f.line, scope)

        def quantified(self, variables: Variables, line: int | None) -> None:
            for var, type_name in variables:
                if type_name not in domain.types:
                    raise fail(f"variable {var} has unknown type {type_name}", line)

    Goal().walk(problem.goal)
