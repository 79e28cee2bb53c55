"""The integer-coded world: the state of one compiled task as a ``bytearray`` of facts.

:class:`FastWorld` is the :class:`~sinergy.model.World` the simulator's hot loop runs on: a fact
is one byte at its fact id (:meth:`Task.layout <sinergy.compile.task.Task.layout>`), static facts
are read from the task's table, ``value`` and ``subjects`` scan contiguous rows. Compiled operator
bodies (generated for PDDL, a Python domain's ``compile=``) read and write ``world.facts`` directly.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from ..errors import DomainError
from ..model.language import Object, Predicate, World

if TYPE_CHECKING:
    from .task import Task

__all__ = ["Body", "FastWorld", "ones"]

Body = Callable[..., Any]
"""An operator body: ``body(world, *objects) -> bool`` (True: applied; False: its preconditions
failed and it changed nothing). A compiled body takes the task's :class:`FastWorld`."""


def ones(row: bytes | bytearray, lo: int) -> list[int]:
    """``lo + k`` for each ``k`` with ``row[k]`` set (``bytearray.find``): the objects whose
    fact of a row or column of the state holds."""
    out = []
    k = row.find(1)
    while k >= 0:
        out.append(lo + k)
        k = row.find(1, k + 1)
    return out


class FastWorld(World):
    """The integer-coded world: one ``bytearray`` of changeable facts, reused across runs.

    ``changes`` counts the facts written since the last :meth:`reset`; the simulator uses it
    to catch an operator that changed the world and then reported its preconditions failed.
    """

    __slots__ = (
        "facts",
        "changes",
        "task",
        "_fid",
        "_static",
        "_lo_last",
        "_n_last",
        "_first",
        "_static_values",
        "_objects",
        "cost",
    )

    def __init__(self, task: Task) -> None:
        self.task = task
        self.facts = bytearray(task.init)
        self.changes = 0
        self._fid = [lay.fid for lay in task.layouts]
        self._static = [lay.predicate.static for lay in task.layouts]
        self._lo_last = [lay.ranges[-1][0] if lay.ranges else 0 for lay in task.layouts]
        self._n_last = [lay.ranges[-1][1] if lay.ranges else 0 for lay in task.layouts]
        self._first = [
            (lay.ranges[0][0], lay.ranges[0][1], lay.strides[0]) if lay.ranges else (0, 0, 0) for lay in task.layouts
        ]
        self._static_values = task.static_values
        self._objects: dict[type[Object] | str, range] = {}
        self.cost = 0.0

    def reset(self, state: bytes | bytearray | None = None, cost: float = 0.0) -> None:
        """Back to the initial state (or to ``state``, after a plan costing ``cost``)."""
        self.facts[:] = self.task.init if state is None else state
        self.changes = 0
        self.cost = cost

    def is_fact(self, predicate: Predicate, *args: int) -> bool:
        i = predicate.index
        if self._static[i]:
            return self._fid[i](*args) in self.task.static_facts
        return self.facts[self._fid[i](*args)] == 1

    def add_fact(self, predicate: Predicate, *args: int) -> None:
        i = predicate.index
        if self._static[i]:
            raise DomainError(f"predicate {predicate.name} is static and cannot be changed")
        self.facts[self._fid[i](*args)] = 1
        self.changes += 1

    def delete_fact(self, predicate: Predicate, *args: int) -> None:
        i = predicate.index
        if self._static[i]:
            raise DomainError(f"predicate {predicate.name} is static and cannot be changed")
        self.facts[self._fid[i](*args)] = 0
        self.changes += 1

    def value(self, predicate: Predicate, *args: int) -> int | None:
        i = predicate.index
        if self._static[i]:
            found = self._static_values.get((i, args))
            return found[0] if found else None
        lo = self._lo_last[i]
        start = self._fid[i](*args, lo)
        j = self.facts.find(1, start, start + self._n_last[i])
        return None if j < 0 else j - start + lo

    def values(self, predicate: Predicate, *args: int) -> list[int]:
        i = predicate.index
        if self._static[i]:
            return list(self._static_values.get((i, args), ()))
        lo = self._lo_last[i]
        start = self._fid[i](*args, lo)
        row = self.facts[start : start + self._n_last[i]]
        return [lo + k for k, b in enumerate(row) if b]

    def subjects(self, predicate: Predicate, *rest: int) -> list[int]:
        i = predicate.index
        lo, n, stride = self._first[i]
        if self._static[i]:
            fid = self._fid[i]
            facts = self.task.static_facts
            return [x for x in range(lo, lo + n) if fid(x, *rest) in facts]
        start = self._fid[i](lo, *rest)
        state = self.facts
        if n <= 8:  # few candidates (the robots of a grid): look at each
            return [lo + k for k in range(n) if state[start + k * stride]]
        return ones(state[start : start + n * stride : stride], lo)

    def objects(self, concept: type[Object] | str) -> range:
        found = self._objects.get(concept)
        if found is None:
            found = self._objects[concept] = self.task.objects(concept)
        return found

    def name(self, obj: int) -> str:
        return self.task.names[obj]

    def object_named(self, name: str) -> int:
        return self.task.object_id[name]

    def number(self, function: str, *args: int) -> float | None:
        return self.task.numbers.get(function, {}).get(args)

    def add_cost(self, amount: float) -> None:
        self.cost += amount
