"""Two robots on a grid with blocks (the paper's 2RNP): each robot has its destination.

The operators of :mod:`sinergy.domains.robot` — ``move-north|south|east|west`` and
``push-north|south|east|west`` — with the robot that acts as their parameter: plans read
``(move-north r)``, ``(push-west s)``. Robots are obstacles to each other (a move or a push into
the other robot is refused) and never push each other. Fitness: the sum of both robots'
Manhattan distances to their destinations. Problems are text maps with ``R``/``S`` the starts
and ``G``/``H`` the destinations (R goes to G, S to H). On a map with mobile blocks
(:mod:`sinergy.domains.grid`) there is ``(wait r)`` / ``(wait s)`` as well.

Encodings (``--encoding``):

* ``paper`` (default): the paper's — the GP operators take no argument (terminals joined by
  ``prog2``) and the robot is bound by turn: counting every operator call of the program from
  0 in execution order, applied or refused, even calls are made by robot 1 (``r``) and odd
  calls by robot 2 (``s``). A refused call still uses its turn, so a robot can wait.
* ``argument``: each operator takes the robot as its argument (``t1`` → r, ``t2`` → s), so
  crossover keeps every step with its robot; ``prog2`` joins steps.
"""

from __future__ import annotations

from sinergy.domains.grid import grid_domain, grid_dynamics, grid_operators

# 50 individuals per island (the paper: 200): on 2RNP-5 islands of 50 solved more seeds, sooner,
# than one of 100 (the runs: docs/measurements.md).
domain, grid = grid_domain(
    "two-robots",
    robots=2,
    encodings={
        "paper": {"connectives": ("prog2",), "turns": "robot"},
        "argument": {"connectives": ("prog2",)},
    },
    population=50,
)
grid_operators(domain, grid)
grid_dynamics(domain, grid)  # mobile blocks: (wait r) and their moves, only on maps that have them
