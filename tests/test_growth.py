"""Goal-by-goal growth (sinergy.gp.growth): committed plan prefixes, backtracking, elimination
over the whole plan, and determinism with islands."""

from __future__ import annotations

import json
from dataclasses import replace

from sinergy.check.validate import validate_plan
from sinergy.compile import compile_task
from sinergy.gp.encoding import Encoding
from sinergy.gp.run import Run
from sinergy.gp.settings import Settings
from sinergy.gp.simulator import Simulator
from sinergy.io.pddl import parse_domain_text, parse_problem_text
from sinergy.parallel.islands import evolve
from sinergy.solving.load import load

from .conftest import shared_path

# Two goals a and b. make-a reaches a at once but closes the way to b for good; make-b and then
# finish-a reach both. A goal-count fitness rewards make-a first: committing it is a dead end.
TRAP = """
(define (domain trap) (:requirements :strips)
  (:predicates (a) (b) (can-b) (spare))
  (:action make-a :parameters () :precondition (can-b) :effect (and (a) (not (can-b))))
  (:action make-b :parameters () :precondition (can-b) :effect (b))
  (:action finish-a :parameters () :precondition (b) :effect (a))
  (:action idle :parameters () :precondition (spare) :effect (not (spare))))
"""
TRAP_PROBLEM = "(define (problem t) (:domain trap) (:init (can-b) (spare)) (:goal (and (a) (b))))"


def trap() -> Encoding:
    return Encoding(compile_task(parse_domain_text(TRAP), parse_problem_text(TRAP_PROBLEM)))


def briefcase(name: str = "bp-s10"):
    return load("briefcase", str(shared_path(f"paper/bp-adl/{name}.pddl")))


def test_a_committed_prefix_is_never_lost_the_reported_program_replays_it_from_the_initial_state():
    loaded = briefcase("bp-s15")
    # GP alone: local search would reach every goal at once, leaving nothing to commit
    run = Run(loaded.encoding, Settings(population=30, generations=3, seed=1, local_search=0))
    run.start()
    run.advance(3)
    growth = run.growth
    assert growth is not None and growth.commits >= 1 and growth.steps
    committed = list(growth.steps)
    result = run.result()
    fresh = Simulator(loaded.encoding)  # no start of its own: the initial state
    assert fresh.plan(result.program)[: len(committed)] == committed
    assert fresh.evaluate(result.program) == result.evaluation
    # every program now starts where the committed steps end, and counts them in its length
    assert run.simulator.base is not None and run.simulator.base[2] == len(committed)
    best = min(range(len(run.population)), key=lambda i: (run.evals[i].fitness, len(run.population[i])))
    assert run.evals[best].length >= len(committed)


def test_a_commit_needs_the_goals_it_asks_for():
    loaded = briefcase()
    run = Run(loaded.encoding, Settings(population=30, generations=1, seed=1, growth=10_000, stop_at_first=True))
    run.start()
    assert run.growth is not None and run.growth.commits == 0 and run.simulator.base is None


def test_backtracking_reopens_a_committed_dead_end():
    # hill-climbing commits to the trap; the default (ehc-lama) has its complete lama search,
    # which solves the trap in the first generation with nothing committed
    settings = Settings(
        population=20, generations=40, seed=0, fitness="goals", backtrack=3, stop_at_first=True, search="ehc"
    )
    run = Run(trap(), settings)
    result = run.run()
    assert run.growth is not None and run.growth.backtracks >= 1
    assert result.solved
    actions = Simulator(trap()).actions(result.program)
    assert actions[0] != ("make-a", ()) and validate_plan(trap().task, actions).valid
    # the same run that never re-opens what it committed stays in the dead end
    stuck = Run(trap(), replace(settings, backtrack=10_000)).run()
    assert not stuck.solved


def test_elimination_over_the_whole_plan_keeps_it_valid_and_never_longer():
    loaded = briefcase("bp-s15")
    # a small hill-climbing budget: the climbs stop short, so prefixes are committed before a plan solves
    result = Run(loaded.encoding, Settings(population=30, generations=25, seed=2, local_search=5)).run()
    assert result.solved and result.growth is not None and result.growth["commits"] >= 1
    # the committed segments became one, without the steps elimination removed
    assert result.growth["segments"] == 1
    actions = Simulator(loaded.encoding).actions(result.program)
    assert validate_plan(loaded.task, actions).valid
    assert len(actions) == result.evaluation.length <= result.first_solution_length


def test_growth_with_islands_is_the_same_run_with_any_number_of_workers():
    loaded = briefcase("bp-s15")
    settings = Settings(population=20, generations=8, seed=2, local_search=5, islands=2, migration_interval=2)
    one = evolve(loaded.encoding, settings, workers=1)
    two = evolve(loaded.encoding, settings, workers=2)
    assert one.growth is not None and one.growth["commits"] >= 1
    assert (one.program, one.evaluation, one.evaluations, one.growth) == (
        two.program,
        two.evaluation,
        two.evaluations,
        two.growth,
    )


def test_the_json_log_records_growth_and_paper_turns_it_off(run_cli, tmp_path):
    log = tmp_path / "run.json"
    problem = str(shared_path("paper/bp-adl/bp-s10.pddl"))
    code, _, _ = run_cli("solve", "briefcase", problem, "--generations", "3", "--json", str(log), "--no-progress")
    data = json.loads(log.read_text())
    assert data["settings"]["growth"] == Settings().growth > 0
    assert set(data["growth"]) == {"commits", "backtracks", "segments", "committed_steps"}
    run_cli("solve", "briefcase", problem, "--paper", "--generations", "2", "--json", str(log), "--no-progress")
    data = json.loads(log.read_text())
    assert data["settings"]["growth"] == 0 and data["growth"] is None
