"""Compilation: a domain and a problem as an integer-coded task (:mod:`.task`) with its state
(:mod:`.world`), PDDL actions run by the reference interpreter (:mod:`.interpret`) and by
generated code (:mod:`.codegen`), parameter types inferred from the problem (:mod:`.types`).

A Python domain's ``compile=`` hooks receive a :class:`Task` and run on its :class:`FastWorld`.
"""

from .task import MAX_STATE_BYTES, GoalSet, Layout, Task, compile_task
from .world import Body, FastWorld

__all__ = ["MAX_STATE_BYTES", "Body", "FastWorld", "GoalSet", "Layout", "Task", "compile_task"]
