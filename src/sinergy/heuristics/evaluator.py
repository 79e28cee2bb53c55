"""Fitness by a relaxed-plan heuristic (h_add, h_FF, h_max) of the goal from a program's final state."""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any, Protocol

from xxhash import xxh3_128_digest

from ..compile.task import GoalSet, Task
from ..compile.world import FastWorld
from ..errors import InputError
from .goals import Fitness
from .ground import RelaxedTask

__all__ = ["KINDS", "MEMO_AFTER", "MEMO_SIZE", "HeuristicEvaluator", "Relaxation", "state_key"]

KINDS = ("hadd", "hff", "hmax")
"""The relaxed-plan heuristics :class:`HeuristicEvaluator` computes."""

_INF = float("inf")

MEMO_AFTER = 0.002
"""Seconds: once the estimates computed so far took this long on average, :meth:`HeuristicEvaluator.evaluate`
remembers them by state (a lifted h_FF on logistics with 1,000 locations costs ~0.1 s a state,
and GP's 200 initial programs there all end in the initial state); below it, the state's key
would cost about what the estimate does."""

MEMO_SIZE = 100_000
"""The most states remembered (then forgotten all at once)."""


def state_key(facts: bytearray | bytes) -> bytes:
    """A state's memo key: a 128-bit XXH3 digest of its facts' bytes. It runs at memory speed
    (some 0.4 µs for rnp-8's 30,000 facts, 0.13 ms for a 4 MB state of the hard-to-ground
    tasks), where listing the true facts first (``bytearray.find`` between them) took 3.7 ms on
    rnp-8's 10,000 true facts: five times the h_FF it was to save."""
    return xxh3_128_digest(facts)


class Relaxation(Protocol):
    """What a relaxation gives the evaluator: :class:`~sinergy.heuristics.ground.RelaxedTask`,
    or a lifted one (``sinergy.heuristics.lifted.LiftedRelaxation``) where grounding is too
    large. ``actions``: the ground actions' text (may be empty). One whose ``preferred_operators``
    is true takes ``actions=`` in :meth:`h_add` too: it receives the relaxed plan's actions
    applicable in the state (``RelaxedTask.h_add``, ``LiftedRelaxation.h_add``)."""

    actions: list[str]

    def h_add(
        self, facts: bytearray | bytes, goals: Sequence[int], *, ff: bool = False, helpful: set[int] | None = None
    ) -> float: ...


class HeuristicEvaluator:
    """Fitness by h_add, h_FF or h_max of the goal from the final state (0 exactly when every
    goal holds).

    Same interface as :class:`~sinergy.heuristics.goals.GoalEvaluator`: the exact goal test
    decides ``solved``; negative goals count one each; a disjunction counts its best alternative.
    A goal atom the relaxation cannot reach counts a penalty (more than any relaxed plan), so
    that GP can still rank such states; :attr:`dead_end` says whether the last state
    :meth:`evaluate` was given is one: some positive goal atom (or every alternative of a
    disjunctive goal) is unreachable even under the relaxation, so no plan from it reaches the
    goal and a search need not go on from it.
    """

    def __init__(self, task: Task, kind: str, exact: Fitness, relaxed: Relaxation | None = None) -> None:
        if kind not in KINDS:
            raise InputError(f"unknown fitness {kind!r} (known: {', '.join(KINDS)})")
        self.relaxed: Any = relaxed if relaxed is not None else RelaxedTask.shared(task)
        self.kind = kind
        self.ff = kind == "hff"
        self.exact = exact
        self.goal = task.goal
        # an unreachable goal atom: more than any relaxed plan (a lifted relaxation may list no actions)
        self.penalty = float((len(self.relaxed.actions) or len(task.init)) + 1)
        self.dead_end = False
        self._negated = getattr(self.relaxed, "negated", None)
        if kind == "hmax" and not hasattr(self.relaxed, "h_max"):
            raise InputError("--fitness hmax needs a relaxation with h_max")
        # estimates by state (:data:`MEMO_AFTER`): an estimate is a function of the state's facts
        # alone, so remembering one changes no result, only when it is computed
        self._memo: dict[bytes, tuple[float, bool]] | None = None
        # the top goal's fact ids, once (visitall problem20's 400 goals cost 10 µs a state to list)
        self._positive = [f for _, _, fids in self.goal.groups for f in fids]
        self._top = self._goal_ids(self.goal)
        # the helpful *actions* of the last helpful()/assess(): the relaxed plan's actions that
        # apply in the state, as (index into the task's operators, object ids) — FD's preferred
        # operators; None where the relaxation does not give them (then only the helpful facts)
        self._operator_level = bool(getattr(self.relaxed, "preferred_operators", False))
        self.helpful_actions: set[tuple[int, tuple[int, ...]]] | None = set() if self._operator_level else None
        self._spent = 0.0  # seconds the estimates took, until the memo is on
        self._computed = 0
        self.memo_hits = 0

    def _of(self, facts: bytearray | bytes, goals: Sequence[int]) -> float:
        if self.kind == "hmax":
            return float(self.relaxed.h_max(facts, goals))
        return float(self.relaxed.h_add(facts, goals, ff=self.ff))

    def _goal_ids(self, goal: GoalSet) -> list[int]:
        """The facts the relaxation is to reach for ``goal``: its positive goal atoms, then its
        negative ones the relaxation sees as not- facts (the ground one's), goals like the others."""
        positive = [f for _, _, fids in goal.groups for f in fids]
        return positive + list(self._negated(goal).values()) if self._negated is not None else positive

    def _h(self, facts: bytearray | bytes, goal: GoalSet) -> tuple[float, bool]:
        """The estimate of ``goal`` from ``facts``, and whether the relaxation cannot reach it."""
        top = goal is self.goal
        h = self._of(facts, self._top if top else self._goal_ids(goal))
        dead = h == _INF
        negated = self._negated(goal) if self._negated is not None and (dead or goal.negative) else {}
        if dead:  # some goal atom is unreachable: the reachable ones' estimates, a penalty for the others
            positive = self._positive if top else [f for _, _, fids in goal.groups for f in fids]
            each = [self._of(facts, [g]) for g in positive if not facts[g]]
            each += [self._of(facts, [n]) for f, n in negated.items() if facts[f]]
            each = [x if x != _INF else self.penalty for x in each]
            h = (max(each) if self.kind == "hmax" else sum(each)) if each else 0.0
        h += sum(1 for _, fid in goal.negative if facts[fid] and fid not in negated)
        h += goal.constant_false * self.penalty
        for choice in goal.choices:
            found = [self._h(facts, alt) for alt in choice]
            h += min((x for x, _ in found), default=self.penalty)
            dead = dead or (bool(found) and all(d for _, d in found))
        return h, dead

    def evaluate(self, world: FastWorld) -> tuple[float, bool]:
        _, solved = self.exact.evaluate(world)
        if solved:
            self.dead_end = False
            return 0.0, True
        memo = self._memo
        if memo is not None:
            key = state_key(world.facts)
            found = memo.get(key)
            if found is not None:
                self.memo_hits += 1
                h, self.dead_end = found
                return h, False
        else:
            start = time.perf_counter()
        h, self.dead_end = self._h(world.facts, self.goal)
        h = max(1.0, h)
        if memo is not None:
            if len(memo) >= MEMO_SIZE:
                memo.clear()
            memo[key] = (h, self.dead_end)
        else:
            self._spent += time.perf_counter() - start
            self._computed += 1
            if self._computed >= 3 and self._spent > MEMO_AFTER * self._computed:
                self._memo = {}
        return h, False

    def helpful(self, world: FastWorld) -> set[int]:
        """The facts of h_FF's relaxed plan (for the positive goal atoms, and the negative ones the
        relaxation has not- facts for) that one applicable action reaches: an action adding one
        of them is *helpful* (:mod:`sinergy.gp.local`).
        Empty under h_add and h_max, and when the relaxation reaches no open goal.
        :attr:`helpful_actions` then holds the actions themselves (where the relaxation gives
        them)."""
        out: set[int] = set()
        actions = self._fresh_actions()
        if self.ff:  # the top goal's facts, listed once (_top: its positive atoms, then its not- facts)
            self._relaxed_ff(world.facts, self._top, out, actions)
        return out

    def _fresh_actions(self) -> set[tuple[int, tuple[int, ...]]] | None:
        if self.helpful_actions is None:
            return None
        self.helpful_actions = set()
        return self.helpful_actions

    def _relaxed_ff(
        self,
        facts: bytearray | bytes,
        goals: Sequence[int],
        helpful: set[int],
        actions: set[tuple[int, tuple[int, ...]]] | None,
    ) -> float:
        if actions is None:
            return float(self.relaxed.h_add(facts, goals, ff=True, helpful=helpful))
        return float(self.relaxed.h_add(facts, goals, ff=True, helpful=helpful, actions=actions))

    def assess(self, world: FastWorld) -> tuple[float, bool, bool, set[int]]:
        """:meth:`evaluate` and :meth:`helpful` of one state in one relaxation: (estimate, every
        goal holds, a dead end, the helpful facts). A lazy best-first search
        (:mod:`sinergy.search.bestfirst`) needs both of every state it expands; two relaxations
        would double its main cost. Where the goal has disjunctions (or is constant false) the two
        calls are made, as they would be."""
        goal = self.goal
        if not self.ff or goal.choices or goal.constant_false:
            h, solved = self.evaluate(world)
            if solved or self.dead_end:
                self._fresh_actions()
                return h, solved, self.dead_end, set()
            return h, solved, False, self.helpful(world)
        actions = self._fresh_actions()
        if self.exact.evaluate(world)[1]:
            self.dead_end = False
            return 0.0, True, False, set()
        out: set[int] = set()
        facts = world.facts
        h = self._relaxed_ff(facts, self._positive, out, actions)
        if h == _INF:  # a dead end: the estimate evaluate() gives it (the penalty counted)
            if actions:
                actions.clear()
            h, self.dead_end = self._h(facts, goal)
            return max(1.0, h), False, True, set()
        self.dead_end = False
        h += sum(1 for _, fid in goal.negative if facts[fid])
        return max(1.0, h), False, False, out
