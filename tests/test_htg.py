"""The hard-to-ground path on tiny generated instances (the htg-domains checkout is for the
benchmark only): the ground-size estimate against the ground build's real size, ``--fitness
auto`` refusing the ground relaxation before building it, and the evaluator's memo of
estimates by state giving the values it would compute."""

from __future__ import annotations

import heapq
import random
import warnings

import pytest

from sinergy.errors import InputError, SinergyWarning
from sinergy.gp.local import LocalSearch
from sinergy.gp.simulator import Simulator
from sinergy.heuristics import evaluator as evaluator_module
from sinergy.heuristics import registry
from sinergy.heuristics.evaluator import HeuristicEvaluator, state_key
from sinergy.heuristics.goals import GoalEvaluator
from sinergy.heuristics.ground import RelaxedTask
from sinergy.heuristics.lifted import LiftedRelaxation
from sinergy.heuristics.size import estimated_units, too_large
from sinergy.solving.load import load

from .conftest import shared_path

# the htg collection's logistics-large-simple domain (untyped, unary predicates as types)
LOGISTICS = """(define (domain logistics-strips)
  (:requirements :strips)
  (:predicates (OBJ ?obj) (TRUCK ?truck) (LOCATION ?loc) (AIRPLANE ?airplane) (CITY ?city)
               (AIRPORT ?airport) (at ?obj ?loc) (in ?obj1 ?obj2) (in-city ?obj ?city))
  (:action LOAD-TRUCK :parameters (?obj ?truck ?loc)
   :precondition (and (OBJ ?obj) (TRUCK ?truck) (LOCATION ?loc) (at ?truck ?loc) (at ?obj ?loc))
   :effect (and (not (at ?obj ?loc)) (in ?obj ?truck)))
  (:action UNLOAD-TRUCK :parameters (?obj ?truck ?loc)
   :precondition (and (OBJ ?obj) (TRUCK ?truck) (LOCATION ?loc) (at ?truck ?loc) (in ?obj ?truck))
   :effect (and (not (in ?obj ?truck)) (at ?obj ?loc)))
  (:action DRIVE-TRUCK :parameters (?truck ?loc-from ?loc-to ?city)
   :precondition (and (TRUCK ?truck) (LOCATION ?loc-from) (LOCATION ?loc-to) (CITY ?city)
                      (at ?truck ?loc-from) (in-city ?loc-from ?city) (in-city ?loc-to ?city))
   :effect (and (not (at ?truck ?loc-from)) (at ?truck ?loc-to)))
  (:action FLY-AIRPLANE :parameters (?airplane ?loc-from ?loc-to)
   :precondition (and (AIRPLANE ?airplane) (AIRPORT ?loc-from) (AIRPORT ?loc-to) (at ?airplane ?loc-from))
   :effect (and (not (at ?airplane ?loc-from)) (at ?airplane ?loc-to))))
"""

BLOCKS = """(define (domain blocksworld)
  (:requirements :strips)
  (:predicates (clear ?x) (on-table ?x) (arm-empty) (holding ?x) (on ?x ?y))
  (:action pickup :parameters (?ob) :precondition (and (clear ?ob) (on-table ?ob) (arm-empty))
   :effect (and (holding ?ob) (not (clear ?ob)) (not (on-table ?ob)) (not (arm-empty))))
  (:action putdown :parameters (?ob) :precondition (holding ?ob)
   :effect (and (clear ?ob) (arm-empty) (on-table ?ob) (not (holding ?ob))))
  (:action stack :parameters (?ob ?underob) :precondition (and (clear ?underob) (holding ?ob))
   :effect (and (arm-empty) (clear ?ob) (on ?ob ?underob) (not (clear ?underob)) (not (holding ?ob))))
  (:action unstack :parameters (?ob ?underob) :precondition (and (on ?ob ?underob) (clear ?ob) (arm-empty))
   :effect (and (holding ?ob) (clear ?underob) (not (on ?ob ?underob)) (not (clear ?ob)) (not (arm-empty)))))
"""


def logistics_problem(cities: int, per_city: int, packages: int, seed: int = 0) -> str:
    """Trucks (one a city) and packages on ``per_city`` locations of each city, one airport a city,
    one airplane; one package's goal in another city."""
    rng = random.Random(seed)
    locs = [[f"l{c}-{i}" for i in range(per_city)] for c in range(cities)]
    objs = [f"c{c}" for c in range(cities)] + [f"t{c}" for c in range(cities)] + ["a0"]
    objs += [x for row in locs for x in row] + [f"p{i}" for i in range(packages)]
    init = [f"(CITY c{c})" for c in range(cities)] + [f"(TRUCK t{c})" for c in range(cities)] + ["(AIRPLANE a0)"]
    for c, row in enumerate(locs):
        init += [f"(LOCATION {x})" for x in row] + [f"(in-city {x} c{c})" for x in row]
        init += [f"(AIRPORT {row[0]})", f"(at t{c} {rng.choice(row)})"]
    init.append(f"(at a0 {locs[0][0]})")
    for i in range(packages):
        init += [f"(OBJ p{i})", f"(at p{i} {rng.choice(rng.choice(locs))})"]
    goal = f"(at p0 {rng.choice(locs[-1])})"
    return (
        f"(define (problem log-{cities}-{per_city}) (:domain logistics-strips) (:objects {' '.join(objs)})"
        f" (:init {' '.join(init)}) (:goal (and {goal})))"
    )


def blocks_problem(n: int, seed: int = 0) -> str:
    """``n`` blocks in random towers; three ``on`` goals."""
    rng = random.Random(seed)
    order = [f"b{i}" for i in range(n)]
    rng.shuffle(order)
    init = ["(arm-empty)"]
    towers: list[list[str]] = []
    for b in order:
        if towers and rng.random() < 0.6:
            init.append(f"(on {b} {towers[-1][-1]})")
            towers[-1].append(b)
        else:
            init.append(f"(on-table {b})")
            towers.append([b])
    init += [f"(clear {t[-1]})" for t in towers]
    goal = " ".join(f"(on b{i} b{i + 1})" for i in range(0, 6, 2))
    return (
        f"(define (problem bw-{n}) (:domain blocksworld) (:objects {' '.join(f'b{i}' for i in range(n))})"
        f" (:init {' '.join(init)}) (:goal (and {goal})))"
    )


def _encoding(tmp_path, domain: str, problem: str):
    (tmp_path / "domain.pddl").write_text(domain)
    (tmp_path / "problem.pddl").write_text(problem)
    return load(str(tmp_path / "domain.pddl"), str(tmp_path / "problem.pddl")).encoding


@pytest.mark.parametrize(
    ("domain", "problem"),
    [
        (LOGISTICS, logistics_problem(1, 12, 3)),
        (LOGISTICS, logistics_problem(3, 7, 4, seed=1)),
        (BLOCKS, blocks_problem(9)),
        (BLOCKS, blocks_problem(14, seed=2)),
    ],
)
def test_estimate_is_the_ground_builds_size_on_strips(tmp_path, domain, problem):
    """On STRIPS schemas without negative static atoms the estimate counts exactly the units
    the ground build makes before it prunes (one a binding its static atoms allow), the count
    its cap refuses on: the build passes a cap of the estimate and refuses one less."""
    task = _encoding(tmp_path, domain, problem).task
    n = estimated_units(task)
    assert n is not None and n > 0
    RelaxedTask(task, max_units=n)
    with pytest.raises(InputError, match="passes"):
        RelaxedTask(task, max_units=n - 1)
    assert too_large(task, n) is None
    assert too_large(task, n - 1) == n


def test_the_estimate_is_counted_once_where_one_count_answers(tmp_path, monkeypatch):
    """held_units keeps the count on the task: a count that stopped past its limit answers every
    smaller limit, one that finished answers every limit; only a larger limit than a stopped
    count's is counted again — with the answers estimated_units itself gives."""
    from sinergy.heuristics import size

    task = _encoding(tmp_path, LOGISTICS, logistics_problem(3, 7, 4, seed=1)).task
    exact = estimated_units(task)
    assert exact is not None and exact > 10
    counts = []
    real = size.estimated_units
    monkeypatch.setattr(size, "estimated_units", lambda t, limit=None: counts.append(limit) or real(t, limit))
    monkeypatch.setattr(size, "bounded_units", lambda t: None)  # the count alone (the bound: below)
    low = size.held_units(task, 10)
    assert low is not None and low > 10 and counts == [10]
    assert size.held_units(task, 5) == low and counts == [10]  # past 10, so past 5
    assert size.held_units(task, exact) == exact and counts == [10, exact]  # a larger limit: counted again
    assert size.held_units(task, None) == exact and size.held_units(task, 3) == exact and counts == [10, exact]
    assert too_large(task, exact - 1) == exact and too_large(task, exact) is None and counts == [10, exact]


@pytest.mark.parametrize(
    ("domain", "problem"),
    [
        (LOGISTICS, logistics_problem(1, 12, 3)),
        (LOGISTICS, logistics_problem(4, 10, 2)),
        (BLOCKS, blocks_problem(9)),
        ("paper/domains/rnp.pddl", "paper/rnp/rnp-4.pddl"),
        ("paper/domains/bp-strips.pddl", "paper/bp-strips/bp-3.pddl"),
    ],
)
def test_the_bound_is_at_least_the_count_and_spares_it_within_a_limit(tmp_path, monkeypatch, domain, problem):
    """bounded_units is an upper bound of the estimate (so of a STRIPS build's units before
    pruning); held_units answers a limit the bound is within without counting, a limit below
    the bound by counting — the verdict (past the limit or not) the count alone gives."""
    from sinergy.heuristics import size

    if domain.endswith(".pddl"):
        task = load(str(shared_path(domain)), str(shared_path(problem))).task
    else:
        task = _encoding(tmp_path, domain, problem).task
    exact, bound = estimated_units(task), size.bounded_units(task)
    assert exact is not None and bound is not None and exact <= bound
    counts = []
    real = size.estimated_units
    monkeypatch.setattr(size, "estimated_units", lambda t, limit=None: counts.append(limit) or real(t, limit))
    assert size.held_units(task, bound) == bound and counts == []  # within: not counted
    assert too_large(task, bound) is None and counts == []
    for limit in (exact - 1, exact):
        found = size.held_units(task, limit)
        assert found is not None and (found > limit) == (exact > limit)


def test_estimate_counts_cities_apart(tmp_path):
    """drive-truck's bindings are per city (from and to in the same city), not all pairs: the
    join over in-city is counted, not the product of the LOCATION domains."""
    task = _encoding(tmp_path, LOGISTICS, logistics_problem(4, 10, 2)).task
    # load/unload: 2 packages x 4 trucks x 40 locations each; drive: 4 trucks x 4 cities x 10 x 10
    # (a truck may drive in any city: in-city constrains locations only); fly: 4 x 4 airports
    assert estimated_units(task) == 2 * (2 * 4 * 40) + 4 * 4 * 10 * 10 + 1 * 4 * 4


def test_auto_refuses_a_large_ground_task_before_building_it(tmp_path, monkeypatch):
    """Past the cap the estimate refuses the ground relaxation without building any of it; the
    lifted relaxation gives the fitness, with a warning that says so."""
    task = _encoding(tmp_path, LOGISTICS, logistics_problem(1, 30, 3)).task
    monkeypatch.setattr(registry, "AUTO_MAX_UNITS", 500)

    def no_build(*_args, **_kwargs):
        raise AssertionError("the ground relaxation was built")

    monkeypatch.setattr(RelaxedTask, "__init__", no_build)
    with pytest.warns(SinergyWarning, match=r"would have [\d,]+ units or more \(estimated"):
        fitness = registry.fitness_of(task, "auto")
    assert isinstance(fitness, HeuristicEvaluator)
    assert isinstance(fitness.relaxed, LiftedRelaxation)


def test_auto_builds_the_ground_task_under_the_cap(tmp_path):
    task = _encoding(tmp_path, LOGISTICS, logistics_problem(1, 8, 2)).task
    with warnings.catch_warnings():
        warnings.simplefilter("error", SinergyWarning)
        fitness = registry.fitness_of(task, "auto")
    assert isinstance(fitness, HeuristicEvaluator)
    assert isinstance(fitness.relaxed, RelaxedTask)


def _walk_states(enc, n: int, seed: int) -> list[bytes]:
    local = LocalSearch(enc, Simulator(enc, fitness="goals"))
    rng = random.Random(seed)
    out = [bytes(enc.task.init)]
    while len(out) < n:
        facts, cost = bytes(enc.task.init), 0.0
        for _ in range(rng.randrange(1, 8)):
            children = local.successors(facts, cost)
            if not children:
                break
            _, facts, cost, _ = rng.choice(children)
            out.append(facts)
    return out[:n]


@pytest.mark.parametrize("relaxation", ["ground", "lifted"])
def test_memo_gives_the_estimates_it_would_compute(tmp_path, monkeypatch, relaxation):
    """With the memo on from the start, every state's (h, dead end) is the memo-free
    evaluator's, states seen again come from the memo, and states that differ get their own."""
    enc = _encoding(tmp_path, LOGISTICS, logistics_problem(2, 6, 3, seed=3))
    task = enc.task
    states = _walk_states(enc, 40, seed=5)
    states = states + states[::3]  # seen again

    def make():
        relaxed = RelaxedTask(task) if relaxation == "ground" else LiftedRelaxation(task)
        return HeuristicEvaluator(task, "hff", GoalEvaluator(task.goal), relaxed=relaxed)

    plain = make()
    monkeypatch.setattr(evaluator_module, "MEMO_AFTER", float("inf"))  # never on
    world = task.world()
    expected = []
    for s in states:
        world.reset(s, 0.0)
        expected.append((plain.evaluate(world), plain.dead_end))
    assert plain.memo_hits == 0
    monkeypatch.setattr(evaluator_module, "MEMO_AFTER", 0.0)  # on after three estimates
    memo = make()
    got = []
    for s in states:
        world.reset(s, 0.0)
        got.append((memo.evaluate(world), memo.dead_end))
    assert got == expected
    distinct = len({state_key(s) for s in states})
    assert distinct == len(set(states))
    assert memo.memo_hits >= len(states) - distinct - 3
    assert memo.memo_hits > 0


def test_state_key_tells_states_apart():
    a = bytearray(1000)
    b = bytearray(1000)
    assert state_key(a) == state_key(b)
    a[999] = 1
    assert state_key(a) != state_key(b)
    b[998] = 1
    assert state_key(a) != state_key(b)
    b[998], b[999] = 0, 1
    assert state_key(a) == state_key(bytes(b))


def test_harness_htg_suite_samples_every_family_and_skips_without_a_checkout(tmp_path, monkeypatch, capsys):
    """The benchmark's ``htg`` suite: a family per top-level folder (per sub-folder under gnad),
    the required instances always in, the same sample every time; no checkout, no tasks, exit 0."""
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    if str(root) not in sys.path:
        sys.path.insert(0, str(root))
    from benchmarks.harness.__main__ import main
    from benchmarks.harness.tasks import find_htg, htg_tasks

    htg = tmp_path / "htg"
    for folder, n in (("logistics-large-simple/goal-1", 6), ("gnad-et-al-aaai19-large-instances/tpp-large", 8),
                      ("gnad-et-al-aaai19-large-instances/blocks-large", 3), ("labyrinth/SAT", 4)):  # fmt: skip
        (htg / folder).mkdir(parents=True)
        (htg / folder / "domain.pddl").write_text("(define (domain d))")
        for i in range(n):
            (htg / folder / f"p{i}.pddl").write_text("x" * (10 + i))
    (htg / "logistics-large-simple/goal-1/p-a1-c1-s1000-p10-t1-g1.pddl").write_text("x" * 1000)
    tasks = htg_tasks(htg, None, None, 1)
    families = [t.domain for t in tasks]
    assert sorted(set(families)) == [
        "gnad-et-al-aaai19-large-instances/blocks-large",
        "gnad-et-al-aaai19-large-instances/tpp-large",
        "labyrinth",
        "logistics-large-simple",
    ]
    assert "goal-1/p-a1-c1-s1000-p10-t1-g1" in [t.problem for t in tasks]
    assert [t.problem for t in tasks if t.domain.endswith("tpp-large")] == ["p2"]  # the lower quartile by size
    assert len([t for t in tasks if t.domain.endswith("tpp-large")]) == 1
    assert [t.problem for t in htg_tasks(htg, None, None, 3) if t.domain.endswith("tpp-large")] == ["p2", "p4", "p5"]
    assert all(Path(t.val_domain).name == "domain.pddl" for t in tasks)
    assert htg_tasks(htg, ["gnad"], None, 1) == [t for t in tasks if t.domain.startswith("gnad")]
    assert htg_tasks(None, None, None, 1) == []
    monkeypatch.delenv("SINERGY_HTG", raising=False)
    assert find_htg(tmp_path / "absent") is None
    monkeypatch.setenv("SINERGY_HTG", str(htg))
    assert find_htg() == htg
    monkeypatch.delenv("SINERGY_HTG")
    assert main(["--suite", "htg", "--htg", str(tmp_path / "absent"), "--out", str(tmp_path / "out")]) == 0
    assert "suite skipped" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("domain", "problem", "fewer"),
    [
        (LOGISTICS, logistics_problem(1, 25, 6, seed=4), True),  # other packages' unloads at the goal's cost
        (LOGISTICS, logistics_problem(3, 6, 5, seed=6), False),
        (BLOCKS, blocks_problem(16, seed=7), True),
    ],
)
def test_lifted_early_stop_changes_no_estimate(tmp_path, monkeypatch, domain, problem, fewer):
    """Stopping once every fact left in the heap costs B - 1 or more gives the h_add, h_max and
    h_FF values, the relaxed plans and the helpful facts of popping the heap to the last goal."""
    enc = _encoding(tmp_path, domain, problem)
    task = enc.task
    goal = [f for _, _, fids in task.goal.groups for f in fids]
    early, full = LiftedRelaxation(task), LiftedRelaxation(task)
    full.stop_early = False
    states = _walk_states(enc, 30, seed=8)
    for s in states:
        got = [
            (r.h_add(s, goal), r.h_max(s, goal), r.h_add(s, goal, ff=True, helpful=(hs := set())), hs,
             r.relaxed_plan(s, goal))
            for r in (early, full)
        ]  # fmt: skip
        assert got[0] == got[1]
    assert any(early.h_add(s, goal) > 1 for s in states)
    # and it does stop early: fewer facts popped over the same states
    pops = {}
    for name, r in (("early", early), ("full", full)):
        count = [0]
        real = heapq.heappop

        def counting(heap, count=count, real=real):
            count[0] += 1
            return real(heap)

        monkeypatch.setattr(heapq, "heappop", counting)
        for s in states:
            r.h_add(s, goal, ff=True)
        monkeypatch.setattr(heapq, "heappop", real)
        pops[name] = count[0]
    assert pops["early"] < pops["full"] if fewer else pops["early"] <= pops["full"]


def test_auto_runs_lama_first_on_a_task_too_large_to_ground_comfortably(tmp_path):
    """``auto``'s portfolio past HUGE_UNITS estimated ground units is lama, then hill-climbing;
    below it (every task of the shared IPC selection, the many-goal briefcases) the default
    portfolio stays."""
    from sinergy.search import registry as searches

    big = _encoding(tmp_path, BLOCKS, blocks_problem(250)).task
    small = _encoding(tmp_path, BLOCKS, blocks_problem(30)).task
    units = estimated_units(big)
    assert units is not None and units > searches.HUGE_UNITS > (estimated_units(small) or 0)
    assert searches.per_island("auto", big, "auto", 2) == searches.HUGE == ("lama", "ehc")
    assert searches.resolve("auto", big, "auto") == "lama"
    assert searches.per_island("auto", small, "auto", 2) == searches.PORTFOLIO
    assert searches.resolve("ehc", big, "auto") == "ehc"  # a search named is the one run
