"""Fitness: how far the final state of a program is from the goal (0: every goal holds).

Moved to :mod:`sinergy.heuristics.goals` (the goals' own fitness) and
:mod:`sinergy.heuristics.registry` (the names ``--fitness`` offers); re-exported here, where GP
and the domains' hooks import them from.
"""

from __future__ import annotations

from ..heuristics.goals import WORST, Fitness, GoalEvaluator, goal_counter
from ..heuristics.registry import FITNESS

__all__ = ["FITNESS", "WORST", "Fitness", "GoalEvaluator", "goal_counter"]
