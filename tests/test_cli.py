"""The command line: plan output, exit codes, JSON, and one clear line for every bad input."""

from __future__ import annotations

import json
import textwrap

import pytest

from tests.conftest import SINERGY, run_process, shared_path, spawned


def test_solve_fig3_prints_an_ipc_plan_and_a_summary(run_cli, tmp_path):
    plan_file = tmp_path / "plan.txt"
    json_file = tmp_path / "run.json"
    code, out, err = run_cli(
        "solve",
        "briefcase",
        "fig3",
        "--seed",
        "1",
        "--generations",
        "30",
        "--plan-file",
        str(plan_file),
        "--json",
        str(json_file),
    )
    assert code == 0
    lines = out.strip().splitlines()
    assert lines[-1] == f"; cost = {len(lines) - 1} (unit cost)"
    assert all(line.startswith("(") and line.endswith(")") for line in lines[:-1])
    assert plan_file.read_text() == out
    assert "solved: first solution at generation" in err
    data = json.loads(json_file.read_text())
    assert data["solved"] and data["validated"]
    assert data["plan_length"] == len(lines) - 1 == len(data["plan"])
    assert len(data["history"]) == data["generations"] == 30
    assert {"generation", "best_fitness", "mean_fitness", "best_length", "evaluations"} <= set(data["history"][0])
    # the shortest plan for Fig. 3 is put-in, move-briefcase
    assert data["plan"] == ["(put-in o1 b1)", "(move-briefcase b1 l2)"]


def test_solve_exit_1_when_budget_ends_unsolved(run_cli):
    # GP alone (local search solves BP-7 within these 2 generations of 10 programs)
    code, out, err = run_cli(
        "solve",
        "briefcase",
        str(shared_path("paper/bp-adl/bp-7.pddl")),
        "--generations",
        "2",
        "--population",
        "10",
        "--local-search",
        "0",
    )
    assert code == 1
    assert out.startswith("; not a solution")
    assert "not solved: best fitness" in err


def test_stop_at_first(run_cli, tmp_path):
    json_file = tmp_path / "r.json"
    code, _, _ = run_cli("solve", "briefcase", "fig3", "--stop-at-first", "--json", str(json_file))
    assert code == 0
    data = json.loads(json_file.read_text())
    assert data["stopped"] == "first-solution"
    assert data["generations"] == data["first_solution_generation"]
    assert 0 <= data["first_solution_seconds"] <= data["seconds"]


def test_validate_command(run_cli, tmp_path):
    good = tmp_path / "good.plan"
    good.write_text("(put-in o1 b1)\n(move-briefcase b1 l2)\n; cost = 2 (unit cost)\n")
    assert run_cli("validate", "briefcase", "fig3", str(good))[0] == 0
    bad = tmp_path / "bad.plan"
    bad.write_text("(move-briefcase b1 l2)\n(put-in o1 b1)\n")
    code, out, _ = run_cli("validate", "briefcase", "fig3", str(bad))
    assert code == 1
    assert "step 2 (put-in o1 b1): preconditions do not hold" in out
    short = tmp_path / "short.plan"
    short.write_text("(put-in o1 b1)\n")
    code, out, _ = run_cli("validate", "briefcase", "fig3", str(short))
    assert code == 1 and "goal not achieved" in out


def _problem(tmp_path, body: str, name: str = "p.pddl"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(body).lstrip())
    return str(path)


GOOD_OBJECTS = "(:objects o1 - obj b1 - briefcase l1 l2 - location)"


@pytest.mark.parametrize(
    "body, expected",
    [
        (  # malformed s-expression: a missing ')'
            f"""(define (problem p) (:domain briefcase)
            {GOOD_OBJECTS}
            (:init (at o1 l1) (at b1 l1)
            (:goal (and (at o1 l2))))
            """,
            ":4:",
        ),
        (
            """(define (problem p) (:domain briefcase)
            (:objects o1 - parcel b1 - briefcase l1 l2 - location)
            (:init (at o1 l1)) (:goal (at o1 l2)))
            """,
            ":2: object o1 has unknown type parcel",
        ),
        (
            f"""(define (problem p) (:domain briefcase)
            {GOOD_OBJECTS}
            (:init (at o1 l1)
                   (at b1 o1))
            (:goal (at o1 l2)))
            """,
            ":4: object o1 is of type obj, but predicate at wants a location there: (at b1 o1)",
        ),
        (
            f"""(define (problem p) (:domain briefcase)
            {GOOD_OBJECTS}
            (:init (at o1 l1) (near o1 l2))
            (:goal (at o1 l2)))
            """,
            ":3: undefined predicate near",
        ),
        (
            f"""(define (problem p) (:domain briefcase)
            {GOOD_OBJECTS}
            (:init (at o1 l1))
            (:goal (at o1 l9)))
            """,
            ":4: undefined object l9 in (at o1 l9)",
        ),
        (
            f"""(define (problem p) (:domain briefcase)
            {GOOD_OBJECTS}
            (:init (at o1 l1 l2))
            (:goal (at o1 l2)))
            """,
            ":3: predicate at takes 2 argument(s), got 3",
        ),
        (
            """(define (problem p) (:domain briefcase)
            (:objects o1 - obj b1 - briefcase l1 l2 - location o1 - obj)
            (:init (at o1 l1)) (:goal (at o1 l2)))
            """,
            ":2: object o1 is declared twice",
        ),
        (
            f"""(define (problem p) (:domain briefcase)
            {GOOD_OBJECTS}
            (:inti (at o1 l1))
            (:goal (at o1 l2)))
            """,
            ":3:",
        ),
    ],
    ids=[
        "malformed",
        "unknown-type",
        "wrong-type",
        "undefined-predicate",
        "undefined-object",
        "arity",
        "duplicate-object",
        "misspelt-keyword",
    ],
)
def test_bad_problem_files_exit_2_with_file_and_line(run_cli, tmp_path, body, expected):
    path = _problem(tmp_path, body)
    code, out, err = run_cli("solve", "briefcase", path, "--generations", "1")
    assert code == 2
    assert out == ""
    assert err.startswith(f"sinergy: error: {path}{expected}"), err
    assert err.count("\n") == 1


@pytest.mark.parametrize(
    "source, expected",
    [
        ("raise RuntimeError('no luck')\n", ":1: domain file raised RuntimeError: no luck"),
        ("x = 1\n\ny = 1 / 0\n", ":3: domain file raised ZeroDivisionError: division by zero"),
        ("def broken(:\n    pass\n", ":1:"),
        ("x = 1\n", ": defines no sinergy Domain"),
        (
            "from sinergy import Domain\ndomain = Domain('empty')\n",
            "domain empty defines no operator",
        ),
        (
            "from sinergy import Domain, Object, World\ndomain = Domain('d')\n"
            "@domain.concept\nclass A(Object): ...\n"
            "@domain.operator\ndef go(w: World, a: 'Missing') -> bool:\n    return False\n",
            ":5: operator go: cannot read its parameter types",
        ),
    ],
    ids=["raises", "raises-later", "syntax", "nothing", "no-operator", "bad-annotation"],
)
def test_bad_domain_files_exit_2_with_one_line(run_cli, tmp_path, source, expected):
    path = tmp_path / "dom.py"
    path.write_text(source)
    code, out, err = run_cli("solve", str(path), "fig3", "--generations", "1")
    assert code == 2, err
    assert expected in err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_unknown_domain_and_problem_names(run_cli):
    code, _, err = run_cli("solve", "rocket", "fig3")
    assert code == 2 and "unknown domain 'rocket'" in err
    code, _, err = run_cli("solve", "briefcase", "BP-99")
    assert code == 2 and "unknown problem 'BP-99'" in err


def test_bad_settings_exit_2(run_cli):
    code, _, err = run_cli("solve", "briefcase", "fig3", "--population", "1")
    assert code == 2 and "population must be at least 2" in err


def test_console_script_demo_runs_from_a_fresh_process():
    proc = run_process([*SINERGY, "demo"])
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert lines[-1].startswith("; cost = ")
    assert "solved: first solution at generation" in proc.stderr


@pytest.mark.parametrize("workers", ["1", "2"])
def test_an_interrupted_run_prints_the_best_plan_so_far(tmp_path, workers):
    import signal
    import time

    plan_file = tmp_path / "plan.txt"
    args = [
        *SINERGY, "solve", "briefcase", str(shared_path("paper/bp-adl/bp-7.pddl")),
        "--generations", "100000", "--workers", workers, "--plan-file", str(plan_file),
    ]  # fmt: skip
    with spawned(args) as proc:
        time.sleep(6)  # past start-up (imports, parsing, forking) even on a loaded machine
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    assert proc.returncode in (0, 1), err
    assert "stopped: interrupted" in err
    assert out.strip().splitlines()[-1].startswith("; cost = ")
    assert plan_file.read_text() == out


def test_library_warnings_reach_the_user_once_as_one_line(run_cli):
    """The library warns (SinergyWarning), it does not print; the CLI shows each warning once.
    (The shared file, not the built-in name BP-4: a built-in instance read by its own domain
    does not warn that its file names domain briefcase-adl.)"""
    bp4 = str(shared_path("paper/bp-adl/bp-4.pddl"))
    code, _, err = run_cli("solve", "briefcase", bp4, "--workers", "1", "--generations", "2", "--no-progress")
    assert code in (0, 1)
    lines = [line for line in err.splitlines() if "warning" in line]
    assert lines == [lines[0]] and lines[0].startswith("sinergy: warning: ") and "briefcase-adl" in lines[0]
    code, _, err = run_cli("solve", "briefcase", "BP-4", "--workers", "1", "--generations", "2", "--no-progress")
    assert code in (0, 1) and "warning" not in err
