"""Plan-aware mutation (sinergy.gp.variation): pruning dead code keeps the plan exactly;
insertion puts an applicable action at the point it names; runs stay deterministic."""

from __future__ import annotations

import json
import random
from dataclasses import replace

import pytest

from sinergy.gp.local import LocalSearch
from sinergy.gp.programs import Program, random_program
from sinergy.gp.run import Run
from sinergy.gp.settings import Settings
from sinergy.gp.simulator import Simulator
from sinergy.gp.variation import PlanMutation
from sinergy.parallel.islands import evolve
from sinergy.solving.load import load

from .conftest import shared_path

BP_ADL = "paper/domains/bp-adl.pddl"


def _loaded(case: str, binding: str | None = None):
    if case == "bp-adl":
        return load(str(shared_path(BP_ADL)), str(shared_path("paper/bp-adl/bp-s10.pddl")), binding=binding)
    domain, problem = case.split(":")
    return load(domain, problem, binding=binding)


def _mutation(loaded, seed: int = 0) -> tuple[PlanMutation, Simulator]:
    enc = loaded.encoding
    sim = Simulator(enc, fitness="goals")
    return PlanMutation(enc, sim, LocalSearch(enc, sim), random.Random(seed)), sim


def _outcome(sim: Simulator, program: Program):
    """Everything a program's run gives: its plan (all calls, applied or not, are not compared:
    pruning removes refused ones), its evaluation and the final state."""
    ev = sim.evaluate(program)
    return sim.plan(program), ev, bytes(sim.world.facts)


@pytest.mark.parametrize(
    ("case", "binding"),
    [("briefcase:BP-4", None), ("robot:RNP-3", None), ("bp-adl", None), ("briefcase:BP-4", "applicable")],
)
def test_pruning_dead_code_keeps_the_plan_state_and_fitness_and_only_shrinks(case, binding):
    loaded = _loaded(case, binding)
    mutation, sim = _mutation(loaded)
    assert mutation.prunes
    rng = random.Random(1)
    pruned = removed = 0
    for _ in range(150):
        program = random_program(rng, loaded.encoding, rng.randint(3, 9), full=rng.random() < 0.5)
        done = mutation.prune(program)
        if done is None:
            continue
        child, shared = done
        assert child[:shared] == program[:shared] and len(child) < len(program)
        assert _outcome(sim, child) == _outcome(sim, program)
        # nothing is left to prune but single refused leaves: pruning twice changes nothing more
        again = mutation.prune(child)
        assert again is None
        pruned += 1
        removed += len(program) - len(child)
    # random programs are mostly dead code: most are pruned, by many nodes
    assert pruned >= 80 and removed >= 5 * pruned


def test_pruning_a_hand_written_program_removes_exactly_its_refused_calls():
    loaded = load("briefcase", "BP-1")
    mutation, sim = _mutation(loaded)
    enc = loaded.encoding
    codes = {op.name: c for c, op in enumerate(enc.operators[: enc.n_real_ops])}
    t = enc.terminal
    live = [t(1), t(0), codes["put-in"]]  # (put-in t2 t1): o2 into b1, applied
    assert [s.applied for s in sim.trace(live).steps] == [True]
    # (prog2 LIVE (take-out t1)): o1 is in no briefcase, the take-out is refused
    program = [*live, t(0), codes["take-out"], enc.sequence]
    assert [s.applied for s in sim.trace(program).steps] == [True, False]
    assert mutation.prune(program) == (live, len(live))
    # (put-in LIVE t1): o2 is in b1 already, the outer put-in is refused; it becomes its first argument
    program = [*live, t(0), codes["put-in"]]
    assert [s.applied for s in sim.trace(program).steps] == [True, False]
    assert mutation.prune(program) == (live, len(live))
    # (put-in (take-out t2) t1): the take-out is refused and the put-in of o2 applies; the dead
    # subtree (take-out t2) becomes its leaf t2, whose value it gave
    program = [t(1), codes["take-out"], t(0), codes["put-in"]]
    assert [s.applied for s in sim.trace(program).steps] == [False, True]
    assert mutation.prune(program) == (live, 1)
    # a program whose every call applies has nothing to prune
    assert mutation.prune([*live, t(1), codes["take-out"], enc.sequence]) is None


def test_pruning_is_off_where_a_refused_call_matters():
    typed = load("briefcase", "BP-4", encoding="typed")
    turns = load("two-robots", "2RNP-1")
    assert not _mutation(typed)[0].prunes  # a refused call still sets its value's slots
    off = _mutation(turns)[0]
    assert not off.prunes and not off.inserts  # a refused call is a robot's wait
    assert off.mutate(random_program(random.Random(0), turns.encoding, 5, full=True)) is None


@pytest.mark.parametrize("case", ["briefcase:BP-4", "bp-adl"])
def test_insertion_puts_an_action_applicable_there_after_the_steps_it_keeps(case):
    loaded = _loaded(case)
    mutation, sim = _mutation(loaded, seed=3)
    enc = loaded.encoding
    rng = random.Random(2)
    inserted = 0
    for _ in range(60):
        program = random_program(rng, enc, rng.randint(4, 9), full=True)
        plan = sim.plan(program)
        if not plan:
            continue
        done = mutation.insert(program)
        assert done is not None  # briefcases can always move
        child, shared = done
        assert child[:shared] == program[:shared] and len(child) > len(program)
        # k: the parent's applied steps before the insertion point, kept as they were
        k = len(sim.plan(program[:shared])) if shared else 0
        after = sim.plan(child)
        assert after[:k] == plan[:k]
        # the next step is the inserted action, applied in the state the k steps reach
        sim.reset()
        for code, objects in plan[:k]:
            sim.task.body(enc.operators[code])(sim.world, *objects)
        applicable = LocalSearch(enc, sim).applicable(bytes(sim.world.facts), sim.world.cost)
        assert after[k] in applicable
        inserted += 1
    assert inserted >= 30


def test_insertion_points_cover_the_start_and_the_end_of_the_plan():
    loaded = _loaded("briefcase:BP-4")
    mutation, sim = _mutation(loaded, seed=5)
    program = random_program(random.Random(7), loaded.encoding, 8, full=True)
    n = len(sim.plan(program))
    assert n >= 3
    points = set()
    for _ in range(40 * (n + 1)):
        child, shared = mutation.insert(program)
        points.add(shared)
    ends = [i for i, c in enumerate(program) if c < loaded.encoding.n_real_ops]
    applied = [i for i, s in zip(ends, sim.trace(program).steps) if s.applied]
    assert points == {0, *(e + 1 for e in applied)}


def test_runs_with_plan_aware_mutation_are_deterministic_and_differ_from_subtree_mutation():
    loaded = load("briefcase", "BP-4")
    settings = Settings(population=40, generations=6, seed=4, local_search=0, growth=0, mutation_rate=0.5)
    planned = replace(settings, plan_mutation=1.0)
    a = Run(loaded.encoding, planned).run()
    b = Run(loaded.encoding, planned).run()
    assert (a.program, a.evaluation, a.evaluations) == (b.program, b.evaluation, b.evaluations)
    blind = Run(loaded.encoding, settings).run()
    assert blind.program != a.program
    # pruned programs are smaller: the population's programs shrink
    assert len(a.program) < len(blind.program)


def test_plan_aware_mutation_with_islands_is_the_same_run_with_any_number_of_workers():
    loaded = load("briefcase", "BP-4")
    settings = Settings(
        population=20, generations=6, seed=2, local_search=5, islands=2, migration_interval=2, plan_mutation=1.0
    )
    one = evolve(loaded.encoding, settings, workers=1)
    two = evolve(loaded.encoding, settings, workers=2)
    assert (one.program, one.evaluation, one.evaluations) == (two.program, two.evaluation, two.evaluations)


def test_the_json_log_records_plan_mutation_and_paper_turns_it_off(run_cli, tmp_path):
    log = tmp_path / "run.json"
    run_cli("solve", "briefcase", "BP-1", "--generations", "2", "--plan-mutation", "0.5", "--json", str(log))
    assert json.loads(log.read_text())["settings"]["plan_mutation"] == 0.5
    run_cli("solve", "briefcase", "BP-1", "--paper", "--generations", "2", "--json", str(log), "--no-progress")
    assert json.loads(log.read_text())["settings"]["plan_mutation"] == 0.0
    code, _, err = run_cli("solve", "briefcase", "BP-1", "--plan-mutation", "2", "--generations", "2")
    assert code == 2 and "rates must be in [0, 1]" in err
