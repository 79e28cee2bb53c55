"""Solving: run GP on a task, then confirm the best plan on the reference world.

A plan is reported as a solution only after :func:`~sinergy.check.validate.validate_plan` has
re-simulated it from the initial state, without the GP machinery, and found every goal reached.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Unpack

from ..check.validate import PlanCheck, validate_plan
from ..deadline import Alarm, Deadline, Overtime
from ..gp.encoding import Encoding
from ..gp.programs import Program
from ..gp.run import Result
from ..gp.settings import Settings
from ..gp.simulator import Simulator
from ..model.plan import Action
from ..parallel.context import Context, ContextFields
from ..parallel.islands import evolve

__all__ = ["Rechecks", "Solution", "solution_of", "solve"]


@dataclass(frozen=True, slots=True)
class Solution:
    """The outcome of :func:`solve`: the GP result, the best plan, and whether it is confirmed."""

    result: Result
    plan: list[Action]
    confirmed: bool  # re-simulated from the initial state: every step applies, every goal holds
    reason: str | None  # why the plan is not a solution, when it is not
    cost: float = 0.0  # the plan's cost on re-simulation (its length under unit costs)


def solve(
    encoding: Encoding, settings: Settings, context: Context | None = None, **fields: Unpack[ContextFields]
) -> Solution:
    """Evolve plans for ``encoding``'s task on ``settings.islands`` islands as ``context`` says
    (:class:`~sinergy.parallel.context.Context`; ``fields``: its fields changed, as keyword
    arguments: ``workers``, ``backend``, ``address``, ``source``, ``on_generation``,
    ``interrupts``, ``on_best``, ``checkpoints``, ``deadline``), then re-check the best plan
    (:func:`solution_of`). The run is :func:`sinergy.parallel.islands.evolve`'s: ``workers``
    processes or Ray actors (``source`` rebuilds the task in Ray actors); an interrupt ends it
    with the best so far; ``on_best`` is told of each new best program; ``checkpoints``: where
    the run writes its state and the state it goes on from, :mod:`sinergy.solving.checkpoint`;
    ``deadline``: the command's, :mod:`sinergy.deadline`, which the run and the re-check of its
    plan share (None: ``settings.time_limit`` from now). Its ``on_solved`` is the planner's:
    the plans re-checked while the run goes on (:class:`Rechecks`)."""
    context = Context.of(context, fields)
    deadline = context.deadline if context.deadline is not None else Deadline.after(settings.time_limit)
    early = Rechecks(encoding, deadline)
    result = evolve(encoding, settings, context.derive(deadline=deadline, on_solved=early))
    return solution_of(encoding, result, deadline, early)


CHECK_GRACE = 0.85
"""Seconds past the command's ``deadline`` by which the best program's
re-trace and the plan's re-check must be over: an operator with hidden state may loop there."""


class Rechecks:
    """Plans re-checked while the run goes on: with islands in worker processes the coordinator
    waits for their reports, so each better solving program one reports is re-traced and its
    plan re-checked then (:func:`sinergy.parallel.islands.evolve`'s ``on_solved``). A plan found
    early by one island is then confirmed even when a slower island keeps the run to its time
    limit and the re-check of the end would not fit in what is left (derived predicates make the
    reference simulation slow: optical-telegraphs' 70 steps take seconds)."""

    SHARE = 0.1
    """Once a plan is confirmed, later ones are re-checked only while the re-checks have taken at
    most this share of the run's time (the coordinator shares the cores with the workers)."""

    def __init__(self, encoding: Encoding, deadline: Deadline | None) -> None:
        self.encoding = encoding
        self.deadline = deadline
        self.done: dict[tuple[int, ...], tuple[list[Action], PlanCheck]] = {}
        self.started = time.perf_counter()
        self.spent = 0.0

    def __call__(self, program: Program) -> bool:
        """Re-check ``program``'s plan (unless the share of time is spent); whether it is a
        solution (False: not one, or not re-checked)."""
        key = tuple(program)
        start = time.perf_counter()
        if key not in self.done and (self.best() is None or self.spent <= self.SHARE * (start - self.started)):
            guard = Alarm(self.deadline, CHECK_GRACE)
            try:
                with guard.armed():
                    self.done[key] = _recheck(self.encoding, program)
            except Overtime:
                pass  # past the time limit: the end's re-check decides
            finally:
                guard.close()
                self.spent += time.perf_counter() - start
        done = self.done.get(key)
        return done is not None and done[1].valid

    def best(self) -> tuple[list[Action], PlanCheck] | None:
        """The cheapest plan re-checked valid, if any."""
        valid = [(check.cost, i, plan, check) for i, (plan, check) in enumerate(self.done.values()) if check.valid]
        return min(valid, key=lambda v: (v[0], v[1]))[2:] if valid else None


def _recheck(encoding: Encoding, program: Program) -> tuple[list[Action], PlanCheck]:
    # the plan is the program's applied steps, whatever the fitness: no relaxed task to build again
    plan = Simulator(encoding).actions(program) if program else []
    return plan, validate_plan(encoding.task, plan)


def solution_of(
    encoding: Encoding, result: Result, deadline: Deadline | None = None, early: Rechecks | None = None
) -> Solution:
    """A run's result as a :class:`Solution`: its best plan, re-simulated from the initial state.

    With a ``deadline`` (the command's, :mod:`sinergy.deadline`), re-tracing the program and
    re-checking its plan end :data:`CHECK_GRACE` seconds past it at the latest, in the main
    thread (the deadline's :class:`~sinergy.deadline.Alarm`): cut short, the plan is
    the cheapest one ``early`` re-checked valid while the run went on, else the steps traced so
    far, not a solution."""
    done = early.done.get(tuple(result.program)) if early is not None else None
    if done is None:
        guard = Alarm(deadline, CHECK_GRACE)
        simulator: Simulator | None = None
        try:
            with guard.armed():
                simulator = Simulator(encoding)
                plan = simulator.actions(result.program) if result.program else []
                done = (plan, validate_plan(encoding.task, plan))
        except Overtime:
            confirmed = early.best() if early is not None else None
            if confirmed is not None:
                return Solution(result, confirmed[0], True, None, confirmed[1].cost)
            names, ops = encoding.task.names, encoding.operators
            traced = simulator.traced if simulator is not None else []
            plan = [(ops[s.code].name, tuple(names[o] for o in s.objects)) for s in traced if s.applied]
            why = f"its re-check was cut short {CHECK_GRACE} s past the time limit (an operator that does not return?)"
            return Solution(result, plan, False, why, float(len(plan)))
        finally:
            guard.close()
    plan, check = done
    reason = check.reason
    if result.solved and not check.valid:
        reason = f"the plan found did not survive re-simulation from the initial state: {reason}"
    return Solution(result, plan, check.valid, reason, check.cost)
