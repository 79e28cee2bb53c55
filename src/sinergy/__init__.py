"""sinergy: a linear planner based on genetic programming (Muslea, SINERGY).

The pipeline, one module a stage::

    language (Python domains) ─┐
    pddl (problem files)      ─┴─> task (integer-coded) ─> encoding (functions, terminals,
    convert_to) ─> simulator (post-order runs, fitness) ─> evolution (GP) ─> plan (IPC text),
    validate (reference re-simulation)
"""

from .errors import DomainError, InputError
from .language import Domain, Object, Operator, Predicate, World, unsatisfied_goals

__version__ = "0.1.0"

__all__ = [
    "Domain",
    "DomainError",
    "InputError",
    "Object",
    "Operator",
    "Predicate",
    "World",
    "unsatisfied_goals",
    "__version__",
]
