"""Argument binding: which objects an operator call acts on.

``paper`` binding is Section 5's: the call's GP argument values are converted by ``convert_to``
(terminal ``t(v+1)`` is the ``v mod |T|``-th object of the parameter's type ``T``), and if the
operator's preconditions do not hold for those objects the call is refused.

``applicable`` binding keeps that call when it applies; when it does not, the call is bound to
an applicable instantiation chosen from the same values, deterministically:

    the instantiations of the call's parameters are taken in lexicographic order over the
    operator's *binding order* of its parameters, each parameter's objects in id order starting
    from the object ``convert_to`` chose and wrapping around its type; the call acts on the
    first one whose preconditions hold (at most :data:`PROBE_LIMIT` tried for a Python operator
    without a ``candidates`` hook); if there is none, the call is refused as under paper binding.

So the terminals still choose (another value starts the search elsewhere), the same program
always gives the same plan, and nothing is grounded: a refused call changes nothing, so trying
an instantiation is calling the operator's body. Where the candidates come from:

* a PDDL action: its lifted successor generator (:mod:`sinergy.compile.successors`), which yields,
  in this order, the instantiations its positive precondition atoms allow in the current state;
  its parameter order is the binding order;
* a Python operator with a ``candidates`` hook (``@domain.operator(..., candidates=f)``):
  ``f(world)`` yields argument tuples, at least every one for which the operator applies (more is
  fine; they are sorted into the order above and tried);
* any other Python operator: every instantiation in that order (parameter order), up to
  :data:`PROBE_LIMIT` tries.

A parameter bound by the turn (the paper's 2RNP) keeps its object.

>>> from sinergy.solving.load import load
>>> from sinergy.gp.encoding import Encoding
>>> from sinergy.gp.simulator import Simulator
>>> task = load("briefcase", "fig3").task   # o1 and b1 at l1, o2 at l3
>>> program = "(put-in t2 t1)"              # put o2 into b1: refused, b1 is not at l3
>>> for binding in ("paper", "applicable"):
...     enc = Encoding(task, binding=binding)
...     print(binding, Simulator(enc).actions(enc.parse_program(program)))
paper []
applicable [('put-in', ('o1', 'b1'))]
"""

from __future__ import annotations

import contextlib
import itertools
from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import TYPE_CHECKING, Any

from ..compile.interpret import Interpreted
from ..compile.successors import SuccessorGenerator
from ..model.language import DomainCodeError, Operator, World, code_error, fatal

if TYPE_CHECKING:
    from ..compile.task import Task

__all__ = ["BINDINGS", "DEFAULT_BINDING", "PAPER_BINDING", "PROBE_LIMIT", "Binding", "Rebind"]

BINDINGS = ("paper", "applicable")
"""The argument bindings (``--binding``)."""

PAPER_BINDING = "paper"
"""The paper's binding: what Tables 2-6, ``--paper``, ``sinergy experiments``, the levels of a
hierarchy and ``sinergy program`` (a program read with the paper's meaning) use, and what an
:class:`~sinergy.gp.encoding.Encoding` made without one has."""

DEFAULT_BINDING = PAPER_BINDING
"""The binding of a run when neither the caller nor the domain (:attr:`sinergy.Domain.binding`)
names one, decided here only (:func:`sinergy.gp.encoding.make_encoding` applies it, for every
command and the library). Paper binding: with local search on (the default) it solved as much
as applicable binding on the shared IPC selection, in less wall time, with plans as short;
applicable binding is what GP alone needs on PDDL (``--local-search 0``). The figures:
``docs/measurements.md``."""

PROBE_LIMIT = 256
"""The most instantiations tried for one refused call of a Python operator without a hook."""

Rebind = Callable[[tuple[int, ...]], tuple[int, ...] | None]
"""``rebind(objects)``: for a call refused on ``objects``, the objects of the instantiation it
binds instead, which it has applied; None when there is none (the world unchanged)."""


class Binding:
    """How one operator's refused calls are bound again (see the module's docstring).

    ``free``: the indexes of the parameters bound from GP values (the others by the turn);
    ``order``: the binding order of those parameters; ``generator`` for a PDDL action."""

    def __init__(self, task: Task, op: Operator, free: Sequence[int], limit: int = PROBE_LIMIT) -> None:
        self.op = op
        self.free = tuple(free)
        self.limit = limit
        self.ranges = [(task.type_range[t][0], task.count(t)) for t in op.params]
        self.generator: SuccessorGenerator | None = None
        body = op.body
        if isinstance(body, Interpreted) and len(self.free) == op.arity:
            self.generator = SuccessorGenerator(task, body.schema)
            self.order: tuple[int, ...] = self.generator.order
        else:
            self.order = self.free
        self.hook = op.candidates

    # -- the order -----------------------------------------------------------------------
    def _key(self, start: Sequence[int]) -> Callable[[Sequence[int]], tuple[int, ...]]:
        ranges = self.ranges
        return lambda x: tuple((x[i] - start[i]) % ranges[i][1] for i in self.order)

    def enumerate(self, start: tuple[int, ...]) -> Iterator[tuple[int, ...]]:
        """Every instantiation, in the binding order from ``start`` (the reference's way)."""
        axes = []
        for i in self.order:
            lo, n = self.ranges[i]
            s = start[i] - lo
            axes.append([lo + (s + k) % n for k in range(n)])
        for combo in itertools.product(*axes):
            x = list(start)
            for i, o in zip(self.order, combo):
                x[i] = o
            yield tuple(x)

    def _hooked(self, world: World, start: tuple[int, ...]) -> list[tuple[int, ...]]:
        assert self.hook is not None
        fixed = [i for i in range(len(start)) if i not in self.free]
        try:
            found = {tuple(x) for x in self.hook(world) if all(x[i] == start[i] for i in fixed)}
            return sorted(found, key=self._key(start))
        except DomainCodeError:
            raise
        except BaseException as error:  # the domain's code: any failure is its contract broken
            if not isinstance(error, Exception) and not fatal(error):
                raise  # an interrupt (a signal, the time limit's timer)
            where = f" ({self.op.source})" if self.op.source else ""
            raise code_error(f"the candidates hook of operator {self.op.name}{where}", error) from None

    def _in_range(self, x: Sequence[int]) -> bool:
        return all(lo <= o < lo + n for o, (lo, n) in zip(x, self.ranges))

    # -- binding ---------------------------------------------------------------------------
    def candidates(
        self, world: Any, start: tuple[int, ...], *, fast: bool, limit: int | None = None
    ) -> Iterable[tuple[int, ...]]:
        """The instantiations to try, in order (``fast``: ``world`` is the task's FastWorld, and a
        PDDL action's generator may read its facts; otherwise every instantiation in order).
        ``limit``: how many a Python operator without a hook gets at most, ``start`` included
        (default: ``start`` and :attr:`limit` others)."""
        if self.generator is not None:
            if fast:
                return self.generator.candidates(world.facts, start)
            return self.enumerate(start)
        if self.hook is not None:
            return [x for x in self._hooked(world, start) if self._in_range(x)]
        return itertools.islice(self.enumerate(start), self.limit + 1 if limit is None else limit)

    def rebind(
        self, world: Any, body: Callable[..., Any], start: tuple[int, ...], *, fast: bool
    ) -> tuple[int, ...] | None:
        """Bind a call refused on ``start``: the first other instantiation ``body`` applies to."""
        for x in self.candidates(world, start, fast=fast):
            try:
                if x != start and body(world, *x) is True:
                    return x
            except BaseException as error:  # the call that raised, for the message that names it
                with contextlib.suppress(AttributeError, TypeError):
                    error.sinergy_objects = x  # type: ignore[attr-defined]
                raise
        return None

    def fast(self, world: Any, body: Callable[..., Any]) -> Rebind:
        """:meth:`rebind` on the task's FastWorld ``world`` with ``body``, as one function."""
        return lambda start: self.rebind(world, body, start, fast=True)
