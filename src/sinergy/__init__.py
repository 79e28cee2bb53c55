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
    api       the library API: solve(domain, problem, **settings), anytime(...)
    up        the unified-planning engine (the ``sinergy[up]`` extra)

The names below are the public API; ``Settings``, ``solve``, ``anytime``, ``load``,
``compile_task``, the task and the hierarchy's classes are imported when first used, so that a
domain file's ``from sinergy import Domain`` loads the domain language only. ``solve`` is
:func:`sinergy.api.solve` (names or files in, a typed :class:`~sinergy.api.Result` out); the
engine's own, on a compiled encoding, is :func:`sinergy.solving.planner.solve`.
"""

from . import _startup  # noqa: F401, I001  (first: the command's Ctrl-C during the imports below is one line)
from typing import TYPE_CHECKING, Any

from .errors import DomainError, InputError, SinergyWarning
from .model.formulas import And, Atom, Exists, Fact, ForAll, Not, Or
from .model.language import Domain, Object, Operator, Predicate, World, unsatisfied_goals
from .model.problem import Problem

if TYPE_CHECKING:
    from .api import Anytime, Improvement, Result, Stats, anytime, solve
    from .compile.task import Task, compile_task
    from .compile.world import FastWorld
    from .gp.settings import Settings
    from .solving.hierarchy import Goal, Hierarchy, Steps
    from .solving.load import load
    from .solving.planner import Solution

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
    "solve": "api",
    "anytime": "api",
    "Anytime": "api",
    "Improvement": "api",
    "Result": "api",
    "Stats": "api",
}

__all__ = [
    "And",
    "Anytime",
    "Atom",
    "Domain",
    "DomainError",
    "Exists",
    "Fact",
    "FastWorld",
    "ForAll",
    "Goal",
    "Hierarchy",
    "Improvement",
    "InputError",
    "Not",
    "Object",
    "Operator",
    "Or",
    "Predicate",
    "Problem",
    "Result",
    "Settings",
    "SinergyWarning",
    "Solution",
    "Stats",
    "Steps",
    "Task",
    "World",
    "anytime",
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
