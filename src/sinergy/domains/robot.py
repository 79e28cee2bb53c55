"""The robot navigation problem (the paper's RNP): one robot on a grid with blocks.

Eight operators without arguments: ``move-north|south|east|west`` into a free neighbouring
cell, and ``push-north|south|east|west`` a block in the neighbouring cell into the free cell
right behind it, the robot moving into the block's cell (see :mod:`sinergy.domains.grid`).
Fitness: the Manhattan distance from the robot to its destination. Problems are text maps. On a
map with mobile blocks (:mod:`sinergy.domains.grid`) there is a ninth operator, ``wait``.

With no argument to carry, how programs compose the operators is a choice (``--encoding``):

* ``prog2`` (default): the operators are terminals, ``prog2`` runs its two arguments in order;
* ``chain``: each operator takes one argument it runs first, ``(move-east (move-north t1))``;
* ``binary``: each operator is a terminal and also a function of two arguments run first.
"""

from __future__ import annotations

from sinergy import World
from sinergy.domains.grid import grid_domain, grid_dynamics, grid_operators

# 25 individuals (the paper: 200). The generation of the first solution depends little on the
# population, so small ones find it in the fewest seconds, and 25 still reach the optimal 198 on
# RNP-8 in 1000 generations (the runs: docs/measurements.md).
domain, grid = grid_domain(
    "robot",
    robots=1,
    encodings={
        "prog2": {"connectives": ("prog2",)},
        "chain": {"compose": "chain"},
        "binary": {"compose": "binary"},
    },
    population=25,
)


def _robot(w: World) -> int:
    return w.objects(grid.robot)[0]


grid_operators(domain, grid, robot=_robot)
grid_dynamics(domain, grid, robot=_robot)  # mobile blocks: (wait) and their moves, only on maps that have them
