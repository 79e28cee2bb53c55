"""Fitness: how far the final state of a program is from the goal (0: every goal holds).

The default (:class:`GoalEvaluator`) is the paper's: per goal predicate, its fitness function
times its weight — by default the number of its goal atoms that do not hold, counted at C speed
over the state's bytes. PDDL problems may use the relaxed-plan estimates h_add, h_FF and h_max
instead (:mod:`sinergy.heuristics.ground`; :func:`~sinergy.heuristics.registry.fitness_of` builds
the one ``--fitness`` names). It lives below :mod:`sinergy.gp` (which re-exports it from
:mod:`sinergy.gp.fitness`) so that the heuristics can fall back to it.
"""

from __future__ import annotations

import operator as _operator
from collections.abc import Callable, Sequence
from typing import Any, Protocol

from ..compile.task import GoalSet
from ..compile.world import FastWorld
from ..errors import DomainError
from ..model.language import WORST, DomainCodeError, fatal

__all__ = ["WORST", "Fitness", "GoalEvaluator", "goal_counter"]


class Fitness(Protocol):
    """Fitness and goal test of a world: ``(fitness, every goal holds)``."""

    def evaluate(self, world: FastWorld) -> tuple[float, bool]: ...


def goal_counter(fids: Sequence[int]) -> Callable[[bytes | bytearray], int]:
    """A function counting how many of ``fids`` are not set in a state (C-speed)."""
    if not fids:
        return lambda facts: 0
    if len(fids) == 1:
        f0 = fids[0]
        return lambda facts: 1 - facts[f0]
    getter: Any = _operator.itemgetter(*fids)
    n = len(fids)
    return lambda facts: n - sum(getter(facts))


def _counted(weight: float, fids: Sequence[int]) -> Callable[[FastWorld], tuple[float, bool]]:
    """:meth:`GoalEvaluator.evaluate` of a goal that is ``fids`` (two or more) of one predicate."""
    getter: Any = _operator.itemgetter(*fids)
    n = len(fids)

    def evaluate(world: FastWorld) -> tuple[float, bool]:
        missing = n - sum(getter(world.facts))
        return (0.0 + weight * missing, False) if missing else (0.0, True)

    return evaluate


def _fitness_error(function: Callable[..., Any], error: BaseException) -> DomainError:
    """A fitness function that raised, as an error naming it and where it is defined (and the
    line of the domain file that raised, when the traceback passes through that file)."""
    code = getattr(function, "__code__", None)
    name = getattr(function, "__qualname__", repr(function))
    file = code.co_filename if code is not None else None
    line = code.co_firstlineno if code is not None else None
    import traceback  # (here: an error's path; 2-5 ms of every start otherwise)

    for frame in traceback.extract_tb(error.__traceback__):
        if frame.filename == file:
            line = frame.lineno
    return DomainCodeError(f"fitness function {name} raised {type(error).__name__}: {error}", file=file, line=line)


class GoalEvaluator:
    """Fitness and goal test of a compiled goal on a world."""

    def __init__(self, goal: GoalSet) -> None:
        self._default: list[tuple[float, Callable[[bytearray], int]]] = []
        self._custom: list[tuple[float, Callable[..., float], list[tuple[int, ...]], Callable[[bytearray], int]]] = []
        for p, args, fids in goal.groups:
            counter = goal_counter(fids)
            if p.fitness is None:
                self._default.append((p.weight, counter))
            else:
                self._custom.append((p.weight, p.fitness, args, counter))
        self._negative = [(p.weight, fid) for p, fid in goal.negative]
        self._choices = [[GoalEvaluator(alt) for alt in choice] for choice in goal.choices]
        self._false = goal.constant_false
        self.simple = not (self._custom or self._negative or self._choices or self._false)
        # one predicate's goals counted, and nothing else: the count in one call (the local
        # search evaluates some 40,000 states a second, with 100 goals each)
        self.evaluate: Callable[[FastWorld], tuple[float, bool]] = self._evaluate
        if self.simple and len(goal.groups) == 1 and len(goal.groups[0][2]) > 1:
            self.evaluate = _counted(self._default[0][0], goal.groups[0][2])

    def _evaluate(self, world: FastWorld) -> tuple[float, bool]:
        facts = world.facts
        fitness = 0.0
        solved = self._false == 0
        fitness += self._false
        for weight, counter in self._default:
            missing = counter(facts)
            if missing:
                solved = False
                fitness += weight * missing
        for weight, function, args, counter in self._custom:
            if counter(facts):
                solved = False
            try:
                fitness += weight * function(world, args)
            except BaseException as error:  # the domain's own code: named, as bad input
                if not isinstance(error, Exception) and not fatal(error):
                    raise  # an interrupt (a signal, the time limit's timer)
                raise _fitness_error(function, error) from None
        for weight, fid in self._negative:
            if facts[fid]:
                solved = False
                fitness += weight
        for choice in self._choices:
            best = WORST
            any_solved = False
            for alt in choice:
                f, s = alt.evaluate(world)
                any_solved = any_solved or s
                best = min(best, f)
            if not any_solved:
                solved = False
            fitness += best if choice else 1.0
        return fitness, solved
