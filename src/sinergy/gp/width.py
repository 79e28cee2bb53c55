"""A width-based search (:mod:`sinergy.search.width`) as GP's local search: the adapter between
:class:`~sinergy.gp.local.LocalSearch` (its successors, its goal count and fitness, how it writes
steps into programs) and a :class:`~sinergy.search.width.WidthSearch` kept across generations."""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING, Any

from ..compile.interpret import Interpreted
from ..heuristics.evaluator import HeuristicEvaluator
from ..search.bestfirst import BestFirstSearch, HelpfulActions
from ..search.registry import BEST_FIRST
from ..search.width import WidthSearch

if TYPE_CHECKING:
    from ..model.language import Operator
    from .local import LocalSearch

__all__ = ["Width", "plain"]

Step = tuple[int, tuple[int, ...]]


def plain(op: Operator, body: Callable[..., object]) -> bool:
    """Whether ``body`` is ``op``'s own Python function (what :class:`~sinergy.search.probe.Guards`
    may learn from)."""
    return op.compile is None and body is op.body and not isinstance(op.body, Interpreted)


class Width:
    """A width-based search (:class:`~sinergy.search.width.WidthSearch`) as local search: the
    :class:`~sinergy.search.width.Space` of :class:`~sinergy.gp.local.LocalSearch`'s states, and
    the one search kept across generations (:meth:`LocalSearch._improve_width
    <sinergy.gp.local.LocalSearch._improve_width>` gives it a budget more each generation).

    The search starts from the best point of the program it is first given, and goes on from
    there in every later call — whatever program is given — until a program reaches a state
    with fewer open goals than the best the search has generated (GP or growth found better:
    a new search starts there), growth commits a prefix (programs start elsewhere), or the search
    runs out of states or room. What it finds is written as the way from where programs start
    to its best state: the plan up to its root (:attr:`prefix`), then the way it found.

    A best-first search (``lama``: :class:`~sinergy.search.bestfirst.BestFirstSearch`,
    :attr:`complete`) is rooted where programs start instead, and kept whatever the programs
    reach: it is complete from there, so a program's better state is no reason to drop its open
    lists; only growth moving the start does."""

    def __init__(self, local: LocalSearch, kind: str) -> None:
        self.local, self.kind = local, kind
        self.world = local.world
        self._count = local.exact.evaluate
        self._estimate = local.goal.evaluate
        self._goal_facts = [f for _, _, fids in local.encoding.task.goal.groups for f in fids]
        self.complete = kind in BEST_FIRST  # a best-first search (lama), rooted where programs start
        self._assess = local.goal.assess if isinstance(local.goal, HeuristicEvaluator) else None
        self.search: WidthSearch | BestFirstSearch | None = None
        self.base: object = None  # the simulator's base when the search started
        self.prefix: list[Step] = []  # the plan from where programs start to the search's root
        self.searches = 0  # width searches started
        self.exhausted = False  # the last call ran out of states (a complete search: none reaches the goal)

    def _new(self, facts: bytes, cost: float) -> WidthSearch | BestFirstSearch:
        if self.complete:
            return BestFirstSearch(self, facts, cost, lazy=self.kind != "lama-eager")
        return WidthSearch(self, facts, cost, self.kind)

    def start(self, facts: bytes, cost: float, base: object, prefix: Sequence[Step]) -> WidthSearch | BestFirstSearch:
        """A new search from state ``facts``, reached by ``prefix`` from where programs start (the
        simulator's ``base``)."""
        self.search = self._new(facts, cost)
        self.base, self.prefix = base, list(prefix)
        self.searches += 1
        return self.search

    def state(self) -> dict[str, object] | None:
        """What a checkpoint keeps of the search: its root and the states it has generated (the
        search is rebuilt by :meth:`restore` running that many again: a search cut in pieces is
        the same search)."""
        search = self.search
        if search is None:
            return {"kind": self.kind, "searches": self.searches, "search": None}
        return {
            "kind": self.kind,
            "searches": self.searches,
            "search": (search.root, search.root_cost, search.evaluations, self.base, list(self.prefix)),
        }

    def restore(self, state: dict[str, Any]) -> None:
        """The search as :meth:`state` left it."""
        self.searches = state["searches"]
        self.search = None
        if state["search"] is not None:
            root, cost, evaluations, self.base, self.prefix = state["search"]
            self.search = self._new(root, cost)
            self.exhausted = self.search.run(evaluations).exhausted

    # -- the space the search moves through (sinergy.search.width.Space) -------------------------
    @property
    def facts(self) -> bytearray:
        return self.world.facts

    @property
    def cost(self) -> float:
        return self.world.cost

    def children(self, facts: bytes, cost: float) -> Iterator[Step]:
        return self.local._applied(facts, cost, {})

    def replay(self, facts: bytes, cost: float, steps: Sequence[Step]) -> None:
        self.local._at(facts, cost, steps)

    def goals(self) -> tuple[float, bool]:
        return self._count(self.world)

    def estimate(self) -> float:
        return self._estimate(self.world)[0]

    def assess(self) -> tuple[float, bool, bool, set[int] | HelpfulActions]:
        # a relaxed-plan fitness gives its estimate, dead ends and helpful facts in one relaxation,
        # and the helpful actions where its relaxation names them (the preferred test then)
        if self._assess is not None:
            h, solved, dead, facts = self._assess(self.world)
            actions = self.local.helpful_steps()
            return h, solved, dead, (facts if actions is None else actions)
        h, solved = self._estimate(self.world)
        return h, solved, False, set()

    def goal_facts(self) -> list[int]:
        return self._goal_facts

    def relaxed(self, facts: bytes) -> Iterator[tuple[list[int], list[int]]]:
        # the Python operators the guards trace (others, PDDL's, have no reads to follow), hooked ones too
        for guards in self.local.relaxers.values():
            yield from guards.relaxed(facts)
