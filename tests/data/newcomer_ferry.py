"""Ferry: a ferry carries any number of cars between ports and lands them all at once. A
zero-argument predicate, a fitness of its own, a ``candidates`` hook, a quantified effect."""

from sinergy import Domain, Object, World

domain = Domain("ferry")


@domain.concept
class Car(Object): ...


@domain.concept
class Port(Object): ...


def near(w: World, goals: list[tuple[int, ...]]) -> float:
    """How far the cars are from their ports (``goals``: the (car, port) of each goal fact of
    ``at``): a car on board is half-way; 0 when every one holds."""
    return sum(0.0 if w.is_fact(at, c, p) else 0.5 if w.is_fact(on, c) else 1.0 for c, p in goals)


at = domain.predicate("at", Car, Port, fitness=near)
at_ferry = domain.predicate("at-ferry", Port)
on = domain.predicate("on", Car)
empty_ferry = domain.predicate("empty-ferry")  # zero arguments: w.is_fact(empty_ferry)


def sail_candidates(w: World):
    """Every (frm, to) sail may apply with: from where the ferry is, to every other port."""
    here = w.value(at_ferry)  # the port p of (at-ferry p)
    return ((here, to) for to in w.objects(Port) if to != here)


@domain.operator(candidates=sail_candidates)
def sail(w: World, frm: Port, to: Port) -> bool:
    if frm == to or not w.is_fact(at_ferry, frm):
        return False
    w.delete_fact(at_ferry, frm)
    w.add_fact(at_ferry, to)
    return True


@domain.operator
def board(w: World, c: Car, p: Port) -> bool:
    if not (w.is_fact(at, c, p) and w.is_fact(at_ferry, p)):
        return False
    w.delete_fact(at, c, p)
    w.delete_fact(empty_ferry)  # deleting a fact that does not hold is allowed
    w.add_fact(on, c)
    return True


@domain.operator
def debark_all(w: World, p: Port) -> bool:
    """A quantified effect is a loop: every car on board lands at p."""
    if w.is_fact(empty_ferry) or not w.is_fact(at_ferry, p):
        return False
    for c in w.subjects(on):  # a new list: changing the world while looping over it is safe
        w.delete_fact(on, c)
        w.add_fact(at, c, p)
    w.add_fact(empty_ferry)
    return True
