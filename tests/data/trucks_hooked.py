"""trucks_user.py with the README's ``candidates=`` hook on ``drive`` (the roads from each truck's
city) and no other change: no compile hooks, no fitness of its own (the goal count). Its problems
are trucks_user.py's (``trucks-user-20.pddl``); a hook alone must not cost it the width search
``auto`` gives the plain domain (:func:`sinergy.search.registry.black_box`).

* ``(drive t from to)``: truck ``t`` at ``from`` drives to ``to`` along a road;
* ``(load p t c)``: package ``p`` at ``c`` goes into truck ``t`` at ``c``;
* ``(unload p t c)``: package ``p`` in truck ``t`` at ``c`` is put down at ``c``.
"""

from sinergy import Domain, Object, World

domain = Domain("trucks-user")  # the same domain: trucks_user.py's problems load


@domain.concept
class City(Object): ...


@domain.concept
class Thing(Object): ...


@domain.concept
class Truck(Thing): ...


@domain.concept
class Package(Thing): ...


at = domain.predicate("at", Thing, City)
inside = domain.predicate("in", Package, Truck)
road = domain.predicate("road", City, City, static=True)


def roads(w: World):
    """The drives that may apply: each truck from its city along each road from there."""
    for t in w.objects(Truck):
        frm = w.value(at, t)
        for to in w.values(road, frm):
            yield t, frm, to


@domain.operator(candidates=roads)
def drive(w: World, t: Truck, frm: City, to: City) -> bool:
    if not w.is_fact(at, t, frm) or not w.is_fact(road, frm, to):
        return False
    w.delete_fact(at, t, frm)
    w.add_fact(at, t, to)
    return True


@domain.operator
def load(w: World, p: Package, t: Truck, c: City) -> bool:
    if not w.is_fact(at, p, c) or not w.is_fact(at, t, c):
        return False
    w.delete_fact(at, p, c)
    w.add_fact(inside, p, t)
    return True


@domain.operator
def unload(w: World, p: Package, t: Truck, c: City) -> bool:
    if not w.is_fact(inside, p, t) or not w.is_fact(at, t, c):
        return False
    w.delete_fact(inside, p, t)
    w.add_fact(at, p, c)
    return True
