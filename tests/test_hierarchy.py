"""Hierarchical operators: levels, refinement, re-planning, BRNP files, the CLI."""

from __future__ import annotations

from pathlib import Path

import pytest

from sinergy.app.cli import main
from sinergy.check.validate import validate_plan
from sinergy.compile import compile_task
from sinergy.errors import InputError
from sinergy.gp.encoding import make_encoding
from sinergy.gp.run import Run
from sinergy.gp.settings import Settings
from sinergy.io.domains import load_domain
from sinergy.io.instances import load_instance
from sinergy.model.formulas import And, Atom
from sinergy.solving.hierarchy import Goal, Steps, eliminate, solve_hierarchy

CORRIDOR = """; a 3x1 corridor: fetch o1 at the east end, bring it to the start
R..
o1 at 2 0 to 0 0
"""


def _task(tmp_path: Path, text: str, name: str = "t.brnp"):
    path = tmp_path / name
    path.write_text(text)
    domain = load_domain("brnp")
    return compile_task(domain, load_instance(str(path), domain))


def test_a_two_level_plan_checked_by_hand(tmp_path: Path) -> None:
    task = _task(tmp_path, CORRIDOR)
    solution = solve_hierarchy(task, seed=0)
    assert solution.confirmed and solution.stopped == "solved"
    # the delivery plan: fetch, load, come back, unload (the only 4-step plan; cost 2+1+2+1)
    (top,) = solution.plans
    assert top.level == 0 and top.attempt == 0 and top.at == 0
    assert top.actions == ("(move-to r c2-0)", "(put-in o1 r)", "(move-to r c0-0)", "(take-out o1 r)")
    # each move-to becomes the goal (at r c2-0) / (at r c0-0), solved by navigation in two moves
    assert solution.plan == [
        ("move-east", ()),
        ("move-east", ()),
        ("put-in", ("o1",)),
        ("move-west", ()),
        ("move-west", ()),
        ("take-out", ("o1",)),
    ]
    spans = [(s.step, s.start, s.end, s.done) for s in solution.segments]
    assert spans == [
        ("(move-to r c2-0)", 0, 2, True),
        ("(put-in o1 r)", 2, 3, True),
        ("(move-to r c0-0)", 3, 5, True),
        ("(take-out o1 r)", 5, 6, True),
    ]
    assert solution.replans == 0 and solution.failures == 0
    assert solution.runs == 3  # the delivery plan and two navigation goals (put-in/take-out are steps)
    assert validate_plan(task, solution.plan).valid


def test_a_failed_refinement_makes_the_level_above_replan_from_the_current_state(tmp_path: Path, monkeypatch) -> None:
    # a 12-cell corridor and navigation runs of 2 generations of 6: a move-to rarely reaches its
    # cell in one run; each failed run leaves its best (closer) walk applied, the delivery level
    # re-plans from there, and the plan ends valid
    from sinergy.domains.brnp import hierarchy

    for key, value in (("generations", 2), ("population", 6), ("after_first", 0), ("local_search", 0)):
        monkeypatch.setitem(hierarchy.base.settings, key, value)
    text = "R...........\no1 at 11 0 to 0 0\n"
    task = _task(tmp_path, text)
    solution = solve_hierarchy(task, seed=3, max_replans=60)
    assert solution.confirmed, solution.reason
    assert solution.failures >= 1 and solution.replans >= 1
    failed = [s for s in solution.segments if not s.done]
    assert failed and all(s.step.startswith("(move-to") for s in failed)
    assert len(solution.plans) == solution.replans + 1  # one delivery plan per (re-)plan
    # each re-plan starts where the plan so far ended: after the failed step's steps
    for plan, seg in zip(solution.plans[1:], failed):
        assert plan.at >= seg.end
    assert [p.attempt for p in solution.plans] == list(range(len(solution.plans)))
    assert validate_plan(task, solution.plan).valid


def test_refinements_are_goals_or_steps() -> None:
    g = Goal(("at", "r", "c1-2"), ("at", "s", "c0-0"), operators=["move-north"])
    assert g.formula() == And((Atom("at", ("r", "c1-2")), Atom("at", ("s", "c0-0"))))
    assert g.operators == ("move-north",) and str(g) == "(at r c1-2) (at s c0-0)"
    assert Steps(("put-in", "o1"), ("wait",)).actions == (("put-in", ("o1",)), ("wait", ()))


def test_the_same_seed_gives_the_same_solve(tmp_path: Path) -> None:
    task = _task(tmp_path, "R...\n.##.\n....\no1 at 3 0 to 0 2\no2 at 3 2 to 1 0\n")
    a, b = solve_hierarchy(task, seed=5), solve_hierarchy(task, seed=5)
    assert a.confirmed and a.plan == b.plan and a.plans == b.plans and a.segments == b.segments
    assert a.evaluations == b.evaluations


def test_the_evaluation_budget_stops_the_solve_with_a_valid_prefix(tmp_path: Path) -> None:
    domain = load_domain("brnp")
    task = compile_task(domain, load_instance("BRNP-medium", domain))
    solution = solve_hierarchy(task, seed=0, evaluations=3000)
    assert not solution.confirmed and solution.stopped == "evaluations"
    assert solution.evaluations >= 3000
    # what was executed is a valid prefix: every step applies from the initial state
    check = validate_plan(task, solution.plan)
    assert check.failed_step is None and "goal not achieved" in (check.reason or "")


def test_eliminate_drops_steps_that_do_not_matter(tmp_path: Path) -> None:
    task = _task(tmp_path, CORRIDOR)
    detour = [("move-east", ()), ("move-west", ()), ("move-east", ()), ("move-east", ())]
    detour += [("put-in", ("o1",)), ("take-out", ("o1",)), ("put-in", ("o1",))]
    detour += [("move-west", ()), ("move-west", ()), ("take-out", ("o1",))]
    short = eliminate(task.derive(task.init, task.problem.goal), detour)
    assert validate_plan(task, short).valid
    assert len(short) < len(detour)
    assert short[-1] == ("take-out", ("o1",))
    with pytest.raises(ValueError):
        eliminate(task, [("move-east", ())])


def test_derive_keeps_the_task_and_changes_state_and_goal(tmp_path: Path) -> None:
    task = _task(tmp_path, CORRIDOR)
    world = task.world()
    assert task.bodies[task.domain.operators["move-east"].index](world) is True
    goal = And((Atom("at", ("r", "c2-0")),))
    derived = task.derive(world.facts, goal)
    assert derived.init == bytes(world.facts) and derived.bodies is task.bodies
    assert derived.problem.goal == goal
    assert validate_plan(derived, [("move-east", ())]).valid  # from c1-0, one step east
    assert not validate_plan(task, [("move-east", ())]).valid  # from the real start, not enough
    with pytest.raises(InputError, match="undefined object"):
        task.derive(world.facts, And((Atom("at", ("r", "c9-9")),)))


def test_the_evaluations_and_after_first_budgets() -> None:
    domain = load_domain("briefcase")
    task = compile_task(domain, load_instance("fig3", domain))
    enc = make_encoding(task)
    run = Run(enc, Settings(population=20, generations=1000, evaluations=300, seed=1))
    result = run.run()
    assert result.stopped in ("evaluations", "first-solution") or result.solved
    if result.stopped == "evaluations":
        assert 300 <= result.evaluations < 300 + 20
    r = Run(enc, Settings(population=30, generations=1000, after_first=5, seed=2)).run()
    assert r.solved and r.stopped == "first-solution"
    assert r.generations == r.first_solution_generation + 5
    with pytest.raises(ValueError):
        Settings(evaluations=0)


BAD_FILES = [
    ("R.x\no1 at 0 0 to 1 0\n", 1, "unknown character 'x' in column 3"),
    ("R..\n...\no1 at 0 0 to 5 0\n", 3, "outside the 3x2 grid"),
    ("R#.\no1 at 1 0 to 2 0\n", 2, "is on a block"),
    ("R..\no1 at 0 0 to 1 0\no1 at 1 0 to 2 0\n", 3, "given twice"),
    ("R..\no1 0 0 1 0\n", 2, "malformed object line"),
    ("R..\n..R\no1 at 0 0 to 1 0\n", 2, "one robot 'R'"),
    ("R..\n", 1, "no object lines"),
    ("R..\no1 at 0 0 to 1 0\n...\n", 3, "grid row after the object lines"),
    ("R..\n..\no1 at 0 0 to 1 0\n", 2, "row of width 2"),
]


@pytest.mark.parametrize(("text", "line", "message"), BAD_FILES)
def test_bad_brnp_files_name_the_line(tmp_path: Path, text: str, line: int, message: str, capsys) -> None:
    path = tmp_path / "bad.brnp"
    path.write_text(text)
    assert main(["solve", "brnp", str(path), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert f"{path}:{line}" in err and message in err and "Traceback" not in err


def test_cli_show_levels_and_validate(tmp_path: Path, capsys) -> None:
    plan_file = tmp_path / "plan.txt"
    code = main(
        ["solve", "brnp", "BRNP-small", "--show-levels", "--seed", "1", "--workers", "1"]
        + ["--no-progress", "--plan-file", str(plan_file), "--json", str(tmp_path / "run.json")]
    )
    out, err = capsys.readouterr()
    assert code == 0, err
    assert out.startswith("; levels: delivery > navigation")
    assert "; delivery plan 1:" in out and "; which navigation steps refine which step:" in out
    assert "solved level by level (delivery > navigation)" in err
    assert main(["validate", "brnp", "BRNP-small", str(plan_file)]) == 0
    assert capsys.readouterr().out.startswith("valid:")
    import json

    data = json.loads((tmp_path / "run.json").read_text())
    assert data["solved"] and data["hierarchy"]["levels"] == ["delivery", "navigation"]
    segments = data["hierarchy"]["segments"]
    assert segments[-1]["end"] == len(data["plan"])
    assert all(a["end"] <= b["start"] for a, b in zip(segments, segments[1:]))


def test_cli_flat_and_refusals(tmp_path: Path, capsys) -> None:
    path = tmp_path / "c.brnp"
    path.write_text(CORRIDOR)
    assert (
        main(["solve", "brnp", str(path), "--flat", "--workers", "1", "--no-progress", "--evaluations", "20000"]) == 0
    )
    out = capsys.readouterr().out
    assert "(take-out o1)" in out and "; levels" not in out
    assert main(["solve", "brnp", str(path), "--flat", "--show-levels", "--no-progress"]) == 2
    assert "--show-levels" in capsys.readouterr().err
    assert main(["solve", "robot", "RNP-1", "--show-levels", "--no-progress"]) == 2
    assert "has no levels" in capsys.readouterr().err
    assert main(["solve", "brnp", str(path), "--encoding", "prog2", "--no-progress"]) == 2


def test_a_level_without_a_refinement_or_a_raising_refinement_is_reported(tmp_path: Path, monkeypatch, capsys) -> None:
    from sinergy.domains.brnp import top

    path = tmp_path / "c.brnp"
    path.write_text(CORRIDOR)
    refine = top.refinements.pop("take-out")
    try:
        assert main(["solve", "brnp", str(path), "--no-progress", "--workers", "1"]) == 2
        assert "level delivery: no refinement for operator(s) take-out" in capsys.readouterr().err
    finally:
        top.refinements["take-out"] = refine

    def broken(world, problem, obj, robot):
        raise KeyError(obj)

    monkeypatch.setitem(top.refinements, "put-in", broken)
    assert main(["solve", "brnp", str(path), "--no-progress", "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert "refinement of (put-in o1 r) raised KeyError" in err and "Traceback" not in err
