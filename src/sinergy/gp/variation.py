"""Plan-aware mutation: program edits chosen by what the program's plan did.

A subtree mutation replaces a random subtree by a random one, blind to what the program does.
These two edits read the program's trace first (:meth:`Simulator.trace`), from where programs
start (the initial state, or after the committed steps of goal-by-goal growth):

* :meth:`PlanMutation.prune` deletes the program's dead code: a subtree whose calls were all
  refused becomes its leftmost leaf, whose value is the subtree's (a call returns its first
  argument's value; a call without arguments, refused, is refused there again), and a refused
  call whose arguments after the first apply nothing becomes its first argument. The plan, its
  state and its fitness are those of the parent; only the program is smaller (under the size
  cap, room for the steps to come). Not in the typed encoding (a refused call still sets the
  slots of its value) nor where the robot comes from the turn (a refused call is a wait there).
* :meth:`PlanMutation.insert` inserts an action applicable at a random point of the plan: after
  the ``k``-th applied step (``k`` uniform in 0 … the plan's length) the program runs
  ``(prog2 S A)``, ``S`` the subtree of that step's call, ``A`` an action applicable in the
  state the first ``k`` steps reach, its operator drawn uniformly among those with an
  applicable action and then its objects uniformly; written with the terminals that
  ``convert_to`` maps onto exactly its objects (:meth:`LocalSearch.action_program`). The steps
  after it run on from the state it leads to, and may now be refused.

``Settings.plan_mutation`` is the share of mutations made this way (each a prune or an insert,
even odds; an insert where there is nothing to prune).
"""

from __future__ import annotations

import random
from collections.abc import Sequence

from .encoding import Encoding
from .local import LocalSearch
from .programs import Program
from .simulator import Simulator, TraceStep

__all__ = ["PlanMutation"]


class PlanMutation:
    """The plan-aware edits of one run: its encoding, simulator and random stream."""

    def __init__(self, encoding: Encoding, simulator: Simulator, writer: LocalSearch, rng: random.Random) -> None:
        self.encoding = encoding
        self.simulator = simulator
        self.writer = writer
        self.rng = rng
        # pruning keeps the plan exactly where a refused call changes nothing but itself
        self.prunes = not encoding.typed and encoding.turns is None
        self.inserts = encoding.turns is None

    def mutate(self, program: Program) -> tuple[Program, int] | None:
        """A plan-aware child of ``program`` with the length of the prefix it shares with it, or
        None where neither edit applies (the program raised, or nothing is applicable)."""
        if self.prunes and self.rng.random() < 0.5:
            pruned = self.prune(program)
            if pruned is not None:
                return pruned
        return self.insert(program) if self.inserts else None

    def _steps(self, program: Sequence[int]) -> list[TraceStep] | None:
        """Each call of ``program`` (its operators' nodes but the connectives', in order): its
        operator, objects and whether it applied; None when the program raised."""
        trace = self.simulator.trace(program)
        return None if trace.evaluation.raised else trace.steps

    def prune(self, program: Program) -> tuple[Program, int] | None:
        """``program`` without its dead code (see the module), with the shared prefix; None
        when it has none."""
        steps = self._steps(program)
        if steps is None:
            return None
        enc = self.encoding
        n_ops, n_real, arity = enc.n_ops, enc.n_real_ops, enc.arity
        # the tree: each node's children (their root indexes); whether its call applied, and
        # whether any call under it did
        children: list[tuple[int, ...]] = [()] * len(program)
        applied = [False] * len(program)
        live = [False] * len(program)
        stack: list[int] = []
        calls = iter(steps)
        for i, c in enumerate(program):
            k = arity[c] if c < n_ops else 0
            if k:
                children[i] = tuple(stack[len(stack) - k :])
                del stack[len(stack) - k :]
            applied[i] = c < n_real and next(calls).applied
            live[i] = applied[i] or any(live[j] for j in children[i])
            stack.append(i)
        out: Program = []
        work = [(len(program) - 1, False)]
        while work:  # post-order, with a stack: a plan is a chain of calls as deep as it is long
            i, expanded = work.pop()
            if expanded:
                out.append(program[i])
                continue
            # a refused call (or a connective) whose arguments after the first apply nothing is its first
            while live[i] and not applied[i] and not any(live[j] for j in children[i][1:]):
                i = children[i][0]
            if not live[i]:
                # nothing applies under it: its leftmost leaf gives its value, and runs first in
                # the same state (a call without arguments: refused there again)
                while children[i]:
                    i = children[i][0]
                out.append(program[i])
                continue
            work.append((i, True))
            work.extend((j, False) for j in reversed(children[i]))
        if len(out) >= len(program):
            return None
        shared = next((i for i, (a, b) in enumerate(zip(program, out)) if a != b), len(out))
        return out, shared

    def insert(self, program: Program) -> tuple[Program, int] | None:
        """``program`` with an applicable action inserted after a random number of its plan's
        steps (see the module), with the shared prefix; None when no action is applicable there."""
        steps = self._steps(program)
        if steps is None:
            return None
        enc, sim = self.encoding, self.simulator
        calls = [i for i, c in enumerate(program) if c < enc.n_real_ops]
        ends = [i for i, s in zip(calls, steps) if s.applied]  # the node of each applied step
        k = self.rng.randrange(len(ends) + 1)
        world = sim.world
        sim.reset()
        for s in [s for s in steps if s.applied][:k]:
            sim.task.body(enc.operators[s.code])(world, *s.objects)
        by_op: dict[int, list[tuple[int, ...]]] = {}
        for code, objects in self.writer.applicable(bytes(world.facts), world.cost):
            by_op.setdefault(code, []).append(objects)
        if not by_op:
            return None
        code = sorted(by_op)[self.rng.randrange(len(by_op))]
        choices = by_op[code]
        action = self.writer.action_program((code, choices[self.rng.randrange(len(choices))]))
        if k == 0:
            return [*action, *program, enc.sequence], 0
        e = ends[k - 1]
        return [*program[: e + 1], *action, enc.sequence, *program[e + 1 :]], e + 1
