"""Local search inside GP (memetic, Lamarckian): enforced hill-climbing from a program's plan,
the actions it finds written back into the program.

GP alone selects on fitness only, and where a plan needs several steps before any goal moves
(load a package, drive, unload) the population has nothing to select on. So each generation
(:meth:`sinergy.gp.run.Run`, ``Settings.local_search``) the best program whose final state has
not been climbed from yet is taken from the population; from the point along its plan where
the fitness is lowest (:meth:`LocalSearch.best_prefix`: the plan truncated at its best state),
**enforced hill-climbing** (Hoffmann & Nebel's FF) looks for better states:

* a breadth-first search over the states the applicable actions reach, up to the first state
  whose fitness is lower, which becomes the new start; until every goal holds, or no better
  state is found within the budget of state evaluations (``local_search``) of one such search
  (a best-first search in its place found longer plans on visitall);
* when that does not reach the goal (a dead end, or a plateau wider than the budget: sokoban),
  a greedy best-first search from the same start, which commits to no state, gets
  :data:`BEST_FIRST` times the (widened) budget, and its way to the best state it saw is kept if
  that is at least as good; under a relaxed-plan fitness a best-first search by the goal count
  comes first, with :data:`COUNTED` times that budget, and its way is kept if it solves or ends
  no worse by the fitness (on bp-adl it solves where h_FF alone mostly does not); once its way
  has been kept and
  h_FF's own search did no better (:data:`LEAD` times in a row), it runs alone, without h_FF's
  hill-climb and search, until it finds nothing (on the largest bp-adl those took most of a
  run and found less); its ties go to the child of the operator
  with the fewest applicable actions in its parent (:meth:`LocalSearch.best_first`);
* when a climb ends short of the goal with its last search out of budget on a plateau, and
  neither best-first search finds the goal, the run's later climbs get twice the budget, up to
  :data:`WIDEN` times: five briefcases over 30 locations need three steps of 150 moves each to
  the next delivery (bp-m30 is solved with widening, not without), and over 50 locations the
  best-first search needs some 280,000 states from the initial state (bp-m50: solved with the
  cap at 1024, not always at 8). The best-first search keeps no states (some 250 bytes a state evaluated), so a
  widened one stays small; hill-climbing's budget widens up to :data:`CLIMB_WIDEN` times only
  (its frontier keeps each node's way, not its state, either way);
* under h_FF (``--fitness hff``, and ``auto`` for PDDL) the children of *helpful* actions are
  searched first (those that add a fact of the relaxed plan's first
  layer: :meth:`HeuristicEvaluator.helpful`), and a state of equal h_FF with fewer open goals
  counts as better (h_FF stays flat on a visitall robot's first moves into unvisited cells);
* under a relaxed-plan fitness a child from which the relaxation reaches no goal (h = ∞: a
  dead end, :attr:`HeuristicEvaluator.dead_end`) is pruned: no search expands it or ends in it,
  and the goal count's way is not kept if it ends in one;
* a state the relaxation cannot tell is a dead end is proven one when a hill-climb's
  breadth-first search from it runs out of states (none better, so no goal): the step that
  committed the climb to it is undone, and the climb goes on from the state before with every
  state that search saw remembered as dead (:attr:`LocalSearch.dead`, never entered again); a
  climb whose own start is proven dead (:attr:`Climb.dead`) ends, and the next starts from the
  last point of the program's plan before it that is not a known dead end.

The actions found are written back into the program as a subtree after it,
``(prog2 PROGRAM (prog2 a1 (prog2 a2 …)))``, each action ``(op t_i t_j …)`` with the terminals
``convert_to`` maps onto exactly its objects, so the program's plan is its old plan followed by
them, under either binding (``prog2`` is in every encoding for this: :attr:`Encoding.sequence`).
When the climb starts before the end of the plan, or the program would pass the size cap, the
plan up to the start is written the same way instead (its applied steps only); past the cap,
an unsolved climb is cut after its last improvement that fits, and a solved one is kept whole
(a plan is never lost). The new program replaces the worst of the population, which inherits
the steps through crossover. A program that reaches every goal is shortened by redundant-action
elimination (:func:`eliminate`, Nakhost & Müller) before it joins the population, and so is
every new best solving program. Everything is deterministic: the successors of a state come in
the binding order of :mod:`sinergy.gp.binding`, from each type's first object.

With ``Settings.search`` naming a width-based search (``--search bfws``, ``bfws-r``, ``alt-bfws``;
``auto`` on a Python domain of plain operators), :meth:`LocalSearch.improve` runs that search
instead (:mod:`sinergy.search.width`, kept across generations by :class:`~sinergy.gp.width.Width`)
and writes its way back the same way; ``--search lama`` runs the LAMA-style best-first search
(:mod:`sinergy.search.bestfirst`) the same way, rooted where programs start. ``--search ehc-lama``
(``auto``'s on PDDL) keeps hill-climbing but runs that lama search, kept across generations, first
in each call and in place of the capped best-first search restarted each time; the hill-climb then
gets no more states than it did. The lama search is never starved by the searches restarted
beside it: it is owed the states hill-climbing and the goal count's search took
(:attr:`LocalSearch.owed`), the goal count's search widens only once its way has been taken, a
search growth moved away from is kept aside for its backtrack (:data:`SHELVED`), and it goes on
every generation, also from a state hill-climbed from before (then alone). Without these
sokoban p04 stayed unsolved at 60 s: the restarted searches took 3.3, 14 and 19 s of three calls,
the lama search 0.1, 0.2 and 0.7 s. ``--search ehc-preferred`` is ``ehc`` whose hill-climbing
evaluates the preferred children (:func:`sinergy.search.bestfirst.preferred`) before any other
(:meth:`LocalSearch._better`).

The applicable actions of a state come from each operator's :class:`~sinergy.gp.binding.Binding`:
a PDDL action's lifted successor generator, a Python operator's ``candidates`` hook, or every
instantiation of its parameters (at most :data:`PROBE_CAP` per operator and state; those of a
plain Python function skipped where their first read of the state says they are refused:
:mod:`sinergy.search.probe`). Encodings
whose operators take an object from the turn (the paper's 2RNP) are not searched.
"""

from __future__ import annotations

import heapq
import itertools
from array import array
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

from xxhash import xxh64_intdigest

from ..model.language import DomainCodeError, code_error, fatal
from ..search.bestfirst import HelpfulActions, preferred
from ..search.probe import Guards
from .binding import Binding
from .encoding import Encoding
from .fitness import WORST, Fitness, GoalEvaluator
from .heuristics import HeuristicEvaluator
from .simulator import Simulator
from .width import Width, plain

if TYPE_CHECKING:
    from ..compile.task import Task
    from ..compile.world import FastWorld

__all__ = [
    "BEST_FIRST",
    "CHILD_BYTES",
    "CLIMB_WIDEN",
    "COUNTED",
    "LEAD",
    "MAX_DEAD",
    "MAX_STATES",
    "PROBE_CAP",
    "SHELVED",
    "WIDEN",
    "Climb",
    "LocalSearch",
    "eliminate",
]

PROBE_CAP = 4096
"""The most instantiations tried per Python operator (without a ``candidates`` hook) and state."""

WIDEN = 1024
"""When a climb neither solves nor finds the goal by best-first search, and its hill-climbing ran
out of budget on a plateau, the later climbs of the run get twice the budget, up to this many times
(the default budget of 500 then gives best-first searches of 5 million states: :data:`MAX_STATES`)."""

CLIMB_WIDEN = 8
"""Hill-climbing's budget widens with the best-first search's, but up to this many times only: a
breadth-first search does not reach a level deeper for twice the states where a state has
hundreds of children, and past 8 times no climb improved on the Python briefcase (50 objects
and 5 briefcases over 50 or 100 locations), where the widest took a large share of the run."""

CHILD_BYTES = 64 << 20
"""The most bytes of child states :meth:`LocalSearch.successors` keeps for one node; the children
past them carry no state (``None``) and are rebuilt from their parent when taken. 100,000 objects
over 10 locations (1 MB states, 10,000 children a node) took all of 23 GB otherwise."""

MAX_DEAD = 1_000_000
"""The most dead-end states (hashes) local search remembers (:meth:`LocalSearch.climb`)."""

SHELVED = 2
"""The most lama searches ``ehc-lama`` keeps aside for the starts growth moved away from."""

MAX_STATES = 5_000_000
"""The most states one best-first search evaluates, whatever its budget (some 250 bytes each: 1.3 GB)."""

BEST_FIRST = 10
"""A best-first search after a hill-climb that did not reach the goal may evaluate this many
times the hill-climb's budget."""

COUNTED = 16
"""Under a relaxed-plan fitness, the best-first search by the goal count that comes first may
evaluate this many times the best-first budget (its states cost about a twentieth of h_FF's on
bp-adl; on assembly, whose successors cost more, about as much)."""

LEAD = 1
"""Under a relaxed-plan fitness, after this many improvements in a row in which the goal count's
search found a way kept and h_FF's own best-first search did no better, the goal count's search
runs alone (no h_FF hill-climb or search) until it finds nothing."""

Step = tuple[int, tuple[int, ...]]
"""An action: (operator code, objects)."""

_key: Callable[[bytes | bytearray], int] = xxh64_intdigest
"""The hash a search remembers a state by: XXH64, measured faster than ``hash()`` on large
states. Not XXH3, faster still alone: its AVX-512 code slowed the whole process where it was
measured, h_FF included (the figures: ``docs/measurements.md``)."""


@dataclass(frozen=True, slots=True)
class Climb:
    """What one hill-climb found: the actions, and the fitness they reach (``solved``: every goal)."""

    steps: list[Step]
    fitness: float
    solved: bool
    evaluations: int
    rounds: tuple[int, ...] = ()  # the number of steps after each improvement (each a better state)
    exhausted: bool = False  # hill-climbing's last search ended on its budget (not on an empty frontier)
    dead: bool = False  # the climb's start is a dead end: every state reachable from it was searched


class LocalSearch:
    """Enforced hill-climbing on the encoding's task, with the simulator's world and fitness."""

    def __init__(self, encoding: Encoding, simulator: Simulator, search: str = "ehc") -> None:
        self.encoding = encoding
        self.simulator = simulator
        self.world = simulator.world
        self.goal = simulator.goal
        relaxed = self.goal if isinstance(self.goal, HeuristicEvaluator) else None
        self.helpful: Callable[..., set[int]] | None = relaxed.helpful if relaxed is not None and relaxed.ff else None
        # under a relaxed-plan fitness, a state as good as the current one that has fewer open
        # goals is better too (h_FF stays flat on visitall's first moves into unvisited cells)
        self.tie: Callable[..., tuple[float, bool]] | None = relaxed.exact.evaluate if relaxed is not None else None
        # whether a plan reaches the goal (for elimination): the exact goal test, without an estimate
        self.exact: Fitness = relaxed.exact if relaxed is not None else self.goal
        # dead ends: a state from which the relaxation reaches no goal (h = inf) is pruned, never
        # committed to (HeuristicEvaluator.dead_end: whether the state it last evaluated is one)
        self.dead_end: Callable[[], bool] = (lambda: relaxed.dead_end) if relaxed is not None else (lambda: False)
        task = encoding.task
        self.enabled = encoding.turns is None
        # improve()s in a row in which the goal count's way was kept and h_FF's search did no better
        # (under a relaxed-plan fitness); from LEAD on, the goal count's search runs alone
        self.led = 0
        self.alone = 0  # improve()s in which it did
        self.dead: set[int] = set()  # hashes of states proven dead ends (every state reachable from them searched)
        self.widened = 1  # the factor the budgets have been widened by (WIDEN at most; CLIMB_WIDEN for hill-climbing)
        # one entry per operator code that writes an action: (code, binding or None, body)
        self._ops: list[tuple[int, Binding | None, Callable[..., object]]] = []
        # the binary composition's copy of a 0-ary operator is written as its leaf, which acts alike
        self._leaf = {
            code: encoding.op_terminals[[encoding.operators[c] for c in encoding.op_terminals].index(op)]
            for code, op in enumerate(encoding.operators[: encoding.n_real_ops])
            if not encoding.bound_params[code] and encoding.arity[code] == 2
        }
        for code in range(encoding.n_real_ops):
            params = encoding.bound_params[code]
            if code in self._leaf:
                continue
            op = encoding.operators[code]
            binding = encoding.rebinding[code]
            if binding is None and params:
                binding = Binding(task, op, range(op.arity))
            self._ops.append((code, binding, task.body(op)))
        self._bodies = {code: body for code, _, body in self._ops}
        # a Python operator without a candidates hook tries the same instantiations in every
        # state (from each type's first object, at most PROBE_CAP): listed once
        self._fixed: dict[int, list[tuple[int, ...]]] = {
            code: self._listed(binding)
            for code, binding, _ in self._ops
            if binding is None or (binding.generator is None and binding.hook is None)
        }
        # those whose body is the domain's own Python function (not compiled, no processes) skip
        # the instantiations their first read of the state shows refused (sinergy.search.probe)
        self._guards: dict[int, Guards] = {
            code: Guards(task, body, self._fixed[code], self._failed(code))
            for code, binding, body in self._ops
            if code in self._fixed and binding is not None and plain(encoding.operators[code], body)
        }
        # the operators the delete relaxation of a width search runs (BFWS(R)'s relaxed plan,
        # sinergy.gp.width): those guards, and a plain function with a candidates hook over every
        # instantiation (at most PROBE_CAP) — its hook answers for real states, and a relaxed state
        # (a truck in many cities at once) may have more; without them BFWS(R) never drives
        self.relaxers: dict[int, Guards] = dict(self._guards)
        for code, binding, body in self._ops:
            if binding is not None and binding.hook is not None and plain(encoding.operators[code], body):
                every = binding.enumerate(tuple(lo for lo, _ in binding.ranges))
                instantiations = list(itertools.islice(every, PROBE_CAP))
                self.relaxers[code] = Guards(task, body, instantiations, self._failed(code))
        # a width-based search (sinergy.search) in place of hill-climbing: ``search`` is the name
        # of a width search of the registry, or "ehc" (the searches below)
        self.width = Width(self, search) if search not in ("ehc", "auto", "ehc-lama", "ehc-preferred") else None
        # ``ehc-lama``: hill-climbing as ``ehc``, with the lama search (sinergy.search.bestfirst),
        # rooted where programs start and kept across generations, in place of the capped
        # best-first search restarted each generation
        self.persistent = Width(self, "lama") if search == "ehc-lama" else None
        # ehc-lama: the states hill-climbing and the goal count's search evaluated beyond the lama
        # search's, owed to it: each call gives the lama search at least as many as the others
        # took, so that the restarted searches never starve it (on sokoban p04 the goal count's
        # search took nearly all of three calls' time and the run ended unsolved, where lama alone
        # solves it: docs/measurements.md)
        self.owed = 0
        # ehc-lama: whether the goal count's search has found a way that was taken; until then its
        # budget does not widen (the lama search, kept, widens instead): a restarted search that
        # found nothing does not get twice the states to find nothing again (sokoban p04)
        self.counted_taken = False
        # ehc-lama: the starts hill-climbed from (hashes); from one of them again only the lama
        # search goes on (the others would find what they found)
        self.started: set[int] = set()
        # ehc-lama: the lama searches of the starts growth moved away from (by the simulator's
        # base), at most SHELVED: a prefix committed that leads nowhere is undone, and the search
        # from before it goes on rather than starting over (sokoban p04: commits and backtracks
        # threw away the search from the initial state twice)
        self.shelved: dict[object, tuple[Any, bool]] = {}
        # ``ehc-preferred``: hill-climbing evaluates the children of their parent's helpful actions
        # (the relaxed plan's actions applicable there, where the relaxation names them; else the
        # children holding a helpful fact) before the others (FD's EHC with preferred operators: _better).
        # Not the default: neutral on the shared IPC selection, 4.4-5.3 times slower with longer plans
        # (113 steps against 90) on bp-adl 30/30/5
        self.preferred_first = search == "ehc-preferred"
        # a relaxation's helpful actions (task operator index, objects) as this search's steps
        index = {id(op): i for i, op in enumerate(task.operators)}
        ops = encoding.operators
        self._code_of = {index[id(ops[c])]: c for c, _, _ in self._ops if id(ops[c]) in index}

    # -- the search ---------------------------------------------------------------------------
    def _listed(self, binding: Binding | None) -> list[tuple[int, ...]]:
        """The instantiations of an operator to try in the world's state."""
        if binding is None:
            return [()]
        start = tuple(lo for lo, _ in binding.ranges)
        return list(binding.candidates(self.world, start, fast=True, limit=PROBE_CAP))

    def helpful_steps(self) -> HelpfulActions | None:
        """The helpful actions of the state the fitness last assessed, as steps (FD's preferred
        operators: :attr:`HeuristicEvaluator.helpful_actions
        <sinergy.heuristics.evaluator.HeuristicEvaluator.helpful_actions>`); None where its
        relaxation does not name them."""
        goal = self.goal
        actions = goal.helpful_actions if isinstance(goal, HeuristicEvaluator) else None
        if actions is None:
            return None
        code_of = self._code_of
        return HelpfulActions((code_of[i], o) for i, o in actions if i in code_of)

    def _failed(self, code: int) -> Callable[[tuple[int, ...], BaseException], None]:
        """What a probe of operator ``code`` that raised does: as any call made outside a program."""
        return lambda objects, error: self.simulator.call_failed(code, objects, error)

    def _applied(self, facts: bytes, cost: float, sizes: dict[int, int]) -> Iterator[Step]:
        """Each action applicable in state ``facts`` (after a plan costing ``cost``), in the
        operators' order (each operator's in the binding order); while the caller holds one, the
        world is in the state it leads to. ``sizes`` gets each operator's number of them."""
        world = self.world
        for code, binding, body in self._ops:
            guards = self._guards.get(code)
            if guards is not None:
                applied = 0
                for objects in guards.applied(world, facts, cost):
                    applied += 1
                    yield code, objects
                sizes[code] = applied
                continue
            world.reset(facts, cost)
            fixed = self._fixed.get(code)
            applied = 0
            for objects in fixed if fixed is not None else self._listed(binding):
                try:  # free unless it raises (Python 3.11): a raising action is not applied
                    applied_here = body(world, *objects) is True
                except BaseException as error:
                    self.simulator.call_failed(code, objects, error)
                    applied_here = False
                if applied_here:
                    applied += 1
                    yield code, objects
                    world.reset(facts, cost)
                elif world.changes:  # broke the contract: the simulator reports it, not this search
                    world.reset(facts, cost)
            sizes[code] = applied

    def successors(self, facts: bytes, cost: float) -> list[tuple[Step, bytes | None, float, int]]:
        """The actions applicable in state ``facts`` (after a plan costing ``cost``), each with the
        state it leads to and its place in the operators' order (each operator's actions in the
        binding order); listed with the operators that have the fewest applicable actions first.

        Hill-climbing takes the first better child it evaluates, and evaluates them in this
        order: of the ways to the next delivery, the one through the put-in or take-out a state
        has few of, not through one of the 245 moves of five briefcases over 50 locations. It
        expands them in the operators' order (expanding the put-ins and take-outs first cost
        one briefcase over 100 locations many more evaluations). Measured on the Python
        briefcase: fewer evaluations to the first plan on bp-m30 and bp-m50, as many on bp-s50
        and bp-s100 (the figures: ``docs/measurements.md``)."""
        world = self.world
        out: list[tuple[Step, bytes | None, float, int]] = []
        sizes: dict[int, int] = {}
        room = CHILD_BYTES // max(len(facts), 1)  # children kept with their state; the rest are rebuilt
        for step in self._applied(facts, cost, sizes):
            out.append((step, bytes(world.facts) if len(out) < room else None, world.cost, len(out)))
        out.sort(key=lambda x: sizes[x[0][0]])  # stable: ties keep the operators' order
        return out

    def _children(
        self,
        state: bytes,
        cost: float,
        seen: set[int],
        goal: Fitness | None = None,
        defer: list[Step] | None = None,
    ) -> Iterator[tuple[Step, bytes, float, float, bool, bool, int]]:
        """The children of ``state`` not in ``seen`` (hashes; they are added), each evaluated, in
        the order of :meth:`successors`: (action, child, its cost, fitness, every goal holds,
        reached by a helpful action, its place in the operators' order). While the caller holds
        one, the world is in that child's state. ``goal``: the fitness to evaluate them by, if not
        the simulator's (then no action counts as helpful). ``defer`` (under a relaxed plan):
        receives the actions to the children that are not preferred
        (:func:`sinergy.search.bestfirst.preferred`), which are then not evaluated here."""
        world = self.world
        evaluate = (goal or self.goal).evaluate
        wanted: set[int] | None = None
        actions: HelpfulActions | None = None
        if goal is None and self.helpful is not None:
            world.reset(state, cost)
            wanted = self.helpful(world)
            if defer is not None:  # ehc-preferred: the helpful actions, where the relaxation names them
                actions = self.helpful_steps()
        for step, kept, child_cost, place in self.successors(state, cost):
            child = kept if kept is not None else bytes(self._at(state, cost, (step,)).facts)
            key = _key(child)
            if key in seen or key in self.dead:
                continue
            seen.add(key)
            helps = wanted is None or preferred(child, actions if actions is not None else wanted, step)
            if defer is not None and not helps:
                defer.append(step)
                continue
            world.reset(child, child_cost)
            h, ok = evaluate(world)
            if goal is None and self.dead_end():
                continue  # a dead end: pruned
            yield step, child, child_cost, h, ok, helps, place

    def _evaluated(
        self,
        facts: bytes,
        cost: float,
        seen: set[int],
        goal: Fitness | None,
        tie: Callable[..., tuple[float, bool]] | None,
    ) -> Iterator[tuple[Step, float, float, bool, bool, int]]:
        """The children of state ``facts`` not in ``seen`` (hashes; they are added), each
        evaluated, in the order of :meth:`successors`: (action, fitness, tie-break, every goal
        holds, reached by a helpful action, the number of actions of its operator applicable in
        ``facts`` — 0 under a relaxed estimate), for a search that evaluates every child of a node
        (:meth:`best_first`; one that stops at the first better child takes :meth:`_children`).

        By the goal count (the exact goals, a Python domain's fitness) a child is evaluated where
        it is made, without a copy of its state: its hash and fitness are all that is kept, which
        makes 100 objects over 100 locations (11 kB states) 1.5 times as fast; the last node's
        children past the one that ends the search are evaluated for nothing. Under a
        relaxed-plan estimate, which costs far more a state, they are evaluated as taken
        (:meth:`_children`)."""
        world = self.world
        fit = goal or self.goal
        if not isinstance(fit, GoalEvaluator):
            for step, _, _, h, ok, helps, _ in self._children(facts, cost, seen, goal):
                yield step, h, (tie(world)[0] if tie is not None and h != WORST else 0.0), ok, helps, 0
            return
        # the goal count is a Python domain's fitness (no relaxed tie-break, no helpful actions)
        # or the search's own goal (then best_first gives no tie-break either)
        assert tie is None
        evaluate = fit.evaluate
        out: list[tuple[Step, int, float, bool]] = []
        sizes: dict[int, int] = {}
        now = world.facts  # the one buffer reset() and the operators write
        for step in self._applied(facts, cost, sizes):
            key = _key(now)
            if key not in seen:
                h, ok = evaluate(world)
                out.append((step, key, h, ok))
        out.sort(key=lambda x: sizes[x[0][0]])  # stable: ties keep the operators' order
        for step, key, h, ok in out:
            if key not in seen:  # else a sibling's state
                seen.add(key)
                yield step, h, 0.0, ok, True, sizes[step[0]]

    def climb(
        self,
        facts: bytes,
        cost: float,
        fitness: float,
        budget: int,
        out_of_time: Callable[[], bool] | None = None,
        total: int | None = None,
    ) -> Climb:
        """Enforced hill-climbing from ``facts`` (of ``fitness``): breadth-first from the current
        state to the first better one, at most ``budget`` states evaluated for each; it goes on
        from there until every goal holds, a search fails, ``total`` states are evaluated in all
        (None: no cap), or ``out_of_time()``."""
        cap = MAX_STATES * WIDEN if total is None else total
        world, tie = self.world, self.tie
        steps: list[Step] = []
        rounds: list[int] = []
        used = 0
        solved = exhausted = dead = False
        # the states committed to before each improvement, to go back to from a dead end
        committed: list[tuple[bytes, float, float, float, int]] = []
        world.reset(facts, cost)
        ties = tie(world)[0] if tie is not None else 0.0
        while not solved and used < cap:
            budget = min(budget, cap - used)
            found, spent, left, blind, seen = self._better(facts, cost, fitness, ties, budget, out_of_time)
            used += spent
            if found is None:
                exhausted = spent >= budget
                if left or exhausted or blind or (out_of_time is not None and out_of_time()):
                    break
                # every state reachable from here was searched (dead ends pruned) and none is
                # better, so none is the goal: a dead end, and so is every state seen. The step
                # that committed to it is undone: back to the state before it, which goes on
                # without them (Climb.dead when the climb's own start is one)
                self._mark_dead(seen)
                if not committed:
                    dead = True
                    break
                facts, cost, fitness, ties, kept = committed.pop()
                del steps[kept:]
                rounds.pop()
                continue
            committed.append((facts, cost, fitness, ties, len(steps)))
            facts, cost, path, fitness, ties, solved = found
            if tie is not None and ties is not None:
                world.reset(facts, cost)
                ties = tie(world)[0]
            steps += path
            rounds.append(len(steps))
        return Climb(steps, fitness, solved, used, tuple(rounds), exhausted, dead)

    def _better(
        self,
        facts: bytes,
        cost: float,
        fitness: float,
        ties: float,
        budget: int,
        out_of_time: Callable[[], bool] | None,
    ) -> tuple[tuple[bytes, float, list[Step], float, float, bool] | None, int, bool, bool, set[int]]:
        """One search of :meth:`climb`: breadth-first from state ``facts`` (of ``fitness``, tie-break
        ``ties``) to the first better state, at most ``budget`` states evaluated: (the better
        state, its cost, the way to it, its fitness and tie-break, every goal holds — or None;
        states evaluated; whether states were left unsearched; whether one was not searched on for
        its infinite fitness; the hashes of the states seen).

        The children of helpful actions are expanded before the others. With
        :attr:`preferred_first` (under a relaxed plan) the other children are not even evaluated
        until every preferred one the search reached has been (expanded in turn, preferred
        children first): hill-climbing takes the first better child it evaluates, and each costs
        one relaxation, so where 500 blocks lie on the table the ~500 pick-ups of a state cost
        the whole budget before the relaxed plan's stack is tried (Fast Downward's EHC prunes
        the non-preferred successors; here they come last, so a search still sees every state).

        A node is its way from the current state (a few steps), its state rebuilt when it is
        expanded: 11 kB states (100 objects over 100 locations) in a frontier of half a million
        would not fit. Each search has its own ``seen`` (hashes, not states): the way on may lead
        back through states an earlier one saw."""
        world, tie = self.world, self.tie
        frontier: deque[list[Step]] = deque([[]])  # evaluated, to expand: children of helpful actions
        later: deque[list[Step]] = deque()  # evaluated, to expand: the others
        waiting: deque[list[Step]] = deque()  # not evaluated yet: children not preferred (preferred_first)
        defer: list[Step] | None = [] if self.preferred_first and self.helpful is not None else None
        seen = {_key(facts)}
        spent = 0
        blind = False
        while (frontier or later or waiting) and spent < budget:
            if out_of_time is not None and out_of_time():
                break
            if not (frontier or later):  # a child not preferred, evaluated now
                path = waiting.popleft()
                self._at(facts, cost, path)
                h, ok = self.goal.evaluate(world)
                if self.dead_end():
                    continue  # pruned
                spent += 1
                t = tie(world)[0] if tie is not None and h == fitness else ties
                if ok or h < fitness or (h == fitness and t < ties):
                    return (bytes(world.facts), world.cost, path, h, t, ok), spent, True, blind, seen
                if h != WORST:
                    frontier.append(path)
                else:
                    blind = True
                continue
            path = frontier.popleft() if frontier else later.popleft()
            self._at(facts, cost, path)
            state, c = bytes(world.facts), world.cost
            queued: list[tuple[int, bool, list[Step]]] = []
            for step, child, child_cost, h, ok, helps, place in self._children(state, c, seen, defer=defer):
                spent += 1
                t = tie(world)[0] if tie is not None and h == fitness else ties
                if ok or h < fitness or (h == fitness and t < ties):
                    return (child, child_cost, [*path, step], h, t, ok), spent, True, blind, seen
                if h != WORST:
                    queued.append((place, helps, [*path, step]))
                else:
                    blind = True  # a state not searched on (an infinite fitness): no proof
                if spent >= budget:
                    break
            queued.sort(key=lambda q: q[0])  # expanded in the operators' order (see successors)
            for _, helps, item in queued:
                (frontier if helps else later).append(item)
            if defer:
                waiting.extend([*path, step] for step in defer)
                defer.clear()
        return None, spent, bool(frontier or later or waiting), blind, seen

    def _mark_dead(self, states: set[int]) -> None:
        """Remember ``states`` (hashes) as dead ends, which no search enters again (at most
        :data:`MAX_DEAD`; past it, the oldest are forgotten: a search then only meets them again)."""
        dead = self.dead
        if len(dead) + len(states) > MAX_DEAD:
            dead.clear()
        dead.update(states)

    def best_first(
        self,
        facts: bytes,
        cost: float,
        fitness: float,
        budget: int,
        out_of_time: Callable[[], bool] | None = None,
        goal: Fitness | None = None,
    ) -> Climb:
        """Greedy best-first search from ``facts`` (lowest fitness first, then fewest open goals,
        the children of helpful actions first, then — by the goal count — those whose operator had
        the fewest applicable actions in their parent, then in the order evaluated), which does not
        commit to a state as hill-climbing does: the way to the best state it evaluates (every
        goal holding, or ``budget`` states, or ``out_of_time()``, ends it).

        The operators' counts break the goal count's ties across the open list as
        :meth:`successors` orders one node's children: where every briefcase carries delivered
        objects, so that any move undoes a goal, the way on starts with a take-out (one of a few)
        rather than one of 500 moves. From the initial state of 100 objects and 5 briefcases over
        100 locations it solves in 1.2 million states (bp-adl; 1.3 million in the Python
        domain), where the order evaluated alone needed 3.0 million (Python: 3 goals open after
        3 million); on 30 and 50 objects it needs 0.75-1.3 times as many states.

        The open list keeps no states: a node is its parent and the action to it, and the state
        of the node expanded is rebuilt by running its actions from ``facts`` (one replay per
        expansion, which then evaluates a few hundred children). That is some 250 bytes per state
        evaluated, whatever the size of a state: 50 objects and 5 briefcases over 50 locations,
        276,677 states, took 90 MB where keeping the states took 480 MB, and 100 over 100
        locations (3 million states, 11 kB each) fits in 0.8 GB.

        ``goal``: search by this fitness instead of the simulator's (``fitness`` is then the
        start's under it, and there is no tie-break). At most :data:`MAX_STATES` states."""
        world = self.world
        tie = self.tie if goal is None else None
        budget = min(budget, MAX_STATES)
        world.reset(facts, cost)
        ties = tie(world)[0] if tie is not None else 0.0
        parents, actions = array("l", [-1]), array("l", [-1])  # per node: its parent, its action's index
        steps: dict[Step, int] = {}
        table: list[Step] = []

        def way(node: int) -> list[Step]:
            out = []
            while node > 0:
                out.append(table[actions[node]])
                node = parents[node]
            return out[::-1]

        frontier: list[tuple[float, float, bool, int, int]] = [(fitness, ties, False, 0, 0)]
        seen = {_key(facts)}
        best, best_tie, best_node, solved = fitness, ties, 0, False
        spent = 0
        while frontier and spent < budget and not solved:
            if out_of_time is not None and out_of_time():
                break
            node = heapq.heappop(frontier)[4]
            self._at(facts, cost, way(node))
            for step, h, t, ok, helps, rank in self._evaluated(bytes(world.facts), world.cost, seen, goal, tie):
                spent += 1
                if h == WORST:
                    continue
                index = steps.get(step)
                if index is None:
                    index = steps[step] = len(table)
                    table.append(step)
                parents.append(node)
                actions.append(index)
                child = len(parents) - 1
                if ok or h < best or (h == best and t < best_tie):
                    best, best_tie, best_node, solved = h, t, child, ok
                    if ok:
                        break
                heapq.heappush(frontier, (h, t, not helps, rank, child))
                if spent >= budget:
                    break
        found = way(best_node)
        return Climb(found, best, solved, spent, (len(found),) if found else ())

    def _at(self, facts: bytes, cost: float, steps: Sequence[Step] = ()) -> FastWorld:
        """The world in the state ``steps`` lead to from ``facts``."""
        world = self.world
        world.reset(facts, cost)
        for code, objects in steps:
            try:
                self._bodies[code](world, *objects)
            except BaseException as error:  # it applied before: a failure now is the domain's
                self.simulator.call_failed(code, objects, error)
                raise self.simulator.replay_error(code, objects, error) from None
        return world

    def best_prefix(self, plan: Sequence[Step]) -> tuple[int, bytes, float, float, int]:
        """Where along ``plan`` (from where programs start) the fitness is lowest, first such
        point: (steps kept, state, cost, fitness, states evaluated)."""
        return (*self.simulator.best_point(plan), len(plan) + 1)

    # -- writing programs -----------------------------------------------------------------------
    def action_program(self, step: Step) -> list[int]:
        """The subtree of one action: its operator over the terminals of its objects."""
        enc = self.encoding
        code, objects = step
        code = self._leaf.get(code, code)
        params = enc.param_ranges[code]
        leaves = [enc.terminal(o - lo) for (lo, _), o in zip(params, objects)]
        if not params and enc.arity[code] == 1:  # the chain composition: (op t1)
            leaves = [enc.terminal(0)]
        return [*leaves, code]

    def sequence(self, steps: Sequence[Step]) -> list[int]:
        """The subtree running ``steps`` in order (``prog2`` between them)."""
        out: list[int] = []
        for step in steps:
            out += self.action_program(step)
        return out + [self.encoding.sequence] * (len(steps) - 1)

    def written(
        self, prefix: Sequence[int] | None, plan: Sequence[Step], climb: Climb, max_size: int
    ) -> list[int] | None:
        """The program that runs ``prefix`` (a program; None: the first steps of ``plan``) and then
        the climb's steps: ``(prog2 PREFIX STEPS)``, else ``plan`` and the steps written as
        one sequence. Past ``max_size``, the climb is cut after its last improvement that fits —
        but for a climb that reaches every goal, which is kept whole (a plan is never lost)."""
        seq = self.encoding.sequence
        candidates: list[Sequence[Step]] = [climb.steps]
        if not climb.solved:
            candidates += [climb.steps[:r] for r in reversed(climb.rounds[:-1])]
        for steps in candidates:
            if prefix is not None:
                out = [*prefix, *self.sequence(steps), seq]
                if len(out) <= max_size:
                    return out
            out = self.sequence([*plan, *steps])
            if len(out) <= max_size or (steps is climb.steps and climb.solved):
                return out
        return None

    def improve(
        self, program: Sequence[int], budget: int, max_size: int, out_of_time: Callable[[], bool] | None = None
    ) -> tuple[list[int] | None, Climb | None]:
        """Hill-climb from the best point of ``program``'s plan (:meth:`best_prefix`): the
        program written back (:meth:`written`: the program followed by the steps found when the
        best point is its end, else its plan up to there followed by them), or None when no
        better state was found; and the climb (None for a program not searched)."""
        if not self.enabled:
            return None, None
        if self.width is not None:
            return self._improve_width(self.width, program, BEST_FIRST * budget, max_size, out_of_time)
        plan = self.simulator.plan(program)
        kept, facts, cost, fitness, used = self.best_prefix(plan)
        if self.dead and _key(facts) in self.dead:
            kept, facts, cost, fitness = self._retreat(plan, kept)
        wide = BEST_FIRST * budget * self.widened
        searched = False  # whether the goal count's search has run from this start
        if self.tie is not None and self.led >= LEAD:
            # the goal count has led: its search runs alone while it keeps finding a way no worse
            # by the fitness (on the largest bp-adl, h_FF's hill-climbs and best-first searches
            # took most of the run and found less)
            lone = self._by_count(facts, cost, fitness, COUNTED * wide, out_of_time)
            used += lone.evaluations
            if lone.steps:
                self.alone += 1
                if not lone.solved and self.widened < WIDEN:
                    self.widened *= 2
                return self._found(program, plan, kept, replace(lone, evaluations=used), max_size)
            self.led = 0  # it found nothing: h_FF's searches again from the same start (not this one)
            searched = True
        ahead_of: Climb | None = None
        if self.persistent is not None:
            # ehc-lama: the lama search first, its budget more each generation (hill-climbing
            # took all of depot p05's minute in its first generation)
            ahead_of, alone = self._lama_first(self.persistent, facts, fitness, wide, out_of_time)
            used += ahead_of.evaluations
            if alone:
                return self._found(program, plan, 0, replace(ahead_of, evaluations=used), max_size)
        # ehc-lama: hill-climbing gets no more states than the lama search got (in all, not each
        # of its breadth-first searches), so that neither takes a generation's time alone
        breadth = budget * min(self.widened, CLIMB_WIDEN)
        if ahead_of is None:
            climb = self.climb(facts, cost, fitness, breadth, out_of_time)
        else:
            climb = self.climb(facts, cost, fitness, breadth, out_of_time, ahead_of.evaluations)
            self.owed += climb.evaluations
        used += climb.evaluations
        if climb.dead:  # nothing to find from this start: the next climb retreats along the plan (_retreat)
            return None, replace(climb, evaluations=used)
        if not climb.solved:
            found = climb
            counted: Climb | None = None
            if self.tie is not None and not searched:
                # under a relaxed-plan fitness, first a best-first search by the goal count, whose
                # states cost a twentieth of h_FF's: where the relaxation is blind (a delivered
                # object in a briefcase that moves on is not lost to it) the goal count leads
                # (bp-adl, 30 objects and 5 briefcases over 30 locations: far fewer states from the
                # initial state than by h_FF: docs/measurements.md)
                narrow = ahead_of is not None and not self.counted_taken
                reach = BEST_FIRST * budget if narrow else wide
                counted = self._by_count(facts, cost, found.fitness, COUNTED * reach, out_of_time)
                used += counted.evaluations
                if ahead_of is not None:
                    self.owed += counted.evaluations
                if counted.solved or counted.steps:
                    found = counted
                    self.counted_taken = True
            if not found.solved:
                # hill-climbing stopped short (a dead end, or a plateau wider than its budget, as
                # in sokoban): a best-first search from the same start, with BEST_FIRST times its
                # budget, keeps every way open (sokoban p01-p03 solved from the initial state,
                # where hill-climbing alone solved none)
                ahead = found is counted
                if ahead_of is not None:
                    wider = ahead_of  # the lama search's, run before the climb
                else:
                    wider = self.best_first(facts, cost, fitness, wide, out_of_time)
                    used += wider.evaluations
                if wider.solved or (wider.steps and wider.fitness <= found.fitness):
                    found = wider
                    if self.persistent is not None:
                        kept = 0  # its way runs from where programs start
                if counted is not None:
                    # the goal count leads when its way was kept and h_FF's own search did no better
                    better = wider.solved or (wider.steps and wider.fitness < counted.fitness)
                    self.led = self.led + 1 if ahead and not better else 0
            if not found.solved and climb.exhausted and self.widened < WIDEN:
                # no search found the goal, and the hill-climb ran out of budget on a plateau
                # (five briefcases over 30 locations: three steps to the next delivery, 150
                # moves each): the later climbs search twice as wide
                self.widened *= 2
            climb = found
        return self._found(program, plan, kept, replace(climb, evaluations=used), max_size)

    def _improve_width(
        self,
        width: Width,
        program: Sequence[int],
        budget: int,
        max_size: int,
        out_of_time: Callable[[], bool] | None,
    ) -> tuple[list[int] | None, Climb]:
        """:meth:`improve` by the width search kept across generations (:class:`Width`: it goes on
        from where it stopped, whatever ``program`` is, but for one that reaches a state with fewer
        open goals than its best, or after growth moved where programs start: a new search from
        there): the program that runs the way to its best state (None when that is no better than
        ``program``'s best point), and the climb."""
        plan = self.simulator.plan(program)
        kept, facts, cost, fitness, used = self.best_prefix(plan)
        goals = self.exact.evaluate(self._at(facts, cost))[0]
        search = width.search
        base = self.simulator.base
        if width.complete:
            # rooted where programs start, kept until growth moves that (see Width)
            if search is None or base != width.base:
                _, root, root_cost, _ = self.simulator.best_point(())
                search = width.start(root, root_cost, base, ())
        elif search is None or base != width.base or goals < search.best_goals:
            search = width.start(facts, cost, base, plan[:kept])
        found = search.run(budget * self.widened, out_of_time)
        width.exhausted = found.exhausted
        if (found.exhausted and not width.complete) or found.full:
            width.search = None  # nothing more to find from its root: the next call starts anew
        if not found.solved and self.widened < WIDEN:
            self.widened *= 2
        used += found.evaluations
        if width.complete and not found.solved and not found.estimate < fitness:
            return None, Climb([], fitness, False, used)
        if not width.complete and not found.solved and found.goals >= goals:
            return None, Climb([], fitness, False, used)
        end = self.goal.evaluate(self._at(search.root, search.root_cost, found.steps))[0]
        climb = Climb(found.steps, end, found.solved, used, (len(found.steps),))
        return self.written(None, width.prefix, climb, max_size), climb

    def _retreat(self, plan: Sequence[Step], kept: int) -> tuple[int, bytes, float, float]:
        """The last point of ``plan`` before ``kept`` steps whose state is not a known dead end
        (where programs start, if none): (steps kept, state, cost, fitness). A climb whose start
        was proven a dead end (:attr:`Climb.dead`) goes on from there the next time, not from the
        program's best point again."""
        world = self.world
        _, facts, cost, _ = self.simulator.best_point(())
        points = [(facts, cost)]
        for step in plan[:kept]:
            self._at(*points[-1], (step,))
            points.append((bytes(world.facts), world.cost))
        k = kept
        while k > 0 and _key(points[k][0]) in self.dead:
            k -= 1
        facts, cost = points[k]
        return k, facts, cost, self.goal.evaluate(self._at(facts, cost))[0]

    def _lama_first(
        self, width: Width, facts: bytes, fitness: float, wide: int, out_of_time: Callable[[], bool] | None
    ) -> tuple[Climb, bool]:
        """``ehc-lama``'s lama search, run first in :meth:`improve` from a start ``facts`` of
        ``fitness``, with ``wide`` states or those owed to it (:attr:`owed`), whichever is more:
        its climb, and whether it is :meth:`improve`'s whole answer — it solved, or ``facts`` was
        hill-climbed from before (its way then kept only if better than ``fitness``)."""
        ahead_of = self._persistent(width, max(wide, self.owed), out_of_time)
        self.owed = max(0, self.owed - ahead_of.evaluations)
        if ahead_of.solved:
            return ahead_of, True
        start = _key(facts)
        if start in self.started:
            better = bool(ahead_of.steps) and ahead_of.fitness < fitness
            return (ahead_of if better else replace(ahead_of, steps=[], rounds=())), True
        if len(self.started) >= MAX_DEAD:
            self.started = set()
        self.started.add(start)
        return ahead_of, False

    def _persistent(self, width: Width, budget: int, out_of_time: Callable[[], bool] | None) -> Climb:
        """``ehc-lama``'s best-first search: the lama search kept across generations (rooted where
        programs start, started anew only when growth moves that) given ``budget`` evaluations
        more; its way from where programs start to its best state, with that state's estimate."""
        search = width.search
        base = self.simulator.base
        if search is None or base != width.base:
            if search is not None:  # set aside, for growth's backtrack to come back to
                self.shelved[width.base] = (search, width.exhausted)
                while len(self.shelved) > SHELVED:
                    del self.shelved[next(iter(self.shelved))]
            back = self.shelved.pop(base, None)
            if back is not None:
                search, width.search, width.base, width.prefix, width.exhausted = back[0], back[0], base, [], back[1]
            else:
                _, root, root_cost, _ = self.simulator.best_point(())
                search = width.start(root, root_cost, base, ())
        found = search.run(budget, out_of_time)
        width.exhausted = found.exhausted
        if found.full:
            width.search = None
        return Climb(found.steps, 0.0 if found.solved else found.estimate, found.solved, found.evaluations)

    @property
    def goes_on(self) -> bool:
        """Whether a search kept across generations goes on in every call, whatever the program's
        state (a width or lama search, ``ehc-lama``'s among them): GP calls :meth:`improve` each
        generation, not only from a state not climbed from yet (sokoban p05 under ``ehc-lama``:
        170 generations, 10 s, without a call while the lama search was 20,000 states from a plan)."""
        return self.width is not None or self.persistent is not None

    def dead_start(self) -> bool:
        """Whether the complete search kept across generations (lama) ran out of states from where
        programs start: no plan starts there, so a prefix growth committed leads to a dead end
        and is to be undone (:meth:`sinergy.gp.run.Run._grow` backtracks)."""
        kept = self.width if self.width is not None and self.width.complete else self.persistent
        return kept is not None and kept.search is not None and kept.exhausted and kept.base == self.simulator.base

    def memory(self) -> dict[str, Any]:
        """What a run's checkpoint keeps of this local search (:meth:`remember`): its widening,
        whether the goal count leads and how often it searched alone, and the search kept
        across generations (:meth:`width_state`)."""
        return {"widened": self.widened, "led": (self.led, self.alone), "width": self.width_state()}

    def remember(self, memory: dict[str, Any]) -> None:
        """This local search as :meth:`memory` found it."""
        self.widened = memory["widened"]
        self.led, self.alone = memory["led"]
        self.restore_width(memory["width"])

    def width_state(self) -> dict[str, Any] | None:
        """What a checkpoint keeps of the search kept across generations (width or lama), or None."""
        kept = self.width or self.persistent
        state = kept.state() if kept is not None else None
        if state is not None and self.persistent is not None:
            # ehc-lama's memories, copied now (the mark is taken while the run goes on)
            state["owed"], state["counted_taken"] = self.owed, self.counted_taken
            state["started"] = sorted(self.started)
            state["shelved"] = [(b, s.root, s.root_cost, s.evaluations, x) for b, (s, x) in self.shelved.items()]
        return state

    def restore_width(self, state: dict[str, Any] | None) -> None:
        """The search kept across generations as a checkpoint kept it
        (:meth:`sinergy.gp.width.Width.state`)."""
        kept = self.width or self.persistent
        if state is not None and kept is not None:
            kept.restore(state)
            self.owed, self.counted_taken = state.get("owed", 0), state.get("counted_taken", False)
            self.started = set(state.get("started", ()))
            self.shelved = {}
            for base, root, cost, evaluations, exhausted in state.get("shelved", ()):
                search = kept._new(root, cost)
                search.run(evaluations)
                self.shelved[base] = (search, exhausted)

    def _found(
        self, program: Sequence[int], plan: Sequence[Step], kept: int, climb: Climb, max_size: int
    ) -> tuple[list[int] | None, Climb]:
        """:meth:`improve`'s answer for ``climb`` from ``plan``'s ``kept`` first steps."""
        if not climb.steps:
            return None, climb
        whole = kept == len(plan)
        return self.written(program if whole else None, plan[:kept], climb, max_size), climb

    def _by_count(
        self, facts: bytes, cost: float, fitness: float, budget: int, out_of_time: Callable[[], bool] | None
    ) -> Climb:
        """Under a relaxed-plan fitness, the best-first search by the goal count from ``facts``:
        its way, with the fitness where it ends, if it solves or ends no worse than ``fitness``;
        else no way (its evaluations counted, the relaxed estimate of its end among them)."""
        counted = self.best_first(
            facts, cost, self.exact.evaluate(self._at(facts, cost))[0], budget, out_of_time, self.exact
        )
        if counted.solved or not counted.steps:
            return counted
        h = self.goal.evaluate(self._at(facts, cost, counted.steps))[0]
        spent = counted.evaluations + 1
        if h <= fitness and not self.dead_end():  # never a way into a dead end
            return replace(counted, fitness=h, evaluations=spent)
        return replace(counted, steps=[], rounds=(), fitness=fitness, evaluations=spent)

    def shorten(self, program: Sequence[int]) -> list[int] | None:
        """A solved program's plan with redundant actions removed (:func:`eliminate`), written
        as one sequence; None when nothing could be removed."""
        plan = self.simulator.plan(program)
        task, ops = self.encoding.task, self.encoding.operators
        kept = eliminate(task, [(task.body(ops[code]), objects) for code, objects in plan], self.exact)
        if kept is None or len(kept) == len(plan):
            return None
        return self.sequence([plan[i] for i in kept])


def _step_error(task: Task, body: Callable[..., object], objects: Sequence[int], error: BaseException) -> Exception:
    if isinstance(error, DomainCodeError):
        return error
    name = next((op.name for op in task.operators if task.body(op) is body), "?")
    return code_error(f"operator ({' '.join((name, *(task.names[o] for o in objects)))})", error)


def eliminate(
    task: Task, steps: Sequence[tuple[Callable[..., object], tuple[int, ...]]], goal: Fitness
) -> list[int] | None:
    """Greedy action elimination (Nakhost and Müller, ICAPS 2010): drop a step, and the later
    steps that no longer apply, whenever what is left still reaches the goal more cheaply;
    repeat from the same place. The indexes of the steps kept; None when the plan does not
    reach ``goal`` (a fitness whose ``solved`` decides)."""
    world = task.world()

    def run(skip: int, among: Sequence[int]) -> tuple[list[int], float] | None:
        world.reset()
        kept = []
        for i in among:
            body, objects = steps[i]
            if i == skip:
                continue
            try:
                applied = body(world, *objects) is True
            except Exception as error:  # a step that raises, in a state the plan never had: not applied
                if isinstance(error, DomainCodeError) or fatal(error):
                    raise _step_error(task, body, objects, error) from None
                applied = False
            except BaseException as error:
                if fatal(error):
                    raise _step_error(task, body, objects, error) from None
                raise
            if applied:
                kept.append(i)
        if not goal.evaluate(world)[1]:
            return None
        return kept, (world.cost if task.has_costs else float(len(kept)))

    full = run(-1, range(len(steps)))
    if full is None:
        return None
    kept, cost = full
    i = 0
    while i < len(kept):
        found = run(kept[i], kept)
        if found is not None and found[1] < cost:
            kept, cost = found
        else:
            i += 1
    return kept
