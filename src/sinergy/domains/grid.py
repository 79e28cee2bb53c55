"""Grid mechanics shared by the robot-navigation domains (the paper's RNP and 2RNP).

A map becomes a problem: cells ``c{x}-{y}`` (x the column from the west edge, y the row from
the south edge, as in ``benchmarks/paper/rnp/*.pddl``), numbered row by row from the south-west
corner; static neighbour facts ``(north c c')`` … and coordinates ``(x-of c nX)``,
``(y-of c nY)``; ``(block c)`` for every block and ``(at robot c)`` for every robot.

Moves and pushes (``direction`` one of the four static neighbour predicates):

* move: into the neighbouring cell if it exists and holds neither a block nor a robot;
* push: the neighbouring cell X holds a block and the cell Y right behind X exists and holds
  neither a block nor a robot: the block moves to Y and the robot into X. Robots are never
  pushed; a push into an edge, a block or a robot is refused.

Fitness of ``at`` goals: the Manhattan distance between each robot and its destination.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from ..goals import And, Atom
from ..language import Domain, Object, Predicate, World
from ..problem import Fact, Problem
from ..task import FastWorld, Task

__all__ = [
    "GridPredicates",
    "compile_grid_operator",
    "declare_grid",
    "grid_domain",
    "grid_operators",
    "grid_problem",
    "move",
    "push",
]


class GridPredicates:
    """The predicates of a grid domain (one instance per domain)."""

    def __init__(self, domain: Domain, robot: type[Object], cell: type[Object], coord: type[Object]) -> None:
        self.robot, self.cell, self.coord = robot, cell, coord

        def manhattan(w: World, goals: Sequence[tuple[int, ...]]) -> float:
            total = 0
            x_of, y_of = self.x_of, self.y_of
            for r, goal in goals:
                here = w.value(self.at, r)
                if here is None:
                    continue
                total += abs(_n(w, w.value(x_of, here)) - _n(w, w.value(x_of, goal)))
                total += abs(_n(w, w.value(y_of, here)) - _n(w, w.value(y_of, goal)))
            return float(total)

        self.at = domain.predicate("at", robot, cell, fitness=manhattan)
        self.block = domain.predicate("block", cell)
        self.north = domain.predicate("north", cell, cell, static=True)
        self.south = domain.predicate("south", cell, cell, static=True)
        self.east = domain.predicate("east", cell, cell, static=True)
        self.west = domain.predicate("west", cell, cell, static=True)
        self.x_of = domain.predicate("x-of", cell, coord, static=True)
        self.y_of = domain.predicate("y-of", cell, coord, static=True)


def _n(w: World, coordinate: int | None) -> int:
    assert coordinate is not None
    return coordinate - w.objects("coord")[0]


def declare_grid(domain: Domain) -> GridPredicates:
    """Declare the concepts ``robot``, ``cell``, ``coord`` and the grid predicates."""

    @domain.concept
    class Robot(Object):
        """A robot."""

    @domain.concept
    class Cell(Object):
        """A grid cell."""

    @domain.concept
    class Coord(Object):
        """A coordinate value (n0, n1, ...)."""

    return GridPredicates(domain, Robot, Cell, Coord)


def grid_domain(
    name: str, robots: int, encodings: dict[str, dict[str, Any]], population: int
) -> tuple[Domain, GridPredicates]:
    """A grid domain whose problems are maps of ``robots`` robots, with the grid's concepts and
    predicates declared (its operators are added with :func:`grid_operators`), recommending
    tournaments of 7 (measured on RNP-8: ``benchmarks/results/rnp_encodings.md``) and
    ``population`` individuals per island."""
    domain = Domain(
        name,
        map_problems=True,
        map_robots=robots,
        encodings=encodings,
        settings={"tournament_size": 7, "population": population},
    )
    return domain, declare_grid(domain)


def _occupied(w: World, g: GridPredicates, cell: int) -> bool:
    return w.is_fact(g.block, cell) or bool(w.subjects(g.at, cell))


def move(w: World, g: GridPredicates, robot: int, direction: Predicate) -> bool:
    """Move ``robot`` one cell in ``direction`` if that cell exists and is free."""
    here = w.value(g.at, robot)
    if here is None:
        return False
    there = w.value(direction, here)
    if there is None or _occupied(w, g, there):
        return False
    w.delete_fact(g.at, robot, here)
    w.add_fact(g.at, robot, there)
    return True


def push(w: World, g: GridPredicates, robot: int, direction: Predicate) -> bool:
    """Push the block in the neighbouring cell X into the free cell behind it; the robot enters X."""
    here = w.value(g.at, robot)
    if here is None:
        return False
    x = w.value(direction, here)
    if x is None or not w.is_fact(g.block, x):
        return False
    y = w.value(direction, x)
    if y is None or _occupied(w, g, y):
        return False
    w.delete_fact(g.block, x)
    w.add_fact(g.block, y)
    w.delete_fact(g.at, robot, here)
    w.add_fact(g.at, robot, x)
    return True


def grid_operators(domain: Domain, g: GridPredicates, robot: Callable[[World], int] | None = None) -> None:
    """Add the eight operators ``move-north`` … ``push-west``: with a ``robot`` parameter, or,
    given ``robot`` (a function of the world), without parameters acting on that robot (the
    first robot of the problem, in the compiled bodies). Each has a compiled body as well
    (:func:`compile_grid_operator`)."""
    for act in (move, push):
        for direction in (g.north, g.south, g.east, g.west):
            name = f"{act.__name__}-{direction.name}"
            compiled = _compiler(g, direction, pushes=act is push)
            if robot is None:
                domain.add_operator(name, ("robot",), _with_robot(act, g, direction), source=__file__, compile=compiled)
            else:
                body = _without_robot(act, g, direction, robot)
                domain.add_operator(name, (), body, source=__file__, compile=compiled)


Act = Callable[[World, GridPredicates, int, Predicate], bool]


def _with_robot(act: Act, g: GridPredicates, direction: Predicate) -> Callable[[World, int], bool]:
    return lambda w, r: act(w, g, r, direction)


def _without_robot(
    act: Act, g: GridPredicates, direction: Predicate, robot: Callable[[World], int]
) -> Callable[[World], bool]:
    return lambda w: act(w, g, robot(w), direction)


def _compiler(g: GridPredicates, direction: Predicate, *, pushes: bool) -> Callable[[Task], Callable[..., bool]]:
    return lambda task: compile_grid_operator(task, g, direction, pushes=pushes)


def compile_grid_operator(task: Task, g: GridPredicates, direction: Predicate, *, pushes: bool) -> Callable[..., bool]:
    """:func:`move` or :func:`push` for one task, over its integer-coded state: the robot's
    cell is the one set byte of its row of ``at`` facts, the neighbour in ``direction`` comes
    from a table built once, blocks and robots are bytes at fixed offsets. Same behaviour as
    the plain operator, call for call (``tests/test_reference.py``). Called
    ``body(world, robot)``, or ``body(world)`` for the problem's first robot."""
    cells, robots = task.objects(g.cell), task.objects(g.robot)
    lo, n = cells.start, len(cells)
    step = [-1] * n  # the neighbour's cell index, -1 off the grid
    for c in cells:
        found = task.static_values.get((direction.index, (c,)))
        if found:
            step[c - lo] = found[0] - lo
    at, block = task.layout(g.at), task.layout(g.block)
    rows = tuple(at.fid(r, lo) for r in robots)  # each robot's row of (at robot c) facts
    block0 = block.fid(lo)
    first = robots.start

    def move_robot(world: FastWorld, r: int = first) -> bool:
        f = world.facts
        row = rows[r - first]
        here = f.find(1, row, row + n)
        if here < 0:
            return False
        there = step[here - row]
        if there < 0 or f[block0 + there]:
            return False
        for other in rows:
            if f[other + there]:
                return False
        f[here] = 0
        f[row + there] = 1
        world.changes += 2
        return True

    def push_block(world: FastWorld, r: int = first) -> bool:
        f = world.facts
        row = rows[r - first]
        here = f.find(1, row, row + n)
        if here < 0:
            return False
        x = step[here - row]
        if x < 0 or not f[block0 + x]:
            return False
        y = step[x]
        if y < 0 or f[block0 + y]:
            return False
        for other in rows:
            if f[other + y]:
                return False
        f[block0 + x] = 0
        f[block0 + y] = 1
        f[here] = 0
        f[row + x] = 1
        world.changes += 4
        return True

    if len(rows) == 1:  # one robot: it is the only one that could stand in the way
        row, end = rows[0], rows[0] + n

        def move_alone(world: FastWorld, r: int = first) -> bool:
            f = world.facts
            here = f.find(1, row, end)
            if here < 0:
                return False
            there = step[here - row]
            if there < 0 or f[block0 + there] or f[row + there]:
                return False
            f[here] = 0
            f[row + there] = 1
            world.changes += 2
            return True

        if not pushes:
            return move_alone
    # without a robot parameter, the call body(world) moves the first robot
    return push_block if pushes else move_robot


ROBOT_NAMES = ("r", "s")


def grid_problem(grid: Any, domain_name: str) -> Problem:
    """The problem of a grid map (``sinergy.maps.GridMap``): one robot per start, R then S."""
    w, h = grid.width, grid.height

    def cell(x: int, y: int) -> str:
        return f"c{x}-{y}"

    objects: list[tuple[str, str]] = [(ROBOT_NAMES[i], "robot") for i in range(len(grid.starts))]
    objects += [(cell(x, y), "cell") for y in range(h) for x in range(w)]
    objects += [(f"n{i}", "coord") for i in range(max(w, h))]
    init: list[Fact] = []
    for y in range(h):
        for x in range(w):
            c = cell(x, y)
            init.append(Fact("x-of", (c, f"n{x}")))
            init.append(Fact("y-of", (c, f"n{y}")))
            if y + 1 < h:
                init.append(Fact("north", (c, cell(x, y + 1))))
            if y > 0:
                init.append(Fact("south", (c, cell(x, y - 1))))
            if x + 1 < w:
                init.append(Fact("east", (c, cell(x + 1, y))))
            if x > 0:
                init.append(Fact("west", (c, cell(x - 1, y))))
    init += [Fact("block", (cell(x, y),)) for x, y in sorted(grid.blocks)]
    init += [Fact("at", (ROBOT_NAMES[i], cell(*p))) for i, p in enumerate(grid.starts)]
    goal = And(tuple(Atom("at", (ROBOT_NAMES[i], cell(*p))) for i, p in enumerate(grid.goals)))
    return Problem(grid.name, domain_name, tuple(objects), tuple(init), goal, source=grid.source)
