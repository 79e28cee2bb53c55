"""Fewer probes of black-box operators: a refused instantiation skipped where its first read says
it is refused again.

A Python operator without a ``candidates`` hook is searched by trying each instantiation of its
parameters (an operator with 3 parameters over 4 trucks and 20 cities is 1,600 calls a state).
Its body reaches the world only through :class:`~sinergy.model.World` calls (the domain
language's contract), so until its first read of a changeable fact its course depends on its
arguments and the static facts alone: that first read ``f`` is the same in every state. If a
call read ``f`` with value ``v`` and nothing else changeable, then returned False, the body
returns False in every state where ``f`` is ``v``. :class:`Guards` learns this per instantiation
while it is probed (on a :class:`TracingWorld` copy of the state) and then lists, for a state,
only the instantiations that may apply — in their order, so a search sees the same successors
in the same order as when every instantiation is tried (``tests/test_search.py`` checks that).
Bodies compiled for the task (``compile=``) read the state directly and are not guarded.
A call that raises is not applied: ``failed`` (the simulator's :meth:`call_failed`) hears of
it, and says it once, or ends the run when the error is fatal.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING, Any

from ..compile.world import FastWorld, ones
from ..model.language import Predicate

if TYPE_CHECKING:
    from ..compile.task import Task

__all__ = ["Guards", "TracingWorld"]

_ROW = -2  # a read of many facts at once (value, values, subjects): no guard from it


class TracingWorld(FastWorld):
    """A :class:`FastWorld` that records the changeable facts read (:attr:`reads`: fact ids, or
    ``-2`` for a read of a row of facts)."""

    __slots__ = ("raised", "reads")

    def __init__(self, task: Task) -> None:
        super().__init__(task)
        self.reads: list[int] = []
        self.raised = False  # the last call on it raised

    def is_fact(self, predicate: Predicate, *args: int) -> bool:
        i = predicate.index
        if not self._static[i]:
            self.reads.append(self._fid[i](*args))
        return super().is_fact(predicate, *args)

    def value(self, predicate: Predicate, *args: int) -> int | None:
        if not self._static[predicate.index]:
            self.reads.append(_ROW)
        return super().value(predicate, *args)

    def values(self, predicate: Predicate, *args: int) -> list[int]:
        if not self._static[predicate.index]:
            self.reads.append(_ROW)
        return super().values(predicate, *args)

    def subjects(self, predicate: Predicate, *rest: int) -> list[int]:
        if not self._static[predicate.index]:
            self.reads.append(_ROW)
        return super().subjects(predicate, *rest)


class Guards:
    """The instantiations of one operator worth trying in a state (see the module's docstring).

    ``instantiations``: every one, in the order to try them; ``body``: the operator's plain body;
    ``failed(objects, error)``: told of a call that raised (it returns, and the call is not
    applied, or raises what ends the run); default: the error goes on up."""

    def __init__(
        self,
        task: Task,
        body: Callable[..., Any],
        instantiations: Sequence[tuple[int, ...]],
        failed: Callable[[tuple[int, ...], BaseException], None] | None = None,
    ) -> None:
        self.body = body
        self.failed = failed
        self.all = list(instantiations)
        n = len(self.all)
        self.first = [-1] * n  # the first changeable fact each reads (-1: not known yet, -2: none usable)
        # per instantiation and value of its first fact: 0 not known, 1 refused for sure, 2 may apply
        self.refused = [bytearray(n), bytearray(n)]
        self.tracer = TracingWorld(task)
        self._index: tuple[dict[int, list[int]], list[int]] | None = None

    def _build(self) -> tuple[dict[int, list[int]], list[int]]:
        """Per fact, the instantiations that may apply only where it holds; and the others
        (those not known yet, and those refused for sure only where their first fact holds)."""
        needs: dict[int, list[int]] = {}
        others: list[int] = []
        off, on = self.refused
        for i, f in enumerate(self.first):
            if f >= 0 and off[i] == 1:
                if on[i] != 1:  # else refused in every state: never tried again
                    needs.setdefault(f, []).append(i)
            else:
                others.append(i)
        return needs, others

    def candidates(self, facts: bytes | bytearray, true: Sequence[int] | None = None) -> list[int]:
        """The indexes (into :attr:`all`) of the instantiations that may apply in ``facts``, in
        order; ``true``: the facts set in it, if known."""
        if self._index is None:
            self._index = self._build()
        needs, others = self._index
        first, on = self.first, self.refused[1]
        out = [i for i in others if not (on[i] == 1 and first[i] >= 0 and facts[first[i]])]
        if true is None:
            for f, group in needs.items():
                if facts[f]:
                    out += group
        else:
            for f in true:
                out += needs.get(f, ())
        out.sort()
        return out

    def probe(self, world: FastWorld, index: int, objects: tuple[int, ...]) -> bool:
        """Call the body on ``world`` for instantiation ``index``, learning from the call while
        what it teaches is not known; True when it applied (``world`` is then in its state)."""
        f = self.first[index]
        if f == -2 or (f >= 0 and self.refused[world.facts[f]][index]):
            return self._call(world, objects)
        tracer = self.tracer
        tracer.reset(world.facts, world.cost)
        tracer.reads = []
        if self._call(tracer, objects):
            self._learn(index, tracer.reads, world.facts, refused=False)
            return self._call(world, objects)
        if tracer.raised:  # nothing learnt from a call that raised: tried again in every state
            self.first[index] = -2
            self._index = None
        else:
            self._learn(index, tracer.reads, world.facts, refused=True)
        return False

    def _call(self, world: FastWorld, objects: tuple[int, ...]) -> bool:
        """The body on ``world``: True when it applied; a call that raised did not (``failed``
        hears of it; :attr:`TracingWorld.raised` says so on the tracer)."""
        if isinstance(world, TracingWorld):
            world.raised = False
        try:
            return self.body(world, *objects) is True
        except BaseException as error:
            if self.failed is None:
                raise
            self.failed(objects, error)
            if isinstance(world, TracingWorld):
                world.raised = True
            return False

    def _learn(self, index: int, reads: list[int], facts: bytes | bytearray, refused: bool) -> None:
        first = reads[0] if reads else -1
        if not reads or first == _ROW:
            # no changeable read: the same verdict everywhere (refused ones are never tried
            # again); a row read first: nothing to learn
            if refused and not reads:
                self.first[index] = 0
                self.refused[0][index] = self.refused[1][index] = 1
            else:
                self.first[index] = -2
            self._index = None
            return
        self.first[index] = first
        v = facts[first]
        if self.refused[v][index] == 0:
            self.refused[v][index] = 1 if refused and len(reads) == 1 else 2
            self._index = None

    def applied(self, world: FastWorld, facts: bytes, cost: float) -> Iterator[tuple[int, ...]]:
        """Each instantiation that applies in state ``facts``, in order; while the caller holds
        one, ``world`` is in the state it leads to."""
        world.reset(facts, cost)
        everything = self.all
        for i in self.candidates(facts):
            objects = everything[i]
            if self.probe(world, i, objects):
                yield objects
                world.reset(facts, cost)
            elif world.changes:
                world.reset(facts, cost)

    def relaxed(self, facts: bytes) -> Iterator[tuple[list[int], list[int]]]:
        """Each instantiation that applies in ``facts`` (a union of states: the delete
        relaxation's), run on the tracing world: the facts it read that hold, and those it added."""
        tracer, everything = self.tracer, self.all
        for i in self.candidates(facts):
            tracer.reset(facts)
            tracer.reads = []
            if self._call(tracer, everything[i]):
                now = tracer.facts
                yield [f for f in tracer.reads if f >= 0 and facts[f]], [f for f in ones(now, 0) if not facts[f]]
