"""Greedy best-first search in LAMA's manner (Richter & Westphal, JAIR 2010; Fast Downward's
``lazy_greedy`` with preferred operators), complete and resumable: one search kept across calls,
each call a budget more, its open lists as the last call left them.

* **Open lists.** Four queues, popped in alternation as Fast Downward's alternation open list
  does (the queue with the lowest priority, which then goes up by one): every successor by the
  space's estimate ``h`` (h_FF under a relaxed-plan fitness), the *preferred* successors only
  by ``h``, every successor by the goal count, the preferred ones only by the goal count. The
  goal count stands in for LAMA's landmark count (the goal atoms are landmarks; sinergy has no
  landmark generator): it is what a goal count search reaches first where the relaxation is
  blind (the many-goal briefcase). With a goal of **one atom** the goal count is the same for
  every state but the goal, so those queues would be plain breadth-first: there they are
  ordered as BFWS(w, h) is (Lipovetzky & Geffner, AAAI 2017) — a successor that holds a fact no
  state generated before held first (novelty 1), then by ``h``, then as before (see
  :meth:`BestFirstSearch._push`). A successor is preferred when the action to it is one of its
  parent's relaxed plan's actions that apply there (FD's preferred operators), where the space
  names them (:class:`HelpfulActions`); else when it holds one of the helpful facts of that
  relaxed plan (an action that adds one of them: Hoffmann & Nebel's helpful actions). The
  actions are the selective test: on blocksworld-large-simple p-500 a third of the children hold
  a helpful fact (with a block in the hand, every stack and the put-down empty it), on
  agricola-large nearly all, so the preferred queues were hardly a guide; by facts p-500-4 and
  agricola-large are unsolved at 40 s, by actions solved in 0.4 s and 2.8 s
  (``benchmarks/results/htg/helpful-actions.md``).
* **Boosting.** Each time a state with a lower ``h`` than any before is evaluated, the preferred
  queues' priorities drop by :data:`BOOST` (FD's ``boost=1000``): the next thousand pops or so
  follow the relaxed plan.
* **Deferred evaluation** (``lazy=True``, the default). A successor is queued with its parent's
  ``h`` and evaluated when it is popped, so one relaxation is computed per state *expanded*, not
  per state generated; what is computed per successor is its hash (duplicates are never queued)
  and its goal count (the goal test, and the goal count queues' key). ``lazy=False`` evaluates
  every successor where it is generated (eager GBFS: the same queues, the children's own ``h``).
* **Dead ends.** A state whose relaxation reaches no goal (``h = ∞``) is never expanded: its
  subtree is not searched, and it is never the best state returned (no way into it is written
  back). Every other state reachable from the root is expanded once (no re-opening), so the search
  is complete: when the open lists run empty (``exhausted``) no state reachable from the root
  satisfies the goal.

A node is its parent and the action to it (states rebuilt by running the way from the nearest
ancestor whose state is kept, as in :mod:`sinergy.search.width`: some 100 bytes a state
generated). Ties go to the state generated first. :meth:`BestFirstSearch.run` returns the way from
the root to the best state evaluated so far (lowest ``h``, first such), every goal holding when it
``solved``.
"""

from __future__ import annotations

import heapq
from array import array
from collections.abc import Callable
from typing import Protocol

from xxhash import xxh64_intdigest

from .novelty import Novelty, novelty_table
from .width import MAX_NODES, Found, Space, Tree

__all__ = ["BOOST", "BestFirstSearch", "HelpfulActions", "HeuristicSpace", "preferred"]

BOOST = 1000
"""How far the preferred queues' priorities drop on progress (Fast Downward's default boost)."""

_INF = float("inf")

Step = tuple[int, tuple[int, ...]]


class HelpfulActions(frozenset[Step]):
    """A state's helpful actions as the steps a space's children are (operator code, objects):
    the relaxed plan's actions that apply in the state (FD's preferred operators)."""


def preferred(facts: bytes | bytearray, helpful: set[int] | HelpfulActions | None, step: Step | None = None) -> bool:
    """Whether a successor whose state is ``facts``, reached by ``step``, is *preferred*: with
    :class:`HelpfulActions`, ``step`` is one of them; with facts, it holds one of the helpful
    facts of its parent's relaxed plan (``helpful``: facts the parent lacks that an action
    applicable in it adds), so the action to it is one of Hoffmann & Nebel's helpful actions.
    None or none helpful: none is. Enforced hill-climbing
    (:meth:`sinergy.gp.local.LocalSearch.climb`) evaluates these successors first."""
    if isinstance(helpful, HelpfulActions):
        return step in helpful
    return bool(helpful) and any(facts[f] for f in helpful or ())


class HeuristicSpace(Space, Protocol):
    """A :class:`~sinergy.search.width.Space` with a heuristic that also says which successors
    are preferred."""

    def assess(self) -> tuple[float, bool, bool, set[int] | HelpfulActions]:
        """The world's state: (estimate, every goal holds, a dead end, the helpful actions — the
        steps to the preferred successors — or the helpful facts, those a preferred successor
        holds)."""
        ...


class BestFirstSearch(Tree):
    """One greedy best-first search from ``facts`` (see the module's docstring)."""

    space: HeuristicSpace

    def __init__(self, space: HeuristicSpace, facts: bytes, cost: float, lazy: bool = True, boost: int = BOOST) -> None:
        self.space, self.root, self.root_cost, self.lazy, self.boost = space, facts, cost, lazy, boost
        self.parents, self.actions = array("l", [-1]), array("l", [-1])
        self._steps: dict[Step, int] = {}
        self._table: list[Step] = []
        self.seen: dict[int, int] = {xxh64_intdigest(facts): 0}  # state hash -> node
        self.closed = bytearray(1)  # per node: expanded, or a dead end (never expanded)
        self.counted = array("d", [0.0])  # per node: its goal count
        self.evaluations = 0  # states generated and states evaluated by the heuristic
        self.expanded = 0
        self.dead_ends = 0
        space.replay(facts, cost, ())
        g, solved = space.goals()
        self.best, self.best_goals, self.solved = 0, g, solved
        self.counted[0] = g
        self.best_h = _INF
        # (h, serial, node) by the estimate, all / preferred; (#g, novelty, h, rank, serial, node)
        # by the goal count (novelty and h 0 but under a one-atom goal)
        self._queues: list[list[tuple[float, int, int] | tuple[float, int, float, int, int, int]]] = [[], [], [], []]
        # a one-atom goal: the facts of the states generated (novelty 1: one of them new)
        self._novelty: Novelty | None = None
        if len(space.goal_facts()) == 1:
            self._novelty = novelty_table(len(facts), width=1)
            self._novelty.state(0, facts)
        self._priority = [0, 0, 0, 0]
        self._serial = 0
        self._started = False
        self._kept: dict[int, tuple[bytes, float]] = {}  # node -> its state, the last KEPT expanded
        self._h: dict[int, tuple[float, set[int] | HelpfulActions]] = {}  # eager: a queued node's h and helpful facts

    # -- nodes ---------------------------------------------------------------------------------
    def _add(self, node: int, step: Step, g: float) -> int:
        child = len(self.parents)
        self.parents.append(node)
        self.counted.append(g)
        index = self._steps.get(step)
        if index is None:
            index = self._steps[step] = len(self._table)
            self._table.append(step)
        self.actions.append(index)
        self.closed.append(0)
        return child

    # -- the open lists ---------------------------------------------------------------------------
    def _push(self, node: int, h: float, g: float, preferred: bool, rank: int = 0, novelty: int = 0) -> None:
        """Queue ``node``. Under a one-atom goal the goal count queues' key is the novelty then
        ``h``: the count alone is a constant there, so those queues were first in, first out,
        and on rnp-6 (the block below the goal a trap h_FF's preferred way walks into) each pop
        of the oldest state, near the start, led the boosted preferred queue down a whole new
        descent into the same trap (``benchmarks/results/rnp-setup/onegoal.md``)."""
        self._serial += 1
        s, q = self._serial, self._queues
        heapq.heappush(q[0], (h, s, node))
        by_goals = (g, novelty, h if self._novelty is not None else 0.0, rank, s, node)
        heapq.heappush(q[2], by_goals)
        if preferred:
            heapq.heappush(q[1], (h, s, node))
            heapq.heappush(q[3], by_goals)

    def _pop(self) -> int | None:
        """The next node to expand: from the queue of lowest priority (then the first), skipping
        nodes already closed; None when every queue is empty."""
        queues, priority, closed = self._queues, self._priority, self.closed
        while True:
            pick = -1
            for i in range(4):
                if queues[i] and (pick < 0 or priority[i] < priority[pick]):
                    pick = i
            if pick < 0:
                return None
            priority[pick] += 1
            node = heapq.heappop(queues[pick])[-1]
            if not closed[node]:
                closed[node] = 1
                return node

    def _progress(self, node: int, h: float, g: float) -> None:
        """A state evaluated: the best so far if its ``h`` is lower (then the preferred queues
        are boosted)."""
        if h < self.best_h:
            self.best_h, self.best, self.best_goals = h, node, g
            self._priority[1] -= self.boost
            self._priority[3] -= self.boost

    # -- the search -------------------------------------------------------------------------------
    def _start(self) -> None:
        self._started = True
        if self.solved:
            return
        if self.lazy:
            self._push(0, 0.0, self.best_goals, False)
            return
        self.space.replay(self.root, self.root_cost, ())
        h, _, dead, helpful = self.space.assess()
        self.evaluations += 1
        if dead:
            self.closed[0] = 1
            self.dead_ends += 1
            return
        self._progress(0, h, self.best_goals)
        self._h[0] = (h, helpful)
        self._push(0, h, self.best_goals, False)

    def run(self, budget: int, out_of_time: Callable[[], bool] | None = None) -> Found:
        """Go on for at most ``budget`` evaluations (states generated and evaluated), until the
        goal, or until ``out_of_time()``: the way to the best state so far. The budget is checked
        between expansions, so a search cut in pieces is the same search."""
        before = self.evaluations
        if not self._started:
            self._start()
        exhausted = full = False
        while not self.solved and self.evaluations - before < budget:
            if out_of_time is not None and out_of_time():
                break
            if len(self.parents) >= MAX_NODES:
                full = True
                break
            node = self._pop()
            if node is None:
                exhausted = True
                break
            self._expand(node)
        steps = self.way(self.best)
        return Found(steps, self.best_goals, self.solved, self.evaluations - before, exhausted, full, self.best_h)

    def _expand(self, node: int) -> None:
        """Evaluate ``node`` (lazy) and queue its children not seen before."""
        space = self.space
        state, cost = self._state(node)
        if self.lazy:
            h, _, dead, helpful = space.assess()
            self.evaluations += 1
            if dead:
                self.dead_ends += 1
                return
            self._progress(node, h, self.counted[node])
        else:
            h, helpful = self._h.pop(node)
        self.expanded += 1
        seen, lazy = self.seen, self.lazy
        made: list[tuple[int, float, bool, int, int]] = []
        novelty = self._novelty
        sizes: dict[int, int] = {}
        for step in space.children(state, cost):
            code = step[0]
            sizes[code] = sizes.get(code, 0) + 1
            now = space.facts
            key = xxh64_intdigest(now)
            if key in seen:
                continue
            self.evaluations += 1
            g, solved = space.goals()
            child = self._add(node, step, g)
            seen[key] = child
            if solved:
                self.best, self.best_goals, self.best_h, self.solved = child, g, 0.0, True
                return
            wanted = preferred(now, helpful, step)
            new = 0 if novelty is None else novelty.state(0, now, state)
            if lazy:
                made.append((child, g, wanted, code, new))
                continue
            hc, _, dead, helps = space.assess()
            self.evaluations += 1
            if dead:
                self.closed[child] = 1
                self.dead_ends += 1
                continue
            self._progress(child, hc, g)
            self._h[child] = (hc, helps)
            self._push(child, hc, g, wanted, sizes[code], new)
        # the goal count's ties: the child of the operator with the fewest actions applicable in
        # the parent first (a take-out of a few rather than one of hundreds of moves, as
        # LocalSearch.best_first does)
        for child, g, wanted, code, new in made:
            self._push(child, h, g, wanted, sizes[code], new)

    def counts(self) -> dict[str, int]:
        """What it did: states generated, expanded, pruned as dead ends."""
        return {"generated": len(self.parents), "expanded": self.expanded, "dead_ends": self.dead_ends}
