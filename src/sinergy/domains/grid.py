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

**Mobile blocks** (dynamic environments; lowercase letters of a map, :mod:`sinergy.io.maps`).
Fixed blocks (``#``) move only when pushed; a mobile block follows its predefined cyclic route
(a tuple of cells, consecutive ones 4-neighbours or equal), whatever the plan does:

* at time 0 every mobile block is at the first cell of its route (phase 0);
* after every applied plan step (``wait`` included; a refused step is no step and lets no time
  pass), each mobile block in map order (by letter) tries to go to the next cell of its route,
  cyclically: it goes if that cell holds no fixed block, no mobile block and no robot at that
  moment (a block that moved earlier in the same round counts where it now is), and its phase
  advances; otherwise it waits where it is and its phase stays. A route cell equal to the
  current one is a pause: the phase always advances;
* a robot cannot move into a cell a mobile block occupies at that moment, a fixed block cannot
  be pushed into it, and a mobile block cannot be pushed (``push`` refuses it: pushing something
  that moves on its own would make its route ambiguous);
* ``wait`` (``(wait)`` in robot, ``(wait r)`` / ``(wait s)`` in two-robots, turn-bound there
  under the paper encoding like every operator) always applies and changes nothing: it only lets
  time pass. It exists only on maps with mobile blocks (``Operator.needs``), so static maps keep
  exactly their eight operators;
* goals and fitness are unchanged: robots on their destinations, mobile blocks anywhere.

State in facts: objects ``mobile-a`` … of concept ``mobile`` and ``k0`` … ``k{L-1}`` of concept
``tick`` (``L`` the longest route), static ``(route m k c)`` (the ``k``-th cell of ``m``'s
route) and dynamic ``(phase m k)``: a block's cell is the route cell of its phase, so the state
is all in facts (checkpoints copy it) and grows by (mobile blocks × L) bytes only. On maps
without mobile blocks these concepts have no instances and their predicates no facts: the task,
its operators and their compiled bodies are exactly those of before, and the process
(:func:`grid_dynamics`) does nothing.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from ..compile.task import Task
from ..compile.world import FastWorld
from ..errors import InputError
from ..io.maps import read_map
from ..model.formulas import And, Atom, Fact
from ..model.language import Domain, Object, Predicate, World
from ..model.problem import Problem

__all__ = [
    "GridPredicates",
    "advance_mobiles",
    "compile_grid_operator",
    "compile_mobiles",
    "declare_grid",
    "grid_domain",
    "grid_dynamics",
    "grid_operators",
    "grid_problem",
    "mobile_at",
    "move",
    "push",
    "wait",
]

MOBILE_PREFIX = "mobile-"
"""Mobile block ``a`` of a map is the object ``mobile-a`` (no clash with the robots ``r``, ``s``)."""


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
        # mobile blocks: concepts without instances on static maps (declared here, after the
        # predicates above, so that a static map's task is laid out exactly as before)
        for concept in ("mobile", "tick"):
            if concept not in domain.types:
                domain.add_type(concept)
        self.mobile, self.tick = "mobile", "tick"
        self.route = domain.predicate("route", "mobile", "tick", cell, static=True)
        self.phase = domain.predicate("phase", "mobile", "tick")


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
    # the paper's binding: with the robot as an argument (2RNP's argument encoding) applicable
    # binding moves the other robot when one is blocked, which solved 2RNP-4 later
    # (benchmarks/results/binding/binding.md); the other encodings bind no argument
    settings = {"tournament_size": 7, "population": population}
    domain = Domain(name, encodings=encodings, settings=settings, binding="paper")
    domain.readers[".map"] = _map_reader(robots)
    return domain, declare_grid(domain)


def _map_reader(robots: int) -> Callable[[Path, Domain], Problem]:
    """The reader of text maps (:mod:`sinergy.io.maps`) for a domain planning for ``robots`` robots."""

    def read(path: Path, domain: Domain) -> Problem:
        grid = read_map(path)
        if grid.robots != robots:
            want = "one robot (R, G)" if robots == 1 else f"{robots} robots (R, G and S, H)"
            other = " (use the two-robots domain)" if grid.robots == 2 else ""
            raise InputError(f"domain {domain.name} plans for {want}, the map has {grid.robots}{other}", file=str(path))
        return grid_problem(grid, domain.name)

    return read


def mobile_at(w: World, g: GridPredicates, cell: int) -> int | None:
    """The mobile block in ``cell`` now (the route cell of its phase), or ``None``."""
    for m in w.objects(g.mobile):
        if w.value(g.route, m, _phase(w, g, m)) == cell:
            return m
    return None


def _phase(w: World, g: GridPredicates, m: int) -> int:
    k = w.value(g.phase, m)
    assert k is not None, "a mobile block without a phase"
    return k


def _occupied(w: World, g: GridPredicates, cell: int) -> bool:
    return w.is_fact(g.block, cell) or bool(w.subjects(g.at, cell)) or mobile_at(w, g, cell) is not None


def advance_mobiles(w: World, g: GridPredicates) -> None:
    """The process of the mobile blocks (see the module docstring): each, in map order, goes to
    the next cell of its route if no fixed block, mobile block or robot holds it, else waits."""
    ticks = w.objects(g.tick)
    for m in w.objects(g.mobile):
        k = _phase(w, g, m)
        here = w.value(g.route, m, k)
        following = k + 1 if k + 1 in ticks and w.value(g.route, m, k + 1) is not None else ticks[0]
        if following == k:
            continue  # a route of one cell: the block stays
        there = w.value(g.route, m, following)
        assert there is not None
        if there != here and _occupied(w, g, there):
            continue  # the next cell is taken: wait, phase unchanged
        w.delete_fact(g.phase, m, k)
        w.add_fact(g.phase, m, following)


def wait(w: World) -> bool:
    """Let time pass: always applies, changes nothing (the mobile blocks move after it)."""
    return True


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


def _cell_text(w: World, cell: int) -> str:
    return w.name(cell)


def _occupant(w: World, g: GridPredicates, cell: int) -> str | None:
    """What stands in ``cell`` (for messages), or ``None``."""
    if w.is_fact(g.block, cell):
        return "holds a block"
    robots = w.subjects(g.at, cell)
    if robots:
        return f"is occupied by robot {w.name(robots[0])}"
    m = mobile_at(w, g, cell)
    if m is not None:
        return f"is occupied by mobile block {w.name(m).removeprefix(MOBILE_PREFIX)} at that moment"
    return None


def explain_step(w: World, g: GridPredicates, robot: int, direction: Predicate, *, pushes: bool) -> str:
    """Why a move or push of ``robot`` in ``direction`` does not apply now, in words."""
    here = w.value(g.at, robot)
    if here is None:
        return f"robot {w.name(robot)} is on no cell"
    x = w.value(direction, here)
    if x is None:
        return f"there is no cell {direction.name} of {_cell_text(w, here)} (the edge of the grid)"
    if not pushes:
        what = _occupant(w, g, x)
        if what == "holds a block":
            return f"cell {_cell_text(w, x)} holds a block (a move does not push it; push-{direction.name} does)"
        return f"cell {_cell_text(w, x)} {what}" if what else "preconditions do not hold"
    m = mobile_at(w, g, x)
    if m is not None:
        letter = w.name(m).removeprefix(MOBILE_PREFIX)
        return f"cell {_cell_text(w, x)} holds mobile block {letter}, and mobile blocks cannot be pushed"
    if not w.is_fact(g.block, x):
        return f"cell {_cell_text(w, x)} holds no block to push"
    y = w.value(direction, x)
    if y is None:
        return f"the block in {_cell_text(w, x)} cannot be pushed off the grid"
    what = _occupant(w, g, y)
    if what:
        return f"the block in {_cell_text(w, x)} cannot be pushed into cell {_cell_text(w, y)}: it {what}"
    return "preconditions do not hold"


def grid_operators(domain: Domain, g: GridPredicates, robot: Callable[[World], int] | None = None) -> None:
    """Add the eight operators ``move-north`` … ``push-west``: with a ``robot`` parameter, or,
    given ``robot`` (a function of the world), without parameters acting on that robot (the
    first robot of the problem, in the compiled bodies). Each has a compiled body as well
    (:func:`compile_grid_operator`)."""
    for act in (move, push):
        for direction in (g.north, g.south, g.east, g.west):
            name = f"{act.__name__}-{direction.name}"
            compiled = _compiler(g, direction, pushes=act is push)
            why = _explainer(g, direction, act is push, robot)
            if robot is None:
                with_robot = _with_robot(act, g, direction)
                domain.add_operator(name, ("robot",), with_robot, source=__file__, compile=compiled, explain=why)
            else:
                body = _without_robot(act, g, direction, robot)
                domain.add_operator(name, (), body, source=__file__, compile=compiled, explain=why)


def grid_dynamics(domain: Domain, g: GridPredicates, robot: Callable[[World], int] | None = None) -> None:
    """Add the mobile blocks' dynamics (see the module docstring): the process
    ``mobile-blocks`` (:func:`advance_mobiles`, compiled by :func:`compile_mobiles`) and the
    operator ``wait``, which exists only on maps with mobile blocks — ``(wait r)`` with a robot
    parameter, or ``(wait)`` given ``robot`` (as :func:`grid_operators`)."""
    if robot is None:
        # no explain: wait always applies, and validation then type-checks its argument
        domain.add_operator("wait", ("robot",), lambda w, r: wait(w), source=__file__, needs=g.mobile)
    else:
        domain.add_operator("wait", (), wait, source=__file__, needs=g.mobile)
    domain.add_process(
        "mobile-blocks",
        lambda w: advance_mobiles(w, g),
        source=__file__,
        compile=lambda task: compile_mobiles(task, g),
    )


def _explainer(
    g: GridPredicates, direction: Predicate, pushes: bool, robot: Callable[[World], int] | None
) -> Callable[..., str]:
    if robot is None:
        return lambda w, r: explain_step(w, g, r, direction, pushes=pushes)
    return lambda w: explain_step(w, g, robot(w), direction, pushes=pushes)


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
    from a table built once, blocks and robots are bytes at fixed offsets, and a mobile block
    (if the map has any) in the target cell, or behind a pushed block, refuses the call. Same
    behaviour as the plain operator, call for call (``tests/test_reference.py``). Called
    ``body(world, robot)``, or ``body(world)`` for the problem's first robot.

    The bodies are the simulator's innermost calls: a map without mobile blocks pays one empty
    look-up (``watch[cell]``) for them, and a lone robot's move none at all."""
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
    dynamic = bool(len(task.objects(g.mobile)))
    mob = _Mobiles(task, g) if dynamic else None
    # per cell index, the (row, route) of the mobile blocks whose route passes it: empty for every
    # cell of a static map, so that the check below costs one look-up there
    watch: tuple[tuple[tuple[int, tuple[int, ...]], ...], ...] = mob.watch if mob is not None else ((),) * n
    width = mob.width if mob is not None else 0

    def taken(f: bytearray, c: int) -> bool:  # a mobile block stands in cell index c now
        return any(route[f.find(1, row, row + width) - row] == c for row, route in watch[c])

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
        if watch[there] and taken(f, there):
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
        if x < 0 or not f[block0 + x]:  # a mobile block is no block: it cannot be pushed
            return False
        y = step[x]
        if y < 0 or f[block0 + y]:
            return False
        for other in rows:
            if f[other + y]:
                return False
        if watch[y] and taken(f, y):
            return False
        f[block0 + x] = 0
        f[block0 + y] = 1
        f[here] = 0
        f[row + x] = 1
        world.changes += 4
        return True

    if len(rows) == 1 and not dynamic and not pushes:  # one robot, no mobile block: nothing else in the way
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

        return move_alone
    # without a robot parameter, the call body(world) moves the first robot
    return push_block if pushes else move_robot


class _Mobiles:
    """The mobile blocks of one task over its integer-coded state: ``rows[i]`` is block i's row
    of ``(phase m k)`` facts (``width`` bytes, one set), ``routes[i][k]`` its cell index at phase
    ``k``, ``nexts[i][k]`` the phase after ``k``; ``watch[c]`` the (row, route) of the blocks
    whose route passes cell index ``c`` (empty for most cells)."""

    def __init__(self, task: Task, g: GridPredicates) -> None:
        cells, mobiles, ticks = task.objects(g.cell), task.objects(g.mobile), task.objects(g.tick)
        lo = cells.start
        phase = task.layout(g.phase)
        self.width = len(ticks)
        self.rows = tuple(phase.fid(m, ticks.start) for m in mobiles)
        routes: list[tuple[int, ...]] = []
        for m in mobiles:
            route: list[int] = []
            for k in ticks:
                found = task.static_values.get((g.route.index, (m, k)))
                if not found:
                    break
                route.append(found[0] - lo)
            routes.append(tuple(route))
        self.routes = tuple(routes)
        self.nexts = tuple(tuple((k + 1) % len(route) for k in range(len(route))) for route in routes)
        watch: list[list[tuple[int, tuple[int, ...]]]] = [[] for _ in cells]
        for row, cells_of in zip(self.rows, routes):
            for c in sorted(set(cells_of)):
                watch[c].append((row, cells_of))
        self.watch = tuple(tuple(w) for w in watch)
        self.moving = any(len(route) > 1 for route in routes)


def compile_mobiles(task: Task, g: GridPredicates) -> Callable[[FastWorld], None] | None:
    """:func:`advance_mobiles` for one task, over its integer-coded state; ``None`` when the
    map has no mobile block that ever moves (then the process does nothing on this task)."""
    if not len(task.objects(g.mobile)):
        return None
    mob = _Mobiles(task, g)
    if not mob.moving:
        return None
    lo = task.objects(g.cell).start
    robots = tuple(task.layout(g.at).fid(r, lo) for r in task.objects(g.robot))
    block0 = task.layout(g.block).fid(lo)
    width = mob.width
    blocks = tuple(zip(mob.rows, mob.routes, mob.nexts))

    def advance(world: FastWorld) -> None:
        f = world.facts
        phases = [f.find(1, row, row + width) - row for row in mob.rows]
        where = [route[k] for (_, route, _), k in zip(blocks, phases)]
        for i, (row, route, nexts) in enumerate(blocks):
            k = phases[i]
            following = nexts[k]
            if following == k:
                continue
            there = route[following]
            if there != where[i]:
                if f[block0 + there] or there in where:
                    continue
                if any(f[r + there] for r in robots):
                    continue
            f[row + k] = 0
            f[row + following] = 1
            world.changes += 2
            where[i] = there

    return advance


ROBOT_NAMES = ("r", "s")


def grid_problem(grid: Any, domain_name: str) -> Problem:
    """The problem of a grid map (``sinergy.io.maps.GridMap``): one robot per start, R then S; its
    mobile blocks (if any) as objects ``mobile-a`` … with their routes and phase 0."""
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
    mobiles = getattr(grid, "mobiles", ())
    if mobiles:
        longest = max(len(mobile.route) for mobile in mobiles)
        objects += [(MOBILE_PREFIX + mobile.name, "mobile") for mobile in mobiles]
        objects += [(f"k{k}", "tick") for k in range(longest)]
        for mobile in mobiles:
            name = MOBILE_PREFIX + mobile.name
            init += [Fact("route", (name, f"k{k}", cell(*c))) for k, c in enumerate(mobile.route)]
            init.append(Fact("phase", (name, "k0")))
    goal = And(tuple(Atom("at", (ROBOT_NAMES[i], cell(*p))) for i, p in enumerate(grid.goals)))
    return Problem(grid.name, domain_name, tuple(objects), tuple(init), goal, source=grid.source)
