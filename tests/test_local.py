"""Local search inside GP (sinergy.gp.local): enforced hill-climbing from a program's final state,
written back into the program; redundant-action elimination; the settings that turn it on."""

from __future__ import annotations

import heapq
import json
import random
from pathlib import Path

import pytest

from sinergy.check.reference import ReferenceSimulator
from sinergy.check.validate import validate_plan
from sinergy.compile import compile_task
from sinergy.gp.encoding import Encoding
from sinergy.gp.fitness import WORST, GoalEvaluator
from sinergy.gp.heuristics import HeuristicEvaluator
from sinergy.gp.local import BEST_FIRST, CLIMB_WIDEN, COUNTED, LEAD, WIDEN, Climb, LocalSearch, eliminate
from sinergy.gp.programs import random_program
from sinergy.gp.run import Run
from sinergy.gp.settings import Settings
from sinergy.gp.simulator import Simulator
from sinergy.io.pddl import parse_domain_text, parse_problem_text
from sinergy.solving.load import load

from .conftest import shared_path

DATA = Path(__file__).parent / "data"

CORRIDOR = """
(define (domain corridor) (:requirements :strips :typing)
  (:types cell key)
  (:predicates (at ?c - cell) (next ?a ?b - cell) (key-at ?k - key ?c - cell) (holding ?k - key)
               (door ?c - cell) (open ?c - cell))
  (:action go :parameters (?from ?to - cell)
    :precondition (and (at ?from) (next ?from ?to) (not (door ?to)))
    :effect (and (not (at ?from)) (at ?to)))
  (:action pass :parameters (?from ?to - cell)
    :precondition (and (at ?from) (next ?from ?to) (door ?to) (open ?to))
    :effect (and (not (at ?from)) (at ?to)))
  (:action take :parameters (?k - key ?c - cell)
    :precondition (and (at ?c) (key-at ?k ?c))
    :effect (and (not (key-at ?k ?c)) (holding ?k)))
  (:action unlock :parameters (?k - key ?from ?to - cell)
    :precondition (and (at ?from) (next ?from ?to) (holding ?k) (door ?to))
    :effect (open ?to)))
"""


def corridor(n: int = 6, binding: str = "applicable") -> Encoding:
    """A corridor c1 … cn with the key at c2 and a locked door at c(n-1); the goal is cn."""
    cells = [f"c{i}" for i in range(1, n + 1)]
    nxt = " ".join(f"(next {a} {b}) (next {b} {a})" for a, b in zip(cells, cells[1:]))
    problem = parse_problem_text(
        f"(define (problem p) (:domain corridor) (:objects {' '.join(cells)} - cell k - key)"
        f" (:init (at c1) {nxt} (key-at k c2) (door c{n - 1})) (:goal (at c{n})))"
    )
    return Encoding(compile_task(parse_domain_text(CORRIDOR), problem), binding=binding)


def search_on(enc: Encoding, fitness: str = "hff") -> LocalSearch:
    return LocalSearch(enc, Simulator(enc, fitness=fitness))


def test_hill_climbing_from_the_initial_state_solves_the_corridor_and_writes_it_back():
    for binding in ("paper", "applicable"):
        enc = corridor(binding=binding)
        local = search_on(enc)
        world = local.world
        world.reset()
        h, _ = local.goal.evaluate(world)
        climb = local.climb(bytes(world.facts), 0.0, h, budget=200)
        assert climb.solved and climb.fitness == 0
        assert climb.rounds and climb.rounds[-1] == len(climb.steps)
        names = [enc.action_text(code, objects) for code, objects in climb.steps]
        assert names[:2] == ["(go c1 c2)", "(take k c2)"]
        assert "(unlock k c4 c5)" in names and names[-1] == "(go c5 c6)"
        # written as a program, the reference simulator runs exactly these steps and solves
        program = local.sequence(climb.steps)
        evaluation, plan, _ = ReferenceSimulator(enc).run(program)
        assert evaluation.solved
        assert [(c, o) for c, o in plan] == climb.steps


@pytest.mark.parametrize("binding", ["paper", "applicable"])
def test_a_program_written_back_runs_its_old_plan_then_the_steps_found(binding):
    enc = corridor(8, binding)
    local = search_on(enc)
    ref = ReferenceSimulator(enc)
    rng = random.Random(4)
    checked = 0
    for _ in range(40):
        program = random_program(rng, enc, 5, full=False)
        old_plan = local.simulator.plan(program)
        found, climb = local.improve(program, budget=300, max_size=10_000)
        if found is None:
            continue
        assert climb is not None and climb.steps
        evaluation, plan, _ = ref.run(found)
        kept = len(plan) - len(climb.steps)
        # the plan is a prefix of the old plan (up to its best point), then the climb
        assert 0 <= kept <= len(old_plan) and plan[:kept] == old_plan[:kept]
        assert plan[kept:] == climb.steps
        assert evaluation.solved == climb.solved
        assert Simulator(enc, fitness="hff").evaluate(found).fitness == climb.fitness
        checked += 1
    assert checked >= 10


def test_a_climb_past_the_size_cap_is_cut_after_an_improvement_unless_it_solves():
    enc = corridor(12)
    local = search_on(enc)
    world = local.world
    world.reset()
    climb = local.climb(bytes(world.facts), 0.0, local.goal.evaluate(world)[0], budget=500)
    assert climb.solved and len(climb.rounds) >= 3
    whole = local.written(None, [], climb, max_size=10_000)
    assert whole is not None
    # a solved climb is kept whole whatever the cap: a plan is never lost
    assert local.written(None, [], climb, max_size=5) == whole
    unsolved = type(climb)(climb.steps, 1.0, False, climb.evaluations, climb.rounds)
    cut = local.written(None, [], unsolved, max_size=len(whole) - 1)
    assert cut is not None and len(cut) <= len(whole) - 1
    assert len(ReferenceSimulator(enc).run(cut)[1]) in unsolved.rounds


@pytest.mark.parametrize("by", ["hff", "goals"])
def test_best_first_search_rebuilds_its_states_and_finds_the_corridors_goal(by):
    """The open list keeps each node's parent and action only: the plan it gives replays from the
    initial state to the goal, step by step, under h_FF and under the goal count alike."""
    enc = corridor(8)
    local = search_on(enc)
    world = local.world
    world.reset()
    goal = local.exact if by == "goals" else None
    start = (goal or local.goal).evaluate(world)[0]
    initial = bytes(world.facts)  # a search leaves the world in a state of its own
    found = local.best_first(initial, 0.0, start, budget=5000, goal=goal)
    assert found.solved and found.fitness == 0
    # c1 .. c8, the key at c2, the door at c7: at least the 9 steps of the shortest plan
    assert len(found.steps) >= 9
    evaluation, plan, _ = ReferenceSimulator(enc).run(local.sequence(found.steps))
    assert evaluation.solved and [(c, o) for c, o in plan] == found.steps
    # a budget too small for the goal: the way to the best state seen, which is better than the start
    short = local.best_first(initial, 0.0, start, budget=3, goal=goal)
    assert not short.solved and short.evaluations == 3
    if short.steps:
        assert short.fitness < start


def refused(local, go):
    """The program of one step refused at the initial state, (go c2 c1) from ``go`` = (go c1 c2):
    its plan is empty, and the climbs start at the initial state."""
    code, (a, b) = go
    program = local.action_program((code, (b, a)))
    assert local.simulator.plan(program) == []
    return program


def _stub(local, monkeypatch, climbs):
    """Hill-climbing that finds nothing and ends on its budget; best-first searches answered from
    ``climbs`` (by the fitness they are given: None, the simulator's; else the goal count), each
    call recorded."""
    calls = []
    monkeypatch.setattr(local, "climb", lambda f, c, h, budget, out=None: Climb([], h, False, budget, (), True))

    def best_first(facts, cost, fitness, budget, out_of_time=None, goal=None):
        calls.append(("goals" if goal is local.exact else "fitness", budget))
        return climbs["goals" if goal is local.exact else "fitness"]

    monkeypatch.setattr(local, "best_first", best_first)
    return calls


def test_under_h_ff_the_goal_count_searches_first_and_every_search_is_counted(monkeypatch):
    enc = corridor(8, "paper")  # the paper binding: a refused step stays refused
    local = search_on(enc)
    world = local.world
    world.reset()
    solution = local.best_first(bytes(world.facts), 0.0, 1.0, budget=5000, goal=local.exact)
    assert solution.solved and enc.action_text(*solution.steps[0]) == "(go c1 c2)"
    program = refused(local, solution.steps[0])
    calls = _stub(local, monkeypatch, {"goals": solution, "fitness": Climb([], 9.0, False, 11)})
    found, climb = local.improve(program, budget=7, max_size=10_000)
    # the hill-climb (7 states), then the goal count with COUNTED times the best-first budget; it
    # solved, so h_FF's best-first search did not run
    assert calls == [("goals", COUNTED * BEST_FIRST * 7)]
    assert climb is not None and climb.solved and climb.steps == solution.steps
    assert found is not None and Simulator(enc).evaluate(found).solved
    assert climb.evaluations == 1 + 7 + solution.evaluations  # the start, the hill-climb, the search
    # an unsolved goal-count search is kept when its end is no worse by h_FF; h_FF's search follows
    part = solution.steps[:3]
    h_part = local.goal.evaluate(local._at(bytes(world.facts), 0.0, part))[0]
    calls = _stub(local, monkeypatch, {"goals": Climb(part, 5.0, False, 20), "fitness": Climb([], 99.0, False, 30)})
    found, climb = local.improve(program, budget=7, max_size=10_000)
    assert [c for c, _ in calls] == ["goals", "fitness"]
    assert climb is not None and climb.steps == part and climb.fitness == h_part  # h_FF's, not the count's
    assert climb.evaluations == 1 + 7 + 20 + 1 + 30  # the end of the goal count's way evaluated by h_FF
    # the goal count's way was kept and h_FF's search did no better: from now on it searches alone
    assert local.led == LEAD == 1 and local.widened == 2
    calls = _stub(local, monkeypatch, {"goals": Climb(part, 5.0, False, 20), "fitness": Climb([], 99.0, False, 30)})
    monkeypatch.setattr(local, "climb", lambda *a, **k: pytest.fail("no hill-climb while the goal count leads"))
    found, climb = local.improve(program, budget=7, max_size=10_000)
    assert calls == [("goals", COUNTED * BEST_FIRST * 7 * 2)]
    assert climb is not None and climb.steps == part and climb.evaluations == 1 + 20 + 1
    assert found is not None and local.alone == 1 and local.widened == 4
    # when it finds nothing, h_FF's hill-climb and search run again from the same start, not it
    calls = _stub(local, monkeypatch, {"goals": Climb([], 5.0, False, 20), "fitness": Climb([], 99.0, False, 30)})
    found, climb = local.improve(program, budget=7, max_size=10_000)
    assert calls == [("goals", COUNTED * BEST_FIRST * 7 * 4), ("fitness", BEST_FIRST * 7 * 4)]
    assert found is None and local.led == 0 and local.alone == 1
    # under the goal count itself (a Python domain's fitness) there is no second search
    plain = search_on(enc, "goals")
    calls = _stub(plain, monkeypatch, {"goals": solution, "fitness": Climb([], 9.0, False, 11)})
    plain.improve(program, budget=7, max_size=10_000)
    assert [c for c, _ in calls] == ["fitness"]


def test_the_budget_widens_twofold_on_every_failed_plateau_up_to_widen(monkeypatch):
    enc = corridor(8, "paper")  # the paper binding: a refused step stays refused
    local = search_on(enc, "goals")
    world = local.world
    world.reset()
    go = local.best_first(bytes(world.facts), 0.0, 1.0, budget=5000).steps[0]
    program = refused(local, go)
    calls = _stub(local, monkeypatch, {"fitness": Climb([], 9.0, False, 11)})
    climbs = []
    for _ in range(WIDEN.bit_length() + 2):
        widened = local.widened
        found, climb = local.improve(program, budget=5, max_size=10_000)
        # nothing better found: the hill-climb's result is kept, and the start, the hill-climb (its
        # budget widened up to CLIMB_WIDEN times) and the best-first search are each counted once
        assert found is None and climb is not None
        climbs.append(climb.evaluations - 1 - 11)
        assert climbs[-1] == 5 * min(widened, CLIMB_WIDEN)
    budgets = [b for _, b in calls]
    assert budgets[:3] == [50, 100, 200]
    assert max(budgets) == BEST_FIRST * 5 * WIDEN and budgets[-1] == budgets[-2] and local.widened == WIDEN
    assert climbs[:4] == [5, 10, 20, 40] and max(climbs) == 5 * CLIMB_WIDEN < 5 * WIDEN


def test_redundant_actions_are_eliminated_and_the_plan_still_solves():
    enc = corridor()
    task = enc.task
    code = {op.name: c for c, op in enumerate(enc.operators)}
    o = task.object_id
    plan = [
        ("go", ("c1", "c2")), ("go", ("c2", "c1")), ("go", ("c1", "c2")), ("take", ("k", "c2")),
        ("go", ("c2", "c3")), ("go", ("c3", "c4")), ("unlock", ("k", "c4", "c5")), ("pass", ("c4", "c5")),
        ("go", ("c5", "c6")),
    ]  # fmt: skip
    steps = [(task.body(enc.operators[code[n]]), tuple(o[a] for a in args)) for n, args in plan]
    kept = eliminate(task, steps, GoalEvaluator(task.goal))
    assert kept is not None and [plan[i][0] for i in kept].count("go") == 4 and len(kept) == 7
    assert eliminate(task, steps[:3], GoalEvaluator(task.goal)) is None  # does not reach the goal


def test_helpful_facts_are_the_relaxed_plans_first_layer():
    enc = corridor()
    task = enc.task
    goal = HeuristicEvaluator(task, "hff", GoalEvaluator(task.goal))
    world = task.world()
    at_c2 = task.fact_id(task.domain.predicates["at"], (task.object_id["c2"],))
    # from c1 the only applicable action on the relaxed plan is the move to c2
    assert goal.helpful(world) == {at_c2}
    world.reset()
    assert HeuristicEvaluator(task, "hadd", GoalEvaluator(task.goal)).helpful(world) == set()


def test_runs_with_local_search_are_deterministic_and_solve_logistics():
    domain = shared_path("ipc/logistics00/domain.pddl")
    problem = shared_path("ipc/logistics00/probLOGISTICS-4-0.pddl")
    loaded = load(str(domain), str(problem))
    settings = Settings(population=40, generations=6, seed=2)
    a = Run(loaded.encoding, settings).run()
    b = Run(loaded.encoding, settings).run()
    assert a.program == b.program and a.evaluations == b.evaluations
    assert a.solved and a.local_search is not None and a.local_search["improvements"] >= 1
    actions = Simulator(loaded.encoding).actions(a.program)
    assert validate_plan(loaded.task, actions).valid
    # without it, the same budget leaves logistics unsolved (GP alone has nothing to select on)
    off = Run(loaded.encoding, Settings(population=40, generations=6, seed=2, local_search=0)).run()
    assert not off.solved and off.local_search is None


def test_a_user_python_domain_climbs_too():
    loaded = load(str(DATA / "gripper_user.py"), str(DATA / "gripper-user-4.pddl"))
    local = LocalSearch(loaded.encoding, Simulator(loaded.encoding))
    world = local.world
    world.reset()
    climb = local.climb(bytes(world.facts), 0.0, local.goal.evaluate(world)[0], budget=2000)
    assert climb.solved
    program = local.sequence(climb.steps)
    assert Simulator(loaded.encoding).evaluate(program).solved


def test_the_json_log_says_whether_local_search_ran_and_paper_turns_it_off(run_cli, tmp_path):
    domain = str(shared_path("ipc/gripper/domain.pddl"))
    problem = str(shared_path("ipc/gripper/prob01.pddl"))
    log = tmp_path / "run.json"
    code, out, _ = run_cli("solve", domain, problem, "--generations", "5", "--json", str(log), "--no-progress")
    assert code == 0
    data = json.loads(log.read_text())
    assert data["settings"]["local_search"] == Settings().local_search > 0
    assert data["settings"]["fitness"] == "auto"
    assert set(data["local_search"]) == {"climbs", "improvements", "evaluations", "goal_count_alone", "width_searches"}
    code, out, _ = run_cli(
        "solve", domain, problem, "--paper", "--generations", "2", "--json", str(log), "--no-progress"
    )
    data = json.loads(log.read_text())
    assert data["settings"]["local_search"] == 0 and data["settings"]["fitness"] == "goals"
    assert data["local_search"] is None


def test_auto_fitness_is_hff_for_pddl_goals_for_python_and_falls_back_with_a_warning(fig3, monkeypatch):
    import sys

    from sinergy.errors import SinergyWarning
    from sinergy.gp.heuristics import fitness_of
    from sinergy.heuristics import ground as heuristics

    enc = corridor()
    found = fitness_of(enc.task, "auto")
    assert isinstance(found, HeuristicEvaluator) and found.ff
    assert isinstance(fitness_of(fig3.task, "auto"), GoalEvaluator)  # a Python domain: its own fitness
    monkeypatch.setattr(heuristics, "MAX_BINDINGS", 1)  # the relaxed task is "too large"
    with pytest.warns(SinergyWarning, match="ground h_FF refused: .*the lifted relaxation instead"):
        fallback = fitness_of(enc.task, "auto")
    assert isinstance(fallback, HeuristicEvaluator) and type(fallback.relaxed).__name__ == "LiftedRelaxation"
    assert fallback.evaluate(enc.task.world()) == found.evaluate(enc.task.world())
    monkeypatch.setitem(sys.modules, "sinergy.heuristics.lifted", None)  # and no lifted relaxation
    with pytest.warns(SinergyWarning, match="no h_FF fitness: .*the goals' own fitness instead"):
        assert isinstance(fitness_of(enc.task, "auto"), GoalEvaluator)
    with pytest.raises(Exception, match="passes"):
        fitness_of(enc.task, "hff")  # asked for by name: refused, not replaced


def _walk(local, steps, rng):
    """The states along a random walk of applicable actions from the initial state."""
    world = local.world
    world.reset()
    states = [(bytes(world.facts), world.cost)]
    for _ in range(steps):
        children = local.successors(*states[-1])
        _, child, cost, _ = rng.choice(children)
        states.append((child, cost))
    return states


@pytest.mark.parametrize("fitness", ["goals", "hff"])
def test_children_evaluated_in_place_are_those_copied_and_evaluated_one_by_one(fitness):
    """The best-first search by the goal count evaluates each child where the operator made it
    (no copy of its state); the order, the hashes that leave out seen states, the fitness and the
    goal test are those of the copies hill-climbing evaluates one by one (:meth:`_children`)."""
    if fitness == "goals":
        loaded = load("briefcase", "BP-7")  # Python operators without a candidates hook
    else:  # PDDL actions: the lifted successor generator's candidates
        loaded = load(str(shared_path("paper/domains/bp-adl.pddl")), str(shared_path("paper/bp-adl/bp-4.pddl")))
    enc = loaded.encoding
    local = LocalSearch(enc, Simulator(enc, fitness=fitness))
    goal = local.exact  # the goal count: in place, whatever the run's fitness
    rng = random.Random(3)
    for facts, cost in _walk(local, 25, rng):
        seen_a, seen_b = set(), set()
        # a state seen before (the parent's) is left out by both
        copied = [(s, h, ok) for s, _, _, h, ok, _, _ in local._children(facts, cost, seen_a, goal)]
        in_place = [(s, h, ok) for s, h, _, ok, _, _ in local._evaluated(facts, cost, seen_b, goal, None)]
        assert in_place == copied and len(copied) > 1
        assert seen_a == seen_b
        # with the first half of the children seen already, both leave out the same ones
        half = set(list(seen_a)[: len(seen_a) // 2])
        again_a, again_b = set(half), set(half)
        left = [s for s, *_ in local._children(facts, cost, again_a, goal)]
        assert [s for s, *_ in local._evaluated(facts, cost, again_b, goal, None)] == left
        assert len(left) == len(copied) - len(half)


def test_the_one_call_goal_count_is_the_general_one():
    """A goal of one predicate's atoms is counted in one call (the local search's hot path): the
    same fitness and goal test as the general evaluation, on states along random walks."""
    loaded = load("briefcase", "BP-7")
    enc = loaded.encoding
    local = LocalSearch(enc, Simulator(enc, fitness="goals"))
    evaluator = local.goal
    assert isinstance(evaluator, GoalEvaluator) and evaluator.evaluate != evaluator._evaluate
    world = local.world
    rng = random.Random(5)
    fids = [f for _, _, group in enc.task.goal.groups for f in group]
    values = set()
    for facts, cost in _walk(local, 60, rng):
        # and the same state with each number of its goal atoms made to hold, 0 … all
        for k in range(len(fids) + 1):
            world.reset(facts, cost)
            for f in rng.sample(fids, k):
                world.facts[f] = 1
            assert evaluator.evaluate(world) == evaluator._evaluate(world)
            values.add(evaluator.evaluate(world))
    assert {(float(m), m == 0) for m in range(len(fids) + 1)} <= values


def _reference_best_first(local, facts, cost, budget, goal):
    """Greedy best-first search as documented, on copies of the states: lowest goal count first,
    then the child whose operator had the fewest applicable actions in its parent, then the one
    evaluated first; states seen before are left out."""
    world = local.world
    world.reset(facts, cost)
    h0 = goal.evaluate(world)[0]
    nodes = [(facts, cost, [])]
    frontier = [(h0, 0, 0)]
    seen = {facts}
    best, best_node, spent = h0, 0, 0
    while frontier and spent < budget:
        state, c, way = nodes[heapq.heappop(frontier)[2]]
        children = local.successors(state, c)
        sizes = {}
        for (code, _), *_ in children:
            sizes[code] = sizes.get(code, 0) + 1
        for step, child, child_cost, _ in children:
            if child in seen:
                continue
            seen.add(child)
            world.reset(child, child_cost)
            h, ok = goal.evaluate(world)
            spent += 1
            if h == WORST:
                continue
            nodes.append((child, child_cost, [*way, step]))
            if ok or h < best:
                best, best_node = h, len(nodes) - 1
                if ok:
                    return nodes[best_node][2], best, spent
            heapq.heappush(frontier, (h, sizes[step[0]], len(nodes) - 1))
            if spent >= budget:
                break
    return nodes[best_node][2], best, spent


@pytest.mark.parametrize("case", ["python", "pddl"])
def test_the_goal_counts_best_first_search_breaks_ties_by_the_rarest_operator(case):
    """The search by the goal count is the plain greedy best-first search whose ties go to the
    child of the operator with the fewest applicable actions in its parent (the take-out that
    frees a briefcase before one of many moves): the same way, end and states evaluated as the
    reference on copies of the states, from the initial state and from states along a walk."""
    if case == "python":
        loaded = load("briefcase", "BP-7")
    else:
        loaded = load(str(shared_path("paper/domains/bp-adl.pddl")), str(shared_path("paper/bp-adl/bp-6.pddl")))
    enc = loaded.encoding
    local = LocalSearch(enc, Simulator(enc, fitness="goals" if case == "python" else "hff"))
    goal = local.exact
    orders = set()
    for facts, cost in _walk(local, 6, random.Random(5))[::2]:
        for budget in (300, 3000):
            local.world.reset(facts, cost)
            h0 = goal.evaluate(local.world)[0]
            found = local.best_first(facts, cost, h0, budget, goal=goal)
            way, end, spent = _reference_best_first(local, facts, cost, budget, goal)
            assert (found.steps, found.fitness, found.evaluations) == (way, end, spent)
            orders.add(tuple(way))
    assert len(orders) > 2


def test_a_checkpointed_run_remembers_that_the_goal_count_leads():
    """What the local search learnt (its widening, whether the goal count leads and how often
    it searched alone) is part of a run's state, so a resumed run searches as the whole one."""
    loaded = load(str(shared_path("paper/domains/bp-adl.pddl")), str(shared_path("paper/bp-adl/bp-4.pddl")))
    run = Run(loaded.encoding, Settings(seed=1, population=20, generations=1))
    run.run()
    assert run.local is not None
    run.local.led, run.local.alone, run.local.widened = 1, 3, 4
    snapshot = run.snapshot()
    assert snapshot is not None
    state = snapshot.layout()
    again = Run(loaded.encoding, Settings(seed=1, population=20, generations=1))
    again.restore(state)
    assert again.local is not None
    assert (again.local.led, again.local.alone, again.local.widened) == (1, 3, 4)
    assert again.local_stats()["goal_count_alone"] == 3


BLOCKS = """
(define (domain blocks) (:requirements :strips)
  (:predicates (on ?x ?y) (ontable ?x) (clear ?x) (handempty) (holding ?x))
  (:action pickup :parameters (?x)
    :precondition (and (clear ?x) (ontable ?x) (handempty))
    :effect (and (not (ontable ?x)) (not (clear ?x)) (not (handempty)) (holding ?x)))
  (:action putdown :parameters (?x)
    :precondition (holding ?x)
    :effect (and (not (holding ?x)) (clear ?x) (handempty) (ontable ?x)))
  (:action stack :parameters (?x ?y)
    :precondition (and (holding ?x) (clear ?y))
    :effect (and (not (holding ?x)) (not (clear ?y)) (clear ?x) (handempty) (on ?x ?y)))
  (:action unstack :parameters (?x ?y)
    :precondition (and (on ?x ?y) (clear ?x) (handempty))
    :effect (and (holding ?x) (clear ?y) (not (clear ?x)) (not (handempty)) (not (on ?x ?y)))))
"""


def on_the_table(n: int, goal: str) -> Encoding:
    """``n`` blocks b1 … bn on the table, the hand empty."""
    blocks = [f"b{i}" for i in range(1, n + 1)]
    problem = parse_problem_text(
        f"(define (problem p) (:domain blocks) (:objects {' '.join(blocks)})"
        f" (:init (handempty) {' '.join(f'(ontable {b}) (clear {b})' for b in blocks)}) (:goal {goal}))"
    )
    return Encoding(compile_task(parse_domain_text(BLOCKS), problem))


def test_hill_climbing_evaluates_the_preferred_children_first():
    # 40 blocks on the table, the goal b40 on b39: the relaxed plan picks up b40, the last of
    # the 40 pick-ups in the operators' order; that child is the only preferred one and the
    # first better state, so preferred-first finds it first where the operators' order
    # evaluates all 40
    enc = on_the_table(40, "(on b40 b39)")
    runs = {}
    for first in (True, False):
        local = LocalSearch(enc, Simulator(enc, fitness="hff"), "ehc-preferred" if first else "ehc")
        assert local.preferred_first is first
        world = local.world
        world.reset()
        runs[first] = local.climb(bytes(world.facts), 0.0, local.goal.evaluate(world)[0], budget=500)
    on, off = runs[True], runs[False]
    assert on.solved and off.solved and on.steps == off.steps  # pick up b40, stack it on b39
    assert on.evaluations == 2 and off.evaluations > 40
    assert ReferenceSimulator(enc).run(search_on(enc).sequence(on.steps))[0].solved


def test_preferred_first_still_reaches_a_child_no_relaxed_plan_prefers():
    # three towers to build: the climb goes through children the relaxed plan did not prefer
    # (they come last, not never) and reaches the goal
    enc = on_the_table(6, "(and (on b1 b2) (on b3 b4) (on b5 b6))")
    local = LocalSearch(enc, Simulator(enc, fitness="hff"), "ehc-preferred")
    world = local.world
    world.reset()
    climb = local.climb(bytes(world.facts), 0.0, local.goal.evaluate(world)[0], budget=2000)
    assert climb.solved
    assert ReferenceSimulator(enc).run(local.sequence(climb.steps))[0].solved
