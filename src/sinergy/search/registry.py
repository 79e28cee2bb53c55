"""The searches local search may run (``--search``, ``Settings.search``): name → what it is.

``auto`` picks per task (:func:`resolve`): BFWS(R) for a Python domain written as a black box —
operators that are plain functions (no ``compile=`` or ``candidates=`` hook) and goals without a
fitness function of their own, so that the fitness is nothing but the goal count — since novelty
and the relaxed plan's facts (found by running those functions) tell apart the states a goal
count cannot: tests/data's trucks, 20 packages, solved in seconds, where BFWS(f5) took half a
minute and hill-climbing found nothing in a minute (``benchmarks/results/search/width.md``).
Everywhere else the enforced hill-climbing and greedy best-first search of
:mod:`sinergy.gp.local`: h_FF's on PDDL; on the built-in briefcase (compiled operators, no
relaxed plan to find by running them) BFWS left BP-6 unsolved in 30 s where hill-climbing
solves it in 0.1 s.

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

__all__ = ["SEARCHES", "SearchKind", "black_box", "check", "resolve"]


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
        SearchKind("auto", "bfws-r on a Python domain of plain operators and goal-count fitness, else ehc", False),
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


def black_box(task: Task, fitness: str) -> bool:
    """Whether ``task`` is a Python domain written as a black box under fitness ``fitness``
    (``--fitness``): every operator a plain function (no ``compile=``, no ``candidates=`` hook),
    no goal with a fitness function of its own, and the fitness ``auto`` or ``goals`` (for a
    Python domain, both are the goals' own: the goal count)."""
    if fitness not in ("auto", "goals") or any(p.fitness is not None for p, _, _ in task.goal.groups):
        return False
    return all(
        op.compile is None and op.candidates is None and not isinstance(op.body, Interpreted) for op in task.operators
    )


def resolve(name: str, task: Task, fitness: str) -> str:
    """The search ``name`` stands for on ``task`` under fitness ``fitness`` (``auto`` resolved)."""
    if name != "auto":
        return name
    return "bfws-r" if black_box(task, fitness) else "ehc"
