"""The one driver loop (:class:`sinergy.gp.run.Driver`): its stop rules, the hooks it tells after
each generation, and runs advanced in pieces (islands, anytime) that are the run advanced whole."""

from __future__ import annotations

from sinergy.gp.run import Driver, GenerationStats, Run, Stop
from sinergy.gp.selection import key_of
from sinergy.gp.settings import Settings

SETTINGS = Settings(seed=3, population=40, generations=25, local_search=0, growth=0)


def _fingerprint(result):
    return (result.program, result.evaluations, result.generations, result.stopped, result.first_solution_generation)


def test_the_hooks_are_told_after_each_generation_in_order(fig3):
    told: list[tuple[str, int]] = []
    bests = []

    def best(program, evaluation, generation):
        told.append(("best", generation))
        bests.append(key_of(evaluation, len(program)))

    def generation(stats: GenerationStats) -> None:
        told.append(("generation", stats.generation))

    run = Run(fig3, SETTINGS)
    driver = Driver(
        run, on_generation=generation, on_best=best, marking=True, on_mark=lambda m: told.append(("mark", m.generation))
    )
    result = driver.complete()
    assert result.stopped is Stop.GENERATIONS and result.generations == 25
    gens = [g for what, g in told if what == "generation"]
    assert gens == list(range(1, 26)) == [s.generation for s in run.state.history]
    assert [g for what, g in told if what == "mark"] == gens  # no time limit: every generation is whole
    for g in gens:  # within a generation: its statistics, its new best if any, its mark
        kinds = [what for what, at in told if at == g]
        assert kinds in (["generation", "mark"], ["generation", "best", "mark"])
    assert bests and all(b < a for a, b in zip(bests, bests[1:]))  # each told once, better than the last
    assert driver.mark is not None and driver.mark.generation == 25


def test_a_run_advanced_in_pieces_is_the_run_advanced_whole(fig3):
    whole = Run(fig3, SETTINGS).run()
    run = Run(fig3, SETTINGS)
    driver = Driver(run)
    for until in (1, 4, 10, 11, 17):
        assert driver.advance(until) is None and run.state.generation == until
    assert driver.advance() is Stop.GENERATIONS
    assert _fingerprint(run.result(Stop.GENERATIONS)) == _fingerprint(whole)


def test_stop_ends_the_run_between_generations_and_a_budget_comes_first(fig3):
    run = Run(fig3, SETTINGS)
    driver = Driver(run)
    assert driver.advance(30, stop=lambda: run.state.generation >= 7) is Stop.INTERRUPTED
    assert run.state.generation == 7
    # the generation cap is asked before stop(): a run at its cap ends by it
    assert driver.advance(None, stop=lambda: True) is Stop.INTERRUPTED
    Driver(run).advance()
    assert Driver(run).advance(None, stop=lambda: True) is Stop.GENERATIONS


def test_the_evaluation_budget_and_the_first_solution_stop_the_run(fig3):
    budget = Run(fig3, Settings(seed=1, population=40, generations=100, evaluations=500, local_search=0)).run()
    assert budget.stopped is Stop.EVALUATIONS and budget.evaluations >= 500
    first = Run(fig3, Settings(seed=1, population=40, generations=100, stop_at_first=True, local_search=0)).run()
    assert first.stopped is Stop.FIRST_SOLUTION and first.generations == first.first_solution_generation
