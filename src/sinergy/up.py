"""sinergy as a unified-planning engine (the ``sinergy[up]`` extra: ``unified-planning>=1.3``).

>>> import sinergy.up
>>> sinergy.up.register()                     # adds "sinergy" to UP's engine factory
>>> from unified_planning.shortcuts import OneshotPlanner
>>> from unified_planning.io import PDDLReader
>>> # problem = PDDLReader().parse_problem("domain.pddl", "problem.pddl")  # or built in Python
>>> # with OneshotPlanner(name="sinergy", params={"seed": 1}) as planner:
>>> #     print(planner.solve(problem).plan)

Registration: :func:`register` calls ``get_environment().factory.add_engine("sinergy",
"sinergy.up", "SinergyEngine")``; the same can be written in an ``up.ini`` (UP 1.3 reads it from
the working directory or its parents, or ``~/up.ini``)::

    [engine sinergy]
    module_name: sinergy.up
    class_name: SinergyEngine

(UP 1.3 has no entry-point discovery of engines.)

The engine is one-shot (``OneshotPlanner(name="sinergy")``) and anytime
(``AnytimePlanner(name="sinergy")``: each INTERMEDIATE result strictly better than the one
before, under the problem's quality metric — action costs, else plan length). It gives no
optimality guarantee. ``params``: ``seed``, ``population``, ``workers``, ``time_limit`` and any
other field of :class:`~sinergy.Settings` (``generations``, ``stop_at_first``, …), plus
``encoding`` and ``binding``; an unknown one raises UP's ``UPUsageError``.

How a UP problem reaches sinergy: converted directly, UP's objects into sinergy's
:class:`~sinergy.Domain` and :class:`~sinergy.Problem` (:mod:`sinergy.io.from_up`, through the PDDL
reader's own domain builder; no PDDL text is written or read), and the plan's steps mapped back
to action instances of the original problem, whatever its names (names PDDL would refuse
included). Every problem :meth:`SinergyEngine.supported_kind` accepts converts so: there is no
fallback through UP's ``PDDLWriter``. Measured on a briefcase problem built with UP's API
(``benchmarks/up_conversion.py``): converting directly is several times faster than reading the
same problem from PDDL files, and the former route through UP's writer grew quadratically (the
figures: ``benchmarks/results/up_conversion.md``).
"""

from __future__ import annotations

import io
import warnings
from collections.abc import Callable, Iterator
from fractions import Fraction
from typing import IO, Any

import unified_planning as up
import unified_planning.engines as engines
import unified_planning.engines.mixins as mixins
from unified_planning.engines import Credits, PlanGenerationResult, PlanGenerationResultStatus
from unified_planning.engines.mixins.anytime_planner import AnytimeGuarantee
from unified_planning.exceptions import UPUsageError
from unified_planning.model import ProblemKind

from . import __version__
from .api import Improvement, anytime
from .api import Result as SinergyResult
from .api import solve as sinergy_solve
from .errors import InputError, SinergyWarning
from .gp.settings import Settings
from .heuristics.registry import names as fitness_names
from .io.from_up import Converted, convert
from .model.language import Domain
from .model.problem import Problem

__all__ = ["NAME", "Converted", "SinergyEngine", "register", "to_sinergy"]

NAME = "sinergy"

_PARAMS = frozenset(f for f in Settings.__dataclass_fields__) | {"workers", "encoding", "binding"}

_CREDITS = Credits(
    name="sinergy",
    author="the sinergy developers",
    contact="https://github.com/ (see the package's metadata)",
    website="https://pypi.org/project/sinergy/",
    license="MIT",
    short_description="A linear planner based on genetic programming (Muslea's SINERGY), anytime.",
    long_description=(
        "sinergy evolves programs whose execution is a plan (Muslea, SINERGY: A Linear Planner Based on Genetic"
        " Programming), lifted over STRIPS and ADL PDDL domains, with local search and goal-by-goal growth;"
        " it keeps improving the plan as long as the budget lasts, and checks every plan from the initial state."
    ),
)


def _kind() -> ProblemKind:
    kind = ProblemKind(version=2)
    kind.set_problem_class("ACTION_BASED")
    kind.set_typing("FLAT_TYPING")
    kind.set_typing("HIERARCHICAL_TYPING")
    for condition in (
        "NEGATIVE_CONDITIONS",
        "DISJUNCTIVE_CONDITIONS",
        "EQUALITIES",
        "EXISTENTIAL_CONDITIONS",
        "UNIVERSAL_CONDITIONS",
    ):
        kind.set_conditions_kind(condition)
    kind.set_effects_kind("CONDITIONAL_EFFECTS")
    kind.set_effects_kind("FORALL_EFFECTS")
    kind.set_quality_metrics("ACTIONS_COST")
    kind.set_quality_metrics("PLAN_LENGTH")
    kind.set_actions_cost_kind("INT_NUMBERS_IN_ACTIONS_COST")
    return kind


_SUPPORTED = _kind()


def to_sinergy(problem: up.model.Problem) -> tuple[Domain, Problem]:
    """The domain and problem sinergy reads a UP problem as (:func:`sinergy.io.from_up.convert`)."""
    converted = convert(problem)
    return converted.domain, converted.problem


class SinergyEngine(engines.Engine, mixins.OneshotPlannerMixin, mixins.AnytimePlannerMixin):
    """sinergy, the genetic-programming planner, as a UP one-shot and anytime planner."""

    def __init__(self, **params: Any) -> None:
        engines.Engine.__init__(self)
        mixins.OneshotPlannerMixin.__init__(self)
        mixins.AnytimePlannerMixin.__init__(self)
        unknown = sorted(set(params) - _PARAMS)
        if unknown:
            raise UPUsageError(
                f"sinergy: unknown parameter(s) {', '.join(unknown)} (known: {', '.join(sorted(_PARAMS))})"
            )
        if "fitness" in params and params["fitness"] not in fitness_names():
            raise UPUsageError(f"sinergy: unknown fitness {params['fitness']!r} (known: {', '.join(fitness_names())})")
        self.params = dict(params)

    @property
    def name(self) -> str:
        return NAME

    @staticmethod
    def get_credits(**kwargs: Any) -> Credits:
        return _CREDITS

    @staticmethod
    def supported_kind() -> ProblemKind:
        return _SUPPORTED

    @staticmethod
    def supports(problem_kind: ProblemKind) -> bool:
        return problem_kind <= _SUPPORTED

    @staticmethod
    def satisfies(optimality_guarantee: engines.OptimalityGuarantee) -> bool:
        return False

    @staticmethod
    def ensures(anytime_guarantee: AnytimeGuarantee) -> bool:
        return anytime_guarantee == AnytimeGuarantee.INCREASING_QUALITY

    # -- running --------------------------------------------------------------------
    def _settings(self, timeout: float | None) -> dict[str, Any]:
        params = dict(self.params)
        if timeout is not None:
            limit = params.get("time_limit")
            params["time_limit"] = timeout if limit is None else min(limit, timeout)
        return params

    def _convert(self, problem: up.model.AbstractProblem) -> Converted:
        assert isinstance(problem, up.model.Problem)
        try:
            return convert(problem)
        except InputError as error:
            raise UPUsageError(f"sinergy cannot read this problem: {error}") from None

    def _solve(
        self,
        problem: up.model.AbstractProblem,
        heuristic: Callable[[up.model.State], float | None] | None = None,
        timeout: float | None = None,
        output_stream: IO[str] | None = None,
    ) -> PlanGenerationResult:
        if heuristic is not None:
            warnings.warn("sinergy does not use a custom heuristic; it is ignored", SinergyWarning, stacklevel=2)
        if not self.supports(problem.kind):  # UP only warns unless error_on_failed_checks is set
            return PlanGenerationResult(PlanGenerationResultStatus.UNSUPPORTED_PROBLEM, None, self.name)
        converted = self._convert(problem)
        out = _Lines(output_stream)
        out.line(f"sinergy {__version__}: {problem.name} read in {converted.seconds:.3f} s")
        try:
            result = sinergy_solve(
                converted.domain, converted.problem, callback=out.improvement, **self._settings(timeout)
            )
        except InputError as error:
            raise UPUsageError(f"sinergy: {error}") from None
        out.summary(result)
        return self._final(converted, result)

    def _final(self, converted: Converted, result: SinergyResult) -> PlanGenerationResult:
        metrics = {
            "engine_internal_time": str(result.stats.seconds),
            "generations": str(result.stats.generations),
            "evaluations": str(result.stats.evaluations),
            "conversion_time": str(converted.seconds),
            "stopped": result.stats.stopped,
        }
        if result.solved:
            status = PlanGenerationResultStatus.SOLVED_SATISFICING
            return PlanGenerationResult(status, converted.plan(result.plan), self.name, metrics=metrics)
        if result.stats.stopped == "time-limit":
            status = PlanGenerationResultStatus.TIMEOUT
        else:
            status = PlanGenerationResultStatus.UNSOLVABLE_INCOMPLETELY
        return PlanGenerationResult(status, None, self.name, metrics=metrics)

    def _get_solutions(
        self,
        problem: up.model.AbstractProblem,
        timeout: float | None = None,
        output_stream: IO[str] | None = None,
    ) -> Iterator[PlanGenerationResult]:
        if not self.supports(problem.kind):
            yield PlanGenerationResult(PlanGenerationResultStatus.UNSUPPORTED_PROBLEM, None, self.name)
            return
        converted = self._convert(problem)
        out = _Lines(output_stream)
        out.line(f"sinergy {__version__}: {problem.name} read in {converted.seconds:.3f} s")
        assert isinstance(problem, up.model.Problem)
        by_cost = any(isinstance(m, up.model.metrics.MinimizeActionCosts) for m in problem.quality_metrics)
        settings = self._settings(timeout)
        try:
            run = anytime(converted.domain, converted.problem, **settings)
        except InputError as error:
            raise UPUsageError(f"sinergy: {error}") from None
        last: Fraction | float | None = None
        try:
            for found in run:
                quality = found.cost if by_cost else found.length
                if last is not None and quality >= last:
                    continue  # as cheap under this metric: not strictly better
                last = quality
                out.improvement(found)
                metrics = {"generation": str(found.generation), "seconds": str(found.seconds)}
                plan = converted.plan(found.plan)
                yield PlanGenerationResult(PlanGenerationResultStatus.INTERMEDIATE, plan, self.name, metrics=metrics)
        finally:
            run.close()
        if run.result is not None:
            out.summary(run.result)
            if not run.result.solved:
                yield self._final(converted, run.result)


class _Lines:
    """The progress lines written to UP's ``output_stream`` (what the command line says)."""

    def __init__(self, stream: IO[str] | None) -> None:
        self.stream = stream

    def line(self, text: str) -> None:
        if self.stream is not None:
            self.stream.write(text + "\n")
            if hasattr(self.stream, "flush") and not isinstance(self.stream, io.StringIO):
                self.stream.flush()

    def improvement(self, found: Improvement) -> None:
        self.line(
            f"better plan: generation {found.generation}, length {found.length}, cost {found.cost:g},"
            f" {found.evaluations:,} evaluations, {found.seconds:.2f} s"
        )

    def summary(self, result: SinergyResult) -> None:
        s = result.stats
        state = f"solved: best plan length {result.length}, cost {result.cost:g}" if result.solved else "not solved"
        self.line(
            f"{state}; {s.evaluations:,} evaluations, {s.generations} generations, {s.seconds:.2f} s"
            f" (stopped: {s.stopped})"
        )


def register(environment: up.environment.Environment | None = None) -> None:
    """Add the engine to UP's factory as ``"sinergy"`` (once: a second call does nothing)."""
    env = environment or up.environment.get_environment()
    if NAME not in env.factory.engines:
        env.factory.add_engine(NAME, __name__, "SinergyEngine")
