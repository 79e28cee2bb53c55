"""Relaxed-plan fitness: moved to :mod:`sinergy.heuristics` (this module re-exports its names for
the modules and domains that import them from here)."""

from __future__ import annotations

from ..heuristics.evaluator import HeuristicEvaluator
from ..heuristics.ground import MAX_UNITS, RelaxedTask
from ..heuristics.registry import fitness_of

__all__ = ["MAX_UNITS", "HeuristicEvaluator", "RelaxedTask", "fitness_of"]
