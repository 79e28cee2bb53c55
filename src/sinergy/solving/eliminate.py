"""Plan improvement: greedy action elimination on a plan that reaches the goal."""

from __future__ import annotations

from collections.abc import Sequence

from ..compile.task import Task
from ..gp.fitness import GoalEvaluator
from ..gp.local import eliminate as _eliminate
from ..model.plan import Action

__all__ = ["eliminate"]


def eliminate(task: Task, plan: Sequence[Action]) -> list[Action]:
    """Greedy action elimination (Nakhost and Müller, ICAPS 2010) on a plan by name (see
    :func:`sinergy.gp.local.eliminate`). ``plan`` must reach ``task``'s goal; so does the result."""
    body = {op.name: task.body(op) for op in task.operators}
    ids = task.object_id
    steps = [(body[name], tuple(ids[a] for a in args)) for name, args in plan]
    kept = _eliminate(task, steps, GoalEvaluator(task.goal))
    if kept is None:
        raise ValueError("eliminate: the plan does not reach the goal")
    return [plan[i] for i in kept]
