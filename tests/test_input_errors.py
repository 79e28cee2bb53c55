"""Bad input of issue 17: each is one line on stderr naming the file (and line), exit 2.

Numbers in PDDL, costs, plan files, map coordinates, program terminals, a fitness function
that raises, counts on the command line, byte-order marks, map files by content.
"""

from __future__ import annotations

import pytest

from tests.conftest import shared_path

COST_DOMAIN = """\
(define (domain c) (:requirements :strips :typing :action-costs)
  (:types room) (:predicates (at ?r - room))
  (:functions (total-cost) - number (dist ?a ?b - room) - number)
  (:action move :parameters (?a ?b - room)
    :precondition (at ?a)
    :effect (and (not (at ?a)) (at ?b) (increase (total-cost) COST))))
"""
COST_PROBLEM = """\
(define (problem p) (:domain c) (:objects r1 r2 - room)
  (:init (at r1) (= (dist r1 r2) DIST) (= (dist r2 r1) 1) (= (total-cost) 0))
  (:goal (at r2)) (:metric minimize (total-cost)))
"""
BIG = "1" * 400


def _one_line_error(run_cli, *args: str) -> str:
    code, out, err = run_cli(*args)
    assert code == 2, (code, err)
    assert out == "" and err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith("sinergy: error: ")
    return err.removeprefix("sinergy: error: ").strip()


@pytest.mark.parametrize(
    "cost, dist, expected",
    [
        ("1.2.3", "1", "d.pddl:6:63: 1.2.3 is not a number"),
        ("1", "1.2.3", "p.pddl:2:34: 1.2.3 is not a number"),
        (BIG, "1", "d.pddl:6:63: number 111111111111... (400 characters) is too large"),
        ("(dist ?a ?b)", BIG, "p.pddl:2:34: number 111111111111... (400 characters) is too large"),
        (
            "(- 5)",
            "1",
            "d.pddl:6: action move: its cost can be negative (as low as -5); action costs must be at least 0",
        ),
        (
            "(- (dist ?a ?b) 10)",
            "1",
            "d.pddl:6: action move: its cost can be negative (as low as -9 with the function values of",
        ),
    ],
    ids=["two-points", "two-points-init", "400-digits", "400-digits-init", "negative", "negative-term"],
)
def test_bad_numbers_and_negative_costs_exit_2_with_file_and_line(run_cli, tmp_path, monkeypatch, cost, dist, expected):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "d.pddl").write_text(COST_DOMAIN.replace("COST", cost))
    (tmp_path / "p.pddl").write_text(COST_PROBLEM.replace("DIST", dist))
    for command in (["solve", "d.pddl", "p.pddl", "--generations", "1", "--workers", "1"], ["program"]):
        if command == ["program"]:
            command = ["program", "d.pddl", "p.pddl", "(move t1 t2)"]
        assert _one_line_error(run_cli, *command).startswith(expected)


def test_a_cost_that_stays_non_negative_is_accepted(run_cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "d.pddl").write_text(COST_DOMAIN.replace("COST", "(- (dist ?a ?b) 0.5)"))
    (tmp_path / "p.pddl").write_text(COST_PROBLEM.replace("DIST", "2"))
    code, out, _ = run_cli("solve", "d.pddl", "p.pddl", "--generations", "5", "--workers", "1")
    assert code == 0 and out.strip().splitlines()[-1] == "; cost = 1.5 (general cost)"


def test_a_plan_file_that_is_not_utf8(run_cli, tmp_path):
    plan = tmp_path / "bad.plan"
    plan.write_bytes(b"\xff\xfe(put-in o1 b1)\n")
    assert _one_line_error(run_cli, "validate", "briefcase", "fig3", str(plan)) == (
        f"{plan}: cannot read plan: not a text file (not UTF-8)"
    )


@pytest.mark.parametrize(
    "text, expected",
    [
        ("R..\nG " + "1" * 4400 + " 0\n", ":2: destination G (..., 0) outside the 3x1 grid"),
        ("R..\nG -" + "1" * 4400 + " 0\n", ":2: destination G (..., 0) outside the 3x1 grid"),
        ("Ra.\nG 2 0\na line " + "9" * 5000 + " 0\n", ":3: mobile block a: cell (..., 0) outside the 3x1 grid"),
        ("R..\nG \u0663 0\n", ":2: malformed destination line 'G \u0663 0'"),  # an Arabic-Indic 3 is no ASCII digit
    ],
    ids=["4400-digits", "negative-4400-digits", "trajectory-5000-digits", "arabic-digit"],
)
def test_map_coordinates_of_thousands_of_digits_or_other_scripts(run_cli, tmp_path, text, expected):
    path = tmp_path / "m.map"
    path.write_text(text, encoding="utf-8")
    assert _one_line_error(run_cli, "solve", "robot", str(path), "--generations", "1").startswith(f"{path}{expected}")


@pytest.mark.parametrize("terminal", ["t\u00b2", "t\u0663", "(put-in t1 t\u00b2)"])
def test_program_terminals_are_ascii_digits_only(run_cli, terminal):
    assert "unknown terminal t" in _one_line_error(run_cli, "program", "briefcase", "fig3", terminal)


def test_a_terminal_of_thousands_of_digits_is_out_of_range_on_one_short_line(run_cli):
    message = _one_line_error(run_cli, "program", "briefcase", "fig3", "t" + "9" * 5000)
    assert message == "program: terminal t99999999999999999999... is out of range t1..t6"


FITNESS_DOMAIN = """\
from sinergy import Domain, Object, World

domain = Domain("fitraise")


@domain.concept
class Room(Object): ...


def far(w: World, goals) -> float:
    return 1.0 / 0


robot_at = domain.predicate("robot-at", Room, fitness=far)


@domain.operator
def move(w: World, to: Room) -> bool:
    for r in w.objects(Room):
        if w.is_fact(robot_at, r):
            w.delete_fact(robot_at, r)
    w.add_fact(robot_at, to)
    return True
"""


def test_a_fitness_function_that_raises_names_the_domain_file_and_the_function(run_cli, tmp_path):
    domain = tmp_path / "fit.py"
    domain.write_text(FITNESS_DOMAIN)
    problem = tmp_path / "p.pddl"
    problem.write_text(
        "(define (problem p) (:domain fitraise) (:objects a b - room) (:init (robot-at a)) (:goal (robot-at b)))"
    )
    expected = f"{domain}:11: fitness function far raised ZeroDivisionError: float division by zero"
    assert (
        _one_line_error(run_cli, "solve", str(domain), str(problem), "--generations", "2", "--workers", "1") == expected
    )
    assert _one_line_error(run_cli, "program", str(domain), str(problem), "(move t1)") == expected


def test_demo_with_no_generations_is_refused(run_cli):
    assert _one_line_error(run_cli, "demo", "--generations", "0") == "bad settings: generations must be at least 1"


@pytest.mark.parametrize(
    "flags, expected",
    [
        (["--islands", "0"], "--islands must be at least 1, not 0"),
        (["--islands", "-3"], "--islands must be at least 1, not -3"),
        (["--workers", "0"], "--workers must be at least 1, not 0"),
    ],
)
def test_counts_are_refused_in_their_own_words(run_cli, flags, expected):
    assert _one_line_error(run_cli, "solve", "briefcase", "fig3", "--generations", "1", *flags) == expected


def test_a_max_depth_below_the_initial_depth_bounds_the_initial_programs(run_cli):
    code, _, err = run_cli("solve", "briefcase", "fig3", "--max-depth", "3", "--generations", "2", "--workers", "1")
    assert code in (0, 1), err
    from sinergy.gp.settings import layered

    assert layered({"max_depth": 3}).init_max_depth == 3
    assert layered({"max_depth": 1}).init_min_depth == 1
    with pytest.raises(Exception, match="max depth 5 is below the depth of the initial programs"):
        layered({"max_depth": 5, "init_max_depth": 8})


def test_a_missing_problem_file_says_no_such_file(run_cli, tmp_path):
    missing = tmp_path / "nowhere" / "p.pddl"
    assert _one_line_error(run_cli, "solve", "briefcase", str(missing)) == f"no such file: {missing}"
    assert _one_line_error(run_cli, "solve", "briefcase", "p.pddl") == "no such file: p.pddl"
    assert _one_line_error(run_cli, "solve", "briefcase", "BP-99").startswith("unknown problem 'BP-99'")


def test_a_byte_order_mark_is_read_in_every_format(run_cli, tmp_path):
    bom = "\ufeff"
    domain = tmp_path / "d.pddl"
    domain.write_text(bom + shared_path("ipc/gripper/domain.pddl").read_text(), encoding="utf-8")
    problem = tmp_path / "p.pddl"
    problem.write_text(bom + shared_path("ipc/gripper/prob01.pddl").read_text(), encoding="utf-8")
    code, out, err = run_cli(
        "solve", str(domain), str(problem), "--generations", "30", "--workers", "1", "--stop-at-first"
    )
    assert code == 0, err
    plan = tmp_path / "plan.txt"
    plan.write_text(bom + out, encoding="utf-8")
    assert run_cli("validate", str(domain), str(problem), str(plan))[0] == 0
    grid = tmp_path / "m.map"
    grid.write_text(bom + "R.G\n", encoding="utf-8")
    assert run_cli("solve", "robot", str(grid), "--generations", "5", "--workers", "1")[0] == 0
    brnp = tmp_path / "b.brnp"
    from sinergy.io.instances import instance_path

    path = instance_path("BRNP-small")
    assert path is not None
    brnp.write_text(bom + path.read_text(), encoding="utf-8")
    code, _, err = run_cli("solve", "brnp", str(brnp), "--generations", "3", "--workers", "1", "--time-limit", "5")
    assert code in (0, 1), err


def test_maps_are_read_by_content_whatever_their_suffix(run_cli, tmp_path):
    text = shared_path("paper/maps/rnp-1.map").read_text()
    for name in ("X.MAP", "rnp1", "rnp1.txt"):
        path = tmp_path / name
        path.write_text(text)
        code, _, err = run_cli("solve", "robot", str(path), "--generations", "30", "--workers", "1")
        assert code in (0, 1) and "error" not in err, (name, err)
    pddl = tmp_path / "problem"  # a suffix-less PDDL problem for a domain with a format of its own
    pddl.write_text(shared_path("ipc/gripper/prob01.pddl").read_text())
    code, _, err = run_cli("solve", "robot", str(pddl), "--generations", "1")
    assert code == 2 and "unknown character" not in err, err  # read as PDDL (then refused: not a grid)


def test_maps_past_the_size_limit_are_refused_before_anything_is_built(run_cli, tmp_path):
    from sinergy.io.maps import MAX_CELLS

    side = int(MAX_CELLS**0.5) + 1
    rows = ["." * side] * side
    path = tmp_path / "big.map"
    path.write_text("R" + rows[0][1:] + "\n" + "\n".join(rows[1:-1]) + "\n" + rows[0][:-1] + "G\n")
    message = _one_line_error(run_cli, "solve", "robot", str(path), "--generations", "1")
    assert message.startswith(f"{path}:1: the map is {side}x{side}, {side * side:,} cells; sinergy reads at most")
    brnp = tmp_path / "big.brnp"
    brnp.write_text("R" + rows[0][1:] + "\n" + "\n".join(rows[1:]) + "\no1 at 1 0 to 2 0\n")
    assert "cells; sinergy reads at most" in _one_line_error(run_cli, "solve", "brnp", str(brnp))
    brnp.write_text("R..\no1 at 1 0 to " + "9" * 5000 + " 0\n")
    assert _one_line_error(run_cli, "solve", "brnp", str(brnp)).endswith(
        ":2: object o1: destination (..., 0) outside the 3x1 grid"
    )


def test_a_program_nested_too_deep_is_refused(run_cli):
    """Found by benchmarks/fuzz.py: the program reader is recursive."""
    program = "(prog2 t1 " + "(or " * 5000 + ")" * 5001
    message = _one_line_error(run_cli, "program", "robot", "RNP-1", program)
    assert message == "program: nested 5001 levels deep (at most 500 are read)"
    deep = "(move-north " * 400 + "t1" + ")" * 400
    code, out, err = run_cli("program", "robot", "RNP-1", deep, "--encoding", "chain")
    assert code == 0, err
