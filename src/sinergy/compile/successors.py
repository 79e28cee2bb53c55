"""A lifted successor generator: the instantiations of a PDDL action that its positive
precondition atoms allow in a state, without a list of ground actions.

For one schema and one task, :class:`SuccessorGenerator` orders the parameters so that each one
is, where possible, *produced* by a positive atom of the precondition's top-level conjunction
whose other arguments are already bound (Powerlifted's join order, Corrêa et al., ICAPS 2020,
applied parameter by parameter): joins with bound parameters first (atoms of two arguments or
more, which leave few values), then unary atoms (type-like sets); static atoms before dynamic
ones (their facts are read from index tables built once per task; dynamic ones from the state's
bytes, a row or a column of fact ids at C speed); then the parameter with the fewest objects.
Every other positive atom is tested as soon as its last parameter is bound; everything else in
the precondition (negation, disjunction, quantifiers, equality, costs) is left to the operator
body that is called on each candidate. So the candidates are a superset of the applicable
instantiations, in a fixed order, and memory stays proportional to the facts.

The order is the one :mod:`sinergy.gp.binding` defines: lexicographic over the parameters in
:attr:`SuccessorGenerator.order`, each parameter's objects taken in id order starting from a
given object and wrapping around (``start``), e.g. the objects the paper's ``convert_to`` chose.

The plan is built here; :mod:`sinergy.compile._successors` (C) walks it, eight times as many
successors a second as the Python walk on depot and sokoban (``benchmarks/successor_speed.py``),
which was most of a long search's time. :meth:`SuccessorGenerator.reference` is that Python walk:
the reference the tests compare the C with, and the fallback where the extension is not built.
"""

from __future__ import annotations

import bisect
import functools
import itertools
import os
import warnings
from collections.abc import Iterable, Iterator, Sequence
from typing import TYPE_CHECKING, Any

from ..errors import SinergyWarning
from ..model.formulas import Atom, conjuncts, nnf
from ..model.schema import EQUALITY, Schema, members

if TYPE_CHECKING:
    from .task import Task

__all__ = ["CORE_LIMIT", "SuccessorGenerator", "rotated"]


CORE_LIMIT = 1 << 16
"""The most instantiations the compiled core lists in one call (about 5 MB of tuples): a caller
that takes the first applicable one (applicable binding) gets the rest lazily from the reference,
not a list of every instantiation of parameters that no atom produces (millions on a large grid)."""


@functools.cache
def _core_class() -> Any:
    """The compiled core's class (:mod:`sinergy.compile._successors`), or None when the extension
    is not built (then every generator runs :meth:`SuccessorGenerator.reference`, with a warning
    once). ``SINERGY_PURE_SUCCESSORS=1`` chooses the pure-Python path (for measuring)."""
    if os.environ.get("SINERGY_PURE_SUCCESSORS") == "1":
        return None
    try:
        from ._successors import Generator
    except ImportError:
        warnings.warn(
            "sinergy's compiled successor generator (sinergy.compile._successors) is not built:"
            " successors are generated in pure Python (slower); reinstall with a C compiler",
            SinergyWarning,
            stacklevel=3,
        )
        return None
    return Generator


def rotated(candidates: Sequence[int], start: int) -> list[int]:
    """``candidates`` (ascending ids) from the first one ``>= start`` on, then the ones before it.

    >>> rotated([2, 5, 7, 9], 6)
    [7, 9, 2, 5]
    """
    i = bisect.bisect_left(candidates, start)
    return [*candidates[i:], *candidates[:i]]


class _Producer:
    """One positive atom read as a producer of its parameter at ``position``: ``args`` are, per
    argument, ("var", parameter index) or ("const", object id)."""

    def __init__(self, task: Task, atom: Atom, args: list[tuple[str, int]], position: int | None) -> None:
        self.predicate = task.domain.predicates[atom.predicate]
        self.static = self.predicate.static
        self.args = args
        self.position = -1 if position is None else position  # None: a test only (every argument bound)
        layout = task.layout(self.predicate)
        self.layout = layout
        self.lo, self.count = layout.ranges[position] if position is not None else (0, 0)
        self.stride = layout.strides[position] if position is not None else 0
        self.table = None
        if self.static and position is not None:
            self.table = task.static_index.get(self.predicate.name, position)
        self.static_facts = task.static_facts

    def _bound(self, env: list[int]) -> list[tuple[int, int]] | None:
        """``(position, id)`` of every argument but the produced one, or None when one lies
        outside the predicate's parameter type there (then no fact has it)."""
        out = []
        for i, (kind, v) in enumerate(self.args):
            if i != self.position:
                x = env[v] if kind == "var" else v
                lo, n = self.layout.ranges[i]
                if not lo <= x < lo + n:
                    return None
                out.append((i, x))
        return out

    def produce(self, facts: bytes | bytearray, env: list[int]) -> list[int]:
        """The ids at ``position`` for which the atom holds (ascending), the others bound."""
        bound = self._bound(env)
        if bound is None:
            return []
        if self.table is not None:
            return self.table.get(tuple(x for _, x in bound), [])
        strides = self.layout.strides
        fid0 = self.layout.base + self.lo * self.stride + sum(x * strides[i] for i, x in bound)
        if self.stride == 1:
            row = facts[fid0 : fid0 + self.count]
        else:
            row = facts[fid0 : fid0 + self.count * self.stride : self.stride]
        out = []
        k = row.find(1)
        while k >= 0:
            out.append(self.lo + k)
            k = row.find(1, k + 1)
        return out

    def plan_args(self) -> list[tuple[int, int, int, int, int]]:
        """Every argument but the produced one as the compiled core reads it:
        (is a parameter, parameter index or object id, type's lo, its count, stride)."""
        return [
            (int(kind == "var"), v, *self.layout.ranges[i], self.layout.strides[i])
            for i, (kind, v) in enumerate(self.args)
            if i != self.position
        ]

    def plan(self) -> tuple[int, int, list[tuple[int, int, int, int, int]]]:
        """The atom as a test for the compiled core: (static, base fact id, arguments)."""
        return int(self.static), self.layout.base, self.plan_args()

    def holds(self, facts: bytes | bytearray, env: list[int]) -> bool:
        """The atom, every argument bound (a test: built with no produced position)."""
        bound = self._bound(env)
        if bound is None:
            return False
        strides = self.layout.strides
        fid = self.layout.base + sum(x * strides[i] for i, x in bound)
        return fid in self.static_facts if self.static else bool(facts[fid])


class SuccessorGenerator:
    """The candidate instantiations of one schema's parameters on one task (see the module's
    docstring). ``order``: the parameters' binding order (indexes into the schema's parameters)."""

    def __init__(self, task: Task, schema: Schema) -> None:
        self.task = task
        self.schema = schema
        names = [v for v, _ in schema.params]
        position_of = {v: i for i, v in enumerate(names)}
        self.ranges: list[list[int]] = []  # per parameter: its objects, ascending
        for _, type_name in schema.params:
            ids: set[int] = set()
            for t in members(task.domain, type_name):
                ids.update(task.objects(t))
            self.ranges.append(sorted(ids))
        # per parameter: its objects as one id interval [lo, hi), or None (an either of several)
        self.spans: list[tuple[int, int] | None] = [
            (r[0], r[-1] + 1) if r and len(r) == r[-1] - r[0] + 1 else None for r in self.ranges
        ]
        self.allowed = [set(r) for r in self.ranges]
        atoms: list[tuple[Atom, list[tuple[str, int]]]] = []
        ground: list[tuple[Atom, list[tuple[str, int]]]] = []  # atoms without variables
        for atom, positive in conjuncts(nnf(schema.precondition)):
            if not positive or atom.predicate == EQUALITY:
                continue
            args: list[tuple[str, int]] = []
            for a in atom.args:
                if a.startswith("?"):
                    if a not in position_of:  # a quantified variable: not a top-level conjunct
                        break
                    args.append(("var", position_of[a]))
                else:
                    args.append(("const", task.object_id[a]))
            else:
                (atoms if any(k == "var" for k, _ in args) else ground).append((atom, args))
        # the join order: next, a parameter some atom of two arguments or more produces from
        # bound ones (a join: few values; static atoms first); else the parameter with the fewest
        # values expected — a unary atom's facts (static: counted; dynamic: as many as hold in
        # the initial state), else its objects. (Ranking any producer over an unproduced
        # parameter put 2RNP's ``(free ?to)`` — ten thousand free cells — before ``?r``, two
        # robots: a refused call on a 100x100 grid went through every free cell.)
        sizes = self._relation_sizes(task, atoms)
        order: list[int] = []
        bound: set[int] = set()
        while len(order) < len(names):
            best: tuple[tuple[int, int, int], int] | None = None
            for p in range(len(names)):
                if p in bound:
                    continue
                joined, static, expected = 0, 0, len(self.ranges[p])
                for i, (atom, args) in enumerate(atoms):
                    params = [v for k, v in args if k == "var"]
                    if params.count(p) == 1 and all(q in bound for q in params if q != p):
                        is_static = int(task.domain.predicates[atom.predicate].static)
                        if len(args) >= 2:  # a join with bound parameters (or constants)
                            joined, static = 1, max(static if joined else 0, is_static)
                        elif not joined:
                            expected = min(expected, sizes[i])
                score = (joined, static, -expected)
                if best is None or score > best[0]:
                    best = (score, p)
            assert best is not None
            order.append(best[1])
            bound.add(best[1])
        self.order = tuple(order)
        # per step of the order: the producer (an atom whose last-bound parameter it is, and
        # that holds it once), and the other atoms to test once it is bound
        rank = {p: i for i, p in enumerate(order)}
        self.producers: list[_Producer | None] = [None] * len(order)
        self.checks: list[list[_Producer]] = [[] for _ in order]

        # the producer of a step: a join (an atom of two arguments or more: few values once the
        # others are bound) before a unary atom (a type-like set), static before dynamic
        def rank_atom(a: tuple[Atom, list[tuple[str, int]]]) -> tuple[bool, bool]:
            return len(a[1]) < 2, not task.domain.predicates[a[0].predicate].static

        for atom, args in sorted(atoms, key=rank_atom):
            params = [v for k, v in args if k == "var"]
            last = max(params, key=lambda q: rank[q])
            step = rank[last]
            if self.producers[step] is None and params.count(last) == 1:
                position = next(i for i, (k, v) in enumerate(args) if k == "var" and v == last)
                self.producers[step] = _Producer(task, atom, args, position)
            else:
                self.checks[step].append(_Producer(task, atom, args, None))
        self._ground = [_Producer(task, atom, args, None) for atom, args in ground]
        core = _core_class()
        self._core = None if core is None else core(*self._plan(), task.static_facts)

    @staticmethod
    def _relation_sizes(task: Task, atoms: list[tuple[Atom, list[tuple[str, int]]]]) -> list[int]:
        """Per unary atom, how many facts its predicate has: static ones counted, dynamic ones as
        many as hold in the initial state (an estimate of how many values it produces)."""
        out = []
        for atom, args in atoms:
            if len(args) >= 2:
                out.append(0)  # not needed: such an atom produces as a join
                continue
            predicate = task.domain.predicates[atom.predicate]
            if predicate.static:
                out.append(len(task.static_index.get(predicate.name, 0).get((), ())))
            else:
                layout = task.layout(predicate)
                out.append(sum(task.init[layout.offset : layout.offset + layout.size]))
        return out

    def _plan(self) -> tuple[list[tuple[object, ...]], list[tuple[int, int, list[tuple[int, int, int, int, int]]]]]:
        """The steps and the ground tests as the compiled core reads them (see _successors.c)."""
        n_objects = len(self.task.names)
        steps: list[tuple[object, ...]] = []
        for step, p in enumerate(self.order):
            producer = self.producers[step]
            values: list[int] = self.ranges[p] if producer is None else []
            kind, table, fid0, lo, count, stride, bound = 0, None, 0, 0, 0, 0, []
            if producer is not None:
                bound = producer.plan_args()
                if producer.table is not None:
                    kind, table = 1, producer.table
                else:
                    kind, lo, count, stride = 2, producer.lo, producer.count, producer.stride
                    fid0 = producer.layout.base + lo * stride
            span = self.spans[p]
            mask = None
            if span is None:
                span = (0, 0)
                mask = bytes(1 if x in self.allowed[p] else 0 for x in range(n_objects))
            checks = [c.plan() for c in self.checks[step]]
            steps.append((p, kind, values, table, fid0, lo, count, stride, bound, span[0], span[1], mask, checks))
        return steps, [g.plan() for g in self._ground]

    def candidates(self, facts: bytes | bytearray, start: Sequence[int]) -> Iterable[tuple[int, ...]]:
        """The instantiations (in parameter order) that satisfy the positive atoms in ``facts``,
        in the binding order: lexicographic over :attr:`order`, each parameter's objects from
        ``start[parameter]`` on, wrapping around. A list from the compiled core where it is
        built, else :meth:`reference`'s iterator (the same instantiations in the same order);
        past :data:`CORE_LIMIT` of them, the list followed by the rest from the reference."""
        if self._core is not None:
            found = self._core.candidates(facts, start, CORE_LIMIT)
            if len(found) < CORE_LIMIT:
                return found
            return itertools.chain(found, itertools.islice(self.reference(facts, start), CORE_LIMIT, None))
        return self.reference(facts, start)

    def reference(self, facts: bytes | bytearray, start: Sequence[int]) -> Iterator[tuple[int, ...]]:
        """:meth:`candidates` in pure Python: the reference the compiled core is tested against."""
        if any(not g.holds(facts, []) for g in self._ground):
            return
        env = [0] * len(self.order)
        order, producers, checks, ranges, spans = self.order, self.producers, self.checks, self.ranges, self.spans
        last = len(order) - 1

        def extend(step: int) -> Iterator[tuple[int, ...]]:
            p = order[step]
            producer = producers[step]
            if producer is None:
                values = ranges[p]
            else:
                produced = producer.produce(facts, env)
                span = spans[p]
                if span is None:
                    permitted = self.allowed[p]
                    values = [x for x in produced if x in permitted]
                else:
                    lo, hi = span
                    values = [x for x in produced if lo <= x < hi]
            tests = checks[step]
            for x in rotated(values, start[p]):
                env[p] = x
                if tests and not all(t.holds(facts, env) for t in tests):
                    continue
                if step == last:
                    yield tuple(env)
                else:
                    yield from extend(step + 1)

        if order:
            yield from extend(0)
        else:
            yield ()
