"""The briefcase problem of the paper's Fig. 2.

* ``(move-briefcase b l)``: if ``b`` is not at ``l``, moves it there with every object in it.
* ``(put-in o b)``: if ``o`` and ``b`` are at the same location (and ``o`` is in no
  briefcase), puts ``o`` in ``b``.
* ``(take-out o)``: if ``o`` is in a briefcase, takes it out.

An object inside a briefcase keeps its own ``(at o l)`` fact, moved along with the briefcase,
so a goal ``(at o l)`` holds while ``o`` sits in a briefcase standing at ``l`` — as in the
paper and in ``benchmarks/paper/domains/bp-adl.pddl``, whose problem files this domain reads as
they are (type ``obj`` for the objects to carry). Fitness: the number of unsatisfied goals of
each predicate.
"""

from __future__ import annotations

from collections.abc import Callable

from sinergy import Domain, Object, World
from sinergy.compile import FastWorld, Task

# the paper's binding: applicable binding solved fewer of BP-4 … BP-7 and later
# (benchmarks/results/binding/binding.md)
domain = Domain("briefcase", binding="paper")


@domain.concept
class Location(Object):
    """A place."""


@domain.concept
class Thing(Object):
    """Whatever has a location: briefcases and objects."""


@domain.concept
class Briefcase(Thing):
    """Carries the objects in it when it moves."""


@domain.concept("obj")
class Obj(Thing):
    """An object to deliver (the paper's concept ``object``; PDDL's root type has that name)."""


at = domain.predicate("at", Thing, Location)
inside = domain.predicate("in", Obj, Briefcase)


# -- auxiliary functions (Fig. 2) ------------------------------------------------------
def get_location(w: World, thing: int) -> int | None:
    """The ``?location`` of ``(at thing ?location)``."""
    return w.value(at, thing)


def get_briefcase(w: World, o: int) -> int | None:
    """The ``?briefcase`` of ``(in o ?briefcase)``."""
    return w.value(inside, o)


def do_move(w: World, o: int, b: int, to: int) -> bool:
    """Move ``o`` to ``to`` if it is in ``b``."""
    if w.is_fact(inside, o, b):
        old = get_location(w, o)
        if old is not None:
            w.delete_fact(at, o, old)
        w.add_fact(at, o, to)
        return True
    return False


# -- compiled forms: the same operators over a task's integer-coded state ---------------
class _Layout:
    """Rows of the state: the ``at`` facts of a thing over all locations, and the ``in`` facts
    of an object over all briefcases, are contiguous fact ids."""

    def __init__(self, task: Task) -> None:
        locations, briefcases, objs = task.objects(Location), task.objects(Briefcase), task.objects(Obj)
        self.l0, self.nl = locations.start, len(locations)
        self.b0, self.nb = briefcases.start, len(briefcases)
        self.o0, self.no = objs.start, len(objs)
        a, i = task.layout(at), task.layout(inside)
        self.at = a.fid(0, self.l0)  # row of thing t: at + t * at_stride
        self.at_stride = a.strides[0]
        self.inside = i.fid(0, self.b0)  # row of object o: inside + o * in_stride
        self.in_stride = i.strides[0]


def _compile_move_briefcase(task: Task) -> Callable[..., bool]:
    lay = _Layout(task)
    at0, ats, nl, l0 = lay.at, lay.at_stride, lay.nl, lay.l0
    in_column, ins, n_objs, o0 = lay.inside + lay.o0 * lay.in_stride - lay.b0, lay.in_stride, lay.no, lay.o0

    def move_briefcase(world: FastWorld, b: int, l: int) -> bool:
        f = world.facts
        row = at0 + b * ats
        to = l - l0
        if f[row + to]:
            return False
        column = in_column + b  # (in o0 b), then the next objects' every in_stride
        carried = f[column : column + n_objs * ins : ins]
        k = carried.find(1)
        while k >= 0:
            orow = at0 + (o0 + k) * ats
            old = f.find(1, orow, orow + nl)
            if old >= 0:
                f[old] = 0
            f[orow + to] = 1
            world.changes += 2
            k = carried.find(1, k + 1)
        old = f.find(1, row, row + nl)
        if old >= 0:
            f[old] = 0
        f[row + to] = 1
        world.changes += 2
        return True

    return move_briefcase


def _compile_put_in(task: Task) -> Callable[..., bool]:
    lay = _Layout(task)
    at0, ats, nl, in0, ins, nb, b0 = lay.at, lay.at_stride, lay.nl, lay.inside, lay.in_stride, lay.nb, lay.b0

    def put_in(world: FastWorld, o: int, b: int) -> bool:
        f = world.facts
        orow = at0 + o * ats
        where = f.find(1, orow, orow + nl)
        if where < 0:
            return False
        brow = at0 + b * ats
        if f.find(1, brow, brow + nl) - brow != where - orow:
            return False
        irow = in0 + o * ins
        if f.find(1, irow, irow + nb) >= 0:
            return False
        f[irow + b - b0] = 1
        world.changes += 1
        return True

    return put_in


def _compile_take_out(task: Task) -> Callable[..., bool]:
    lay = _Layout(task)
    in0, ins, nb = lay.inside, lay.in_stride, lay.nb

    def take_out(world: FastWorld, o: int) -> bool:
        f = world.facts
        irow = in0 + o * ins
        j = f.find(1, irow, irow + nb)
        if j < 0:
            return False
        f[j] = 0
        world.changes += 1
        return True

    return take_out


# -- planning operators ----------------------------------------------------------------
@domain.operator("move-briefcase", compile=_compile_move_briefcase)
def move_briefcase(w: World, b: Briefcase, l: Location) -> bool:
    if w.is_fact(at, b, l):
        return False
    # Fig. 2 writes (for-all 'object #'do-move ...); only the objects in b move, so ask for
    # those directly: the same effect as w.for_all(Obj, do_move, b, l), without a call per object.
    for o in w.subjects(inside, b):
        do_move(w, o, b, l)
    old = get_location(w, b)
    if old is not None:
        w.delete_fact(at, b, old)
    w.add_fact(at, b, l)
    return True


@domain.operator("put-in", compile=_compile_put_in)
def put_in(w: World, o: Obj, b: Briefcase) -> bool:
    where = get_location(w, o)
    if where is None or where != get_location(w, b) or get_briefcase(w, o) is not None:
        return False
    w.add_fact(inside, o, b)
    return True


@domain.operator("take-out", compile=_compile_take_out)
def take_out(w: World, o: Obj) -> bool:
    b = get_briefcase(w, o)
    if b is None:
        return False
    w.delete_fact(inside, o, b)
    return True
