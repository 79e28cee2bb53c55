"""sinergy as a unified-planning engine: UP's own example problems (written by the UP team),
solved through ``OneshotPlanner(name="sinergy")`` and checked by UP's ``PlanValidator``; the
ones its kind rejects refused by UP before solving; anytime results strictly improving;
parameters onto Settings, unknown ones UP's error."""

from __future__ import annotations

import io
import warnings

import pytest

up = pytest.importorskip("unified_planning")

from unified_planning.engines import PlanGenerationResultStatus  # noqa: E402
from unified_planning.engines.mixins.anytime_planner import AnytimeGuarantee  # noqa: E402
from unified_planning.exceptions import UPUsageError  # noqa: E402
from unified_planning.io import PDDLReader, PDDLWriter  # noqa: E402
from unified_planning.shortcuts import (  # noqa: E402
    AnytimePlanner,
    OneshotPlanner,
    OptimalityGuarantee,
    PlanValidator,
    get_environment,
)
from unified_planning.test.examples import get_example_problems  # noqa: E402

import sinergy.up  # noqa: E402

from .conftest import shared_path  # noqa: E402

get_environment().credits_stream = None
sinergy.up.register()

EXAMPLES = get_example_problems()
ACCEPTED = sorted(n for n, ex in EXAMPLES.items() if sinergy.up.SinergyEngine.supports(ex.problem.kind))
REJECTED = sorted(n for n in EXAMPLES if n not in ACCEPTED)
BUDGET = {"seed": 1, "generations": 30, "stop_at_first": True}


def test_the_kind_accepts_the_classical_examples_and_rejects_the_rest():
    # UP 1.3's examples: 20 classical ones within the kind (every one solved below), 46 outside
    # it (numeric fluents, time, hierarchies of tasks, scheduling, processes, …)
    assert len(ACCEPTED) >= 20 and len(REJECTED) >= 40
    assert {"basic", "basic_conditional", "basic_exists", "basic_forall", "basic_with_costs"} <= set(ACCEPTED)
    assert {"robot", "matchcellar", "htn-go"} & set(REJECTED)


@pytest.mark.parametrize("name", ACCEPTED)
def test_an_accepted_example_is_solved_and_the_plan_is_valid(name):
    problem = EXAMPLES[name].problem
    with OneshotPlanner(name="sinergy", params=BUDGET) as planner:
        result = planner.solve(problem)
    assert result.status == PlanGenerationResultStatus.SOLVED_SATISFICING, result
    with PlanValidator(problem_kind=problem.kind) as validator:
        assert validator.validate(problem, result.plan).status.name == "VALID"


@pytest.mark.parametrize("name", REJECTED)
def test_a_rejected_example_is_refused_by_up_before_solving(name, monkeypatch):
    problem = EXAMPLES[name].problem
    called = []
    real = sinergy.up.SinergyEngine._solve
    monkeypatch.setattr(
        sinergy.up.SinergyEngine, "_solve", lambda self, *a, **k: called.append(a) or real(self, *a, **k)
    )
    with OneshotPlanner(name="sinergy") as planner:
        planner.error_on_failed_checks = True
        with pytest.raises(UPUsageError, match="cannot establish whether sinergy can solve"):
            planner.solve(problem)
    assert not called
    # UP's default only warns, and calls the engine: it answers UNSUPPORTED_PROBLEM, no plan, no crash
    with OneshotPlanner(name="sinergy") as planner, pytest.warns(UserWarning, match="cannot establish"):
        result = planner.solve(problem)
    assert result.status == PlanGenerationResultStatus.UNSUPPORTED_PROBLEM and result.plan is None


def test_the_engine_states_its_guarantees_and_credits():
    engine = sinergy.up.SinergyEngine
    assert not engine.satisfies(OptimalityGuarantee.SOLVED_OPTIMALLY)
    assert engine.ensures(AnytimeGuarantee.INCREASING_QUALITY)
    assert not engine.ensures(AnytimeGuarantee.OPTIMAL_PLANS)
    assert engine.get_credits().name == "sinergy"
    assert engine().name == "sinergy"


def _briefcase(instance: str):
    return PDDLReader().parse_problem(
        str(shared_path("paper/domains/bp-adl.pddl")), str(shared_path(f"paper/bp-adl/{instance}.pddl"))
    )


def test_anytime_yields_at_least_two_strictly_improving_plans_on_a_briefcase_instance():
    problem = _briefcase("bp-3")
    stream = io.StringIO()
    with AnytimePlanner(name="sinergy", params={"seed": 2, "generations": 40}) as planner:
        results = list(planner.get_solutions(problem, output_stream=stream))
    assert len(results) >= 2
    assert all(r.status == PlanGenerationResultStatus.INTERMEDIATE for r in results)
    lengths = [len(r.plan.actions) for r in results]
    assert all(b < a for a, b in zip(lengths, lengths[1:])), lengths
    with PlanValidator(problem_kind=problem.kind) as validator:
        assert all(validator.validate(problem, r.plan).status.name == "VALID" for r in results)
    lines = stream.getvalue().splitlines()
    assert sum(line.startswith("better plan:") for line in lines) == len(results)
    assert lines[-1].startswith("solved: best plan length")


def test_a_problem_built_in_python_and_the_same_read_from_pddl_give_the_same_plan(tmp_path):
    built = EXAMPLES["robot_loader_adv"].problem
    writer = PDDLWriter(built)
    writer.write_domain(str(tmp_path / "domain.pddl"))
    writer.write_problem(str(tmp_path / "problem.pddl"))
    read = PDDLReader().parse_problem(str(tmp_path / "domain.pddl"), str(tmp_path / "problem.pddl"))
    plans = []
    for problem in (built, read):
        with OneshotPlanner(name="sinergy", params={"seed": 3, "generations": 20}) as planner:
            result = planner.solve(problem)
        assert result.status == PlanGenerationResultStatus.SOLVED_SATISFICING
        plans.append(
            [(a.action.name.lower(), tuple(str(p).lower() for p in a.actual_parameters)) for a in result.plan.actions]
        )
    assert plans[0] == plans[1]


def test_params_map_onto_settings_and_unknown_params_raise_ups_error():
    engine = sinergy.up.SinergyEngine(seed=4, population=30, workers=1, time_limit=2.0)
    assert engine._settings(None) == {"seed": 4, "population": 30, "workers": 1, "time_limit": 2.0}
    assert engine._settings(1.0)["time_limit"] == 1.0  # the smaller of the param and UP's timeout
    with pytest.raises(UPUsageError, match="unknown parameter.*populaton"):
        OneshotPlanner(name="sinergy", params={"populaton": 10})
    with (
        OneshotPlanner(name="sinergy", params={"population": 0}) as planner,
        pytest.raises(UPUsageError, match="population"),
    ):
        planner.solve(EXAMPLES["basic"].problem)


def test_a_budget_without_a_plan_is_unsolvable_incompletely_or_a_timeout():
    problem = _briefcase("bp-7")
    settings = {"seed": 1, "generations": 1, "population": 2, "local_search": 0, "growth": 0, "fitness": "goals"}
    with OneshotPlanner(name="sinergy", params=settings) as planner:
        result = planner.solve(problem)
    assert result.status == PlanGenerationResultStatus.UNSOLVABLE_INCOMPLETELY and result.plan is None
    with OneshotPlanner(name="sinergy", params={**settings, "generations": None}) as planner:
        result = planner.solve(problem, timeout=0.3)
    assert result.status == PlanGenerationResultStatus.TIMEOUT and result.plan is None


def test_register_twice_is_harmless():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sinergy.up.register()
    assert "sinergy" in get_environment().factory.engines
