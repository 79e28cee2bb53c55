"""The heuristics by name: what ``--fitness``, :class:`~sinergy.Settings`, ``--json`` and the
unified-planning engine (:mod:`sinergy.up`) offer, each with the class that computes it, its
options and a one-line description; :func:`fitness_of` builds the one a run names."""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from ..compile.interpret import Interpreted
from ..compile.task import Task
from ..errors import InputError, SinergyWarning
from .evaluator import HeuristicEvaluator
from .goals import Fitness, GoalEvaluator
from .ground import MAX_UNITS
from .size import too_large

__all__ = ["AUTO", "FITNESS", "REGISTRY", "Heuristic", "describe", "fitness_of", "names", "register"]

AUTO = "auto"
"""Not a heuristic of its own: h_FF for a PDDL domain (the goals' own where its relaxation is too
large), the goals' own for a Python domain."""

AUTO_MAX_UNITS = MAX_UNITS
"""The most units (estimated by :func:`~sinergy.heuristics.size.too_large`, before anything is
built) for which ``auto`` builds the ground relaxation; past it, the lifted one."""


@dataclass(frozen=True)
class Heuristic:
    """A fitness the registry offers: ``build(task, exact, **options)`` makes it, ``exact`` being
    the goal's own :class:`~sinergy.heuristics.goals.GoalEvaluator` (the goal test);
    ``pddl_only``: it needs the operators as PDDL schemas."""

    name: str
    description: str
    cls: type
    build: Callable[..., Fitness]
    options: Mapping[str, Any] = field(default_factory=dict)
    pddl_only: bool = False


REGISTRY: dict[str, Heuristic] = {}
"""name -> :class:`Heuristic`, in the order ``--fitness`` lists them."""


def register(entry: Heuristic) -> None:
    """Add ``entry`` to :data:`REGISTRY` (a name may be registered once)."""
    if entry.name in REGISTRY or entry.name == AUTO:
        raise ValueError(f"heuristic {entry.name!r} is registered already")
    REGISTRY[entry.name] = entry


def _relaxed(task: Task, exact: Fitness, *, kind: str) -> Fitness:
    return HeuristicEvaluator(task, kind, exact)


register(
    Heuristic(
        "goals",
        "unsatisfied goal atoms (a Python domain's fitness functions)",
        GoalEvaluator,
        lambda task, exact: exact,
    )
)
for _name, _what in (
    ("hadd", "h_add: the sum of the goal atoms' relaxed costs"),
    ("hff", "h_FF: the length of the h_add relaxed plan, with helpful actions"),
    ("hmax", "h_max: the costliest goal atom's relaxed cost (admissible)"),
):
    register(Heuristic(_name, _what, HeuristicEvaluator, _relaxed, {"kind": _name}, pddl_only=True))


def names() -> tuple[str, ...]:
    """The fitness names a run may give (``auto`` first, then :data:`REGISTRY`'s)."""
    return (AUTO, *REGISTRY)


FITNESS = names()
"""The fitness names at import (``--fitness``'s choices; :func:`names` sees later registrations)."""


def describe() -> str:
    """One line per fitness name: the help text of ``--fitness``."""
    return "; ".join(
        [f"{AUTO}: h_FF for PDDL, the goals' own for Python"]
        + [f"{h.name}: {h.description}" for h in REGISTRY.values()]
    )


def _lifted(task: Task) -> Any | None:
    """The lifted relaxation of ``task`` (``sinergy.heuristics.lifted``), or None where that
    module is not there."""
    try:
        from .lifted import LiftedRelaxation  # type: ignore[import-not-found,unused-ignore]
    except ImportError:
        return None
    return LiftedRelaxation(task)


def fitness_of(task: Task, kind: str = "goals") -> Fitness:
    """The fitness ``kind`` (:func:`names`) of ``task``'s goal. ``auto``: h_FF for a PDDL domain
    (on the lifted relaxation when the ground one is too large, and where there is none the
    goals' own, with a warning), the goals' own for a Python domain."""
    exact = GoalEvaluator(task.goal)
    if kind == AUTO:
        if not all(isinstance(op.body, Interpreted) for op in task.operators):
            return exact
        try:
            estimate = too_large(task, AUTO_MAX_UNITS)
            if estimate is not None:  # refused before anything is built (the build takes seconds to refuse)
                raise InputError(
                    f"the relaxed task of {task.problem.name} would have {estimate:,} units or more"
                    f" (estimated; auto grounds at most {AUTO_MAX_UNITS:,})"
                )
            return HeuristicEvaluator(task, "hff", exact)
        except InputError as error:
            try:
                lifted = _lifted(task)
            except InputError:
                lifted = None
            why = str(error).removeprefix("--fitness hadd/hff: ").replace("; use --fitness goals", "")
            if lifted is not None:
                warnings.warn(
                    f"ground h_FF refused: {why}; the lifted relaxation instead", SinergyWarning, stacklevel=2
                )
                return HeuristicEvaluator(task, "hff", exact, relaxed=lifted)
            warnings.warn(f"no h_FF fitness: {why}; the goals' own fitness instead", SinergyWarning, stacklevel=2)
            return exact
    entry = REGISTRY.get(kind)
    if entry is None:
        raise InputError(f"unknown fitness {kind!r} (known: {', '.join(names())})")
    return entry.build(task, exact, **entry.options)
