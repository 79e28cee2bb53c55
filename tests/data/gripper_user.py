"""A gripper written the way the README's "Writing a domain" teaches: unary operators, plain
World calls, no compile hooks, no candidates hooks, no encoding hints. Applicable binding and
the automatic prog2 connective must make it plan with default flags."""

from sinergy import Domain, Object, World

domain = Domain("gripper-user")


@domain.concept
class Room(Object): ...


@domain.concept
class Ball(Object): ...


robot_at = domain.predicate("robot-at", Room)
at = domain.predicate("at", Ball, Room)
holding = domain.predicate("holding", Ball)


def robot_room(w: World) -> int | None:
    rooms = [r for r in w.objects(Room) if w.is_fact(robot_at, r)]
    return rooms[0] if rooms else None


@domain.operator
def move(w: World, to: Room) -> bool:
    here = robot_room(w)
    if here is None or here == to:
        return False
    w.delete_fact(robot_at, here)
    w.add_fact(robot_at, to)
    return True


@domain.operator
def pick(w: World, b: Ball) -> bool:
    here = robot_room(w)
    held = sum(1 for x in w.objects(Ball) if w.is_fact(holding, x))
    if here is None or held >= 2 or not w.is_fact(at, b, here):
        return False
    w.delete_fact(at, b, here)
    w.add_fact(holding, b)
    return True


@domain.operator
def drop(w: World, b: Ball) -> bool:
    here = robot_room(w)
    if here is None or not w.is_fact(holding, b):
        return False
    w.delete_fact(holding, b)
    w.add_fact(at, b, here)
    return True
