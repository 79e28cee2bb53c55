"""The robot navigation problem (the paper's RNP): one robot on a grid with blocks.

Eight operators without arguments: ``move-north|south|east|west`` into a free neighbouring
cell, and ``push-north|south|east|west`` a block in the neighbouring cell into the free cell
right behind it, the robot moving into the block's cell (see :mod:`sinergy.domains.grid`).
Fitness: the Manhattan distance from the robot to its destination. Problems are text maps.

With no argument to carry, programs are built with the ``prog2`` connective: the operators
are terminals, ``prog2`` runs its two arguments in order.
"""

from __future__ import annotations

from sinergy import Domain, World
from sinergy.domains.grid import declare_grid, move, push

domain = Domain("robot", connectives=("prog2",), map_problems=True)
grid = declare_grid(domain)


def _robot(w: World) -> int:
    return w.objects(grid.robot)[0]


@domain.operator("move-north")
def move_north(w: World) -> bool:
    return move(w, grid, _robot(w), grid.north)


@domain.operator("move-south")
def move_south(w: World) -> bool:
    return move(w, grid, _robot(w), grid.south)


@domain.operator("move-east")
def move_east(w: World) -> bool:
    return move(w, grid, _robot(w), grid.east)


@domain.operator("move-west")
def move_west(w: World) -> bool:
    return move(w, grid, _robot(w), grid.west)


@domain.operator("push-north")
def push_north(w: World) -> bool:
    return push(w, grid, _robot(w), grid.north)


@domain.operator("push-south")
def push_south(w: World) -> bool:
    return push(w, grid, _robot(w), grid.south)


@domain.operator("push-east")
def push_east(w: World) -> bool:
    return push(w, grid, _robot(w), grid.east)


@domain.operator("push-west")
def push_west(w: World) -> bool:
    return push(w, grid, _robot(w), grid.west)
