"""Solving: run GP on a task, then confirm the best plan on the reference world.

A plan is reported as a solution only after :func:`~sinergy.check.validate.validate_plan` has
re-simulated it from the initial state, without the GP machinery, and found every goal reached.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from ..check.validate import validate_plan
from ..gp.encoding import Encoding
from ..gp.run import GenerationStats, Result
from ..gp.settings import Settings
from ..gp.simulator import Simulator
from ..model.plan import Action
from ..parallel.islands import BestHook, Interrupts, evolve
from ..parallel.runners import EncodingSource
from .checkpoint import Checkpoints

__all__ = ["Solution", "solution_of", "solve"]


@dataclass(frozen=True, slots=True)
class Solution:
    """The outcome of :func:`solve`: the GP result, the best plan, and whether it is confirmed."""

    result: Result
    plan: list[Action]
    confirmed: bool  # re-simulated from the initial state: every step applies, every goal holds
    reason: str | None  # why the plan is not a solution, when it is not
    cost: float = 0.0  # the plan's cost on re-simulation (its length under unit costs)


def solve(
    encoding: Encoding,
    settings: Settings,
    *,
    on_generation: Callable[[GenerationStats], None] | None = None,
    workers: int = 1,
    backend: str = "process",
    address: str | None = None,
    source: EncodingSource | None = None,
    interrupts: Interrupts | None = None,
    on_best: BestHook | None = None,
    checkpoints: Checkpoints | None = None,
) -> Solution:
    """Evolve plans for ``encoding``'s task on ``settings.islands`` islands run by ``workers``
    processes or Ray actors (:func:`sinergy.parallel.islands.evolve`; ``source`` rebuilds the task in
    Ray actors); an interrupt ends the run with the best so far (``interrupts``: as ``evolve``'s;
    ``on_best`` is told of each new best program; ``checkpoints``: where the run writes its
    state and the state it goes on from, :mod:`sinergy.solving.checkpoint`)."""
    result = evolve(
        encoding,
        settings,
        workers=workers,
        backend=backend,
        address=address,
        source=source,
        on_generation=on_generation,
        interrupts=interrupts,
        on_best=on_best,
        checkpoints=checkpoints,
    )
    return solution_of(encoding, result)


def solution_of(encoding: Encoding, result: Result) -> Solution:
    """A run's result as a :class:`Solution`: its best plan, re-simulated from the initial state."""
    # the plan is the program's applied steps, whatever the fitness: no relaxed task to build again
    plan = Simulator(encoding).actions(result.program) if result.program else []
    check = validate_plan(encoding.task, plan)
    reason = check.reason
    if result.solved and not check.valid:
        reason = f"the plan found did not survive re-simulation from the initial state: {reason}"
    return Solution(result, plan, check.valid, reason, check.cost)
