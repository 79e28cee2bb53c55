"""Heuristics: how far a state is from the goal, the fitness GP and the local search rank by.

A layer between :mod:`sinergy.compile` (the integer-coded task) and :mod:`sinergy.gp`, which
imports it (never the other way round):

* :mod:`.goals` — the goals' own fitness (unsatisfied goal atoms, a Python domain's fitness
  functions) and the :class:`~.goals.Fitness` protocol;
* :mod:`.ground` — the ground delete relaxation and h_add, h_max, h_FF on it, computed by a
  compiled core (C, :mod:`._relaxed`) or its pure-Python reference;
* :mod:`.evaluator` — fitness by a relaxed-plan heuristic, with the dead-end test;
* :mod:`.registry` — the heuristics by name, and :func:`~.registry.fitness_of`.
"""

from __future__ import annotations

from .evaluator import HeuristicEvaluator
from .goals import WORST, Fitness, GoalEvaluator
from .ground import RelaxedTask
from .registry import FITNESS, REGISTRY, fitness_of, names

__all__ = [
    "FITNESS",
    "REGISTRY",
    "WORST",
    "Fitness",
    "GoalEvaluator",
    "HeuristicEvaluator",
    "RelaxedTask",
    "fitness_of",
    "names",
]
