"""The plain reference simulator: what a program does, computed the slow, obvious way.

Every program runs from the initial state on a :class:`~sinergy.check.validate.ReferenceWorld` (a set
of fact tuples by name, type-checked at every call), with the domain's own operator bodies (for
PDDL domains, the formula interpreter) followed by the plain bodies of the task's processes after
every applied step, arguments bound by :meth:`Encoding.bind` call by call (under applicable
binding, a refused call tries every instantiation in the binding order, without the successor
generator: :mod:`sinergy.gp.binding`),
no compiled operator, no checkpoint and no cache; fitness is computed from the goal's atoms on
that world. The fast :class:`~sinergy.gp.simulator.Simulator` must agree with it on every program
(``tests/test_reference.py``), and ``benchmarks/speed.py`` measures the fast one against it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from ..compile.task import GoalSet
from ..gp.encoding import Encoding
from ..gp.fitness import WORST
from ..gp.simulator import Evaluation
from ..model.language import DomainCodeError, code_error, fatal
from .validate import ReferenceWorld

__all__ = ["ReferenceSimulator"]


class ReferenceSimulator:
    """Runs programs of one encoding on plain reference worlds.

    Its loop over the program repeats :meth:`Simulator.trace <sinergy.gp.simulator.Simulator.trace>`
    on purpose: it is the independent implementation the fast simulator is checked against, so it
    shares no code with it beyond the encoding's ``bind`` and ``node_value`` (the semantics of a
    call)."""

    def __init__(self, encoding: Encoding) -> None:
        self.encoding = encoding
        self.task = encoding.task
        self.calls = 0  # operator calls executed (applied or refused), over all programs
        self.steps = 0  # applied steps

    def run(self, program: Sequence[int]) -> tuple[Evaluation, list[tuple[int, tuple[int, ...]]], ReferenceWorld]:
        """The evaluation, the applied steps ``(code, objects)`` and the final world of ``program``."""
        enc, task = self.encoding, self.task
        world = ReferenceWorld(task)
        stack: list[Any] = []
        plan: list[tuple[int, tuple[int, ...]]] = []
        turn = 0
        for c in program:
            if c >= enc.n_ops:
                stack.append(c - enc.n_ops)
                continue
            k = enc.arity[c]
            values = tuple(stack[len(stack) - k :])
            del stack[len(stack) - k :]
            if enc.is_connective(c):
                stack.append(values[0])
                continue
            objects = enc.bind(c, values, turn)
            turn += enc.turn_bound[c]
            self.calls += 1
            body = task.plain_body(enc.operators[c])
            binding = enc.rebinding[c]
            try:
                applied = body(world, *objects)
                if applied is False and binding is not None:  # every instantiation, in the binding order
                    found = binding.rebind(world, body, objects, fast=False)
                    if found is not None:
                        objects, applied = found, True
            except DomainCodeError:
                raise
            except BaseException as error:
                if fatal(error):
                    raise code_error(enc.call_text(c, objects), error) from None
                if not isinstance(error, Exception):
                    raise  # an interrupt
                return Evaluation(WORST, False, len(plan), raised=True), plan, world
            stack.append(enc.node_value(c, values, objects))
            if applied is True:
                plan.append((c, objects))
        self.steps += len(plan)
        fitness, solved = _fitness(task.goal, world)
        cost = world.cost if task.has_costs else len(plan)
        return Evaluation(fitness, solved, len(plan), cost=cost), plan, world

    def evaluate(self, program: Sequence[int]) -> Evaluation:
        return self.run(program)[0]


def _fitness(goal: GoalSet, world: ReferenceWorld) -> tuple[float, bool]:
    """Goal fitness on a reference world: per predicate, its fitness function (or the number of
    its goal atoms that do not hold) times its weight; a negative goal that holds counts its
    weight; a disjunction counts its best alternative (1 when it has none)."""
    task = world.task
    fitness = float(goal.constant_false)
    solved = goal.constant_false == 0
    for p, args, _ in goal.groups:
        missing = sum(1 for a in args if not world.is_fact(p, *a))
        solved = solved and missing == 0
        fitness += p.weight * (missing if p.fitness is None else p.fitness(world, args))
    for p, fid in goal.negative:
        if world.is_fact(p, *task.fact_args(p, fid)):
            solved = False
            fitness += p.weight
    for choice in goal.choices:
        outcomes = [_fitness(alt, world) for alt in choice]
        solved = solved and any(s for _, s in outcomes)
        fitness += min((f for f, _ in outcomes), default=1.0)
    return fitness, solved
