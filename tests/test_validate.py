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
from sinergy.model.problem import Problem
from sinergy.solving.load import load

from .conftest import shared_path
from .test_binding import _hooked_domain, _tokens_problem


def _lamps(behaviour: str) -> tuple[Domain, Problem]:
    """Three lamps, ``light`` turns one on; lit already, it fails after changing the world
    (``dirty``: the next lamp lit), after an add and a delete that cancel out (``undone``), or
    cleanly (``clean``)."""
    d = Domain("lamps")

    @d.concept
    class Lamp(Object): ...

    lit = d.predicate("lit", Lamp)

    @d.operator("light")
    def light(w: World, lamp: Lamp) -> bool:
        if w.is_fact(lit, lamp):
            others = [x for x in w.objects(Lamp) if not w.is_fact(lit, x)]
            if behaviour == "dirty" and others:
                w.add_fact(lit, others[0])
            elif behaviour == "undone" and others:
                w.add_fact(lit, others[0])
                w.delete_fact(lit, others[0])
            return False
        w.add_fact(lit, lamp)
        return True

    goal = And(tuple(Atom("lit", (f"l{i}",)) for i in range(3)))
    return d, Problem("p", "lamps", tuple((f"l{i}", "lamp") for i in range(3)), (), goal)


def test_a_step_that_changes_the_world_and_fails_is_caught_one_that_undoes_its_changes_is_refused():
    good = [("light", (f"l{i}",)) for i in range(3)]
    for behaviour in ("clean", "dirty", "undone"):
        task = compile_task(*_lamps(behaviour))
        assert validate_plan(task, good).valid
        check = validate_plan(task, [good[0], good[0]])  # l0 is lit: refused
        assert not check.valid and check.failed_step == 2
        if behaviour == "dirty":
            assert check.reason == "step 2 (light l0): operator changed the world but reported failure"
        else:  # no change in the end: the refusal itself
            assert check.reason == "step 2 (light l0): preconditions do not hold"


def test_the_look_up_tables_answer_as_a_scan_of_the_facts_whenever_first_read():
    """values()/subjects() of each predicate, read before, between and after random adds and
    deletes (a predicate's table is built at its first read, from the facts then), equal a scan
    of the facts."""
    task = compile_task(_hooked_domain(False), _tokens_problem())  # tokens on slots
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
