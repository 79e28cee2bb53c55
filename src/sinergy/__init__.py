"""sinergy: a linear planner based on genetic programming (Muslea, SINERGY).

The sub-packages, in the order data flows through them::

    model     the domain language, formulas, problems, plans
    io        PDDL, text maps, BRNP files, domains by name or file, built-in instances
    compile   the integer-coded task and state, the schema interpreter, code generation
    gp        encoding, simulator (the hot loop), fitness, programs, selection, the run
    parallel  islands with migration, in processes or Ray actors
    check     plan validation, the reference simulator, grid A*
    solving   load (the composition root), solve, hierarchical solving
    domains   the built-in example domains
    app       the command line, its outputs, the experiments, drawing

The names below are the public API; ``Settings``, ``solve``, ``load``, ``compile_task``, the task
and the hierarchy's classes are imported when first used, so that a domain file's ``from
sinergy import Domain`` loads the domain language only.
"""

from typing import TYPE_CHECKING, Any

from .errors import DomainError, InputError, SinergyWarning
from .model.formulas import And, Atom, Exists, Fact, ForAll, Not, Or
from .model.language import Domain, Object, Operator, Predicate, World, unsatisfied_goals
from .model.problem import Problem

if TYPE_CHECKING:
    from .compile.task import Task, compile_task
    from .compile.world import FastWorld
    from .gp.settings import Settings
    from .solving.hierarchy import Goal, Hierarchy, Steps
    from .solving.load import load
    from .solving.planner import Solution, solve

__version__ = "0.1.0"

_LAZY = {
    "Task": "compile.task",
    "compile_task": "compile.task",
    "FastWorld": "compile.world",
    "Settings": "gp.settings",
    "Goal": "solving.hierarchy",
    "Hierarchy": "solving.hierarchy",
    "Steps": "solving.hierarchy",
    "load": "solving.load",
    "Solution": "solving.planner",
    "solve": "solving.planner",
}

__all__ = [
    "And",
    "Atom",
    "Domain",
    "DomainError",
    "Exists",
    "Fact",
    "FastWorld",
    "ForAll",
    "Goal",
    "Hierarchy",
    "InputError",
    "Not",
    "Object",
    "Operator",
    "Or",
    "Predicate",
    "Problem",
    "Settings",
    "SinergyWarning",
    "Solution",
    "Steps",
    "Task",
    "World",
    "compile_task",
    "load",
    "solve",
    "unsatisfied_goals",
    "__version__",
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'sinergy' has no attribute {name!r}")
