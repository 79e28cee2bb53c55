"""A run's execution context: who runs it, until when, where it keeps its state, who is told what.

A run's :class:`~sinergy.gp.settings.Settings` say what it computes; its :class:`Context` says
how it is executed and watched — the workers and their backend (processes or Ray actors, a Ray
cluster's address, the source a Ray actor rebuilds the task from), the command's
:class:`~sinergy.deadline.Deadline`, the checkpoints it writes and resumes from, and the hooks
told of its progress (each generation, each new best program, each solving program as reports
come in) and of interrupts. None of it changes what the run computes: the same seed and
settings give the identical run whatever the context (the time limit aside, which stops islands
wherever they are).

One context is made where a command or a library call starts (the command line,
:func:`sinergy.solve`) and travels down whole — :func:`sinergy.solving.planner.solve`,
:func:`sinergy.parallel.islands.evolve`, its runners — each layer deriving what it adds
(:meth:`Context.derive`: the planner's early re-checks, a hierarchy level's workers and
deadline) instead of passing the same keyword arguments on. The public functions still take
those keyword arguments (:data:`ContextFields`) and make a context of them (:meth:`Context.of`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, TypedDict, Unpack

from ..deadline import Deadline
from ..gp.programs import Program
from ..gp.run import BestHook

if TYPE_CHECKING:
    from ..gp.encoding import Encoding
    from ..gp.run import GenerationStats
    from ..gp.settings import Settings
    from .checkpointing import Checkpointing

__all__ = ["BestHook", "Context", "ContextFields", "EncodingSource", "Interrupts", "SolvedHook"]

SolvedHook = Callable[[Program], bool | None]
"""Told of each solving program better than the ones told before, as islands' reports come in;
true when it confirmed the program's plan (:func:`sinergy.parallel.islands.evolve`)."""


class Interrupts(Protocol):
    """How a caller handles interrupts (the command line's :class:`sinergy.app.signals.Signals`)."""

    def hurry(self) -> bool:
        """An interrupted run should stop waiting for its islands to report (a second Ctrl-C)."""
        ...

    def protect(self) -> None:
        """The run is over: from here on an interrupt must not lose its result."""
        ...


class EncodingSource(Protocol):
    """How to rebuild a run's encoding in another process or on another machine (picklable):
    :class:`sinergy.solving.load.Source`."""

    def load(self) -> Encoding: ...


@dataclass(frozen=True, slots=True, kw_only=True)
class Context:
    """How a run is executed and watched (see the module's docstring); immutable, derived with
    :meth:`derive`. The defaults: one worker process, no deadline (the run's own
    ``settings.time_limit`` from its start: :meth:`timed`), no checkpoints, no hooks."""

    workers: int = 1  # processes or Ray actors running the islands
    backend: str = "process"  # "process" or "ray" (sinergy.parallel.islands.BACKENDS)
    address: str | None = None  # a Ray cluster's head (None: Ray on this machine)
    source: EncodingSource | None = None  # how a Ray actor rebuilds the task (the ray backend needs it)
    deadline: Deadline | None = None  # the command's (sinergy.deadline); None: settings.time_limit from now
    checkpoints: Checkpointing | None = None  # where the run writes its state, and the state it goes on from
    on_generation: Callable[[GenerationStats], None] | None = None  # each generation's statistics
    on_best: BestHook | None = None  # each new best program, in an order the workers do not change
    on_solved: SolvedHook | None = None  # each better solving program, as reports come in
    interrupts: Interrupts | None = None  # told when the run is over; asked whether to hurry

    def derive(self, **changes: Unpack[ContextFields]) -> Context:
        """This context with ``changes`` (fields of :class:`Context`)."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def of(cls, context: Context | None, fields: ContextFields) -> Context:
        """``context`` (None: the default one) with ``fields`` changed: what the public functions'
        keyword arguments make."""
        if context is None:
            return cls(**fields)
        return context.derive(**fields) if fields else context

    def timed(self, settings: Settings) -> Context:
        """This context with a deadline: its own, else ``settings.time_limit`` from now (the run
        is a command of its own)."""
        return self if self.deadline is not None else self.derive(deadline=Deadline.after(settings.time_limit))

    def within(self, seconds: float | None) -> Context:
        """This context with a deadline no later than ``seconds`` from now (None or infinite: its own)."""
        own, mine = Deadline.after(seconds), self.deadline
        if own.at is None or (mine is not None and mine.at is not None and mine.at <= own.at):
            return self
        return self.derive(deadline=own)


class ContextFields(TypedDict, total=False):
    """The fields of :class:`Context` as keyword arguments (``solve(encoding, settings,
    workers=2)``): the public functions take them, over the context they are given."""

    workers: int
    backend: str
    address: str | None
    source: EncodingSource | None
    deadline: Deadline | None
    checkpoints: Checkpointing | None
    on_generation: Callable[[GenerationStats], None] | None
    on_best: BestHook | None
    on_solved: SolvedHook | None
    interrupts: Interrupts | None
