"""Best-first width search (BFWS: Lipovetzky & Geffner, AAAI 2017; Powerlifted's alternation:
Corrêa & Seipp, ICAPS 2022), resumable: one search kept across calls, each call a budget more.

A search runs over a :class:`Space` (the states a simulator reaches: successors by running the
operators, as a black box) and orders its open list by

* ``bfws`` — BFWS(f5): the novelty ``w`` of a state among the states with the same number of
  open goals ``#g`` (width 2, :class:`~sinergy.search.novelty.NoveltyTable`), then ``#g``;
* ``bfws-r`` — BFWS(R): the novelty among the states with the same ``#g`` and the same number
  ``#r`` of *relevant* facts not true, then ``#g``; the relevant facts are those added on the
  ways an IW(1) search from the first start finds to each goal fact (Francès et al., IJCAI 2017,
  for simulators: no action model needed);
* ``alt-bfws`` — two open lists popped in turn: BFWS(f5)'s and one by the space's own estimate
  (h_FF where the fitness is a relaxed-plan estimate; the goal count otherwise), as
  Powerlifted's alternated BFWS (without its preferred operators).

Ties go to the state generated first (breadth-first). A node is its parent and the action to it
(states are rebuilt by running the way from the root when expanded: some 100 bytes a state
generated, whatever its size). Every call of :meth:`WidthSearch.run` goes on from where the last
stopped, with its open list, the states seen and the novelty tables as they were; it returns the
way from the root to the best state generated so far (fewest open goals, first such), which is
every goal holding when it ``solved``.
"""

from __future__ import annotations

import heapq
from array import array
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Protocol

from xxhash import xxh64_intdigest

from .novelty import NoveltyTable

__all__ = ["MAX_NODES", "Found", "Space", "WidthSearch", "true_facts"]

MAX_NODES = 5_000_000
"""The most states one search keeps (some 100 bytes each); past it, :meth:`WidthSearch.run` says
it is ``full`` and its caller starts another."""

Step = tuple[int, tuple[int, ...]]


def true_facts(facts: bytes | bytearray) -> list[int]:
    """The ids of the facts set in a state (``bytearray.find``, at C speed between them)."""
    out = []
    k = facts.find(1)
    while k >= 0:
        out.append(k)
        k = facts.find(1, k + 1)
    return out


class Space(Protocol):
    """The states a search moves through; the world (:attr:`facts`, :attr:`cost`) is one buffer."""

    @property
    def facts(self) -> bytearray: ...

    @property
    def cost(self) -> float: ...

    def children(self, facts: bytes, cost: float) -> Iterator[Step]:
        """Each action applicable in ``facts``; while the caller holds one, the world is in the
        state it leads to (and must not be changed)."""
        ...

    def replay(self, facts: bytes, cost: float, steps: Sequence[Step]) -> None:
        """The world in the state ``steps`` lead to from ``facts``."""
        ...

    def goals(self) -> tuple[float, bool]:
        """The world's open goals (the goal count) and whether every goal holds."""
        ...

    def estimate(self) -> float:
        """The world's distance to the goal by the space's own estimate (``alt-bfws``)."""
        ...

    def goal_facts(self) -> list[int]:
        """The ids of the facts the goal asks for (BFWS(R)'s relevant facts lead to them)."""
        ...


@dataclass(frozen=True, slots=True)
class Found:
    """What a search found so far: the way from its root to its best state, its open goals,
    whether every goal holds there, the states generated in this call, and whether the search
    has nothing left to expand (``exhausted``) or no room for more states (``full``)."""

    steps: list[Step]
    goals: float
    solved: bool
    evaluations: int
    exhausted: bool = False
    full: bool = False


class WidthSearch:
    """One BFWS from ``facts`` (see the module's docstring); ``kind`` is ``bfws``, ``bfws-r`` or
    ``alt-bfws``."""

    def __init__(self, space: Space, facts: bytes, cost: float, kind: str = "bfws", width: int = 2) -> None:
        self.space, self.root, self.root_cost, self.kind = space, facts, cost, kind
        self.novelty = NoveltyTable(len(facts), width)
        self.parents, self.actions = array("l", [-1]), array("l", [-1])
        self.keys: list[tuple[float, int]] = []  # per node: (#g, #r), its novelty table's key
        self._steps: dict[Step, int] = {}
        self._table: list[Step] = []
        self.seen: dict[int, int] = {xxh64_intdigest(facts): 0}  # state hash -> node
        self.closed = bytearray(1)
        self.relevant: bytearray | None = None
        self.evaluations = 0
        space.replay(facts, cost, ())
        g, solved = space.goals()
        self.best, self.best_goals, self.solved = 0, g, solved
        self._serial = 0
        self._open: list[tuple[float, float, int, int]] = []  # (w, #g, serial, node)
        self._other: list[tuple[float, int, int]] | None = [] if kind == "alt-bfws" else None  # (h, serial, node)
        self._turn = 0
        self._started = False

    # -- nodes -----------------------------------------------------------------------------
    def way(self, node: int) -> list[Step]:
        """The actions from the root to ``node``."""
        out = []
        parents, actions, table = self.parents, self.actions, self._table
        while node > 0:
            out.append(table[actions[node]])
            node = parents[node]
        return out[::-1]

    def node_of(self, facts: bytes | bytearray) -> int | None:
        """The node of state ``facts`` if the search has generated it."""
        return self.seen.get(xxh64_intdigest(facts))

    def _key(self, facts: bytes | bytearray, g: float) -> tuple[float, int]:
        relevant = self.relevant
        if relevant is None:
            return (g, 0)
        return (g, self._n_relevant - sum(facts[f] for f in self._relevant_ids))

    def _push(self, node: int, w: float, g: float) -> None:
        self._serial += 1
        heapq.heappush(self._open, (w, g, self._serial, node))
        if self._other is not None:
            heapq.heappush(self._other, (self.space.estimate(), self._serial, node))

    def _pop(self) -> int | None:
        other = self._other
        while self._open or other:
            self._turn ^= 1
            by_estimate = bool(other) and (self._turn == 1 or not self._open)
            node = heapq.heappop(other)[2] if other and by_estimate else heapq.heappop(self._open)[3]
            if not self.closed[node]:
                self.closed[node] = 1
                return node
        return None

    # -- the search --------------------------------------------------------------------------
    def _start(self) -> None:
        """The root evaluated and queued (after BFWS(R)'s relevant facts are found)."""
        self._started = True
        if self.kind == "bfws-r":
            self._find_relevant()
        space = self.space
        space.replay(self.root, self.root_cost, ())
        g = self.best_goals
        key = self._key(space.facts, g)
        self.keys.append(key)
        self.novelty.novelty(key, true_facts(space.facts))
        self._push(0, 1, g)

    def run(self, budget: int, out_of_time: Callable[[], bool] | None = None) -> Found:
        """Go on for at most ``budget`` states generated (or until ``out_of_time()``): the way
        to the best state so far."""
        before = self.evaluations
        if not self._started:
            self._start()
        exhausted = full = False
        space, novelty, seen, parents, actions, keys = (
            self.space,
            self.novelty,
            self.seen,
            self.parents,
            self.actions,
            self.keys,
        )
        while not self.solved and self.evaluations - before < budget:
            if out_of_time is not None and out_of_time():
                break
            if len(parents) >= MAX_NODES:
                full = True
                break
            node = self._pop()
            if node is None:
                exhausted = True
                break
            space.replay(self.root, self.root_cost, self.way(node))
            state, cost = bytes(space.facts), space.cost
            key = keys[node]
            for step in space.children(state, cost):
                now = space.facts
                h = xxh64_intdigest(now)
                if h in seen:
                    continue
                self.evaluations += 1
                g, solved = space.goals()
                child = len(parents)
                seen[h] = child
                parents.append(node)
                index = self._steps.get(step)
                if index is None:
                    index = self._steps[step] = len(self._table)
                    self._table.append(step)
                actions.append(index)
                self.closed.append(0)
                facts = true_facts(now)
                child_key = self._key(now, g)
                keys.append(child_key)
                added = [f for f in facts if not state[f]] if child_key == key else None
                w = novelty.novelty(child_key, facts, added)
                if solved or g < self.best_goals:
                    self.best, self.best_goals, self.solved = child, g, solved
                    if solved:
                        break
                self._push(child, w, g)
        return Found(self.way(self.best), self.best_goals, self.solved, self.evaluations - before, exhausted, full)

    def _find_relevant(self, limit: int = 100_000) -> None:
        """BFWS(R)'s relevant facts: IW(1) from the root (breadth-first, a state kept only if it
        makes a fact true for the first time), and the facts added on the way to the first state
        in which each goal fact holds (at most ``limit`` states generated, counted)."""
        space = self.space
        space.replay(self.root, self.root_cost, ())
        table = NoveltyTable(len(self.root), 1)
        table.novelty(0, true_facts(space.facts))
        goal_facts = space.goal_facts()
        open_goals = {f for f in goal_facts if not self.root[f]}
        relevant = bytearray(len(self.root))
        frontier: list[list[Step]] = [[]]
        generated = 0
        while frontier and open_goals and generated < limit:
            layer: list[list[Step]] = []
            for way in frontier:
                space.replay(self.root, self.root_cost, way)
                state, cost = bytes(space.facts), space.cost
                for step in space.children(state, cost):
                    generated += 1
                    now = space.facts
                    if table.novelty(0, true_facts(now)) > 1:
                        continue
                    reached = [f for f in open_goals if now[f]]
                    if reached:
                        open_goals.difference_update(reached)
                        self._mark_way(relevant, [*way, step])
                    layer.append([*way, step])
            frontier = layer
        self.evaluations += generated
        self.relevant = relevant
        self._relevant_ids = true_facts(relevant)
        self._n_relevant = len(self._relevant_ids)

    def _mark_way(self, relevant: bytearray, way: Sequence[Step]) -> None:
        """Mark the facts each step of ``way`` adds (from the root)."""
        space = self.space
        space.replay(self.root, self.root_cost, ())
        before = bytes(space.facts)
        for i in range(len(way)):
            space.replay(self.root, self.root_cost, way[: i + 1])
            now = space.facts
            for f in true_facts(now):
                if not before[f]:
                    relevant[f] = 1
            before = bytes(now)
