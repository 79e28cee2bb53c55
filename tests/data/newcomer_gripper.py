"""Gripper, written from the README alone: a robot with two hands carries balls between rooms."""

from sinergy import Domain, Object, World

domain = Domain("gripper")


@domain.concept
class Room(Object): ...


@domain.concept
class Ball(Object): ...


@domain.concept
class Gripper(Object): ...


at_robby = domain.predicate("at-robby", Room)
at = domain.predicate("at", Ball, Room)
free = domain.predicate("free", Gripper)
carry = domain.predicate("carry", Ball, Gripper)


@domain.operator
def move(w: World, frm: Room, to: Room) -> bool:
    if frm == to or not w.is_fact(at_robby, frm):
        return False
    w.delete_fact(at_robby, frm)
    w.add_fact(at_robby, to)
    return True


@domain.operator
def pick(w: World, b: Ball, r: Room, g: Gripper) -> bool:
    if not (w.is_fact(at, b, r) and w.is_fact(at_robby, r) and w.is_fact(free, g)):
        return False
    w.delete_fact(at, b, r)
    w.delete_fact(free, g)
    w.add_fact(carry, b, g)
    return True


@domain.operator
def drop(w: World, b: Ball, r: Room, g: Gripper) -> bool:
    if not (w.is_fact(carry, b, g) and w.is_fact(at_robby, r)):
        return False
    w.delete_fact(carry, b, g)
    w.add_fact(at, b, r)
    w.add_fact(free, g)
    return True
