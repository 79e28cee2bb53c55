"""BRNP: the briefcase problem on a robot-navigation grid, with two levels of abstraction (the
paper's Section 7).

The world (the lowest level, ``navigation``): the grid of :mod:`sinergy.domains.grid` with its
blocks and one robot ``r`` carrying the briefcase, and objects lying in cells. Operators:

* ``move-north|south|east|west`` and ``push-north|south|east|west``: the RNP moves (a carried
  object travels with the robot; objects lying in cells never stand in the way, and a block may
  be pushed over one);
* ``(put-in o)``: the object ``o`` lies in the robot's cell: it goes into the briefcase;
* ``(take-out o)``: ``o`` is in the briefcase: it is left in the robot's cell.

Goals are ``(obj-at o c)``: object ``o`` lies (out of the briefcase) in cell ``c``. The flat
fitness (for plain GP on this level, ``--flat``) adds, for every object not delivered, 1 for
each put-in/take-out it still needs and the Manhattan distance from where it is (the robot's
cell when carried) to its destination, plus the robot's distance to the nearest object still to
fetch or to deliver.

The level above (``delivery``) is the briefcase problem: places (the cells where objects lie,
their destinations, and the robot's cell), ``(move-to r p)``, ``(put-in o r)``,
``(take-out o r)``; a move costs the Manhattan distance between the places, put-in and take-out
1, so that GP, after a first plan, prefers short tours. Refinement: ``(move-to r c3-4)``
becomes the goal ``(at r c3-4)``, solved by GP with the eight navigation operators from the
state the earlier steps left; ``(put-in o r)`` and ``(take-out o r)`` are the same steps below.

Problems are ``.brnp`` files (:mod:`sinergy.io.brnp`): a text map (``.`` free, ``#`` block, ``R`` the robot), then one
line per object, ``NAME at X Y to X Y`` (its cell and its destination; ``x`` the column from
the west edge, ``y`` the row from the south edge, as in :mod:`sinergy.io.maps`); ``;`` starts a
comment line::

    ; a 4x3 corridor
    ....
    .##.
    R...
    o1 at 3 0 to 0 2
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from ..compile.task import Task
from ..compile.world import FastWorld
from ..errors import InputError
from ..io.brnp import BriefcaseMap, format_brnp, parse_brnp, read_brnp
from ..model.formulas import And, Atom, Fact
from ..model.language import Domain, Object, World
from ..model.problem import Problem
from ..solving.hierarchy import Goal, Hierarchy, Steps
from .grid import grid_domain, grid_operators, grid_problem

__all__ = ["BriefcaseMap", "domain", "delivery", "format_brnp", "hierarchy", "parse_brnp", "read_brnp"]

Cell = tuple[int, int]

# -- the world: the lowest level ---------------------------------------------------------
domain, grid = grid_domain("brnp", robots=1, encodings={"prog2": {"connectives": ("prog2",)}}, population=200)


@domain.concept("obj")
class Item(Object):
    """An object to carry."""


def _xy(w: World, cell: int) -> tuple[int, int]:
    first = w.objects(grid.coord)[0]
    x, y = w.value(grid.x_of, cell), w.value(grid.y_of, cell)
    assert x is not None and y is not None
    return x - first, y - first


def _distance(w: World, a: int, b: int) -> int:
    (ax, ay), (bx, by) = _xy(w, a), _xy(w, b)
    return abs(ax - bx) + abs(ay - by)


def flat_fitness(w: World, goals: Sequence[tuple[int, ...]]) -> float:
    """How far the world is from delivering every object (see the module docstring)."""
    robot = w.value(grid.at, w.objects(grid.robot)[0])
    if robot is None:
        return float(sum(3 for _ in goals))
    total = 0
    nearest: int | None = None
    for o, dest in goals:
        if w.is_fact(carried, o):
            where, need, target = robot, 1, dest
        else:
            here = w.value(obj_at, o)
            if here == dest:
                continue
            assert here is not None
            where, need, target = here, 2, here
        total += need + _distance(w, where, dest)
        d = _distance(w, robot, target)
        nearest = d if nearest is None else min(nearest, d)
    return float(total + (nearest or 0))


obj_at = domain.predicate("obj-at", Item, grid.cell, fitness=flat_fitness)
carried = domain.predicate("carried", Item)


def _robot(w: World) -> int:
    return w.objects(grid.robot)[0]


grid_operators(domain, grid, robot=_robot)
NAVIGATION = tuple(f"{act}-{d}" for act in ("move", "push") for d in ("north", "south", "east", "west"))


class _Carrying:
    """The BRNP task's fact layout for the compiled put-in and take-out: the robot's row of
    ``at`` facts, each object's row of ``obj-at`` facts and its ``carried`` fact."""

    def __init__(self, task: Task) -> None:
        cells, items = task.objects(grid.cell), task.objects(Item)
        self.n = len(cells)
        self.row = task.layout(grid.at).fid(task.objects(grid.robot)[0], cells.start)
        lay = task.layout(obj_at)
        self.rows = [lay.fid(o, cells.start) for o in items]
        self.held = task.layout(carried).fid(items.start)
        self.first = items.start


def _compile_put_in(task: Task) -> object:
    c = _Carrying(task)
    n, row, rows, held, first = c.n, c.row, c.rows, c.held, c.first

    def put_in_fast(world: FastWorld, o: int) -> bool:
        f = world.facts
        here = f.find(1, row, row + n)
        if here < 0:
            return False
        fid = rows[o - first] + here - row
        if not f[fid]:
            return False
        f[fid] = 0
        f[held + o - first] = 1
        world.changes += 2
        return True

    return put_in_fast


def _compile_take_out(task: Task) -> object:
    c = _Carrying(task)
    n, row, rows, held, first = c.n, c.row, c.rows, c.held, c.first

    def take_out_fast(world: FastWorld, o: int) -> bool:
        f = world.facts
        if not f[held + o - first]:
            return False
        here = f.find(1, row, row + n)
        if here < 0:
            return False
        f[held + o - first] = 0
        f[rows[o - first] + here - row] = 1
        world.changes += 2
        return True

    return take_out_fast


@domain.operator("put-in", compile=_compile_put_in)  # type: ignore[arg-type]
def put_in(w: World, o: Item) -> bool:
    here = w.value(grid.at, _robot(w))
    if here is None or not w.is_fact(obj_at, o, here):
        return False
    w.delete_fact(obj_at, o, here)
    w.add_fact(carried, o)
    return True


@domain.operator("take-out", compile=_compile_take_out)  # type: ignore[arg-type]
def take_out(w: World, o: Item) -> bool:
    here = w.value(grid.at, _robot(w))
    if here is None or not w.is_fact(carried, o):
        return False
    w.delete_fact(carried, o)
    w.add_fact(obj_at, o, here)
    return True


# -- the level above: delivery --------------------------------------------------------------
delivery = Domain("brnp-delivery", functions={"distance": ("place", "place")}, costs=True)


@delivery.concept("robot")
class Agent(Object):
    """The robot with the briefcase."""


@delivery.concept("place")
class Place(Object):
    """A cell where an object lies or must go, or where the robot is."""


@delivery.concept("obj")
class Thing(Object):
    """An object to carry."""


def _steps_left(w: World, goals: Sequence[tuple[int, ...]]) -> float:
    """Delivery fitness: for each goal (obj-at o p) not reached, 1 if o is in the briefcase
    (a take-out to go), 2 if it lies elsewhere (a put-in and a take-out)."""
    total = 0
    for o, p in goals:
        if not w.is_fact(lies_at, o, p):
            total += 1 if w.values(inside, o) else 2
    return float(total)


robot_at = delivery.predicate("robot-at", Agent, Place)
lies_at = delivery.predicate("obj-at", Thing, Place, fitness=_steps_left)
inside = delivery.predicate("carried", Thing, Agent)


class _Delivery:
    """The delivery task's fact layout, for the compiled operators below."""

    def __init__(self, task: Task) -> None:
        places, self.robots, self.items = task.objects(Place), task.objects(Agent), task.objects(Thing)
        self.plo, self.n = places.start, len(places)
        at, lies, held = task.layout(robot_at), task.layout(lies_at), task.layout(inside)
        self.robot_rows = [at.fid(r, self.plo) for r in self.robots]
        self.item_rows = [lies.fid(o, self.plo) for o in self.items]
        self.held = {(o, r): held.fid(o, r) for o in self.items for r in self.robots}
        table = task.numbers.get("distance", {})
        self.distance = [[table.get((a, b), 0.0) for b in places] for a in places]


def _compile_move_to(task: Task) -> object:
    d = _Delivery(task)
    rows, first, n, plo, distance = d.robot_rows, d.robots.start, d.n, d.plo, d.distance

    def move_to_fast(world: FastWorld, r: int, p: int) -> bool:
        f = world.facts
        row = rows[r - first]
        here = f.find(1, row, row + n)
        there = p - plo
        if here < 0 or here - row == there:
            return False
        f[here] = 0
        f[row + there] = 1
        world.changes += 2
        world.cost += distance[here - row][there]
        return True

    return move_to_fast


def _compile_put_in_briefcase(task: Task) -> object:
    d = _Delivery(task)
    rows, items, first, n, held = d.robot_rows, d.item_rows, d.robots.start, d.n, d.held
    ofirst = d.items.start

    def put_in_briefcase_fast(world: FastWorld, o: int, r: int) -> bool:
        f = world.facts
        row = rows[r - first]
        here = f.find(1, row, row + n)
        if here < 0:
            return False
        fid = items[o - ofirst] + here - row
        if not f[fid]:
            return False
        f[fid] = 0
        f[held[o, r]] = 1
        world.changes += 2
        world.cost += 1.0
        return True

    return put_in_briefcase_fast


def _compile_take_out_of_briefcase(task: Task) -> object:
    d = _Delivery(task)
    rows, items, first, n, held = d.robot_rows, d.item_rows, d.robots.start, d.n, d.held
    ofirst = d.items.start

    def take_out_of_briefcase_fast(world: FastWorld, o: int, r: int) -> bool:
        f = world.facts
        fid = held[o, r]
        if not f[fid]:
            return False
        row = rows[r - first]
        here = f.find(1, row, row + n)
        if here < 0:
            return False
        f[fid] = 0
        f[items[o - ofirst] + here - row] = 1
        world.changes += 2
        world.cost += 1.0
        return True

    return take_out_of_briefcase_fast


@delivery.operator("move-to", compile=_compile_move_to)  # type: ignore[arg-type]
def move_to(w: World, r: Agent, p: Place) -> bool:
    here = w.value(robot_at, r)
    if here is None or here == p:
        return False
    w.delete_fact(robot_at, r, here)
    w.add_fact(robot_at, r, p)
    w.add_cost(w.number("distance", here, p) or 0.0)
    return True


@delivery.operator("put-in", compile=_compile_put_in_briefcase)  # type: ignore[arg-type]
def put_in_briefcase(w: World, o: Thing, r: Agent) -> bool:
    here = w.value(robot_at, r)
    if here is None or not w.is_fact(lies_at, o, here):
        return False
    w.delete_fact(lies_at, o, here)
    w.add_fact(inside, o, r)
    w.add_cost(1.0)
    return True


@delivery.operator("take-out", compile=_compile_take_out_of_briefcase)  # type: ignore[arg-type]
def take_out_of_briefcase(w: World, o: Thing, r: Agent) -> bool:
    here = w.value(robot_at, r)
    if here is None or not w.is_fact(inside, o, r):
        return False
    w.delete_fact(inside, o, r)
    w.add_fact(lies_at, o, here)
    w.add_cost(1.0)
    return True


def delivery_problem(w: World, problem: Problem) -> Problem:
    """The delivery problem of a BRNP world in its current state: the places are the robot's
    cell, the cells where objects lie and the destinations of the goals."""
    robots = list(w.objects(grid.robot))
    where = {r: w.value(grid.at, r) for r in robots}
    destinations: list[tuple[str, str]] = []
    for atom in _atoms(problem.goal):
        if atom.predicate != "obj-at":
            raise InputError(f"BRNP goals are (obj-at OBJECT CELL), not ({' '.join((atom.predicate, *atom.args))})")
        destinations.append((atom.args[0], atom.args[1]))
    init: list[Fact] = []
    places: set[int] = {c for c in where.values() if c is not None}
    for r, c in where.items():
        if c is not None:
            init.append(Fact("robot-at", (w.name(r), w.name(c))))
    for o in w.objects(Item):
        if w.is_fact(carried, o):
            init.append(Fact("carried", (w.name(o), w.name(robots[0]))))
            continue
        c = w.value(obj_at, o)
        if c is not None:
            places.add(c)
            init.append(Fact("obj-at", (w.name(o), w.name(c))))
    places |= {w.object_named(d) for _, d in destinations}
    ordered = sorted(places)
    numbers = tuple(
        ("distance", (w.name(a), w.name(b)), float(_distance(w, a, b))) for a in ordered for b in ordered if a != b
    )
    objects = (
        tuple((w.name(r), "robot") for r in robots)
        + tuple((w.name(c), "place") for c in ordered)
        + tuple((w.name(o), "obj") for o in w.objects(Item))
    )
    goal = And(tuple(Atom("obj-at", (o, d)) for o, d in destinations))
    return Problem(f"{problem.name}-delivery", delivery.name, objects, tuple(init), goal, numbers=numbers)


def _atoms(formula: object) -> list[Atom]:
    if isinstance(formula, Atom):
        return [formula]
    if isinstance(formula, And):
        return [a for part in formula.parts for a in _atoms(part)]
    raise InputError("BRNP goals are a conjunction of (obj-at OBJECT CELL) atoms")


# GP settings of each level. Delivery (a briefcase problem of up to 2n+1 places for n objects):
# 200 individuals (first plans sooner than with 100), 100 generations of shortening the tour
# after the first plan; navigation: the robot domain's 25 individuals and tournaments of 7, and
# 100 generations of shortening (plans less than half as long as with 30; the runs:
# docs/measurements.md).
hierarchy = Hierarchy(
    domain,
    "navigation",
    operators=NAVIGATION,
    settings={"population": 25, "tournament_size": 7, "generations": 1000, "after_first": 100},
)
top = hierarchy.level(
    "delivery",
    delivery,
    abstract=delivery_problem,
    settings={"population": 200, "generations": 1000, "after_first": 100},
)


MOVES = NAVIGATION[:4]


@top.refine("move-to")
def _refine_move_to(w: World, problem: Problem, robot: str, place: str) -> Goal:
    """``(at robot place)``, keeping blocks off the cells where objects lie and are to go (a
    block pushed there, in a corner, would never come off again); moves alone first, which
    cannot wall anything in, then moves and pushes."""
    keep = {w.name(c) for o in w.objects(Item) for c in w.values(obj_at, o)}
    keep |= {atom.args[1] for atom in _atoms(problem.goal)}
    keep.discard(place)
    avoid = [("not", "block", c) for c in sorted(keep)]
    return Goal(("at", robot, place), *avoid, prefer=MOVES)


@top.refine("put-in")
def _refine_put_in(w: World, problem: Problem, obj: str, robot: str) -> Steps:
    return Steps(("put-in", obj))


@top.refine("take-out")
def _refine_take_out(w: World, problem: Problem, obj: str, robot: str) -> Steps:
    return Steps(("take-out", obj))


# -- problem files (read by sinergy.io.brnp) ---------------------------------------------------
def brnp_problem(m: BriefcaseMap) -> Problem:
    """The lowest-level problem of a BRNP instance."""
    base = grid_problem(m.grid, domain.name)

    def cell(c: Cell) -> str:
        return f"c{c[0]}-{c[1]}"

    objects = base.objects + tuple((o, "obj") for o, _, _ in m.objects)
    init = base.init + tuple(Fact("obj-at", (o, cell(c))) for o, c, _ in m.objects)
    goal = And(tuple(Atom("obj-at", (o, cell(d))) for o, _, d in m.objects))
    return Problem(m.grid.name, domain.name, objects, init, goal, source=m.grid.source)


def _read_problem(path: Path, _: Domain) -> Problem:
    return brnp_problem(read_brnp(path))


domain.readers[".brnp"] = _read_problem
