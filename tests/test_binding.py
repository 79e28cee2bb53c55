"""Applicable binding (sinergy.gp.binding) on small hand-checked domains, and the successor
generator against a plain enumeration of every instantiation."""

from __future__ import annotations

import itertools
import random
from pathlib import Path

import pytest

from sinergy import Domain, Object, World
from sinergy.check.reference import ReferenceSimulator
from sinergy.check.validate import validate_plan
from sinergy.compile import compile_task
from sinergy.compile.successors import SuccessorGenerator
from sinergy.errors import InputError
from sinergy.gp.encoding import Encoding, make_encoding
from sinergy.gp.programs import random_program
from sinergy.gp.simulator import Simulator
from sinergy.io.pddl import parse_domain_text, parse_problem_text
from sinergy.model.formulas import And, Atom
from sinergy.model.problem import Fact, Problem
from sinergy.solving.load import load

from .conftest import shared_path

DATA = Path(__file__).parent / "data"

ROOMS = """
(define (domain rooms) (:requirements :strips :typing)
  (:types room)
  (:predicates (at ?r - room) (door ?a ?b - room) (locked ?r - room))
  (:action go :parameters (?from ?to - room)
    :precondition (and (at ?from) (door ?from ?to) (not (locked ?to)))
    :effect (and (not (at ?from)) (at ?to))))
"""


def rooms(doors: str, goal: str = "(at r4)", extra: str = "") -> Encoding:
    domain = parse_domain_text(ROOMS)
    problem = parse_problem_text(
        f"(define (problem p) (:domain rooms) (:objects r1 r2 r3 r4 - room)"
        f" (:init (at r1) {doors} {extra}) (:goal {goal}))"
    )
    return Encoding(compile_task(domain, problem), binding="applicable")


def plan_of(enc: Encoding, program: str) -> list[tuple[str, tuple[str, ...]]]:
    return Simulator(enc).actions(enc.parse_program(program))


def test_a_refused_call_takes_the_one_applicable_instantiation():
    enc = rooms("(door r1 r3)")
    assert plan_of(enc, "(go t1 t1)") == [("go", ("r1", "r3"))]  # (go r1 r1): no door; r1 -> r3 is the only one
    paper = Encoding(enc.task, binding="paper")
    assert plan_of(paper, "(go t1 t1)") == []


def test_no_applicable_instantiation_is_refused_and_changes_nothing():
    enc = rooms("(door r1 r3)", extra="(locked r3)")
    sim = Simulator(enc)
    trace = sim.trace(enc.parse_program("(go t1 t2)"))
    assert [s.applied for s in trace.steps] == [False]
    assert bytes(sim.world.facts) == enc.task.init


def test_the_terminals_choose_by_rotation_from_the_convert_to_objects():
    """Objects are tried in id order from the one convert_to chose, wrapping around: from r3
    the first door out of r1 is r4, from r1 it is r2."""
    enc = rooms("(door r1 r2) (door r1 r4)")
    assert plan_of(enc, "(go t1 t3)") == [("go", ("r1", "r4"))]
    assert plan_of(enc, "(go t1 t1)") == [("go", ("r1", "r2"))]
    assert plan_of(enc, "(go t2 t2)") == [("go", ("r1", "r2"))]  # ?from is bound first: only r1 holds the robot
    # a call whose own objects apply keeps them
    assert plan_of(enc, "(go t1 t4)") == [("go", ("r1", "r4"))]


def test_the_reference_agrees_on_a_grid_written_in_pddl():
    """rnp.pddl's moves and pushes (three interlocked parameters) bound by the successor
    generator, against the reference's enumeration of every instantiation."""
    enc = make_encoding(load(str(shared_path("paper/domains/rnp.pddl")), str(DATA / "rnp-3x3.pddl")).task)
    rng = random.Random(5)
    for _ in range(20):
        program = random_program(rng, enc, rng.randint(2, 7), full=False)
        evaluation, plan, _ = ReferenceSimulator(enc).run(program)
        assert Simulator(enc).evaluate(program) == evaluation
        assert Simulator(enc).plan(program) == plan


def test_same_program_same_plan_and_plans_are_valid():
    task = load(str(shared_path("paper/domains/rnp.pddl")), str(shared_path("paper/rnp/rnp-3.pddl"))).task
    assert make_encoding(task).binding == "paper"  # the default (measured stronger with local search)
    enc = make_encoding(task, binding="applicable")
    assert enc.binding == "applicable"
    rng = random.Random(7)
    for _ in range(20):
        program = random_program(rng, enc, 6, full=False)
        first, second = Simulator(enc).actions(program), Simulator(enc).actions(program)
        assert first == second
        check = validate_plan(enc.task, first)
        assert check.valid or check.failed_step is None, check.reason  # every step applies


def _states(enc: Encoding, n: int, seed: int) -> list[bytes]:
    """States reached by random programs (applicable binding moves the world a lot)."""
    rng = random.Random(seed)
    sim = Simulator(enc)
    out = [bytes(enc.task.init)]
    while len(out) < n:
        sim.evaluate(random_program(rng, enc, rng.randint(2, 8), full=False))
        out.append(bytes(sim.world.facts))
    return out


@pytest.mark.parametrize(
    "domain, problem",
    [
        ("ipc/gripper/domain.pddl", "ipc/gripper/prob01.pddl"),
        ("ipc/logistics00/domain.pddl", "ipc/logistics00/probLOGISTICS-4-0.pddl"),
        ("ipc/elevators-sat08-strips/domain.pddl", "ipc/elevators-sat08-strips/p01.pddl"),
        ("ipc/miconic-fulladl/domain.pddl", "ipc/miconic-fulladl/f2-0.pddl"),
        ("paper/domains/bp-adl.pddl", "paper/bp-adl/bp-3.pddl"),
        ("paper/domains/rnp.pddl", "data/rnp-3x3.pddl"),
    ],
)
def test_the_successor_generator_yields_every_applicable_instantiation_in_the_binding_order(domain, problem):
    problem_file = DATA / problem[5:] if problem.startswith("data/") else shared_path(problem)
    enc = make_encoding(load(str(shared_path(domain)), str(problem_file)).task)
    task = enc.task
    world = task.world()
    rng = random.Random(3)
    for state in _states(enc, 12, seed=1):
        for op in task.operators:
            gen = SuccessorGenerator(task, op.body.schema)
            body = task.body(op)
            ranges = [list(task.objects(t)) for t in op.params]
            start = tuple(rng.choice(r) for r in ranges)
            applicable = []
            for x in itertools.product(*ranges):
                world.reset(state)
                if body(world, *x) is True:
                    applicable.append(x)
            world.reset(state)
            generated = list(gen.candidates(world.facts, start))
            assert set(applicable) <= set(generated), op.name
            assert len(set(generated)) == len(generated)

            def rank(x, start=start, own=gen.ranges, order=gen.order):
                return tuple((own[i].index(x[i]) - own[i].index(start[i])) % len(own[i]) for i in order)

            assert generated == sorted(generated, key=rank), op.name


def _hooked_domain(with_hook: bool) -> Domain:
    d = Domain("tokens")

    @d.concept
    class Slot(Object): ...

    @d.concept
    class Token(Object): ...

    on = d.predicate("on", Token, Slot)
    free = d.predicate("free", Slot)

    def hook(w: World):
        return [(t, s) for t in w.objects(Token) for s in w.objects(Slot) if w.is_fact(free, s)]

    @d.operator("place", candidates=hook if with_hook else None)
    def place(w: World, t: Token, s: Slot) -> bool:
        if not w.is_fact(free, s) or w.value(on, t) is not None:
            return False
        w.delete_fact(free, s)
        w.add_fact(on, t, s)
        return True

    return d


def _tokens_problem() -> Problem:
    objects = tuple((f"t{i}", "token") for i in range(3)) + tuple((f"s{i}", "slot") for i in range(5))
    init = tuple(Fact("free", (f"s{i}",)) for i in (1, 3, 4))
    goal = And(tuple(Atom("on", (f"t{i}", f"s{j}")) for i, j in ((0, 1), (1, 3), (2, 4))))
    return Problem("p", "tokens", objects, init, goal)


def test_a_candidates_hook_gives_the_plans_of_trying_every_instantiation():
    plain = Encoding(compile_task(_hooked_domain(False), _tokens_problem()), binding="applicable")
    hooked = Encoding(compile_task(_hooked_domain(True), _tokens_problem()), binding="applicable")
    rng = random.Random(11)
    for _ in range(200):
        program = random_program(rng, plain, rng.randint(1, 7), full=False)
        expected = Simulator(plain).actions(program)
        assert Simulator(hooked).actions(program) == expected
        assert ReferenceSimulator(hooked).evaluate(program) == Simulator(hooked).evaluate(program)


def test_a_bad_candidates_hook_is_refused():
    d = Domain("bad")

    @d.concept
    class Thing(Object): ...

    with pytest.raises(InputError, match="candidates must be a function"):

        @d.operator("poke", candidates=42)  # type: ignore[arg-type]
        def poke(w: World, x: Thing) -> bool:
            return False


def test_an_unknown_binding_is_refused(fig3):
    with pytest.raises(InputError, match="unknown binding"):
        Encoding(fig3.task, binding="greedy")


def test_a_unary_python_domain_gets_prog2_and_plans_with_default_flags(run_cli, tmp_path):
    """The README-style gripper: no hooks, no connectives declared, default flags."""
    loaded = load(str(DATA / "gripper_user.py"), str(DATA / "gripper-user-4.pddl"))
    assert "prog2" in [op.name for op in loaded.encoding.operators]
    out = tmp_path / "run.json"
    code, stdout, err = run_cli(
        "solve", str(DATA / "gripper_user.py"), str(DATA / "gripper-user-4.pddl"),
        "--workers", "1", "--stop-at-first", "--json", str(out), "--seed", "2",
    )  # fmt: skip
    assert code == 0, err
    assert "(drop " in stdout


def test_program_keeps_the_paper_binding_unless_asked(run_cli):
    code, out, _ = run_cli("program", "briefcase", "fig3", "(put-in t2 t1)", "--json")
    assert code == 0 and '"plan": []' in out  # Table 3's semantics: (put-in o2 b1) is refused
    code, out, _ = run_cli("program", "briefcase", "fig3", "(put-in t2 t1)", "--json", "--binding", "applicable")
    assert code == 0 and '"plan": ["(put-in o1 b1)"]' in out
