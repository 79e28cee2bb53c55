"""Best-first width search (BFWS: Lipovetzky & Geffner, AAAI 2017; Powerlifted's alternation:
Corrêa & Seipp, ICAPS 2022), resumable: one search kept across calls, each call a budget more.

A search runs over a :class:`Space` (the states a simulator reaches: successors by running the
operators, as a black box) and orders its open list by

* ``bfws`` — BFWS(f5): the novelty ``w`` of a state among the states with the same number of
  open goals ``#g`` (width 2, :class:`~sinergy.search.novelty.NoveltyTable`, compiled where
  built: :func:`~sinergy.search.novelty.novelty_table`), then ``#g``;
* ``bfws-r`` — BFWS(R): the novelty among the states with the same ``#g`` and the same number
  ``#r`` of *relevant* facts not true, then ``#g``; the relevant facts are those of a relaxed
  plan from the root (Powerlifted's R_x), the relaxation run on the simulator itself — the
  actions that apply in the union of the facts reached, layer by layer — so that it needs no
  action model (the simulators of Francès et al., IJCAI 2017);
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
import operator
from array import array
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from xxhash import xxh64_intdigest

from .novelty import novelty_table

__all__ = ["MAX_NODES", "Found", "Space", "WidthSearch", "true_facts"]

MAX_NODES = 5_000_000
"""The most states one search keeps (some 100 bytes each); past it, :meth:`WidthSearch.run` says
it is ``full`` and its caller starts another."""

KEPT = 4096
"""The most states of expanded nodes a search keeps, to rebuild their children's states from."""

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

    def relaxed(self, facts: bytes) -> Iterator[tuple[list[int], list[int]]]:
        """Each action that applies in ``facts`` (a union of states, for the delete relaxation):
        the facts it read that hold there, and the facts it adds."""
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
    estimate: float = float("inf")  # a best-first search's: the estimate (h) of its best state


class Tree:
    """A search's nodes: each a parent and the action that reached it (``parents``, ``actions``
    into the step ``_table``), its state rebuilt on demand from the nearest one kept (``_kept``,
    the last :data:`KEPT`), found by its state's hash (``seen``); shared by the width searches and
    :class:`~sinergy.search.bestfirst.BestFirstSearch`."""

    space: Space
    root: bytes
    root_cost: float
    parents: array[int]
    actions: array[int]
    _table: list[Step]
    _kept: dict[int, tuple[bytes, float]]
    seen: dict[int, int]

    def way(self, node: int) -> list[Step]:
        """The actions from the root to ``node``."""
        out = []
        parents, actions, table = self.parents, self.actions, self._table
        while node > 0:
            out.append(table[actions[node]])
            node = parents[node]
        return out[::-1]

    def _state(self, node: int) -> tuple[bytes, float]:
        """The state of ``node`` (and its cost), rebuilt from its nearest ancestor whose state is
        kept: the last :data:`KEPT` nodes expanded keep theirs, so a node whose parent was expanded
        lately (most are, depth-first along a promising way) costs one step, not its whole way."""
        kept = self._kept
        steps: list[Step] = []
        up = node
        parents, actions, table = self.parents, self.actions, self._table
        while up > 0 and up not in kept:
            steps.append(table[actions[up]])
            up = parents[up]
        facts, cost = kept.get(up, (self.root, self.root_cost))
        self.space.replay(facts, cost, steps[::-1])
        state = bytes(self.space.facts), self.space.cost
        kept[node] = state
        if len(kept) > KEPT:
            del kept[next(iter(kept))]
        return state

    def node_of(self, facts: bytes | bytearray) -> int | None:
        """The node of state ``facts`` if the search has generated it."""
        return self.seen.get(xxh64_intdigest(facts))


class WidthSearch(Tree):
    """One BFWS from ``facts`` (see the module's docstring); ``kind`` is ``bfws``, ``bfws-r`` or
    ``alt-bfws``."""

    def __init__(self, space: Space, facts: bytes, cost: float, kind: str = "bfws", width: int = 2) -> None:
        self.space, self.root, self.root_cost, self.kind = space, facts, cost, kind
        self.novelty = novelty_table(len(facts), width)  # compiled where built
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
        self._kept: dict[int, tuple[bytes, float]] = {}  # node -> its state, the last KEPT expanded

    # -- nodes -----------------------------------------------------------------------------
    def _key(self, facts: bytes | bytearray, g: float) -> tuple[float, int]:
        if self.relevant is None:
            return (g, 0)
        return (g, self._count_relevant(facts))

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
        self.novelty.state(key, space.facts)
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
            state, cost = self._state(node)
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
                child_key = self._key(now, g)
                keys.append(child_key)
                # under the parent's key only the facts it lacked can be new
                w = novelty.state(child_key, now, state if child_key == key else None)
                if solved or g < self.best_goals:
                    self.best, self.best_goals, self.solved = child, g, solved
                    if solved:
                        break
                self._push(child, w, g)
        return Found(self.way(self.best), self.best_goals, self.solved, self.evaluations - before, exhausted, full)

    def _find_relevant(self) -> None:
        """BFWS(R)'s relevant facts (Powerlifted's R_x): those of a relaxed plan from the root.

        The relaxation is run on the simulator itself (:meth:`Space.relaxed`): every action that
        applies in the union of the facts reached so far adds its facts (none deleted), layer by
        layer, until every goal fact is reached or nothing new is; each fact remembers the facts
        its first achiever read as true. The relevant facts are the goal facts and, back from them,
        their achievers' facts read, recursively (what the plan's actions need and add)."""
        space = self.space
        union = bytearray(self.root)
        goals = space.goal_facts()
        achiever: dict[int, list[int]] = {}
        while not all(union[g] for g in goals):
            new: dict[int, list[int]] = {}
            for reads, adds in space.relaxed(bytes(union)):
                self.evaluations += 1
                for f in adds:
                    if not union[f] and f not in new:
                        new[f] = reads
            if not new:
                break
            for f, reads in new.items():
                union[f] = 1
                achiever[f] = reads
        relevant = bytearray(len(self.root))
        stack = [g for g in goals if union[g]]
        while stack:
            f = stack.pop()
            if not relevant[f]:
                relevant[f] = 1
                stack += achiever.get(f, ())
        self.relevant = relevant
        self._relevant_ids = true_facts(relevant)
        self._n_relevant = len(self._relevant_ids)
        ids = self._relevant_ids
        getter: Any = operator.itemgetter(*ids) if len(ids) > 1 else None
        n = len(ids)
        self._count_relevant = (
            (lambda facts: n - sum(getter(facts)))
            if getter is not None
            else (lambda facts: n - sum(facts[f] for f in ids))
        )
