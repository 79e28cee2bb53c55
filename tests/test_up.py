"""sinergy as a unified-planning engine: UP's own example problems (written by the UP team),
solved through ``OneshotPlanner(name="sinergy")`` and checked by UP's ``PlanValidator``; the
ones its kind rejects refused by UP before solving; anytime results strictly improving;
parameters onto Settings, unknown ones UP's error."""

from __future__ import annotations

import dataclasses
import io
import re
import warnings
from pathlib import Path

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
from sinergy.errors import InputError, SinergyWarning  # noqa: E402
from sinergy.io.from_up import convert  # noqa: E402
from sinergy.io.pddl import parse_domain_text, parse_problem_text  # noqa: E402
from sinergy.model import formulas  # noqa: E402
from sinergy.model.schema import Cost  # noqa: E402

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


def briefcase_in_python(objects: int = 5, locations: int = 5, cases: int = 2, seed: int = 0):
    """The paper's ADL briefcase domain (``bp-adl.pddl``: forall and conditional effects,
    equality, existential preconditions) and a random instance, built with UP's Python API."""
    import random

    from unified_planning.shortcuts import (
        And,
        BoolType,
        Equals,
        Exists,
        Fluent,
        InstantaneousAction,
        Not,
        Object,
        Problem,
        UserType,
        Variable,
    )

    location, thing = UserType("location"), UserType("thing")
    briefcase, obj = UserType("briefcase", thing), UserType("obj", thing)
    at = Fluent("at", BoolType(), t=thing, l=location)
    inside = Fluent("in", BoolType(), o=obj, b=briefcase)
    move = InstantaneousAction("move-briefcase", b=briefcase, l=location)
    b, l = move.parameters
    old, o = Variable("old", location), Variable("o", obj)
    move.add_precondition(Not(at(b, l)))
    move.add_effect(at(b, l), True)
    move.add_effect(at(b, old), False, condition=And(at(b, old), Not(Equals(old, l))), forall=[old])
    move.add_effect(at(o, l), True, condition=inside(o, b), forall=[o])
    move.add_effect(at(o, old), False, condition=And(inside(o, b), at(o, old), Not(Equals(old, l))), forall=[o, old])
    put = InstantaneousAction("put-in", o=obj, b=briefcase)
    o2, b2 = put.parameters
    where, other = Variable("l", location), Variable("x", briefcase)
    put.add_precondition(Exists(And(at(o2, where), at(b2, where)), where))
    put.add_precondition(Not(Exists(inside(o2, other), other)))
    put.add_effect(inside(o2, b2), True)
    take = InstantaneousAction("take-out", o=obj)
    (o3,) = take.parameters
    take.add_precondition(Exists(inside(o3, other), other))
    take.add_effect(inside(o3, other), False, condition=inside(o3, other), forall=[other])
    problem = Problem(f"bp-python-{seed}")
    problem.add_fluent(at, default_initial_value=False)
    problem.add_fluent(inside, default_initial_value=False)
    problem.add_actions([move, put, take])
    rng = random.Random(seed)
    ls = [Object(f"l{i}", location) for i in range(locations)]
    bs = [Object(f"b{i}", briefcase) for i in range(cases)]
    os_ = [Object(f"o{i}", obj) for i in range(objects)]
    problem.add_objects([*ls, *bs, *os_])
    for x in (*bs, *os_):
        problem.set_initial_value(at(x, rng.choice(ls)), True)
    for x in os_:
        problem.add_goal(at(x, rng.choice(ls)))
    return problem


SAME = [*ACCEPTED, "briefcase"]


def _problem(name: str):
    return briefcase_in_python() if name == "briefcase" else EXAMPLES[name].problem


def _through_pddl(problem, folder):
    """``problem`` written by UP's PDDLWriter to files and read back by UP's PDDLReader."""
    writer = PDDLWriter(problem)
    writer.write_domain(str(folder / "domain.pddl"))
    writer.write_problem(str(folder / "problem.pddl"))
    return PDDLReader().parse_problem(str(folder / "domain.pddl"), str(folder / "problem.pddl"))


@pytest.mark.parametrize("name", SAME)
def test_a_problem_built_in_python_and_the_same_read_from_pddl_give_the_same_plan(name, tmp_path):
    built = _problem(name)
    read = _through_pddl(built, tmp_path)
    plans = []
    for problem in (built, read):
        with OneshotPlanner(name="sinergy", params={"seed": 3, "generations": 20}) as planner:
            result = planner.solve(problem)
        assert result.status == PlanGenerationResultStatus.SOLVED_SATISFICING
        with PlanValidator(problem_kind=problem.kind) as validator:
            assert validator.validate(problem, result.plan).status.name == "VALID"
        plans.append(
            [(a.action.name.lower(), tuple(str(p).lower() for p in a.actual_parameters)) for a in result.plan.actions]
        )
    assert plans[0] == plans[1]


def _unlined(x):
    """A model value with every ``line`` left out (the PDDL reader keeps them, UP has none)."""
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        fields = {f.name: None if f.name == "line" else _unlined(getattr(x, f.name)) for f in dataclasses.fields(x)}
        return type(x)(**fields)
    return tuple(_unlined(i) for i in x) if isinstance(x, tuple) else x


def _canonical(schema):
    """A schema (lines left out) with its variables renamed ?v1, ?v2, … in the order they appear."""
    names: dict[str, str] = {}

    def walk(x):
        if isinstance(x, str) and x.startswith("?"):
            return names.setdefault(x, f"?v{len(names) + 1}")
        if dataclasses.is_dataclass(x) and not isinstance(x, type):
            return type(x)(**{f.name: walk(getattr(x, f.name)) for f in dataclasses.fields(x)})
        return tuple(walk(i) for i in x) if isinstance(x, tuple) else x

    return walk(_unlined(schema))


@pytest.mark.parametrize("name", SAME)
def test_the_direct_conversion_builds_what_sinergys_pddl_reader_builds_from_ups_writer(name):
    problem = _problem(name)
    direct = convert(problem)
    writer = PDDLWriter(problem, needs_requirements=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SinergyWarning)
        domain, read = parse_domain_text(writer.get_domain()), parse_problem_text(writer.get_problem())
    assert list(direct.domain.types.items()) == list(domain.types.items())
    assert direct.domain.constants == domain.constants
    assert [(p.name, p.params, p.static) for p in direct.domain.predicates.values()] == [
        (p.name, p.params, p.static) for p in domain.predicates.values()
    ]
    assert direct.domain.connectives == domain.connectives
    assert direct.domain.costs == (domain.costs and read.metric is not None)
    schemas = {n: _canonical(op.body.schema) for n, op in domain.operators.items()}
    if direct.problem.metric is None:  # plan length: UP writes a cost of 1 on every action, sinergy's unit cost
        schemas = {
            n: dataclasses.replace(s, effects=tuple(e for e in s.effects if not isinstance(e, Cost)))
            for n, s in schemas.items()
        }
    assert {n: _canonical(op.body.schema) for n, op in direct.domain.operators.items()} == schemas
    assert set(_unlined(direct.problem.init)) == set(_unlined(read.init))
    assert _canonical(direct.problem.goal) == _canonical(read.goal)

    def by_type(objects):
        return {t: [n for n, u in objects if u == t] for _, t in objects}

    assert by_type(direct.problem.objects) == by_type(read.objects)  # object ids number each type's in order


def test_names_pddl_would_refuse_convert_and_the_plan_maps_back_to_the_original_objects():
    from unified_planning.shortcuts import BoolType, Fluent, InstantaneousAction, Not, Object, Problem, UserType

    room = UserType("Room (big)")
    parent = UserType("object")  # PDDL's root type's name, as a UP type
    robot = UserType("1st robot", parent)
    at = Fluent("at(x)", BoolType(), r=robot, where=room)
    go = InstantaneousAction("go!", r=robot, a=room, b=room)
    r, a, b = go.parameters
    go.add_precondition(at(r, a))
    go.add_precondition(Not(at(r, b)))
    go.add_effect(at(r, a), False)
    go.add_effect(at(r, b), True)
    problem = Problem("names?")
    problem.add_fluent(at, default_initial_value=False)
    problem.add_action(go)
    rooms = [Object(n, room) for n in ("A", "a", "Room 1", "?x", "prog2")]
    bot = Object("R2-D2 (droid)", robot)
    problem.add_objects([*rooms, bot])
    problem.set_initial_value(at(bot, rooms[0]), True)
    problem.add_goal(at(bot, rooms[3]))
    converted = convert(problem)
    names = [n for n, _ in converted.problem.objects]
    assert len(set(names)) == len(names) == 6 and all(n[0].isalpha() and n == n.lower() for n in names)
    with OneshotPlanner(name="sinergy", params={"seed": 1, "generations": 20}) as planner:
        result = planner.solve(problem)
    assert result.status == PlanGenerationResultStatus.SOLVED_SATISFICING
    with PlanValidator(problem_kind=problem.kind) as validator:
        assert validator.validate(problem, result.plan).status.name == "VALID"
    step = result.plan.actions[-1]
    assert step.action is go and step.actual_parameters[2].object() is rooms[3]


def test_an_action_left_out_last_does_not_make_the_goals_objects_constants():
    """An action whose precondition simplifies to false is left out; when it is the last one, the
    objects the goal names afterwards are still the problem's objects (they were once read as
    constants of an action and dropped from both)."""
    from unified_planning.shortcuts import FALSE, BoolType, Fluent, InstantaneousAction, Object, Problem, UserType

    room = UserType("room")
    at = Fluent("at", BoolType(), r=room)
    go = InstantaneousAction("go", a=room, b=room)
    go.add_precondition(at(go.a))
    go.add_effect(at(go.a), False)
    go.add_effect(at(go.b), True)
    never = InstantaneousAction("never", a=room)
    never.add_precondition(FALSE())
    never.add_effect(at(never.a), True)
    problem = Problem("left-out")
    problem.add_fluent(at, default_initial_value=False)
    problem.add_actions([go, never])
    r1, r2 = Object("r1", room), Object("r2", room)
    problem.add_objects([r1, r2])
    problem.set_initial_value(at(r1), True)
    problem.add_goal(at(r2))
    converted = convert(problem)
    assert sorted(converted.domain.operators) == ["go"]
    assert converted.problem.objects == (("r1", "room"), ("r2", "room")) and not converted.domain.constants


def test_the_conversion_reads_defaults_iff_equality_and_nested_quantifiers():
    from unified_planning.shortcuts import (
        And,
        BoolType,
        Equals,
        Exists,
        Fluent,
        Forall,
        Iff,
        Implies,
        InstantaneousAction,
        Not,
        Object,
        Or,
        Problem,
        UserType,
        Variable,
    )

    cell = UserType("cell")
    free = Fluent("free", BoolType(), c=cell)  # default true: every cell free unless said otherwise
    lit = Fluent("lit", BoolType(), c=cell)
    mark = Fluent("mark", BoolType(), c=cell)
    x, y = Variable("x", cell), Variable("y", cell)
    paint = InstantaneousAction("paint", c=cell)
    (c,) = paint.parameters
    paint.add_precondition(Iff(free(c), Not(lit(c))))
    paint.add_precondition(Exists(Exists(And(free(x), Not(Equals(x, y))), y), x))
    paint.add_precondition(Implies(mark(c), lit(c)))
    paint.add_effect(lit(c), True)
    paint.add_effect(free(c), False)
    paint.add_effect(mark(x), True, condition=Or(lit(x), Equals(x, c)), forall=[x])
    problem = Problem("cells")
    problem.add_fluent(free, default_initial_value=True)
    problem.add_fluent(lit, default_initial_value=False)
    problem.add_fluent(mark, default_initial_value=False)
    problem.add_action(paint)
    cells = [Object(f"c{i}", cell) for i in range(3)]
    problem.add_objects(cells)
    problem.set_initial_value(free(cells[2]), False)
    problem.set_initial_value(lit(cells[2]), True)
    problem.add_goal(Forall(mark(x), x))
    converted = convert(problem)
    assert sorted(f.args for f in converted.problem.init if f.predicate == "free") == [("c0",), ("c1",)]
    pre = converted.domain.operators["paint"].body.schema.precondition
    (exists,) = [q for q in pre.parts if isinstance(q, formulas.Exists)]
    assert len(exists.variables) == 2  # nested exists read flat
    with OneshotPlanner(name="sinergy", params={"seed": 1, "generations": 20}) as planner:
        result = planner.solve(problem)
    assert result.status == PlanGenerationResultStatus.SOLVED_SATISFICING
    with PlanValidator(problem_kind=problem.kind) as validator:
        assert validator.validate(problem, result.plan).status.name == "VALID"


def test_what_cannot_be_converted_is_named():
    from unified_planning.shortcuts import Fluent, InstantaneousAction, IntType, Problem

    problem = Problem("numeric")
    fuel = Fluent("fuel", IntType(0, 10))
    problem.add_fluent(fuel, default_initial_value=3)
    burn = InstantaneousAction("burn")
    burn.add_decrease_effect(fuel, 1)
    problem.add_action(burn)
    with pytest.raises(InputError, match="fluent fuel is not boolean"):
        convert(problem)
    assert not sinergy.up.SinergyEngine.supports(problem.kind)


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


def test_the_readme_example_runs_on_a_domain_and_problem_file(tmp_path, monkeypatch, capsys):
    """The README's unified-planning example, extracted and run as it is, in a folder holding a
    ``domain.pddl`` and a ``problem.pddl`` (the briefcase, BP-1): it prints a plan UP validates."""
    readme = Path(__file__).resolve().parent.parent / "README.md"
    section = readme.read_text().split("### From unified-planning", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S)
    assert code is not None
    (tmp_path / "domain.pddl").write_text(shared_path("paper/domains/bp-adl.pddl").read_text())
    (tmp_path / "problem.pddl").write_text(shared_path("paper/bp-adl/bp-1.pddl").read_text())
    monkeypatch.chdir(tmp_path)
    exec(compile(code.group(1), str(readme), "exec"), {})
    out = capsys.readouterr().out
    assert re.search(r"^\s*put-in\(o\d+, b\d+\)$", out, re.M), out
