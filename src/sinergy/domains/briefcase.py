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

from sinergy import Domain, Object, World

domain = Domain("briefcase")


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


# -- planning operators ----------------------------------------------------------------
@domain.operator("move-briefcase")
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


@domain.operator("put-in")
def put_in(w: World, o: Obj, b: Briefcase) -> bool:
    where = get_location(w, o)
    if where is None or where != get_location(w, b) or get_briefcase(w, o) is not None:
        return False
    w.add_fact(inside, o, b)
    return True


@domain.operator("take-out")
def take_out(w: World, o: Obj) -> bool:
    b = get_briefcase(w, o)
    if b is None:
        return False
    w.delete_fact(inside, o, b)
    return True
