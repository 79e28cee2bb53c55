"""Moved: :mod:`sinergy.compile` (``Task``, ``FastWorld``, ``compile_task``). This module re-exports
them for one release, for domains whose ``compile=`` hooks import ``sinergy.task``."""

import warnings

from .compile.task import MAX_STATE_BYTES, GoalSet, Layout, Task, compile_task, with_processes
from .compile.world import FastWorld
from .gp.fitness import goal_counter
from .model.formulas import nnf

__all__ = [
    "MAX_STATE_BYTES",
    "FastWorld",
    "GoalSet",
    "Layout",
    "Task",
    "compile_task",
    "goal_counter",
    "nnf",
    "with_processes",
]

warnings.warn(
    "sinergy.task moved to sinergy.compile; this alias goes in the next release", DeprecationWarning, stacklevel=2
)
