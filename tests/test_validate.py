"""The plan validator (sinergy.check.validate): its reference world's look-up tables, built per
predicate when first read, answer as a scan of its facts does whenever they are read; a step that
changes the world and then reports failure is caught without a copy of the facts per step; and
an invalid plan is refused with its step and reason on the 100x100 PDDL grid."""

from __future__ import annotations

import random

from sinergy import Domain, Object, World
from sinergy.check.validate import ReferenceWorld, validate_plan
from sinergy.compile import compile_task
from sinergy.model.formulas import And, Atom
from sinergy.model.problem import Fact, Problem
from sinergy.solving.load import load

from .conftest import shared_path


def _tokens(behaviour: str) -> Domain:
    """Tokens on slots; ``place`` fails after changing the world (``dirty``), after an add and a
    delete that cancel out (``undone``), or cleanly (``clean``) when the slot is not free."""
    d = Domain("tokens")

    @d.concept
    class Slot(Object): ...

    @d.concept
    class Token(Object): ...

    on = d.predicate("on", Token, Slot)
    free = d.predicate("free", Slot)

    @d.operator("place")
    def place(w: World, t: Token, s: Slot) -> bool:
        if not w.is_fact(free, s) or w.value(on, t) is not None:
            if behaviour == "dirty":
                w.add_fact(free, s)
            elif behaviour == "undone":
                w.add_fact(on, t, s)
                w.delete_fact(on, t, s)
            return False
        w.delete_fact(free, s)
        w.add_fact(on, t, s)
        return True

    return d


def _problem() -> Problem:
    objects = tuple((f"t{i}", "token") for i in range(3)) + tuple((f"s{i}", "slot") for i in range(5))
    init = tuple(Fact("free", (f"s{i}",)) for i in (1, 3, 4))
    goal = And(tuple(Atom("on", (f"t{i}", f"s{j}")) for i, j in ((0, 1), (1, 3), (2, 4))))
    return Problem("p", "tokens", objects, init, goal)


def test_a_step_that_changes_the_world_and_fails_is_caught_one_that_undoes_its_changes_is_refused():
    good = [("place", ("t0", "s1")), ("place", ("t1", "s3")), ("place", ("t2", "s4"))]
    for behaviour in ("clean", "dirty", "undone"):
        task = compile_task(_tokens(behaviour), _problem())
        assert validate_plan(task, good).valid
        check = validate_plan(task, [good[0], ("place", ("t1", "s1"))])  # s1 is taken: refused
        assert not check.valid and check.failed_step == 2
        if behaviour == "dirty":
            assert check.reason == "step 2 (place t1 s1): operator changed the world but reported failure"
        else:  # no change in the end: the refusal itself
            assert check.reason == "step 2 (place t1 s1): preconditions do not hold"


def test_the_look_up_tables_answer_as_a_scan_of_the_facts_whenever_first_read():
    """values()/subjects() of each predicate, read before, between and after random adds and
    deletes (a predicate's table is built at its first read, from the facts then), equal a scan
    of the facts."""
    task = compile_task(_tokens("clean"), _problem())
    on, free = task.domain.predicates["on"], task.domain.predicates["free"]
    tokens, slots = list(task.objects("token")), list(task.objects("slot"))
    rng = random.Random(5)
    for first_read in range(0, 60, 10):
        world = ReferenceWorld(task)
        for step in range(60):
            if step >= first_read:
                for t in tokens:
                    expected = sorted(s for s in slots if ("on", task.names[t], task.names[s]) in world.facts)
                    assert world.values(on, t) == expected
                for s in slots:
                    expected = sorted(t for t in tokens if ("on", task.names[t], task.names[s]) in world.facts)
                    assert world.subjects(on, s) == expected
                assert world.subjects(free) == sorted(s for s in slots if ("free", task.names[s]) in world.facts)
            t, s = rng.choice(tokens), rng.choice(slots)
            change = rng.choice([world.add_fact, world.delete_fact])
            if rng.random() < 0.5:
                change(on, t, s)
            else:
                change(free, s)


def test_an_invalid_plan_on_the_large_grid_is_refused_at_its_step():
    """rnp-5 (100x100, no blocks): the optimal plan up and across is valid; the same plan with a
    move into the grid's edge, or one step short, is not."""
    loaded = load(str(shared_path("paper/domains/rnp.pddl")), str(shared_path("paper/rnp/rnp-5.pddl")))
    task = loaded.task
    plan = [("move-north", (f"c0-{y}", f"c0-{y + 1}")) for y in range(99)]
    plan += [("move-east", (f"c{x}-99", f"c{x + 1}-99")) for x in range(99)]
    assert validate_plan(task, plan).valid
    edge = [*plan[:99], ("move-north", ("c0-99", "c1-99")), *plan[99:]]  # (north c0-99 c1-99) is no fact
    check = validate_plan(task, edge)
    assert check.reason == "step 100 (move-north c0-99 c1-99): precondition (north c0-99 c1-99) is false"
    short = validate_plan(task, plan[:-1])
    assert not short.valid and short.failed_step is None and "(robot-at c99-99)" in (short.reason or "")
