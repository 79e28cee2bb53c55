"""The searches local search may run (``--search``, ``Settings.search``): name → what it is.

``auto`` picks per task (:func:`resolve`): BFWS(R) for a Python domain written as a black box —
operators that are plain functions (no ``compile=`` hook; a ``candidates=`` hook only lists the
successors, which a width search uses as hill-climbing does) and goals without a fitness function
of their own, so that the fitness is nothing but the goal count — since novelty
and the relaxed plan's facts (found by running those functions) tell apart the states a goal
count cannot: tests/data's trucks, 20 packages, solved sooner than by BFWS(f5), where
hill-climbing found nothing (``benchmarks/results/search/width.md``);
with a ``candidates=`` hook on ``drive`` (tests/data/trucks_hooked.py) hill-climbing left it
unsolved where BFWS(R) solves it as it does the plain domain
(``benchmarks/results/search-core/ehc-preferred.md``).
On PDDL (no derived predicates) ``ehc-lama``: the enforced hill-climbing of
:mod:`sinergy.gp.local` with the lama search kept beside it and never starved — every problem of
the shared IPC selection at one worker and 60 s, where ``ehc`` lost one in the same sweep
(``benchmarks/results/search-core/defaults/``), while the many-goal briefcases stay
hill-climbing's (its goal count's search solves bp-adl 30/30/5 and 50/50/1 in seconds, and
100/100/5 as ``ehc`` does, where ``lama`` alone leaves the first two unsolved).
Everywhere else ``ehc``: on the built-in briefcase (compiled operators, no relaxed plan to find
by running them) BFWS left BP-6 unsolved where hill-climbing solves it at once
(``docs/measurements.md``).

The islands (``Settings.islands``) are a portfolio: ``--search`` may name one search per island,
a comma list (``ehc,alt-bfws``: island ``i`` runs the ``(i mod n)``-th) or ``portfolio``
(:data:`PORTFOLIO`); the islands exchange their best programs by migration as ever, so a plan
one island's search finds reaches the other, which goes on shortening it. On PDDL ``auto`` is that
portfolio, ``ehc-lama`` then alt-BFWS: hill-climbing alone missed depot p05 and sokoban p04/p05
of the shared IPC selection, which alt-BFWS solves, and alt-BFWS misses the many-goal briefcases
(bp-adl 30/30/5, 50/50/1) hill-climbing solves in seconds (``benchmarks/results/portfolio/``);
on a PDDL task too large to ground comfortably (:data:`HUGE_UNITS`) it is :data:`HUGE`, lama
first. On a Python black box ``auto`` is :data:`BLACK_BOX`. One island runs the first search named.

``ehc-preferred`` (hill-climbing that evaluates the preferred children first, Fast Downward's EHC
with preferred operators) is one flag away too: on blocksworld-large-simple p-500-5 one hill-climb
from the initial state gets from h_FF 10 to 6 in 522 evaluations where ``ehc``'s stays at 10 after
500; neutral on the shared IPC selection, but 4.4-5.3 times slower with 25 % longer plans on bp-adl
30/30/5 (``benchmarks/results/search-core/ehc-preferred.md``).

``lama`` (:mod:`sinergy.search.bestfirst`: LAMA-style greedy best-first search, complete, kept
across generations) is one flag away, and ``auto``'s only on derived predicates and huge tasks:
on every problem of the shared IPC selection at one worker it solves 86/86, with plans as long as
FD lama-first's, but it leaves the many-goal briefcases (bp-adl 30/30/5, 50/50/1) unsolved that
hill-climbing solves in seconds (h_FF is blind there and its progress keeps boosting the
preferred queues; every expansion pays for h_FF where hill-climbing's goal count search does
not); as the portfolio's second island it ties with alt-bfws (faster on visitall, slower on
depot p05 and sokoban: ``benchmarks/results/search-core/``). ``ehc-lama`` has both.

>>> sorted(SEARCHES)
['alt-bfws', 'auto', 'bfws', 'bfws-r', 'ehc', 'ehc-lama', 'ehc-preferred', 'lama', 'lama-eager']
>>> SEARCHES["bfws"].width
True
>>> entries("ehc, alt-bfws")
('ehc', 'alt-bfws')
>>> check("ehc,nope").split(" (")[0]
'search: unknown nope in the portfolio ehc,nope'
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..compile.interpret import Interpreted
from ..heuristics.size import held_units

if TYPE_CHECKING:
    from ..compile.task import Task

__all__ = [
    "BEST_FIRST",
    "BLACK_BOX",
    "DERIVED",
    "HUGE",
    "HUGE_UNITS",
    "PORTFOLIO",
    "SEARCHES",
    "SearchKind",
    "black_box",
    "check",
    "entries",
    "per_island",
    "resolve",
]


@dataclass(frozen=True, slots=True)
class SearchKind:
    """One search of the registry: its name, what it does, and whether it is a search kept
    across generations (``width``: :class:`~sinergy.search.width.WidthSearch`, or
    :class:`~sinergy.search.bestfirst.BestFirstSearch` for ``lama``) or the hill-climbing of
    :mod:`sinergy.gp.local`."""

    name: str
    summary: str
    width: bool


SEARCHES: dict[str, SearchKind] = {
    k.name: k
    for k in (
        SearchKind(
            "auto",
            "bfws-r,bfws on a Python domain of plain operators (candidates hooks allowed) and goal-count fitness;"
            " on PDDL the portfolio ehc-lama,alt-bfws (lama,ehc with derived predicates or past 100,000"
            " estimated ground units); else ehc",
            False,
        ),
        SearchKind("ehc", "enforced hill-climbing, then greedy best-first search (restarted each generation)", False),
        SearchKind("bfws", "BFWS(f5): novelty w<=2 among states with as many open goals, then #goals", True),
        SearchKind("bfws-r", "BFWS(R): novelty by #goals and #relaxed-plan facts not true, then #goals", True),
        SearchKind("alt-bfws", "BFWS(f5) alternated with greedy best-first search by the fitness", True),
        SearchKind(
            "lama",
            "LAMA-style greedy best-first search: deferred evaluation, preferred-successor queues boosted on"
            " progress, dead ends pruned, complete, kept across generations",
            True,
        ),
        SearchKind("lama-eager", "lama with every successor evaluated where it is generated", True),
        SearchKind(
            "ehc-lama",
            "enforced hill-climbing as ehc with the lama search kept across generations beside it (in place of"
            " the capped best-first search restarted each generation), given as many states as the others took",
            False,
        ),
        SearchKind(
            "ehc-preferred",
            "ehc whose hill-climbing evaluates the children of the relaxed plan's helpful actions first",
            False,
        ),
    )
}
"""Every search, by name (the command line's choices)."""


PORTFOLIO: tuple[str, ...] = ("ehc-lama", "alt-bfws")
"""``--search portfolio``, and ``auto``'s on PDDL: island 0 hill-climbs with the lama search kept
beside it (``ehc-lama``: what one worker runs), island 1 runs alt-BFWS."""

BLACK_BOX: tuple[str, ...] = ("bfws-r", "bfws")
"""``auto``'s portfolio on a Python domain written as a black box: BFWS(R) solves the sparse-road
trucks, BFWS(f5) the 16 blocks sooner and a third shorter."""

DERIVED: tuple[str, ...] = ("lama", "ehc")
"""``auto``'s portfolio on PDDL with derived predicates (axioms): on the first five problems of
optical-telegraphs, philosophers, psr-small, psr-middle and psr-large, lama alone solves 25 of 25
at one worker, where hill-climbing stalls on optical-telegraphs p04-p05 (23 of 25) and alt-BFWS
misses them too (``benchmarks/results/axioms/lama/``, ``benchmarks/results/portfolio/lama/``);
the second island hill-climbs, as the default portfolio's first does."""

HUGE: tuple[str, ...] = ("lama", "ehc")
"""``auto``'s portfolio on a PDDL task past :data:`HUGE_UNITS` (the hard-to-ground tasks): lama
first. There a state has hundreds or thousands of successors and hill-climbing evaluates every
child it looks at, where lama evaluates only the states it expands and follows the relaxed plan's
helpful actions: on the hard-to-ground sample at one worker it solves more than hill-climbing
and more than Powerlifted (``benchmarks/results/htg/report.md``; figures in
``docs/measurements.md``). The second island hill-climbs, as the default portfolio's first does."""

HUGE_UNITS = 100_000
"""The estimated ground units (:func:`~sinergy.heuristics.size.estimated_units`) past which a
PDDL task is :data:`HUGE`: the shared IPC selection's largest is 4,500, the many-goal briefcases'
(bp-adl 30/30/5 … 200/200/5) 300-2,000, the hard-to-ground sample's 2,900 to 10^16 (18 of its 22
past 400,000)."""

_CONCRETE = tuple(k for k in SEARCHES if k != "auto")

BEST_FIRST = frozenset({"lama", "lama-eager"})
"""The searches that are :class:`~sinergy.search.bestfirst.BestFirstSearch` (complete, rooted where
programs start) rather than width-based."""


def entries(spec: str) -> tuple[str, ...]:
    """The searches ``spec`` names, one per island in turn (not validated): a name, ``portfolio``,
    or a comma list."""
    if spec == "portfolio":
        return PORTFOLIO
    return tuple(part.strip() for part in spec.split(","))


def check(spec: str) -> str | None:
    """Why ``spec`` is no search or portfolio (a message), or None."""
    if spec in SEARCHES or spec == "portfolio":
        return None
    if "," not in spec:
        return f"search must be one of {', '.join(SEARCHES)}, portfolio, or a comma list of {', '.join(_CONCRETE)}"
    for name in entries(spec):
        if name not in _CONCRETE:
            what = f"unknown {name}" if name else "an empty name"
            return f"search: {what} in the portfolio {spec} (each one of {', '.join(_CONCRETE)})"
    return None


def black_box(task: Task, fitness: str) -> bool:
    """Whether ``task`` is a Python domain written as a black box under fitness ``fitness``
    (``--fitness``): every operator a plain function (no ``compile=`` hook: a compiled body gives
    the relaxation nothing to trace; a ``candidates=`` hook is fine, it only lists successors),
    no goal with a fitness function of its own, and the fitness ``auto`` or ``goals`` (for a
    Python domain, both are the goals' own: the goal count)."""
    if fitness not in ("auto", "goals") or any(p.fitness is not None for p, _, _ in task.goal.groups):
        return False
    return all(op.compile is None and not isinstance(op.body, Interpreted) for op in task.operators)


def _pddl(task: Task) -> bool:
    """Whether ``task``'s operators are PDDL schemas (interpreted or compiled from them)."""
    return bool(task.operators) and all(isinstance(op.body, Interpreted) for op in task.operators)


def per_island(spec: str, task: Task, fitness: str, islands: int) -> tuple[str, ...]:
    """The search each of ``islands`` islands runs under ``spec`` on ``task`` (``auto`` and
    ``portfolio`` resolved): island ``i`` the ``(i mod n)``-th of the ``n`` named."""
    names = _auto(task, fitness) if spec == "auto" else entries(spec)
    return tuple(names[i % len(names)] for i in range(islands))


def _auto(task: Task, fitness: str) -> tuple[str, ...]:
    """``auto``'s portfolio on ``task`` (the module's docstring says why each)."""
    if black_box(task, fitness):
        return BLACK_BOX
    if not _pddl(task):
        return ("ehc",)
    if task.axioms is not None:
        return DERIVED
    units = held_units(task, HUGE_UNITS)
    return HUGE if units is not None and units > HUGE_UNITS else PORTFOLIO


def resolve(name: str, task: Task, fitness: str, island: int = 0) -> str:
    """The search island ``island`` runs under ``name`` on ``task`` with fitness ``fitness``
    (``auto`` and portfolios resolved; one island: the first)."""
    return per_island(name, task, fitness, island + 1)[island]
