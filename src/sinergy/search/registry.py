"""The searches local search may run (``--search``, ``Settings.search``): name → what it is.

``auto`` picks per task (:func:`resolve`): BFWS(R) where the fitness is nothing but the goal
count — a Python domain whose goals have no fitness function of their own, or ``--fitness
goals`` — since novelty and the relaxed plan's facts tell apart the states a goal count cannot
(tests/data's trucks, 20 packages: solved in seconds, where BFWS(f5) took half a minute and
hill-climbing found nothing in a minute; ``benchmarks/results/search/width.md``); else the
enforced hill-climbing and greedy best-first search of :mod:`sinergy.gp.local` (h_FF's on PDDL,
measured there).

>>> sorted(SEARCHES)
['alt-bfws', 'auto', 'bfws', 'bfws-r', 'ehc']
>>> SEARCHES["bfws"].width
True
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..compile.interpret import Interpreted

if TYPE_CHECKING:
    from ..compile.task import Task

__all__ = ["SEARCHES", "SearchKind", "check", "resolve"]


@dataclass(frozen=True, slots=True)
class SearchKind:
    """One search of the registry: its name, what it does, and whether it is a width-based
    search (:class:`~sinergy.search.width.WidthSearch`, kept across generations) or the
    hill-climbing of :mod:`sinergy.gp.local`."""

    name: str
    summary: str
    width: bool


SEARCHES: dict[str, SearchKind] = {
    k.name: k
    for k in (
        SearchKind("auto", "bfws-r where the fitness is only the goal count, else ehc", False),
        SearchKind("ehc", "enforced hill-climbing, then greedy best-first search (restarted each generation)", False),
        SearchKind("bfws", "BFWS(f5): novelty w<=2 among states with as many open goals, then #goals", True),
        SearchKind("bfws-r", "BFWS(R): novelty by #goals and #relaxed-plan facts not true, then #goals", True),
        SearchKind("alt-bfws", "BFWS(f5) alternated with greedy best-first search by the fitness", True),
    )
}
"""Every search, by name (the command line's choices)."""


def check(name: str) -> str | None:
    """Why ``name`` is no search (a message), or None."""
    if name in SEARCHES:
        return None
    return f"search must be one of {', '.join(SEARCHES)}"


def goal_count_only(task: Task, fitness: str) -> bool:
    """Whether the fitness ``fitness`` (``--fitness``) of ``task`` is the plain goal count: its
    goals have no fitness function of their own, and it is ``goals``, or ``auto`` on a Python
    domain (whose ``auto`` is the goals' own)."""
    if any(p.fitness is not None for p, _, _ in task.goal.groups):
        return False
    python = not all(isinstance(op.body, Interpreted) for op in task.operators)
    return fitness == "goals" or (fitness == "auto" and python)


def resolve(name: str, task: Task, fitness: str) -> str:
    """The search ``name`` stands for on ``task`` under fitness ``fitness`` (``auto`` resolved)."""
    if name != "auto":
        return name
    return "bfws-r" if goal_count_only(task, fitness) else "ehc"
