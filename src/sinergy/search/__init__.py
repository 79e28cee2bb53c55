"""Searches over a task's states, below GP: novelty tables and best-first width search, LAMA-style
greedy best-first search (:mod:`.bestfirst`), and the registry of the searches local search may
run (``--search``).

:mod:`sinergy.gp.local` drives them from the programs' plans and writes what they find back
into programs; they know nothing of GP: a search sees a space of states (successors by running
the operators, a goal count), so a Python domain is a black-box simulator to it.
"""

from .bestfirst import BestFirstSearch
from .novelty import NoveltyTable
from .registry import SEARCHES, SearchKind, check, resolve
from .width import Found, Space, WidthSearch

__all__ = [
    "BestFirstSearch",
    "SEARCHES",
    "Found",
    "NoveltyTable",
    "SearchKind",
    "Space",
    "WidthSearch",
    "check",
    "resolve",
]
