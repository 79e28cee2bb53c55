"""The evolution engine: genomes, crossover, incremental evaluation, determinism, solving."""

from __future__ import annotations

import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sinergy.compile import compile_task
from sinergy.gp.encoding import Encoding
from sinergy.gp.programs import depth, random_program, subtree_start
from sinergy.gp.run import Run
from sinergy.gp.settings import Settings
from sinergy.gp.simulator import Simulator
from sinergy.io.domains import load_domain
from sinergy.io.instances import load_instance
from tests.conftest import shared_path


@pytest.fixture(scope="module")
def bp3():
    d = load_domain("briefcase")
    return Encoding(compile_task(d, load_instance(str(shared_path("paper/bp-adl/bp-3.pddl")), d)))


def is_complete(enc: Encoding, program: list[int]) -> bool:
    need = 0
    for c in program:
        need += 1 - enc.code_arity(c)
        if need <= 0:
            return False
    return need == 1


@given(seed=st.integers(0, 10_000), d=st.integers(1, 7), full=st.booleans())
@settings(max_examples=60, deadline=None)
def test_random_programs_are_complete_and_within_depth(bp3, seed, d, full):
    prog = random_program(random.Random(seed), bp3, d, full=full)
    assert is_complete(bp3, prog)
    got = depth(prog, bp3.n_ops, bp3.arity)
    assert got <= d
    if full:
        assert got == d


@given(seed=st.integers(0, 10_000))
@settings(max_examples=60, deadline=None)
def test_subtree_slices_are_complete_programs(bp3, seed):
    rng = random.Random(seed)
    prog = random_program(rng, bp3, 6, full=False)
    end = rng.randrange(len(prog))
    start = subtree_start(prog, end, bp3.n_ops, bp3.arity)
    assert is_complete(bp3, prog[start : end + 1])


@given(seed=st.integers(0, 100_000))
@settings(max_examples=80, deadline=None)
def test_crossover_children_complete_and_incremental_evaluation_matches_fresh(bp3, seed):
    run = Run(bp3, Settings(seed=seed, max_size=400))
    a = random_program(run.rng, bp3, 7, full=True)
    b = random_program(run.rng, bp3, 7, full=False)
    fresh = Simulator(bp3)
    parent_cps: list = []
    fresh.evaluate(a, checkpoints=parent_cps)
    (c1, shared1), (c2, _) = run.breeder.crossover(run.rng, a, b)
    assert is_complete(bp3, c1) and is_complete(bp3, c2)
    assert c1[:shared1] == a[:shared1]
    ev, cps = run.evaluate(c1, parent_cps, shared1)
    assert ev == fresh.evaluate(c1)
    # the child's checkpoints are those a fresh run would make
    own: list = []
    fresh.evaluate(c1, checkpoints=own)
    assert cps == own


def _bp(i: int) -> Encoding:
    d = load_domain("briefcase")
    return Encoding(compile_task(d, load_instance(str(shared_path(f"paper/bp-adl/bp-{i}.pddl")), d)))


def test_same_seed_same_run():
    enc = _bp(2)
    r1 = Run(enc, Settings(seed=11, generations=25)).run()
    r2 = Run(enc, Settings(seed=11, generations=25)).run()
    assert r1.program == r2.program
    strip = [
        (h.generation, h.best_fitness, h.mean_fitness, h.best_length, h.solved_count, h.evaluations) for h in r1.history
    ]
    assert strip == [
        (h.generation, h.best_fitness, h.mean_fitness, h.best_length, h.solved_count, h.evaluations) for h in r2.history
    ]
    r3 = Run(enc, Settings(seed=12, generations=25)).run()
    assert [h.mean_fitness for h in r3.history] != [h.mean_fitness for h in r1.history]


def test_fig3_is_solved_with_the_shortest_plan(fig3):
    result = Run(fig3, Settings(seed=0, generations=20)).run()
    assert result.solved and result.first_solution_generation is not None
    assert result.evaluation.length == 2


def test_run_keeps_shortening_after_the_first_solution():
    enc = _bp(1)
    result = Run(enc, Settings(seed=2, generations=200)).run()
    assert result.solved
    assert result.evaluation.length <= result.first_solution_length
    solved_lengths = [h.best_length for h in result.history if h.best_solved]
    assert solved_lengths == sorted(solved_lengths, reverse=True)  # never gets worse once solved


def test_fitness_proportionate_selection_runs_and_is_deterministic():
    enc = _bp(1)
    a = Run(enc, Settings(seed=5, generations=15, selection="proportionate")).run()
    b = Run(enc, Settings(seed=5, generations=15, selection="proportionate")).run()
    assert a.program == b.program and [h.mean_fitness for h in a.history] == [h.mean_fitness for h in b.history]


def test_mutation_rate_changes_the_run():
    enc = _bp(1)
    a = Run(enc, Settings(seed=5, generations=10, mutation_rate=0.0)).run()
    b = Run(enc, Settings(seed=5, generations=10, mutation_rate=0.2)).run()
    assert [h.mean_size for h in a.history] != [h.mean_size for h in b.history]


def test_time_limit_stops_the_run():
    enc = _bp(4)
    result = Run(enc, Settings(seed=0, generations=100_000, time_limit=1.0)).run()
    assert result.stopped == "time-limit"
    assert result.seconds < 5


@pytest.mark.parametrize("instance", [1, 2, 3, 4, 5, 6])
def test_paper_bp_instances_are_solved_within_200_x_1000(instance):
    """Table 6, BP-1 … BP-6: solved within the paper's budget (first solution, one seed)."""
    result = Run(_bp(instance), Settings(seed=0, stop_at_first=True)).run()
    assert result.solved, f"BP-{instance}: best fitness {result.evaluation.fitness} after {result.generations}"


def test_the_time_limit_holds_in_the_first_generation(fig3):
    """A slow fitness: the first generation stops evaluating when the limit passes."""
    import time as _time

    from sinergy.gp.run import Stop

    run = Run(fig3, Settings(population=200, generations=None, time_limit=0.2, seed=1, local_search=0))
    original = run.simulator.evaluate

    def slow(*args, **kwargs):
        _time.sleep(0.02)
        return original(*args, **kwargs)

    run.simulator.evaluate = slow  # type: ignore[method-assign]
    result = run.run()
    assert result.stopped == Stop.TIME_LIMIT and result.generations == 1
    assert result.evaluations < 50  # 200 evaluations of 20 ms each would take 4 s
    assert result.program  # the best of those evaluated is kept
