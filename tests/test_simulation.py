"""Simulation semantics: post-order steps, skipped steps, fitness, quantified goals."""

from __future__ import annotations

import textwrap
import warnings

import pytest

from sinergy import Domain, Object, World
from sinergy.check.validate import validate_plan
from sinergy.compile import compile_task
from sinergy.errors import InputError, SinergyWarning
from sinergy.gp.encoding import Encoding
from sinergy.gp.simulator import OperatorError, Simulator
from sinergy.model.formulas import And, Atom, Exists, ForAll, Not
from sinergy.model.problem import Fact, Problem


def run(enc: Encoding, text: str):
    return Simulator(enc).trace(enc.parse_program(text))


def test_skipped_step_changes_nothing_and_is_not_in_the_plan(fig3):
    sim = Simulator(fig3)
    prog = fig3.parse_program("(move-briefcase (take-out t2) t2)")
    trace = sim.trace(prog)
    assert [s.applied for s in trace.steps] == [False, True]
    assert [fig3.action_text(c, o) for c, o in sim.plan(prog)] == ["(move-briefcase b1 l2)"]
    assert sim.evaluate(prog).length == 1
    # the skipped take-out left the state as it was: o2 still at l3, in no briefcase
    world = sim.world
    names = fig3.task.object_id
    at = fig3.task.domain.predicates["at"]
    inside = fig3.task.domain.predicates["in"]
    assert world.is_fact(at, names["o2"], names["l3"])
    assert world.value(inside, names["o2"]) is None


def test_every_operator_returns_its_first_argument(fig3):
    # (move-briefcase (put-in t1 t2) t2): move-briefcase receives t1, the value put-in returned
    trace = run(fig3, "(move-briefcase (put-in t1 t2) t2)")
    assert trace.calls == [(fig3.code_of["put-in"], (0, 1)), (fig3.code_of["move-briefcase"], (0, 1))]


def test_fast_and_traced_evaluations_agree(fig3):
    sim = Simulator(fig3)
    for text in ["(take-out (put-in t1 t2))", "(move-briefcase (put-in t1 t2) t2)", "(take-out (take-out t2))"]:
        prog = fig3.parse_program(text)
        assert sim.evaluate(prog) == sim.trace(prog).evaluation


def test_fitness_is_weighted_sum_of_predicate_functions():
    d = Domain("w")

    @d.concept
    class Item(Object): ...

    def half(w: World, goals) -> float:
        return 0.5 * sum(1 for (x,) in goals if not w.is_fact(red, x))

    red = d.predicate("red", Item, weight=3.0, fitness=half)
    d.predicate("blue", Item, weight=2.0)

    @d.operator
    def paint(w: World, x: Item) -> bool:
        if w.is_fact(red, x):
            return False
        w.add_fact(red, x)
        return True

    p = Problem(
        "p",
        "w",
        (("a", "item"), ("b", "item")),
        (),
        And((Atom("red", ("a",)), Atom("red", ("b",)), Atom("blue", ("a",)))),
    )
    enc = Encoding(compile_task(d, p))
    sim = Simulator(enc)
    ev = sim.evaluate(enc.parse_program("(paint t1)"))
    # red: 3 * 0.5 * 1 unsatisfied (b) ; blue: 2 * 1 unsatisfied
    assert ev.fitness == pytest.approx(3 * 0.5 + 2 * 1)
    assert not ev.solved


def _quantified_domain():
    d = Domain("q")

    @d.concept
    class Box(Object): ...

    @d.concept
    class Room(Object): ...

    inroom = d.predicate("in", Box, Room)
    opened = d.predicate("open", Box)

    def unopened(w: World, b: int) -> bool:
        return not w.is_fact(opened, b)

    @d.operator
    def put(w: World, b: Box, r: Room) -> bool:
        # a disjunctive precondition with exists: some box still closed, or b not yet in r
        if w.is_fact(inroom, b, r) and not w.exists(Box, unopened):
            return False
        for old in w.values(inroom, b):
            w.delete_fact(inroom, b, old)
        w.add_fact(inroom, b, r)
        return True

    @d.operator("open-all")
    def open_all(w: World, b: Box, r: Room) -> bool:
        # a universal precondition and a quantified effect: every box must be in r (b with them)
        if not w.for_all(Box, lambda w, b, r: w.is_fact(inroom, b, r), r):
            return False
        w.for_all(Box, lambda w, b: w.add_fact(opened, b) or True)
        return True

    return d


def test_forall_and_exists_inside_operators_and_in_goals():
    d = _quantified_domain()
    objects = (("b1", "box"), ("b2", "box"), ("r1", "room"), ("r2", "room"))
    goal = And((ForAll((("?b", "box"),), Atom("open", ("?b",))), Exists((("?r", "room"),), Atom("in", ("b1", "?r")))))
    p = Problem("p", "q", objects, (Fact("in", ("b1", "r1")),), goal)
    enc = Encoding(compile_task(d, p))
    sim = Simulator(enc)
    # n = lcm(2, 2) = 2: t1 -> b1/r1, t2 -> b2/r2
    assert sim.evaluate(enc.parse_program("(open-all t1 t1)")).fitness == 2  # b2 not in r1: skipped
    ev = sim.evaluate(enc.parse_program("(open-all (put t2 t1) t1)"))  # put b2 r1, then open all in r1
    assert ev.solved and ev.fitness == 0 and ev.length == 2
    check = validate_plan(enc.task, [("put", ("b2", "r1")), ("open-all", ("b2", "r1"))])
    assert check.valid


def test_negative_and_disjunctive_goals():
    d = _quantified_domain()
    objects = (("b1", "box"), ("r1", "room"), ("r2", "room"))
    goal = And((Not(Atom("in", ("b1", "r1"))),))
    p = Problem("p", "q", objects, (Fact("in", ("b1", "r1")),), goal)
    enc = Encoding(compile_task(d, p))
    sim = Simulator(enc)
    assert sim.evaluate(enc.parse_program("(open-all t1 t1)")).fitness == 1
    ev = sim.evaluate(enc.parse_program("(put t1 t2)"))
    assert ev.solved


def test_operator_that_raises_gets_worst_fitness_and_is_reported():
    d = Domain("boom")

    @d.concept
    class Thing(Object): ...

    flag = d.predicate("flag", Thing)

    @d.operator
    def explode(w: World, x: Thing) -> bool:
        if w.name(x) == "bad":
            raise ZeroDivisionError("kaboom")
        w.add_fact(flag, x)
        return True

    p = Problem("p", "boom", (("good", "thing"), ("bad", "thing")), (), Atom("flag", ("good",)))
    enc = Encoding(compile_task(d, p))
    sim = Simulator(enc)
    with pytest.warns(SinergyWarning) as caught:
        ev = sim.evaluate(enc.parse_program("(explode (explode t2))"))
    assert ev.raised and ev.fitness == float("inf") and not ev.solved
    (warning,) = caught  # said once, however many programs raise
    assert "operator (explode bad)" in str(warning.message) and "ZeroDivisionError: kaboom" in str(warning.message)
    with warnings.catch_warnings():
        warnings.simplefilter("error", SinergyWarning)
        assert sim.evaluate(enc.parse_program("(explode (explode t2))")).raised
    assert sim.evaluate(enc.parse_program("(explode t1)")).solved  # the run goes on


@pytest.mark.parametrize("bug", ["returns-none", "changes-then-false"])
def test_operator_contract_violations_are_domain_errors(bug):
    d = Domain("bug")

    @d.concept
    class Thing(Object): ...

    flag = d.predicate("flag", Thing)

    if bug == "returns-none":

        @d.operator
        def touch(w: World, x: Thing) -> bool:
            w.add_fact(flag, x)
            return None  # type: ignore[return-value]

    else:

        @d.operator
        def touch(w: World, x: Thing) -> bool:
            w.add_fact(flag, x)
            return False

    p = Problem("p", "bug", (("a", "thing"),), (), Atom("flag", ("a",)))
    enc = Encoding(compile_task(d, p))
    with pytest.raises(OperatorError, match="touch"):
        Simulator(enc).evaluate(enc.parse_program("(touch t1)"))


def test_static_predicates_live_outside_the_state():
    d = Domain("s")

    @d.concept
    class Node(Object): ...

    edge = d.predicate("edge", Node, Node, static=True)
    here = d.predicate("here", Node)

    @d.operator
    def go(w: World, a: Node, b: Node) -> bool:
        if not (w.is_fact(here, a) and w.is_fact(edge, a, b)):
            return False
        w.delete_fact(here, a)
        w.add_fact(here, b)
        return True

    nodes = tuple((f"n{i}", "node") for i in range(3))
    p = Problem(
        "p",
        "s",
        nodes,
        (Fact("edge", ("n0", "n1")), Fact("edge", ("n1", "n2")), Fact("here", ("n0",))),
        Atom("here", ("n2",)),
    )
    task = compile_task(d, p)
    assert task.n_facts == 3  # only `here` is in the state
    enc = Encoding(task)
    # n = 3: t1 -> n0, t2 -> n1, t3 -> n2. Innermost (go n0 n1) applies and returns t1; the
    # middle (go n2 n0) is skipped and returns t3; the outer call is (go n1 n2).
    sim = Simulator(enc)
    ev = sim.evaluate(enc.parse_program("(go t2 (go t3 (go t1 t2)))"))
    assert ev.solved and ev.length == 2
    assert task.world().value(edge, 1) == 2


def test_a_python_domain_file_loaded_by_path(tmp_path, run_cli):
    domain_file = tmp_path / "lamps.py"
    domain_file.write_text(
        textwrap.dedent('''
        from sinergy import Domain, Object, World

        domain = Domain("lamps")

        @domain.concept
        class Lamp(Object):
            """A lamp."""

        lit = domain.predicate("lit", Lamp)

        @domain.operator("light-from")
        def light_from(w: World, lamp: Lamp, other: Lamp) -> bool:
            """Light a lamp from another lamp that is lit."""
            if w.is_fact(lit, lamp) or not w.is_fact(lit, other):
                return False
            w.add_fact(lit, lamp)
            return True
    ''')
    )
    problem = tmp_path / "p.pddl"
    problem.write_text(
        "(define (problem p) (:domain lamps) (:objects a b c - lamp) (:init (lit b))"
        " (:goal (forall (?l - lamp) (lit ?l))))"
    )
    code, out, err = run_cli("solve", str(domain_file), str(problem), "--seed", "3", "--generations", "50")
    assert code == 0, err
    lines = out.strip().splitlines()
    assert len(lines) == 3 and all(line.startswith("(light-from ") for line in lines[:-1])
    assert {line.split()[1] for line in lines[:-1]} == {"a", "c"}
    assert lines[-1] == "; cost = 2 (unit cost)"


def test_an_object_of_the_wrong_type_is_refused(briefcase):
    p = Problem(
        "p",
        "briefcase",
        (("o1", "obj"), ("b1", "briefcase")),
        (Fact("at", ("o1", "b1"), 4),),
        Atom("at", ("o1", "b1")),
        source="p.pddl",
    )
    message = r"p.pddl:4: object b1 is of type briefcase, but predicate at wants a location"
    with pytest.raises(InputError, match=message):
        compile_task(briefcase, p)


def test_prog2_connective_sequences_zero_ary_operators_and_is_no_step():
    d = Domain("counter")

    @d.concept
    class Lamp(Object): ...

    lit = d.predicate("lit", Lamp)

    @d.operator("light-all")
    def light_all(w: World) -> bool:
        if all(w.is_fact(lit, x) for x in w.objects(Lamp)):
            return False
        for x in w.objects(Lamp):
            w.add_fact(lit, x)
        return True

    @d.operator("dark-all")
    def dark_all(w: World) -> bool:
        if not any(w.is_fact(lit, x) for x in w.objects(Lamp)):
            return False
        for x in w.objects(Lamp):
            w.delete_fact(lit, x)
        return True

    p = Problem("p", "counter", (("a", "lamp"),), (), Atom("lit", ("a",)))
    enc = Encoding(compile_task(d, p), connectives=("prog2",))
    assert enc.n_terminals == 0 and [enc.operators[c].name for c in enc.functions] == ["prog2"]
    sim = Simulator(enc)
    prog = enc.parse_program("(prog2 (prog2 (light-all) (dark-all)) (light-all))")
    ev = sim.evaluate(prog)
    assert ev.solved and ev.length == 3
    trace = sim.trace(prog)
    assert [enc.operators[c].name for c, _ in trace.calls] == ["light-all", "dark-all", "light-all"]
    assert enc.program_text(prog) == "(prog2 (prog2 (light-all) (dark-all)) (light-all))"
    with pytest.raises(InputError, match="unknown connective"):
        Encoding(compile_task(d, p), connectives=("progn",))


def test_validation_handles_predicates_without_arguments():
    d = Domain("flags")

    @d.concept
    class Thing(Object):
        pass

    flag = d.predicate("flag")
    done = d.predicate("done", Thing)

    @d.operator("mark")
    def mark(w: World, t: Thing) -> bool:
        if not w.is_fact(flag) or w.is_fact(done, t):
            return False
        w.delete_fact(flag)
        w.add_fact(done, t)
        return True

    problem = Problem("f1", "flags", (("a", "thing"),), (Fact("flag", ()),), Atom("done", ("a",)))
    task = compile_task(d, problem)
    assert validate_plan(task, [("mark", ("a",))]).valid
    check = validate_plan(task, [("mark", ("a",)), ("mark", ("a",))])
    assert not check.valid and check.failed_step == 2
