"""`sinergy experiments` runs the paper's own set-up by default and says so; `--sinergy-gp` runs
sinergy's GP operators and its report says that they are not the paper's."""

from __future__ import annotations

from sinergy.app import cli, experiments
from sinergy.gp.settings import layered
from sinergy.io.domains import load_domain


def test_the_tables_default_is_solve_paper_set_up():
    for name, problem in (("robot", "RNP-1"), ("two-robots", "2RNP-1"), ("briefcase", "BP-1")):
        domain = load_domain(name)
        args = cli.build_parser().parse_args(["solve", name, problem, "--paper"])
        assert cli._settings(args, domain) == layered(domain.settings, experiments.setup(), islands=1)
    assert experiments.paper_differences(experiments.setup(), ["robot", "two-robots", "briefcase"]) == []


def test_sinergy_gp_names_what_it_runs():
    differences = experiments.paper_differences(experiments.setup(sinergy_gp=True), ["robot", "briefcase"])
    assert differences == [
        "robot: selection tournament (size 7)",
        "robot: mutation rate 0.1",
        "briefcase: selection tournament (size 3)",
        "briefcase: mutation rate 0.1",
    ]
    assert experiments.paper_differences(experiments.setup(), ["briefcase"], binding="applicable") == [
        "binding applicable"
    ]


def test_the_report_says_which_set_up_ran(run_cli, tmp_path):
    base = ["experiments", "--table", "4", "--instances", "RNP-1", "--seeds", "1", "--generations", "2"]
    code, paper, err = run_cli(*base, "--workers", "1", "--out", str(tmp_path / "paper"))
    assert code == 0, err
    assert "selection proportionate, mutation rate 0.0" in paper
    assert "Set-up: the paper's (fitness-proportionate selection" in paper
    assert "| paper |" in paper and "tournament" not in paper
    code, ours, err = run_cli(*base, "--workers", "1", "--sinergy-gp", "--out", str(tmp_path / "gp"))
    assert code == 0, err
    assert "Set-up: NOT the paper's — robot: selection tournament (size 7); robot: mutation rate 0.1." in ours
    assert "| paper (its set-up, not this one) |" in ours


def _record(solved: bool, generations: int, stopped: str) -> experiments.RunRecord:
    return experiments.RunRecord(
        instance="RNP-5",
        encoding="prog2",
        seed=0,
        solved=solved,
        first_solution_generation=generations if solved else None,
        first_length=200 if solved else None,
        best_length=200 if solved else None,
        evaluations=1,
        seconds=1.0,
        first_solution_seconds=1.0 if solved else None,
        generations=generations,
        stopped=stopped,
    )


def test_unsolved_runs_say_how_far_they_got():
    solved = _record(True, 120, "first-solution")
    cut = [_record(False, g, "time-limit") for g in (305, 212)]
    full = _record(False, 1000, "generations")
    assert experiments.unsolved_cell([solved], 1000) == "–"
    assert (
        experiments.unsolved_cell([solved, *cut, full], 1000)
        == "2 cut by the time limit at gen 212, 305; 1 ran all 1000"
    )
    many = [_record(False, g, "time-limit") for g in (100, 200, 300, 400, 500)]
    assert experiments.unsolved_cell(many, 1000) == "5 cut by the time limit at gen 300 (100–500)"
    line = experiments.cut_short_line([solved, *cut, full], 1000)
    assert line.startswith("2 run(s) were ended by the time limit before generation 1000 (2 of them unsolved")
    assert experiments.cut_short_line([solved, full], 1000) == ""


def test_a_run_cut_by_the_time_limit_is_reported_as_such(run_cli, tmp_path):
    # seed 0 of RNP-5 first solves at generation 133 in the paper's set-up: half a second is far short of it
    code, report, err = run_cli(
        "experiments", "--table", "4", "--instances", "RNP-5", "--seeds", "1", "--workers", "1",
        "--time-limit", "0.5", "--out", str(tmp_path),
    )  # fmt: skip
    assert code == 0, err
    row = next(line for line in report.splitlines() if line.startswith("| RNP-5"))
    cells = [c.strip() for c in row.split("|")]
    assert cells[3] == "0/1" and cells[4].startswith("1 cut by the time limit at gen ")
    reached = int(cells[4].rsplit(" ", 1)[1])
    assert 1 <= reached < 133
    assert "1 run(s) were ended by the time limit before generation 1000 (1 of them unsolved" in report
