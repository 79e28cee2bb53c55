"""The library API (``sinergy.solve``, ``sinergy.anytime``): typed results, typed errors, the
improvements as a callback and as an iterator, nothing printed; and the README's example, run."""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import pytest

import sinergy
from sinergy.check.validate import validate_plan
from sinergy.solving.load import load

from .conftest import shared_path

README = Path(__file__).resolve().parent.parent / "README.md"


def _strictly_better(found) -> bool:
    return all((b.cost, b.length) < (a.cost, a.length) for a, b in zip(found, found[1:]))


def test_solve_returns_a_typed_result_whose_plan_is_valid(capsys):
    result = sinergy.solve("briefcase", "BP-3", seed=1, generations=40)
    assert isinstance(result, sinergy.Result)
    assert result.solved and result.reason is None
    assert all(isinstance(name, str) and isinstance(args, tuple) for name, args in result.plan)
    check = validate_plan(load("briefcase", "BP-3").task, result.plan)
    assert check.valid and check.cost == result.cost == result.length
    assert result.stats.generations == 40 and result.stats.stopped == "generations"
    assert result.stats.evaluations > 0 and result.stats.first_solution_generation == 1
    assert result.settings.seed == 1 and result.settings.generations == 40
    # the improvements: at least two on this seed, strictly better, the last one the plan returned
    assert len(result.improvements) >= 2 and _strictly_better(result.improvements)
    assert result.improvements[-1].plan == result.plan
    assert [i.generation for i in result.improvements] == sorted(i.generation for i in result.improvements)
    assert result.plan_text().endswith(f"; cost = {result.length} (unit cost)\n")
    assert capsys.readouterr() == ("", "")  # the library prints nothing


def test_the_callback_sees_each_improvement_as_it_is_found():
    seen = []
    result = sinergy.solve("briefcase", "BP-3", seed=1, generations=40, callback=seen.append)
    assert seen == list(result.improvements)


def test_the_callback_works_with_islands_on_several_workers():
    seen = []
    result = sinergy.solve("briefcase", "BP-3", seed=1, generations=30, workers=2, callback=seen.append)
    assert result.settings.islands == 2
    assert seen and _strictly_better(seen) and result.solved
    assert (result.cost, result.length) <= (seen[-1].cost, seen[-1].length)


def test_anytime_yields_the_same_improvements_as_solve_for_the_same_seed():
    run = sinergy.anytime("briefcase", "BP-3", seed=1, generations=40)
    assert run.result is None
    found = list(run)
    solved = sinergy.solve("briefcase", "BP-3", seed=1, generations=40)
    assert [(f.plan, f.generation) for f in found] == [(f.plan, f.generation) for f in solved.improvements]
    assert run.result is not None and run.result.plan == solved.plan
    assert run.result.stats.stopped == "generations" and run.result.stats.generations == 40


def test_leaving_the_anytime_loop_stops_the_run_there():
    run = sinergy.anytime("briefcase", "BP-3", seed=1, generations=1000)
    first = next(iter(run))
    run.close()
    assert run.result is not None and run.result.stats.stopped == "interrupted"
    assert run.result.stats.generations < 1000
    assert run.result.plan == first.plan


def test_anytime_refuses_several_islands():
    with pytest.raises(sinergy.InputError, match="one island"):
        sinergy.anytime("briefcase", "fig3", workers=2)


def test_the_problem_may_be_pddl_text_a_path_or_a_problem_object():
    path = shared_path("paper/bp-adl/bp-1.pddl")
    text = path.read_text()
    by_name = sinergy.solve("briefcase", "BP-1", seed=2, generations=5)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sinergy.SinergyWarning)  # the file names domain briefcase-adl
        by_text = sinergy.solve("briefcase", text, seed=2, generations=5)
        by_path = sinergy.solve("briefcase", path, seed=2, generations=5)
    assert by_name.plan == by_text.plan == by_path.plan
    problem = load("briefcase", "BP-1").task.problem
    assert sinergy.solve(sinergy.load("briefcase", "fig3").domain, problem, seed=2, generations=5).plan == by_name.plan


def test_bad_input_raises_input_error_with_file_and_line():
    text = (
        "(define (problem p) (:domain briefcase)\n (:objects o1 - obj)\n (:init (at o1 nowhere))\n (:goal (at o1 l1)))"
    )
    with pytest.raises(sinergy.InputError) as caught:
        sinergy.solve("briefcase", text)
    assert caught.value.file == "<problem text>" and caught.value.line == 3
    assert "nowhere" in caught.value.message


def test_unknown_settings_and_bad_values_raise_input_error():
    with pytest.raises(sinergy.InputError, match="unknown setting.*populaton"):
        sinergy.solve("briefcase", "fig3", populaton=10)
    with pytest.raises(sinergy.InputError, match="bad settings"):
        sinergy.solve("briefcase", "fig3", population=0)
    with pytest.raises(sinergy.InputError, match="workers"):
        sinergy.solve("briefcase", "fig3", workers=0)
    with pytest.raises(sinergy.InputError, match="unknown problem"):
        sinergy.solve("briefcase", "no-such-instance")


def test_a_time_limit_alone_lets_the_run_use_its_time():
    result = sinergy.solve("briefcase", "fig3", seed=1, time_limit=0.5)
    assert result.settings.generations is None and result.stats.stopped == "time-limit"


def test_a_whole_settings_object_is_taken_as_it_is():
    settings = sinergy.Settings(seed=3, generations=4, population=50)
    result = sinergy.solve("briefcase", "fig3", settings=settings, local_search=0)
    assert result.stats.generations == 4 and result.settings.population == 50 and result.settings.local_search == 0


def test_the_readme_example_runs(capsys):
    """The README's "From Python" example, extracted and run as it is."""
    section = README.read_text().split("## From Python", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S)
    assert code is not None
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the example runs without a warning
        exec(compile(code.group(1), str(README), "exec"), {})
    out = capsys.readouterr().out
    assert out.startswith("True ")
    assert "better plan:" in out
    assert re.search(r"^\(put-in o\d b\d\)$", out, re.M)
    assert "bad input: <problem text> 1 syntax error" in out


@pytest.mark.parametrize(
    ("flags", "options"),
    [
        (["--time-limit", "5"], {"time_limit": 5.0}),
        (["--time-limit", "5", "--generations", "50"], {"time_limit": 5.0, "generations": 50}),
        (["--time-limit", "5", "--paper"], {"time_limit": 5.0, "paper": True}),
        (["--population", "30"], {"population": 30}),
    ],
)
@pytest.mark.parametrize("cap", [None, 77])
def test_the_command_line_and_the_library_build_the_same_settings(flags, options, cap):
    """``sinergy solve`` and :func:`sinergy.solve` build their settings the one way
    (``layered(..., time_decides=True)``): a time limit without a generation cap from the flags,
    ``--paper`` or the domain's recommendation (``cap``) means no cap, the same in both."""
    import dataclasses

    from sinergy.api import prepare
    from sinergy.app import cli
    from sinergy.gp.settings import PAPER_SETUP
    from sinergy.io.domains import load_domain

    domain = load_domain("briefcase")
    if cap is not None:
        domain = dataclasses.replace(domain, settings={**domain.settings, "generations": cap})
    args = cli.build_parser().parse_args(["solve", "briefcase", "fig3", "--workers", "1", *flags])
    from_flags = cli._settings(args, domain)
    options = dict(options)
    if options.pop("paper", False):  # the library has no --paper: its set-up given as options
        options = {**PAPER_SETUP, "islands": 1, **options}
    _, from_library, _ = prepare(domain, "fig3", **options)
    assert from_flags == from_library
    uncapped = "--time-limit" in flags and "--generations" not in flags and "--paper" not in flags and cap is None
    assert (from_flags.generations is None) == uncapped
