"""The heuristics layer: the compiled core against the pure-Python reference, disjunctions relaxed
exactly (dead ends seen), h_max, the registry, and the dead ends the local search prunes."""

from __future__ import annotations

import itertools
import os
import random
import sys
import types
import warnings
from array import array
from functools import cache
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sinergy.compile import compile_task
from sinergy.errors import InputError, SinergyWarning
from sinergy.gp.encoding import Encoding
from sinergy.gp.local import LocalSearch
from sinergy.gp.settings import Settings
from sinergy.gp.simulator import Simulator
from sinergy.heuristics import ground, registry
from sinergy.heuristics.evaluator import HeuristicEvaluator
from sinergy.heuristics.goals import GoalEvaluator
from sinergy.heuristics.ground import ADD, FF, MAX, Reference, RelaxedTask
from sinergy.io.pddl import parse_domain_text, parse_problem_text
from sinergy.solving.load import load

from .conftest import shared_path

AXIOMS = Path(__file__).parent / "data" / "axioms"

TASKS = [
    ("ipc/gripper/domain.pddl", "ipc/gripper/prob04.pddl"),
    ("ipc/logistics00/domain.pddl", "ipc/logistics00/probLOGISTICS-5-0.pddl"),
    ("ipc/sokoban-sat08-strips/domain.pddl", "ipc/sokoban-sat08-strips/p01.pddl"),
    ("ipc/miconic-fulladl/domain.pddl", "ipc/miconic-fulladl/f2-0.pddl"),
    ("ipc/assembly/domain.pddl", "ipc/assembly/prob02.pddl"),
    ("ipc/schedule/domain.pddl", "ipc/schedule/probschedule-2-0.pddl"),
    ("paper/domains/bp-adl.pddl", "paper/bp-adl/bp-4.pddl"),
    ("paper/domains/rnp.pddl", "paper/rnp/rnp-3.pddl"),
]

DERIVED = [  # tasks with derived predicates: their rules are units of no action (-1), of cost 0
    (str(AXIOMS / "blocks-domain.pddl"), str(AXIOMS / "blocks-4.pddl")),
    (str(AXIOMS / "blocks-domain.pddl"), str(AXIOMS / "blocks-6.pddl")),
    (str(AXIOMS / "power-domain.pddl"), str(AXIOMS / "power-1.pddl")),
]

ALL = TASKS + DERIVED


@cache
def _loaded(index: int):
    domain, problem = ALL[index]
    if index < len(TASKS):
        domain, problem = str(shared_path(domain)), str(shared_path(problem))
    loaded = load(domain, problem)
    relaxed = RelaxedTask(loaded.task)
    return loaded, relaxed, LocalSearch(loaded.encoding, Simulator(loaded.encoding, fitness="goals"))


def _walk(local: LocalSearch, rng: random.Random, steps: int) -> bytes:
    """The state a random walk of ``steps`` applicable actions from the initial state ends in."""
    world = local.world
    world.reset()
    state, cost = bytes(world.facts), world.cost
    for _ in range(steps):
        children = local.successors(state, cost)
        if not children:
            break
        _, state, cost, _ = rng.choice(children)
    return state


def _everything(core, facts, goals, kind):
    helpful: set[int] = set()
    plan: set[int] = set()
    return core.evaluate(facts, goals, kind, helpful, plan), helpful, plan


def _needs_core():
    if ground.compiled_core() is None:
        pytest.skip("the compiled core is not built (CI builds it and asserts so)")


def test_ci_builds_the_compiled_core_and_uses_it():
    """In CI the C extension must have been built by `pip install -e .` and be what RelaxedTask
    runs on, so that the comparisons below really test the C."""
    if os.environ.get("CI") != "true":
        pytest.skip("CI only (outside CI an install without a compiler falls back to the reference)")
    core = ground.compiled_core()
    assert core is not None and core.__module__ == "sinergy.heuristics._relaxed"
    _, relaxed, _ = _loaded(0)
    assert isinstance(relaxed.core, core) and relaxed.core is not relaxed.reference


@pytest.mark.parametrize("index", range(len(ALL)), ids=[p.rsplit("/", 1)[-1] for _, p in ALL])
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), steps=st.integers(0, 40), subset=st.booleans())
def test_the_compiled_core_gives_the_references_values_helpful_facts_and_relaxed_plans(index, seed, steps, subset):
    _needs_core()
    loaded, relaxed, local = _loaded(index)
    rng = random.Random(seed)
    facts = relaxed.state(_walk(local, rng, steps))  # with its not- facts (if any)
    goals = [f for _, _, fids in loaded.task.goal.groups for f in fids]
    if subset:  # some of the goals, repeated, and facts of no goal
        goals = [rng.randrange(len(facts)) for _ in range(rng.randrange(1, 6))] + goals[: rng.randrange(len(goals) + 1)]
    for kind in (ADD, MAX, FF):
        assert _everything(relaxed.core, facts, goals, kind) == _everything(relaxed.reference, facts, goals, kind)


@pytest.mark.parametrize("index", range(len(ALL)), ids=[p.rsplit("/", 1)[-1] for _, p in ALL])
def test_the_compiled_build_prunes_and_lays_out_the_units_as_the_reference(index):
    """The compiled core's build (reachability, relevance, the flat tables) gives the tables the
    Python reference's _prune and _index give, array by array, and the same actions."""
    _needs_core()
    loaded, relaxed, _ = _loaded(index)
    reference = RelaxedTask(loaded.task, compiled=False)
    assert isinstance(reference.core, Reference) and not isinstance(relaxed.core, Reference)
    assert relaxed.actions == reference.actions and relaxed.tables.n_facts == reference.tables.n_facts
    for name in ground._Tables.LAID_OUT:
        assert getattr(relaxed.tables, name) == getattr(reference.tables, name), name


def test_the_compiled_build_refuses_bad_units():
    _needs_core()
    build = ground._compiled_build()
    assert build is not None
    assert build([(0, (0,), (1,))], 2, b"\1\0", [1])[0] == array("i", [0]).tobytes()
    assert build([(0, (1,), (0,))], 2, b"\1\0", [0])[0] == b""  # not reachable: pruned
    with pytest.raises(ValueError, match="fact 2 out of range"):
        build([(0, (2,), (1,))], 2, b"\1\0", [1])
    with pytest.raises(TypeError, match="a unit is"):
        build([(0, [0], (1,))], 2, b"\1\0", [1])
    with pytest.raises(ValueError, match="an initial state of 1 facts, 2 expected"):
        build([], 2, b"\1", [])
    with pytest.raises(IndexError, match="goal fact 5 out of range"):
        build([], 2, b"\1\0", [5])


@pytest.mark.parametrize("index", range(len(TASKS)), ids=[p.rsplit("/", 1)[-1] for _, p in TASKS])
def test_hmax_is_at_most_hadd_and_ff_and_infinite_together(index):
    loaded, relaxed, local = _loaded(index)
    rng = random.Random(index)
    goals = [f for _, _, fids in loaded.task.goal.groups for f in fids]
    for _ in range(10):
        facts = _walk(local, rng, rng.randrange(30))
        h_max, h_add, h_ff = relaxed.h_max(facts, goals), relaxed.h_add(facts, goals), relaxed.h_ff(facts, goals)
        assert h_max <= h_ff <= h_add or h_max == h_ff == h_add == float("inf")
        assert (h_max == 0) == all(facts[g] for g in goals)


def test_the_core_refuses_bad_input():
    _needs_core()
    _, relaxed, _ = _loaded(0)
    n = relaxed.tables.n_facts
    with pytest.raises(ValueError, match="facts"):
        relaxed.core.evaluate(bytes(n - 1), [0])
    with pytest.raises(IndexError):
        relaxed.core.evaluate(bytes(n), [n])
    with pytest.raises(TypeError):
        relaxed.core.evaluate(bytes(n), [0], FF, [], None)  # helpful must be a set
    core = ground.compiled_core()
    assert core is not None
    args = list(relaxed.tables.arguments())
    args[4] = type(args[4])("i", [n + 5])  # a precondition fact out of range
    with pytest.raises(ValueError, match="out of range|offsets"):
        core(*args)


def test_without_the_compiled_core_the_reference_runs_with_one_warning(monkeypatch):
    monkeypatch.setattr(ground, "_core", [])
    monkeypatch.setitem(sys.modules, "sinergy.heuristics._relaxed", None)  # import fails
    loaded = load(str(shared_path(TASKS[0][0])), str(shared_path(TASKS[0][1])))
    with pytest.warns(SinergyWarning, match="not built"):
        relaxed = RelaxedTask(loaded.task)
    assert isinstance(relaxed.core, Reference)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert isinstance(RelaxedTask(loaded.task).core, Reference)  # said once only
    goals = [f for _, _, fids in loaded.task.goal.groups for f in fids]
    assert relaxed.h_ff(loaded.task.init, goals) == RelaxedTask(loaded.task, compiled=False).h_ff(
        loaded.task.init, goals
    )


PIT = """
(define (domain pit) (:requirements :strips :typing :disjunctive-preconditions)
  (:types cell)
  (:predicates (at ?c - cell) (next ?a ?b - cell) (pit ?c - cell) (lit ?c - cell) (warm ?c - cell) (done))
  (:action go :parameters (?from ?to - cell)
    :precondition (and (at ?from) (next ?from ?to) (not (pit ?from)))
    :effect (and (not (at ?from)) (at ?to)))
  (:action light :parameters (?c - cell) :precondition (and (at ?c) (not (pit ?c))) :effect (lit ?c))
  (:action heat :parameters (?c - cell) :precondition (and (at ?c) (not (pit ?c))) :effect (warm ?c))
  (:action finish :parameters (?c - cell)
    :precondition (and (at ?c) (or (lit ?c) (warm ?c)))
    :effect (done)))
"""


def pit(extra: str = "") -> Encoding:
    """c1 - c2 - c3 and a pit p beside c1 (one way in, none out, nothing to do there); the goal:
    (done), which needs a cell lit or warm, and (at c3)."""
    problem = parse_problem_text(
        "(define (problem p) (:domain pit) (:objects c1 c2 c3 p - cell)"
        f" (:init (at c1) (next c1 c2) (next c2 c1) (next c2 c3) (next c3 c2) (next c1 p) (pit p) {extra})"
        " (:goal (and (done) (at c3))))"
    )
    return Encoding(compile_task(parse_domain_text(PIT), problem))


def _state(task, *atoms: tuple[str, ...]) -> bytes:
    facts = bytearray(task.init)
    for f in (task.fact_id(task.domain.predicates["at"], (task.object_id["c1"],)),):
        facts[f] = 0
    for name, *args in atoms:
        facts[task.fact_id(task.domain.predicates[name], tuple(task.object_id[a] for a in args))] = 1
    return bytes(facts)


def test_a_disjunction_is_relaxed_exactly_each_way_its_own_unit():
    task = pit().task
    relaxed = RelaxedTask(task)
    done = task.fact_id(task.domain.predicates["done"], ())
    finishes = [u for u in relaxed.units if relaxed.actions[u[0]].startswith("(finish")]
    assert len(finishes) == 3 * 2  # each cell but the pit, lit or warm
    # from c1: light c1 (or heat it), finish
    assert (
        relaxed.h_add(task.init, [done]) == 2.0 == relaxed.h_ff(task.init, [done]) == relaxed.h_max(task.init, [done])
    )
    # in the pit nothing is reachable: the relaxation sees the dead end (the over-approximation
    # of before, which needed only (at ?c) — what both ways share — reached (done) at once)
    in_pit = _state(task, ("at", "p"))
    assert relaxed.h_add(in_pit, [done]) == float("inf") == relaxed.h_max(in_pit, [done])


def test_past_the_cap_a_disjunction_needs_what_all_its_ways_need(monkeypatch):
    monkeypatch.setattr(ground, "MAX_ALTERNATIVES", 1)
    task = pit().task
    relaxed = RelaxedTask(task)
    done = task.fact_id(task.domain.predicates["done"], ())
    assert relaxed.h_add(_state(task, ("at", "p")), [done]) == 1.0  # finish needs (at p) only


def test_ways_needing_more_than_another_are_dropped():
    a, b, c = frozenset({1}), frozenset({1, 2}), frozenset({3})
    assert ground._minimal([b, a, c, a]) == (a, c)
    assert ground._both((a, c), (frozenset({2}),)) == (b, frozenset({2, 3}))
    assert ground._either([(), (a,)]) == (a,)


def test_the_evaluator_reports_dead_ends_and_the_local_search_prunes_them():
    enc = pit()
    task = enc.task
    goal = HeuristicEvaluator(task, "hff", GoalEvaluator(task.goal))
    world = task.world()
    h, solved = goal.evaluate(world)
    assert not solved and not goal.dead_end and h == 4.0  # light c1, finish c1, go c2, go c3
    world.reset(_state(task, ("at", "p")))
    h, _ = goal.evaluate(world)
    assert goal.dead_end and h < float("inf")  # GP still ranks it (a penalty per unreachable atom)
    local = LocalSearch(enc, Simulator(enc, fitness="hff"))
    world.reset()
    children = list(local._children(bytes(world.facts), 0.0, set()))
    names = {local.encoding.operators[code].name + str(objects) for (code, objects), *_ in children}
    p = task.object_id["p"]
    assert not any(objects == (task.object_id["c1"], p) for (_, objects), *_ in children), names
    assert children  # the way on (go c2, light c1) is kept
    counted = list(local._children(bytes(world.facts), 0.0, set(), goal=GoalEvaluator(task.goal)))
    assert len(counted) == len(children) + 1  # the goal count's own search sees no dead end


def test_a_climb_never_commits_to_a_dead_end():
    enc = pit()
    local = LocalSearch(enc, Simulator(enc, fitness="hff"))
    world = local.world
    world.reset()
    climb = local.climb(bytes(world.facts), 0.0, local.goal.evaluate(world)[0], budget=200)
    assert climb.solved
    p = enc.task.object_id["p"]
    assert all(p not in objects for _, objects in climb.steps)


def test_the_registry_names_every_fitness_and_the_front_ends_read_it(capsys):
    assert registry.names() == ("auto", "goals", "hadd", "hff", "hmax") == registry.FITNESS
    from sinergy.gp.fitness import FITNESS

    assert FITNESS == registry.FITNESS
    for name in registry.REGISTRY:
        entry = registry.REGISTRY[name]
        assert entry.description and isinstance(entry.cls, type)
        Settings(fitness=name)
    with pytest.raises(ValueError, match="fitness must be one of auto, goals, hadd, hff, hmax"):
        Settings(fitness="hfff")
    with pytest.raises(ValueError, match="registered already"):
        registry.register(registry.REGISTRY["hff"])
    from sinergy.app.cli import main

    with pytest.raises(SystemExit) as exit_:
        main(["solve", "briefcase", "fig3", "--fitness", "nope"])
    assert exit_.value.code == 2 and "'hff', 'hmax')" in capsys.readouterr().err


def test_hmax_is_a_fitness_of_its_own():
    task = pit().task
    found = registry.fitness_of(task, "hmax")
    assert isinstance(found, HeuristicEvaluator) and found.kind == "hmax" and not found.ff
    world = task.world()
    assert found.evaluate(world) == (2.0, False)  # h_max of (done) 2, of (at c3) 2: the costlier
    assert found.helpful(world) == set()
    with pytest.raises(InputError, match="unknown fitness"):
        registry.fitness_of(task, "hfff")


def test_auto_falls_back_to_the_lifted_relaxation_where_it_exists(monkeypatch):
    task = pit().task
    monkeypatch.setattr(ground, "MAX_BINDINGS", 1)  # the ground relaxed task is "too large"

    class LiftedRelaxation:
        actions: list[str] = []

        def __init__(self, task):
            self.task = task

        def h_add(self, facts, goals, *, ff=False, helpful=None):
            return 7.0

    lifted = types.ModuleType("sinergy.heuristics.lifted")
    lifted.LiftedRelaxation = LiftedRelaxation  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "sinergy.heuristics.lifted", lifted)
    with pytest.warns(SinergyWarning, match="ground h_FF refused: .*the lifted relaxation instead"):
        found = registry.fitness_of(task, "auto")
    assert isinstance(found, HeuristicEvaluator) and isinstance(found.relaxed, LiftedRelaxation)
    assert found.evaluate(task.world()) == (7.0, False)  # the lifted relaxation's h_FF of the goal atoms
    assert found.penalty == len(task.init) + 1  # no ground actions listed
    monkeypatch.setitem(sys.modules, "sinergy.heuristics.lifted", None)  # no such module
    with pytest.warns(SinergyWarning, match="no h_FF fitness"):
        assert isinstance(registry.fitness_of(task, "auto"), GoalEvaluator)


def test_the_unified_planning_engine_reads_the_fitness_names_from_the_registry():
    pytest.importorskip("unified_planning")
    from unified_planning.exceptions import UPUsageError

    from sinergy.up import SinergyEngine

    assert SinergyEngine(fitness="hmax").params["fitness"] == "hmax"
    with pytest.raises(UPUsageError, match="unknown fitness 'hfff' .*hmax"):
        SinergyEngine(fitness="hfff")


def _doubling(n: int) -> ground._Tables:
    """Facts x0, y0 … xn, yn: a free unit adds x0 and y0; for each i one unit needing xi and yi
    adds x(i+1), another y(i+1): h_add(xi) = 2^(i+1) - 1, past the core's bucket levels for large n."""
    units = [(0, (), (0, 1))]
    for i in range(n):
        units += [(1 + 2 * i, (2 * i, 2 * i + 1), (2 * i + 2,)), (2 + 2 * i, (2 * i, 2 * i + 1), (2 * i + 3,))]
    return _tables(2 * (n + 1), units, 2 * n + 1)


@pytest.mark.parametrize("n", [10, 20])  # costs up to 2,047; up to 2,097,151 (the heap's, past the buckets)
def test_the_core_agrees_with_the_reference_on_costs_of_any_size(n):
    _needs_core()
    core_class = ground.compiled_core()
    assert core_class is not None
    tables = _doubling(n)
    core, reference = core_class(*tables.arguments()), Reference(tables)
    state = bytes(tables.n_facts)
    for kind in (ADD, MAX, FF):
        assert _everything(core, state, [2 * n], kind) == _everything(reference, state, [2 * n], kind)
    assert core.evaluate(state, [2 * n], ADD) == 2 ** (n + 1) - 1
    assert core.evaluate(state, [2 * n], MAX) == n + 1


def _tables(n_facts: int, units: list[tuple[int, tuple[int, ...], tuple[int, ...]]], n_actions: int) -> ground._Tables:
    """Tables of hand-made (or random) units, laid out as RelaxedTask._index lays them out."""
    tables = ground._Tables(n_facts, n_actions)
    consumers: dict[int, list[int]] = {}
    for u, (a, pre, adds) in enumerate(units):
        tables.action.append(a)
        tables.pre.extend(pre)
        tables.pre_start.append(len(tables.pre))
        tables.add.extend(adds)
        tables.add_start.append(len(tables.add))
        for f in pre:
            consumers.setdefault(f, []).append(u)
    for f in range(n_facts):
        tables.consumer.extend(consumers.get(f, ()))
        tables.consumer_start.append(len(tables.consumer))
    tables.free.extend(u for u, (_, pre, _) in enumerate(units) if not pre)
    tables.consumed.extend(consumers)
    return tables


def test_rules_cost_nothing_are_no_action_and_settle_within_their_cost():
    """Facts 0-7. Action 0 (free) adds 2 and 4 at cost 1; settling 2 (before 4), rule 2 -> 3
    reaches 3 at cost 1 too, smaller than 4: settled next, so action 1 (needing 3) reaches 7
    before action 2 (needing 4) does, both at cost 2. Rules 6 -> 5 -> 1 carry action 3's fact 6
    to 1 at no cost; a rule needing nothing makes 0 hold at cost 0."""
    units = [
        (0, (), (2, 4)),
        (ground.RULE, (2,), (3,)),
        (2, (4,), (7,)),
        (1, (3,), (7,)),
        (3, (7,), (6,)),
        (ground.RULE, (6,), (5,)),
        (ground.RULE, (5,), (1,)),
        (ground.RULE, (), (0,)),
    ]
    tables = _tables(8, units, 4)
    reference = Reference(tables)
    cores = [reference]
    if ground.compiled_core() is not None:
        core_class = ground.compiled_core()
        assert core_class is not None
        cores.append(core_class(*tables.arguments()))
    state = bytes(8)
    for core in cores:
        assert core.evaluate(state, [1], ADD) == 3.0  # actions 0, 1 and 3; the rules free
        assert core.evaluate(state, [1], MAX) == 3.0
        assert core.evaluate(state, [0], ADD) == core.evaluate(state, [0], FF) == 0.0
        assert core.evaluate(state, [1, 3], ADD) == 4.0
        assert _everything(core, state, [1], FF) == (3.0, {2}, {0, 1, 3})  # action 1, not 2
        assert _everything(core, state, [3], FF) == (1.0, {2}, {0})  # 3 is a rule's: not helpful
        # 3's rule's body holds: 3 costs 0, is no step, and no action is helpful for it
        assert _everything(core, bytes([0, 0, 1, 0, 0, 0, 0, 0]), [3], FF) == (0.0, set(), set())
        # action 1 needs 3, which the state lacks (a rule reaches it): not applicable, as in FD
        assert _everything(core, bytes([0, 0, 1, 0, 0, 0, 0, 0]), [1], FF) == (2.0, set(), {1, 3})
    assert ground.compiled_core() is None or all(
        _everything(cores[1], bytes(s), g, k) == _everything(reference, bytes(s), g, k)
        for s in ([0] * 8, [0, 0, 1, 0, 0, 0, 0, 0], [0, 0, 0, 0, 1, 0, 0, 0])
        for g in ([1], [7], [0, 1, 5])
        for k in (ADD, MAX, FF)
    )


@settings(max_examples=300, deadline=None)
@given(data=st.data(), n_facts=st.integers(1, 6), n_units=st.integers(1, 30), rules=st.floats(0, 1))
def test_the_compiled_core_agrees_with_the_reference_on_random_tasks_with_rules(data, n_facts, n_units, rules):
    """Random units, a share ``rules`` of them rules (action -1, cost 0), on every state, each
    fact a goal and all of them: the same values, helpful facts and relaxed plans (ties
    included: rules reach facts at the cost being settled, of any id)."""
    _needs_core()
    core_class = ground.compiled_core()
    assert core_class is not None
    fact = st.integers(0, n_facts - 1)
    units = []
    for _ in range(n_units):
        pre = tuple(sorted(set(data.draw(st.lists(fact, max_size=2)))))
        adds = tuple(sorted(set(data.draw(st.lists(fact, min_size=1, max_size=3)))))
        rule = data.draw(st.floats(0, 1)) < rules
        units.append((ground.RULE if rule else data.draw(st.integers(0, 7)), pre, adds))
    tables = _tables(n_facts, units, 8)
    core, reference = core_class(*tables.arguments()), Reference(tables)
    actions = data.draw(st.lists(st.integers(0, 7), max_size=10))  # any order, repeats kept
    for state in itertools.product(b"\0\1", repeat=n_facts):
        for goals in [*([g] for g in range(n_facts)), list(range(n_facts))]:
            for kind in (ADD, MAX, FF):
                assert _everything(core, bytes(state), goals, kind) == _everything(reference, bytes(state), goals, kind)
        # the actions with a unit (a rule's is none) whose preconditions all hold, in the order given
        expected = [a for a in actions if any(x == a and all(state[g] for g in pre) for x, pre, _ in units)]
        assert core.applicable(bytes(state), actions) == reference.applicable(bytes(state), actions) == expected


def test_the_core_accepts_rules_but_no_other_negative_action():
    _needs_core()
    core_class = ground.compiled_core()
    assert core_class is not None
    core_class(*_tables(2, [(ground.RULE, (0,), (1,))], 0).arguments())  # a rule, no action at all
    with pytest.raises(ValueError, match="action: item 0 \\(-2\\) out of range"):
        core_class(*_tables(2, [(-2, (0,), (1,))], 1).arguments())
    core = core_class(*_tables(2, [(0, (0,), (1,))], 1).arguments())
    assert core.applicable(b"\1\0", [0, 0]) == [0, 0] and core.applicable(b"\0\0", iter([0])) == []
    with pytest.raises(IndexError, match="action 1 out of range"):
        core.applicable(b"\1\0", [1])
    with pytest.raises(ValueError, match="a state of 1 facts, 2 expected"):
        core.applicable(b"\1", [0])
