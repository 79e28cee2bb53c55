"""Searches below GP (sinergy.search): novelty tables, best-first width search over a black-box
Python domain and a PDDL task, the guarded probing of Python operators, the registry and its
flag, and the default search solving the Python domains of tests/data."""

from __future__ import annotations

import json
import random
from pathlib import Path

import pytest

from sinergy.check.validate import validate_plan
from sinergy.errors import InputError
from sinergy.gp.local import LocalSearch
from sinergy.gp.run import Run
from sinergy.gp.settings import Settings, layered
from sinergy.gp.simulator import Simulator
from sinergy.search import SEARCHES, NoveltyTable, WidthSearch, resolve
from sinergy.search.probe import Guards
from sinergy.solving.load import load

from .conftest import resumed_from_a_mark, shared_path

DATA = Path(__file__).parent / "data"
TRUCKS = (str(DATA / "trucks_user.py"), str(DATA / "trucks-user-4.pddl"))
BLOCKS = (str(DATA / "blocks_user.py"), str(DATA / "blocks-user-6.pddl"))
HOOKED = (str(DATA / "trucks_hooked.py"), str(DATA / "trucks-user-4.pddl"))


# -- novelty ------------------------------------------------------------------------------------
def test_novelty_of_width_one_and_two_on_hand_made_states():
    table = NoveltyTable(5, width=2)
    assert table.novelty("a", [0, 1]) == 1  # new facts
    assert table.novelty("a", [0, 1]) == 3  # nothing new
    assert table.novelty("a", [1, 2]) == 1  # fact 2
    assert table.novelty("a", [0, 2]) == 2  # no new fact; the pair (0, 2) is new
    assert table.novelty("a", [2, 0]) == 3  # the same pair, in another order
    assert table.novelty("b", [0, 2]) == 1  # another key is a table of its own
    one = NoveltyTable(5, width=1)
    assert [one.novelty(0, s) for s in ([0, 1], [1, 2], [0, 2], [0, 1])] == [1, 1, 2, 2]


def test_novelty_from_the_added_facts_equals_novelty_from_all_facts():
    rng = random.Random(3)
    full, quick = NoveltyTable(12, width=2), NoveltyTable(12, width=2)
    parent = sorted(rng.sample(range(12), 4))
    full.novelty(0, parent)
    quick.novelty(0, parent)
    for _ in range(300):
        child = sorted(set(rng.sample(range(12), rng.randint(1, 6))))
        added = [f for f in child if f not in parent]
        assert quick.novelty(0, child, added) == full.novelty(0, child)
        parent = child
        # the next child's parent was recorded under the same key in both
        full.novelty(0, parent)
        quick.novelty(0, parent)


def test_pairs_past_the_memory_bound_fall_back_to_width_one():
    table = NoveltyTable(10, width=2, pair_bytes=100)  # room for one key's pairs (10 x 10 bytes)
    for key in (0, 1):
        assert table.novelty(key, [0, 1]) == 1 and table.novelty(key, [1, 2]) == 1
    assert table.novelty(0, [0, 2]) == 2  # key 0 keeps pairs: (0, 2) is new
    assert table.novelty(1, [0, 2]) == 2 and table.novelty(1, [0, 1, 2]) == 2  # key 1: width 1 ("not novel" is 2)
    assert table.nbytes() == 10 * 10 + 2 * 10


# -- the registry and the flag ---------------------------------------------------------------------
def test_the_registry_feeds_settings_and_auto_resolves_by_the_fitness():
    assert set(SEARCHES) >= {"auto", "ehc", "bfws", "bfws-r", "alt-bfws"}
    assert layered(search="bfws").search == "bfws"
    with pytest.raises(InputError, match="search must be one of"):
        layered(search="astar")
    python = load(*TRUCKS).task
    pddl = load(str(shared_path("ipc/gripper/domain.pddl")), str(shared_path("ipc/gripper/prob01.pddl"))).task
    assert resolve("auto", python, "auto") == "bfws-r"
    assert resolve("auto", pddl, "auto") == "ehc-lama" and resolve("auto", pddl, "goals") == "ehc-lama"
    assert resolve("auto", python, "hff") == "ehc"  # (refused later: no relaxed task for Python)
    assert resolve("ehc", python, "auto") == "ehc"
    # a Python domain whose goals have a fitness of their own keeps hill-climbing on it, and so
    # does one whose operators are compiled (the built-in briefcase)
    assert resolve("auto", load("robot", "RNP-1").task, "auto") == "ehc"
    assert resolve("auto", load("briefcase", "BP-4").task, "auto") == "ehc"
    # a candidates= hook only lists successors: the domain is still a black box to auto
    assert resolve("auto", load(*HOOKED).task, "auto") == "bfws-r"


def test_a_candidates_hook_keeps_its_operator_in_the_relaxation_bfws_r_follows():
    """BFWS(R)'s relaxed plan runs the traced operators; a hooked drive must be among them, with
    the same relaxed facts as the plain domain's, or BFWS(R) never plans a drive."""
    plain = LocalSearch(load(*TRUCKS).encoding, Simulator(load(*TRUCKS).encoding))
    hooked_enc = load(*HOOKED).encoding
    hooked = LocalSearch(hooked_enc, Simulator(hooked_enc))
    drive = next(c for c, op in enumerate(hooked_enc.operators) if op.name == "drive")
    assert drive not in hooked._guards and drive in hooked.relaxers
    facts = bytes(hooked_enc.task.init)
    union = bytearray(facts)  # a relaxed state: what one layer of every action adds, kept
    for _, child, _, _ in plain.successors(facts, 0.0):
        assert child is not None
        union = bytearray(a | b for a, b in zip(union, child, strict=True))
    for state in (facts, bytes(union)):
        a = sorted((tuple(r), tuple(e)) for g in hooked.relaxers.values() for r, e in g.relaxed(state))
        b = sorted((tuple(r), tuple(e)) for g in plain.relaxers.values() for r, e in g.relaxed(state))
        assert a == b and a


# -- guarded probing --------------------------------------------------------------------------------
@pytest.mark.parametrize("files", [TRUCKS, BLOCKS, (str(DATA / "gripper_user.py"), str(DATA / "gripper-user-4.pddl"))])
def test_guarded_probing_gives_the_same_successors_as_trying_every_instantiation(files):
    loaded = load(*files)
    guarded = LocalSearch(loaded.encoding, Simulator(loaded.encoding))
    plain = LocalSearch(loaded.encoding, Simulator(loaded.encoding))
    plain._guards = {}
    assert guarded._guards  # the Python operators are guarded
    rng = random.Random(1)
    facts, cost = bytes(loaded.task.init), 0.0
    for _ in range(150):  # a random walk; the guards learn as it goes
        a = [(s, c) for s, c, _, _ in guarded.successors(facts, cost)]
        b = [(s, c) for s, c, _, _ in plain.successors(facts, cost)]
        assert a == b
        if not a:
            break
        (_, facts), cost = rng.choice(a), 0.0
    # and it tried fewer instantiations once it had learnt
    g = next(iter(guarded._guards.values()))
    assert len(g.candidates(facts)) <= len(g.all)


def test_guards_skip_what_the_first_read_refuses():
    loaded = load(*TRUCKS)
    local = LocalSearch(loaded.encoding, Simulator(loaded.encoding))
    facts = bytes(loaded.task.init)
    local.successors(facts, 0.0)
    drive = next(g for code, g in local._guards.items() if loaded.encoding.operators[code].name == "drive")
    # 2 trucks, 6 cities: of the 72 drives, those from a truck's own city along a road remain
    # (the static road read after the truck's place counts for nothing): t1 at c1, t2 at c3
    left = [drive.all[i] for i in drive.candidates(facts)]
    names = loaded.task.names
    assert len(drive.all) == 72
    assert sorted(" ".join(names[o] for o in x) for x in left) == ["t1 c1 c2", "t1 c1 c6", "t2 c3 c2", "t2 c3 c4"]
    assert isinstance(drive, Guards)


# -- width search ---------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["bfws", "bfws-r", "alt-bfws"])
@pytest.mark.parametrize("files", [TRUCKS, BLOCKS])
def test_width_searches_solve_small_python_domains_and_their_plans_validate(kind, files):
    loaded = load(*files)
    local = LocalSearch(loaded.encoding, Simulator(loaded.encoding), kind)
    assert local.width is not None
    search = WidthSearch(local.width, bytes(loaded.task.init), 0.0, kind)
    found = search.run(200_000)
    assert found.solved and found.goals == 0
    program = local.sequence(found.steps)
    actions = Simulator(loaded.encoding).actions(program)
    assert validate_plan(loaded.task, actions).valid


def test_bfws_r_takes_its_relevant_facts_from_a_relaxed_plan_run_on_the_simulator():
    loaded = load(*TRUCKS)
    local = LocalSearch(loaded.encoding, Simulator(loaded.encoding), "bfws-r")
    assert local.width is not None
    search = WidthSearch(local.width, bytes(loaded.task.init), 0.0, "bfws-r")
    search.run(1)
    assert search.relevant is not None
    task = loaded.task
    relevant = {f for f in range(len(search.relevant)) if search.relevant[f]}
    assert set(local.width.goal_facts()) <= relevant  # every goal fact is reached by the relaxation
    # p1 (at c1, to c6) goes by t1 (at c1, a road to c6): the relaxed plan loads it into t1
    ids = task.object_id
    assert task.fact_id(task.domain.predicates["in"], (ids["p1"], ids["t1"])) in relevant
    assert task.fact_id(task.domain.predicates["in"], (ids["p1"], ids["t2"])) not in relevant
    assert len(relevant) < len(search.relevant) / 2  # 16 of the 44 facts


def test_a_width_search_goes_on_where_it_stopped():
    loaded = load(*TRUCKS)
    local = LocalSearch(loaded.encoding, Simulator(loaded.encoding), "bfws")
    assert local.width is not None
    start = bytes(loaded.task.init)
    whole = WidthSearch(local.width, start, 0.0).run(200_000)
    pieces = WidthSearch(local.width, start, 0.0)
    spent, found = 0, pieces.run(20)
    while not found.solved:
        spent += found.evaluations
        found = pieces.run(20)
    # the same search, cut in pieces: the same plan, the same states generated in all
    assert found.steps == whole.steps and spent + found.evaluations == whole.evaluations


def test_bfws_solves_a_pddl_task():
    loaded = load(
        str(shared_path("ipc/logistics00/domain.pddl")), str(shared_path("ipc/logistics00/probLOGISTICS-4-0.pddl"))
    )
    local = LocalSearch(loaded.encoding, Simulator(loaded.encoding, fitness="goals"), "bfws")
    assert local.width is not None
    found = WidthSearch(local.width, bytes(loaded.task.init), 0.0).run(200_000)
    assert found.solved
    assert validate_plan(loaded.task, Simulator(loaded.encoding).actions(local.sequence(found.steps))).valid


# -- inside GP ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("files", [TRUCKS, BLOCKS])
def test_the_default_run_solves_the_python_domains_by_bfws_deterministically(files):
    loaded = load(*files)
    settings = Settings(population=40, generations=5, seed=1, stop_at_first=True)
    a, b = Run(loaded.encoding, settings).run(), Run(loaded.encoding, settings).run()
    assert a.solved and a.program == b.program and a.evaluations == b.evaluations
    assert a.local_search is not None and a.local_search["width_searches"] >= 1
    assert validate_plan(loaded.task, Simulator(loaded.encoding).actions(a.program)).valid
    ehc = Run(loaded.encoding, Settings(population=40, generations=5, seed=1, stop_at_first=True, search="ehc")).run()
    assert ehc.local_search is not None and ehc.local_search["width_searches"] == 0


def test_solve_reports_the_search_in_json_and_the_same_run_on_any_number_of_workers(run_cli, tmp_path):
    runs = []
    for workers in (1, 2):
        out = tmp_path / f"run{workers}.json"
        code, _, err = run_cli(
            "solve",
            *TRUCKS,
            "--seed",
            "3",
            "--islands",
            "2",
            "--workers",
            str(workers),
            "--generations",
            "4",
            "--population",
            "30",
            "--json",
            str(out),
            "--no-progress",
        )
        assert code == 0, err
        runs.append(json.loads(out.read_text()))
    assert runs[0]["search"] == "bfws-r" and runs[0]["settings"]["search"] == "auto"
    assert runs[0]["plan"] == runs[1]["plan"] and runs[0]["evaluations"] == runs[1]["evaluations"]
    out = tmp_path / "ehc.json"
    code, _, _ = run_cli("solve", *TRUCKS, "--search", "ehc", "--generations", "3", "--json", str(out), "--no-progress")
    assert json.loads(out.read_text())["search"] == "ehc"
    out = tmp_path / "paper.json"
    code, _, _ = run_cli("solve", *BLOCKS, "--paper", "--generations", "2", "--json", str(out), "--no-progress")
    assert json.loads(out.read_text())["search"] is None  # --paper: no local search at all


@pytest.mark.parametrize("files", [TRUCKS, BLOCKS])
def test_a_run_resumed_from_a_mark_goes_on_as_the_uninterrupted_run_with_its_width_search(files):
    loaded = load(*files)
    settings = Settings(population=30, generations=6, seed=4, local_search=20)  # small: several calls
    a, b, mark = resumed_from_a_mark(loaded.encoding, settings)
    assert mark["width"] is not None
    assert a.program == b.program and a.evaluations == b.evaluations
