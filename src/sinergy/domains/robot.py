"""The robot navigation problem (the paper's RNP): one robot on a grid with blocks.

Eight operators without arguments: ``move-north|south|east|west`` into a free neighbouring
cell, and ``push-north|south|east|west`` a block in the neighbouring cell into the free cell
right behind it, the robot moving into the block's cell (see :mod:`sinergy.domains.grid`).
Fitness: the Manhattan distance from the robot to its destination. Problems are text maps.

With no argument to carry, programs are built with the ``prog2`` connective: the operators
are terminals, ``prog2`` runs its two arguments in order.
"""

from __future__ import annotations

from collections.abc import Callable

from sinergy import Domain, Predicate, World
from sinergy.domains.grid import GridPredicates, declare_grid, move, push

domain = Domain("robot", connectives=("prog2",), map_problems=True)
grid = declare_grid(domain)


def _robot(w: World) -> int:
    return w.objects(grid.robot)[0]


def _operator(
    act: Callable[[World, GridPredicates, int, Predicate], bool], direction: Predicate
) -> Callable[[World], bool]:
    def body(w: World) -> bool:
        return act(w, grid, _robot(w), direction)

    return body


for _act in (move, push):
    for _direction in (grid.north, grid.south, grid.east, grid.west):
        domain.add_operator(f"{_act.__name__}-{_direction.name}", (), _operator(_act, _direction), source=__file__)
