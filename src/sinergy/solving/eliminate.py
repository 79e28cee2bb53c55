"""Plan improvement: greedy action elimination on a plan that reaches the goal."""

from __future__ import annotations

from collections.abc import Sequence

from ..compile.task import Task
from ..gp.fitness import GoalEvaluator
from ..model.plan import Action

__all__ = ["eliminate"]


def eliminate(task: Task, plan: Sequence[Action]) -> list[Action]:
    """Greedy action elimination (Nakhost and Müller, ICAPS 2010): drop a step, and the later
    steps that no longer apply, whenever what is left still reaches the goal more cheaply;
    repeat from the same place. ``plan`` must reach ``task``'s goal; so does the result."""
    body = {op.name: task.body(op) for op in task.operators}
    ids = task.object_id
    steps = [(body[name], tuple(ids[a] for a in args)) for name, args in plan]
    world = task.world()
    goal = GoalEvaluator(task.goal)

    def run(skip: int) -> tuple[list[int], float] | None:
        world.reset()
        kept = []
        for i, (body, objects) in enumerate(steps):
            if i != skip and body(world, *objects) is True:
                kept.append(i)
        if not goal.evaluate(world)[1]:
            return None
        return kept, (world.cost if task.has_costs else float(len(kept)))

    full = run(-1)
    if full is None:
        raise ValueError("eliminate: the plan does not reach the goal")
    kept, cost = full
    plan = [plan[i] for i in kept]
    steps = [steps[i] for i in kept]
    i = 0
    while i < len(steps):
        found = run(i)
        if found is not None and found[1] < cost:
            kept, cost = found
            plan = [plan[k] for k in kept]
            steps = [steps[k] for k in kept]
        else:
            i += 1
    return plan
