"""Derived predicates (PDDL 2.2 axioms) through the whole engine.

The compiled task's ground rules (:mod:`sinergy.compile.axioms`) against the plain fixpoint
(:func:`sinergy.model.axioms.close`) on random states; the fast simulator against the reference
simulator on random programs (PDDL and Python rules); the checks (stratification, actions that
write a derived predicate); the relaxation's rules; plans that print, re-simulate and pass VAL.
"""

from __future__ import annotations

import random
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sinergy.check.reference import ReferenceSimulator
from sinergy.check.val import find_validate, val_validate
from sinergy.check.validate import ReferenceWorld, validate_plan
from sinergy.compile import compile_task
from sinergy.compile.axioms import relaxed_axiom_units
from sinergy.errors import InputError
from sinergy.gp.encoding import make_encoding
from sinergy.gp.heuristics import RelaxedTask
from sinergy.gp.programs import random_program
from sinergy.gp.simulator import Simulator
from sinergy.heuristics.ground import RULE
from sinergy.io.domains import load_domain
from sinergy.io.instances import load_instance
from sinergy.io.pddl import parse_domain_text, read_domain
from sinergy.model.axioms import close, strata
from sinergy.model.formulas import Atom

DATA = Path(__file__).parent / "data" / "axioms"

CASES = [
    ("blocks-domain.pddl", "blocks-4.pddl"),
    ("blocks-domain.pddl", "blocks-6.pddl"),
    ("power-domain.pddl", "power-1.pddl"),
    ("blocks_derived.py", "blocks-4.pddl"),
    ("blocks_derived.py", "blocks-6.pddl"),
]

_TASKS: dict[tuple[str, str], object] = {}


def task_of(case):
    if case not in _TASKS:
        domain = load_domain(str(DATA / case[0]))
        _TASKS[case] = compile_task(domain, load_instance(str(DATA / case[1]), domain))
    return _TASKS[case]


def derived_facts(task, state):
    return {(p.name, args) for p, args in task.state_facts(state) if p.derived}


def test_derived_predicates_are_read_with_their_strata():
    domain = read_domain(DATA / "power-domain.pddl")
    derived = {name for name, p in domain.predicates.items() if p.derived}
    assert derived == {"fed", "dark", "safe", "all-fed"}
    assert not any(p.static for p in domain.predicates.values() if p.derived)
    layers = strata(domain)
    order = [name for layer in layers for name in layer]
    assert order.index("fed") < order.index("dark") < order.index("all-fed")  # negation: strictly lower
    assert len(domain.axioms) == 5 and domain.axioms[0].source.endswith("power-domain.pddl:11")


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c[0]}-{c[1]}")
def test_initial_state_is_closed_as_the_reference_closes_it(case):
    task = task_of(case)
    world = ReferenceWorld(task)
    by_name = {(name, tuple(task.object_id[a] for a in args)) for name, *args in world.facts}
    expected = {(n, a) for n, a in by_name if task.domain.predicates[n].derived}
    assert derived_facts(task, task.init) == expected
    assert expected  # the cases have derived facts in their initial states


@pytest.mark.parametrize("case", [c for c in CASES if c[0].endswith(".pddl")], ids=lambda c: f"{c[0]}-{c[1]}")
@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), density=st.floats(0.05, 0.6))
def test_ground_rules_agree_with_the_plain_fixpoint_on_random_states(case, seed, density):
    """Random basic facts (derived ones random too, to be overwritten); the ground evaluation,
    run twice in a row on related states (its 'inputs unchanged' shortcut), against the plain one."""
    task = task_of(case)
    rng = random.Random(seed)
    basic = [
        fid
        for lay in task.layouts
        if not lay.predicate.static
        for fid in range(lay.offset, lay.offset + lay.size)
        if not lay.predicate.derived
    ]
    for _ in range(3):
        world = task.world()
        for fid in range(task.n_facts):
            world.facts[fid] = rng.random() < density
        task.axioms.close(world.facts)
        plain = task.world()
        plain.facts[:] = world.facts
        close(task.domain, plain)
        assert derived_facts(task, world.facts) == derived_facts(task, plain.facts)
        fid = rng.choice(basic)  # one basic fact flipped, then closed again
        world.facts[fid] ^= 1
        plain.facts[fid] ^= 1
        task.axioms.close(world.facts)
        close(task.domain, plain)
        assert derived_facts(task, world.facts) == derived_facts(task, plain.facts)


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c[0]}-{c[1]}")
@pytest.mark.parametrize("binding", ["paper", "applicable"])
@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(seed=st.integers(0, 2**32 - 1), depth=st.integers(1, 8), full=st.booleans())
def test_fast_and_reference_simulation_agree_on_random_programs(case, binding, seed, depth, full):
    enc = make_encoding(task_of(case), None, binding=binding)
    program = random_program(random.Random(seed), enc, depth, full=full)
    evaluation, plan, world = ReferenceSimulator(enc).run(program)
    fast = Simulator(enc)
    assert fast.evaluate(program) == evaluation
    assert fast.plan(program) == plan


@pytest.mark.parametrize(
    "text, expected",
    [
        (
            "(define (domain x) (:predicates (p) (q) (r))\n (:derived (p) (r))\n (:derived (q) (p))\n"
            " (:derived (p) (not (q)))\n (:action a :parameters () :effect (r)))",
            "d.pddl:4: derived predicate p is not stratified: its rule reads q under a negation, and q depends on p",
        ),
        (
            "(define (domain x) (:predicates (p) (q))\n (:derived (p) (q))\n (:action a :parameters ()\n"
            " :effect (and (q) (not (p)))))",
            "d.pddl:4: action a: changes the derived predicate p in (p)",
        ),
        (
            "(define (domain x) (:predicates (p) (q))\n (:derived (r) (q))\n (:action a :parameters () :effect (q)))",
            "d.pddl:2: derived predicate r is not declared in :predicates",
        ),
        (
            "(define (domain x) (:predicates (p) (q ?a))\n (:derived (p) (q ?z))\n"
            " (:action a :parameters () :effect (p)))",
            "d.pddl:2: derived predicate p: unbound variable ?z in (q ?z)",
        ),
        (
            "(define (domain x) (:predicates (p ?a) (q ?a))\n (:derived (p) (q ?z))\n"
            " (:action a :parameters (?a) :effect (q ?a)))",
            "d.pddl:2: derived predicate p takes 1 argument(s), its rule has 0",
        ),
    ],
)
def test_rule_errors_are_one_clear_line(text, expected):
    with pytest.raises(InputError) as raised:
        parse_domain_text(text, file="d.pddl")
    assert str(raised.value).startswith(expected)


def test_an_unstratified_domain_exits_2_with_file_and_line(run_cli):
    code, out, err = run_cli(
        "validate", str(DATA / "unstratified-domain.pddl"), str(DATA / "power-1.pddl"), "/dev/null"
    )
    assert code == 2
    assert err.strip().endswith(
        "unstratified-domain.pddl:6: derived predicate p is not stratified: its rule reads q under a negation,"
        " and q depends on p (a rule may negate only predicates that do not depend on its own)"
    )
    assert "Traceback" not in err


def test_relaxed_rules_reach_derived_goals_and_are_not_counted_as_actions():
    task = task_of(("blocks-domain.pddl", "blocks-4.pddl"))
    units = relaxed_axiom_units(task)
    assert units and all(len(adds) == 1 for _, adds in units)
    relaxed = RelaxedTask(task)
    goals = [f for _, _, fids in task.goal.groups for f in fids]
    above = task.domain.predicates["above"]
    assert any(p is above for p, _, _ in task.goal.groups)  # the goal is on a derived predicate
    h = relaxed.h_add(task.init, goals, ff=True)
    # (above c a) (above b c) (on d a): at least pick-up d, stack d a, and a move of c or b;
    # an action count (the rules cost nothing and are not actions)
    assert 3 <= h <= 8 and h == int(h)
    rules = [u for u in relaxed.units if u[0] == RULE]
    assert rules and len(rules) <= len(units)  # the rules kept as units of no action (-1)
    assert all(0 <= u[0] < len(relaxed.actions) for u in relaxed.units if u[0] != RULE)
    assert not any(a.startswith("(derived") for a in relaxed.actions)  # no pseudo-action
    helpful: set[int] = set()
    plan: set[int] = set()
    assert relaxed.h_ff(task.init, goals, helpful, plan) == h == len(plan)  # actions only
    assert all(0 <= a < len(relaxed.actions) for a in plan)
    # a derived goal is a rule's fact: never helpful itself, the facts actions reach for it are
    assert helpful and not helpful & {f for p, _, fids in task.goal.groups if p.derived for f in fids}
    assert relaxed.h_add(task.init, goals, ff=False) >= h >= relaxed.h_max(task.init, goals)


def test_a_derived_goal_that_already_holds_has_heuristic_zero():
    task = task_of(("blocks-domain.pddl", "blocks-4.pddl"))
    relaxed = RelaxedTask(task)
    above = task.domain.predicates["above"]
    ids = task.object_id
    holds = task.fact_id(above, (ids["a"], ids["c"]))  # a on b on c
    assert task.init[holds] and relaxed.h_add(task.init, [holds], ff=True) == 0.0


def test_python_rules_are_refused_by_the_relaxation_grounding_but_plan(run_cli, tmp_path):
    task = task_of(("blocks_derived.py", "blocks-4.pddl"))
    assert task.axioms is None and relaxed_axiom_units(task) == []
    plan = tmp_path / "plan"
    code, out, err = run_cli(
        "solve",
        str(DATA / "blocks_derived.py"),
        str(DATA / "blocks-4.pddl"),
        "--workers",
        "1",
        "--seed",
        "1",
        "--stop-at-first",
        "--time-limit",
        "60",
        "--no-progress",
        "--plan-file",
        str(plan),
    )
    assert code == 0, err
    steps = [line for line in plan.read_text().splitlines() if line.startswith("(")]
    named = [(s[1:-1].split()[0], tuple(s[1:-1].split()[1:])) for s in steps]
    assert validate_plan(task, named).valid


@pytest.mark.parametrize("case", [c for c in CASES if c[0].endswith(".pddl")], ids=lambda c: f"{c[0]}-{c[1]}")
def test_pddl_plans_with_derived_predicates_print_validate_and_pass_val(run_cli, tmp_path, case):
    plan = tmp_path / "plan"
    domain, problem = str(DATA / case[0]), str(DATA / case[1])
    code, out, err = run_cli(
        "solve", domain, problem, "--workers", "1", "--seed", "2", "--stop-at-first", "--time-limit", "60",
        "--no-progress", "--plan-file", str(plan),
    )  # fmt: skip
    assert code == 0, err
    text = plan.read_text()
    steps = [line for line in text.splitlines() if line.startswith("(")]
    assert steps
    code, out, err = run_cli("validate", domain, problem, str(plan))
    assert code == 0, out + err
    if find_validate() is not None:
        verdict = val_validate(domain, problem, text)
        assert verdict.valid, verdict.report


def test_a_python_operator_that_writes_a_derived_fact_fails_validation():
    from sinergy import Domain, Object
    from sinergy.model.problem import Problem

    domain = Domain("cheat")

    @domain.concept
    class Thing(Object): ...

    done = domain.predicate("done", Thing)

    @domain.derived("all-done")
    def all_done(w) -> bool:
        return all(w.is_fact(done, t) for t in w.objects(Thing))

    @domain.operator
    def finish(w, t: Thing) -> bool:
        w.add_fact(done, t)
        w.add_fact(all_done)  # not allowed: all-done is derived
        return True

    problem = Problem(name="p", domain_name="cheat", objects=(("a", "thing"),), init=(), goal=Atom("all-done", ()))
    task = compile_task(domain, problem)
    check = validate_plan(task, [("finish", ("a",))])
    assert not check.valid and "all-done is derived" in check.reason


NEGATED_DOMAIN = """
(define (domain grid-safety)
  (:requirements :adl :derived-predicates)
  (:types dev)
  (:predicates (closed ?d - dev) (faulty ?d - dev) (link ?d ?e - dev) (unsafe ?d - dev) (warm ?d - dev))
  (:derived (unsafe ?d - dev) (and (closed ?d) (faulty ?d)))
  (:derived (warm ?d - dev)
     (and (closed ?d) (or (faulty ?d) (exists (?e - dev) (and (link ?d ?e) (warm ?e))))))
  (:action open :parameters (?d - dev) :precondition (closed ?d) :effect (not (closed ?d)))
  (:action close :parameters (?d - dev)
     :precondition (and (not (closed ?d)) (forall (?e - dev) (not (unsafe ?e))))
     :effect (closed ?d)))
"""

NEGATED_PROBLEM = """
(define (problem p) (:domain grid-safety)
  (:objects a b c d - dev)
  (:init (closed a) (closed b) (closed c) (faulty a) (faulty b) (link c a) (link a c) (link c d) (link d c))
  (:goal (and (forall (?d - dev) (not (unsafe ?d))) (closed d) (not (warm c)))))
"""


def _negated_task():
    from sinergy.compile import compile_task as compile_
    from sinergy.io.pddl import parse_problem_text

    domain = parse_domain_text(NEGATED_DOMAIN, file="d.pddl")
    return compile_(domain, parse_problem_text(NEGATED_PROBLEM, file="p.pddl"))


def _apply(task, world, text):
    name, *args = text.strip("()").split()
    i = next(k for k, op in enumerate(task.operators) if op.name == name)
    assert task.bodies[i](world, *[task.object_id[a] for a in args]) is True, text


def test_negative_goals_and_preconditions_on_derived_atoms_are_not_facts_of_the_relaxation():
    """As FD's translator compiles them: ``(not (unsafe a))`` is a not- fact that the negated rule
    reaches once ``(closed a)``'s not- fact is (an action deleting it: open a); before, negative
    goals were left to the goal count and the relaxation's h was 0 on them."""
    from sinergy.heuristics.evaluator import HeuristicEvaluator
    from sinergy.heuristics.goals import GoalEvaluator

    task = _negated_task()
    relaxed = RelaxedTask(task, compiled=False)
    compiled = RelaxedTask(task)
    negated = relaxed.negated(task.goal)
    ids, unsafe, warm = task.object_id, task.domain.predicates["unsafe"], task.domain.predicates["warm"]
    assert set(negated) == {task.fact_id(unsafe, (ids[x],)) for x in "abcd"} | {task.fact_id(warm, (ids["c"],))}
    positive = [f for _, _, fids in task.goal.groups for f in fids]
    goals = positive + list(negated.values())
    world = task.world()
    assert world.facts[task.fact_id(warm, (ids["c"],))]  # through (warm a): a is faulty and closed
    # (warm c) reads (warm d) and (warm d) reads (warm c) back: c's rule is cyclic, assumed to fail
    # (its not- fact costs nothing), as FD assumes a negated derived atom of a cycle reachable
    assert any(cyclic for _, _, cyclic in task.axioms.rules())
    for r in (relaxed, compiled):  # open a, open b (the unsafe ones), then close d (its precondition)
        plan: set[int] = set()
        assert r.h_ff(world.facts, goals, None, plan) == 3.0
        assert sorted(r.actions[a] for a in plan) == ["(close d)", "(open a)", "(open b)"]
        assert r.h_max(world.facts, goals) == 2.0  # close d after open a (or b)
        assert r.h_add(world.facts, goals) == 5.0  # 1 + 1 for the unsafe ones, close d 1 + (1 + 1)
    fitness = HeuristicEvaluator(task, "hff", GoalEvaluator(task.goal), compiled)
    assert fitness.evaluate(world) == (3.0, False)  # the not- facts' estimate, not counted again
    _apply(task, world, "(open a)")
    assert relaxed.h_ff(world.facts, goals) == compiled.h_ff(world.facts, goals) == 2.0
    _apply(task, world, "(open b)")
    # the not- facts live after the task's facts: a relaxed task's states are extended; a helpful
    # fact is a fact of the task's (an action reaching a not- fact is not told helpful: the
    # searches test helpful facts on states)
    assert len(relaxed.state(world.facts)) == relaxed.tables.n_facts > len(task.init)
    for r in (relaxed, compiled):
        helpful: set[int] = set()
        r.h_ff(world.facts, goals, helpful)
        assert helpful == {task.fact_id(task.domain.predicates["closed"], (ids["d"],))}
    _apply(task, world, "(close d)")
    assert not world.facts[task.fact_id(warm, (ids["c"],))]  # the least fixpoint: c and d stay cold
    assert fitness.evaluate(world) == (0.0, True)


@pytest.mark.parametrize("case", [("power-domain.pddl", "power-1.pddl"), "negated"])
@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1))
def test_the_negated_rules_never_make_a_reachable_state_a_dead_end(case, seed):
    """Over-approximations only: from any state of a random walk, the relaxation reaches every
    fact and every not- fact of any later state of it that it keeps (relevant to the goal; h_max
    finite), and the compiled core agrees with the pure-Python reference on the extended states."""
    from sinergy.gp.local import LocalSearch

    task = _negated_task() if case == "negated" else task_of(case)
    relaxed, reference = RelaxedTask(task), RelaxedTask(task, compiled=False)
    local = LocalSearch(make_encoding(task), Simulator(make_encoding(task), fitness="goals"))
    rng = random.Random(seed)
    local.world.reset()
    states = [bytes(local.world.facts)]
    for _ in range(12):
        children = local.successors(states[-1], 0.0)
        if not children:
            break
        states.append(children[rng.randrange(len(children))][1])
    neg = relaxed._neg
    added = {f for _, _, adds in relaxed.units for f in adds}  # the facts kept (relevant to the goal)
    for i, s in enumerate(states):
        for later in states[i:]:
            want = [f for f in range(len(later)) if later[f] and f in added]
            want += [n for f, n in neg.of.items() if not later[f] and n in added]
            assert relaxed.h_max(s, want) < float("inf")
        goals = [rng.randrange(relaxed.tables.n_facts) for _ in range(4)]
        for kind in ("h_add", "h_max"):
            assert getattr(relaxed, kind)(s, goals) == getattr(reference, kind)(s, goals)
        plans: tuple[set[int], set[int]] = (set(), set())
        assert relaxed.h_ff(s, goals, None, plans[0]) == reference.h_ff(s, goals, None, plans[1])
        assert plans[0] == plans[1]
