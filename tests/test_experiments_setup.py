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
