"""The LAMA-style best-first search (sinergy.search.bestfirst): it solves PDDL tasks with valid
plans, prunes dead ends and proves a task unsolvable by running out of states, follows the
relaxed plan's preferred successors, goes on where it stopped (a search cut in pieces is the same
search, and a run resumed from a checkpoint mark is the uninterrupted run); and hill-climbing
(sinergy.gp.local) undoing a step that committed it to a dead end."""

from __future__ import annotations

import pickle
from pathlib import Path

import pytest
from xxhash import xxh64_intdigest

from sinergy.check.validate import validate_plan
from sinergy.gp.local import LocalSearch
from sinergy.gp.settings import Settings
from sinergy.gp.simulator import Simulator
from sinergy.search import SEARCHES, resolve
from sinergy.search.bestfirst import BestFirstSearch, HelpfulActions
from sinergy.solving.load import load

from .conftest import resumed_from_a_mark, shared_path

DATA = Path(__file__).parent / "data"
FUEL = str(DATA / "fuel-domain.pddl")


def _ipc(domain: str, problem: str):
    return load(str(shared_path(f"ipc/{domain}/domain.pddl")), str(shared_path(f"ipc/{domain}/{problem}.pddl")))


def _search(loaded, lazy: bool = True, kind: str = "lama") -> tuple[LocalSearch, BestFirstSearch]:
    local = LocalSearch(loaded.encoding, Simulator(loaded.encoding, fitness="auto"), kind)
    assert local.width is not None and local.width.complete
    return local, BestFirstSearch(local.width, bytes(loaded.task.init), 0.0, lazy=lazy)


@pytest.mark.parametrize("lazy", [True, False])
@pytest.mark.parametrize(("domain", "problem"), [("gripper", "prob03"), ("logistics00", "probLOGISTICS-4-0")])
def test_lama_solves_pddl_tasks_with_valid_plans(domain, problem, lazy):
    loaded = _ipc(domain, problem)
    local, search = _search(loaded, lazy)
    found = search.run(200_000)
    assert found.solved and found.goals == 0 and found.estimate == 0
    assert validate_plan(loaded.task, Simulator(loaded.encoding).actions(local.sequence(found.steps))).valid
    counts = search.counts()
    assert counts["expanded"] > 0 and counts["generated"] > counts["expanded"]


def test_deferred_evaluation_evaluates_one_state_per_expansion():
    loaded = _ipc("gripper", "prob03")
    _, lazy = _search(loaded, True)
    _, eager = _search(loaded, False)
    a, b = lazy.run(200_000), eager.run(200_000)
    assert a.solved and b.solved
    # lazy: every state generated (its goal count) and every state expanded (its relaxation) count
    assert a.evaluations == len(lazy.parents) - 1 + lazy.expanded + lazy.dead_ends
    # eager: every state generated is evaluated where it is made, so it evaluates more per expansion
    assert b.evaluations / eager.expanded > a.evaluations / lazy.expanded


def test_dead_ends_are_pruned_and_an_exhausted_search_proves_no_plan():
    loaded = load(FUEL, str(DATA / "fuel-unsolvable.pddl"))
    _, search = _search(loaded)
    found = search.run(1000)
    # the root's relaxation sees a plan; its one child burnt the fuel: h = inf, never expanded
    assert found.exhausted and not found.solved and not found.steps
    assert search.dead_ends == 1 and search.expanded == 1
    assert search.run(1000).exhausted  # and stays so


def test_lama_goes_around_the_trap_the_relaxation_cannot_see():
    loaded = load(FUEL, str(DATA / "fuel-problem.pddl"))
    local, search = _search(loaded)
    found = search.run(1000)
    names = [loaded.encoding.operators[code].name for code, _ in found.steps]
    assert found.solved and names == ["a-to-c", "c-go", "c-finish"]
    assert search.dead_ends == 1  # the state after b-go


def test_preferred_successors_are_those_of_helpful_actions_and_progress_boosts_them():
    loaded = _ipc("logistics00", "probLOGISTICS-4-0")
    local, search = _search(loaded)
    space = local.width
    assert space is not None
    space.replay(search.root, 0.0, ())
    _, _, dead, helpful = space.assess()
    assert isinstance(helpful, HelpfulActions) and helpful and not dead
    facts = local.goal.helpful(local.world)  # the relaxed plan's first-layer facts
    search.run(1)  # the root expanded: its children queued
    every = sorted(node for _, _, node in search._queues[0])
    preferred = sorted(node for _, _, node in search._queues[1])
    assert set(preferred) < set(every)
    for node in every:
        (step,) = search.way(node)
        assert (node in preferred) == (step in helpful)
        space.replay(search.root, 0.0, [step])
        if node in preferred:  # a helpful action adds a helpful fact (not every such child is one)
            assert any(space.facts[f] for f in facts)
    # the root's evaluation was progress (the first h): the preferred queues were boosted
    assert search._priority[1] < 0 and search._priority[3] < 0 and search._priority[0] >= 0


def test_a_best_first_search_goes_on_where_it_stopped():
    loaded = _ipc("logistics00", "probLOGISTICS-4-0")
    _, whole = _search(loaded)
    a = whole.run(500_000)
    _, pieces = _search(loaded)
    spent, found = 0, pieces.run(50)
    while not found.solved:
        spent += found.evaluations
        found = pieces.run(50)
    assert found.steps == a.steps and spent + found.evaluations == a.evaluations


@pytest.mark.parametrize("search", ["lama", "ehc-lama"])
def test_a_run_resumed_from_a_mark_goes_on_as_the_uninterrupted_run_with_its_best_first_search(search):
    loaded = _ipc("depot", "p02")
    settings = Settings(population=20, generations=6, seed=2, local_search=5, search=search)
    a, b, mark = resumed_from_a_mark(loaded.encoding, settings)
    assert mark["width"] is not None
    assert a.program == b.program and a.evaluations == b.evaluations
    assert a.solved and validate_plan(loaded.task, Simulator(loaded.encoding).actions(a.program)).valid


def test_an_ehc_lama_run_resumed_from_a_mark_goes_on_as_the_uninterrupted_run_with_what_it_owes():
    """What ``ehc-lama`` remembers across calls — the states owed to its lama search, whether the
    goal count's search has been taken, the starts climbed from, the searches set aside — is in
    the mark, so a resumed run is the uninterrupted run."""
    loaded = _ipc("sokoban-sat08-strips", "p02")
    settings = Settings(population=20, generations=12, seed=0, local_search=2, search="ehc-lama")
    a, b, mark = resumed_from_a_mark(loaded.encoding, settings, at=3)
    kept = mark["width"]
    assert kept["owed"] > 0 and kept["started"] and "counted_taken" in kept and "shelved" in kept
    assert a.program == b.program and a.evaluations == b.evaluations and a.generations == b.generations


def test_the_registry_lists_the_best_first_searches():
    assert {"lama", "lama-eager", "ehc-lama"} <= set(SEARCHES)
    pddl = _ipc("gripper", "prob01").task
    assert resolve("lama", pddl, "auto") == "lama" and resolve("ehc,lama", pddl, "auto", 1) == "lama"


# -- hill-climbing undoes a step into a dead end --------------------------------------------------------
def test_hill_climbing_backtracks_out_of_a_dead_end_it_committed_to():
    loaded = load(FUEL, str(DATA / "fuel-problem.pddl"))
    local = LocalSearch(loaded.encoding, Simulator(loaded.encoding, fitness="auto"))
    start = bytes(loaded.task.init)
    fitness = local.goal.evaluate(local._at(start, 0.0))[0]
    climb = local.climb(start, 0.0, fitness, 100)
    names = [loaded.encoding.operators[code].name for code, _ in climb.steps]
    # a-to-b improves h (3 -> 2) and is taken first; from b every way is a dead end, so the
    # climb undoes it and goes by c
    assert climb.solved and names == ["a-to-c", "c-go", "c-finish"] and not climb.dead
    first = local.successors(start, 0.0)[0]  # a-to-b
    assert loaded.encoding.operators[first[0][0]].name == "a-to-b" and first[1] is not None
    assert xxh64_intdigest(first[1]) in local.dead


def test_a_climb_from_a_dead_end_says_so_and_the_next_starts_before_it():
    loaded = load(FUEL, str(DATA / "fuel-unsolvable.pddl"))
    local = LocalSearch(loaded.encoding, Simulator(loaded.encoding, fitness="auto"))
    start = bytes(loaded.task.init)
    climb = local.climb(start, 0.0, local.goal.evaluate(local._at(start, 0.0))[0], 100)
    assert climb.dead and not climb.solved and not climb.steps


def _sweep_ehc_lama(loaded, budget: int, calls: int):
    """``ehc-lama``'s improve() called as GP calls it, each time on the last program it wrote
    back: per call (states the lama search got, states the others took, owed before), and the
    last climb."""
    local = LocalSearch(loaded.encoding, Simulator(loaded.encoding, fitness="auto"), "ehc-lama")
    assert local.persistent is not None and local.width is None and local.goes_on
    world = local.world
    world.reset()
    first = local.successors(bytes(world.facts), 0.0)[0][0]
    program, rows, climb = local.sequence([first]), [], None
    for _ in range(calls):
        lama = local.persistent
        before = lama.search.evaluations if lama.search is not None else 0
        owed = local.owed
        found, climb = local.improve(program, budget=budget, max_size=100_000)
        assert climb is not None
        got = lama.search.evaluations - before if lama.search is not None else 0
        rows.append((got, climb.evaluations - got, owed))
        if climb.solved:
            return local, rows, found
        program = found or program
    return local, rows, None


def test_ehc_lama_owes_its_lama_search_the_states_the_restarted_searches_took():
    """Hill-climbing and the goal count's search restarted each call took all the time of
    ``ehc-lama`` on sokoban p04 and the lama search kept beside them starved: each call now gives
    the lama search at least the states the others took before it (``owed``), and the run solves
    with a valid plan."""
    loaded = _ipc("sokoban-sat08-strips", "p02")
    local, rows, found = _sweep_ehc_lama(loaded, budget=2, calls=40)
    assert found is not None and Simulator(loaded.encoding).evaluate(found).solved
    assert validate_plan(loaded.task, Simulator(loaded.encoding).actions(found)).valid
    assert len(rows) > 2 and rows[0][1] > 10 * rows[0][0]  # the first call: the others took far more
    assert rows[1][2] >= 0.8 * rows[0][1]  # owed: what hill-climbing and the goal count's search took
    for got, _, owed in rows[1:-1]:  # a call that did not solve: the lama search got what it was owed
        assert got >= owed


def test_ehc_lama_keeps_its_lama_search_aside_when_growth_moves_the_start_and_goes_on_with_it_back():
    loaded = _ipc("sokoban-sat08-strips", "p01")
    local = LocalSearch(loaded.encoding, Simulator(loaded.encoding, fitness="auto"), "ehc-lama")
    lama, simulator = local.persistent, local.simulator
    assert lama is not None
    local._persistent(lama, 300, None)
    root = lama.search
    assert root is not None and root.evaluations >= 300
    world = local.world
    world.reset()
    step = local.successors(bytes(world.facts), 0.0)[0][0]
    local._at(bytes(world.facts), 0.0, (step,))
    simulator.base = (bytes(world.facts), world.cost, 1)  # growth committed one step
    local._persistent(lama, 50, None)
    assert lama.search is not root and list(local.shelved.values())[0][0] is root
    # a checkpoint keeps the search set aside: rebuilt, it is where it was
    again = LocalSearch(loaded.encoding, Simulator(loaded.encoding, fitness="auto"), "ehc-lama")
    again.restore_width(pickle.loads(pickle.dumps(local.width_state())))
    ((kept, _),) = again.shelved.values()
    assert list(again.shelved) == list(local.shelved)
    assert kept.root == root.root and kept.evaluations == root.evaluations
    assert kept.run(1000).steps == root.run(1000).steps
    simulator.base = None  # growth backtracked: the search from before goes on
    local._persistent(lama, 50, None)
    assert lama.search is root and root.evaluations >= 350 and len(local.shelved) == 1


def _fifo(search: BestFirstSearch) -> BestFirstSearch:
    """``search`` with its goal count queues first in, first out under a one-atom goal too (the
    order before the novelty rule)."""
    search._novelty = None
    return search


def test_a_one_atom_goal_orders_the_goal_count_queues_by_novelty_then_h():
    # assembly prob01's goal is one atom: the goal count tells no two states apart, so its queues
    # were breadth-first; by novelty then h the search needs far fewer states
    loaded = _ipc("assembly", "prob01")
    local, search = _search(loaded)
    assert search._novelty is not None
    _, fifo = _search(loaded)
    new, old = search.run(200_000), _fifo(fifo).run(200_000)
    assert new.solved and old.solved
    assert validate_plan(loaded.task, Simulator(loaded.encoding).actions(local.sequence(new.steps))).valid
    assert new.evaluations * 2 < old.evaluations
    # a goal of many atoms keeps the goal count's own order
    assert _search(_ipc("gripper", "prob03"))[1]._novelty is None


def test_rnp_6s_trap_below_the_goal_is_gone_round_without_breadth_first_restarts():
    # the block below the goal: breadth-first goal count queues restarted the boosted preferred
    # descent from near the start six times (some 4,000 evaluations); by novelty then h, once
    loaded = load(str(shared_path("paper/domains/rnp.pddl")), str(shared_path("paper/rnp/rnp-6.pddl")))
    local, search = _search(loaded)
    found = search.run(200_000)
    assert found.solved and len(found.steps) == 200
    assert validate_plan(loaded.task, Simulator(loaded.encoding).actions(local.sequence(found.steps))).valid
    assert found.evaluations < 1500
