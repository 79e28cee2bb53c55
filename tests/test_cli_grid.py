"""The command line on grid domains and the experiments command: map errors, encodings,
--draw, and `sinergy experiments` on a tiny budget."""

from __future__ import annotations

import csv

import pytest

from sinergy.app import experiments


@pytest.mark.parametrize(
    "text, line, what",
    [
        ("R..\n.#\n..G\n", 2, "row of width 2"),  # ragged rows
        ("R.X\n..G\n", 1, "unknown character 'X' in column 3"),  # lowercase letters are mobile blocks now
        ("R.x\n..G\n", 1, "mobile block 'x' in column 3 has no trajectory line"),
        ("...\n..G\n", 1, "no robot start 'R'"),
        ("R.R\n..G\n", 1, "duplicate 'R' in column 3"),
        ("R..\n...\n", 1, "no destination 'G'"),
        ("R.G\n..G\n", 2, "duplicate 'G'"),
    ],
)
def test_bad_maps_exit_2_with_the_line(run_cli, tmp_path, text, line, what):
    path = tmp_path / "bad.map"
    path.write_text(text)
    code, out, err = run_cli("solve", "robot", str(path), "--generations", "2", "--no-progress")
    assert code == 2 and out == ""
    assert f"{path}:{line}" in err and what in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_solve_two_robots_names_the_robot_in_every_step(run_cli, tmp_path):
    path = tmp_path / "swap.map"
    path.write_text("R...\n....\n...S\n; R goes to S's corner and S to R's\nG 3 0\nH 0 2\n")
    for encoding in ("paper", "argument"):
        code, out, err = run_cli(
            "solve", "two-robots", str(path), "--encoding", encoding, "--seed", "0", "--generations", "80"
        )
        assert code == 0, err
        steps = out.strip().splitlines()[:-1]
        assert steps and all(s.endswith((" r)", " s)")) for s in steps)
        assert {s[-2] for s in steps} == {"r", "s"}


def test_draw_writes_a_png_of_the_plan(run_cli, tmp_path):
    out_png = tmp_path / "plan.png"
    code, _, err = run_cli("solve", "robot", "RNP-1", "--seed", "1", "--generations", "30", "--draw", str(out_png))
    assert code == 0, err
    assert out_png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_draw_needs_a_grid_map_and_encodings_are_checked(run_cli, tmp_path):
    code, _, err = run_cli("solve", "briefcase", "fig3", "--draw", str(tmp_path / "x.png"))
    assert code == 2 and "--draw needs a grid map" in err
    code, _, err = run_cli("solve", "briefcase", "fig3", "--encoding", "chain")
    assert code == 2 and "encodings: paper, typed" in err


def test_experiments_on_a_tiny_budget_write_results_report_and_convergence(run_cli, tmp_path):
    out = tmp_path / "ex"
    code, stdout, err = run_cli(
        "experiments",
        "--table",
        "all",
        "--instances",
        "RNP-1",
        "2RNP-1",
        "BP-1",
        "--seeds",
        "2",
        "--population",
        "20",
        "--generations",
        "3",
        "--workers",
        "2",
        "--out",
        str(out),
    )
    assert code == 0, err
    with (out / "results.csv").open() as f:
        rows = list(csv.DictReader(f))
    # RNP in its default encoding, 2RNP and BP in both of theirs, 2 seeds each
    pairs = sorted({(r["instance"], r["encoding"]) for r in rows})
    assert pairs == sorted(
        [("RNP-1", "prog2"), ("2RNP-1", "paper"), ("2RNP-1", "argument"), ("BP-1", "paper"), ("BP-1", "typed")]
    )
    assert len(rows) == 10 and {r["seed"] for r in rows} == {"0", "1"}
    for r in rows:
        assert int(r["evaluations"]) > 0 and int(r["generations"]) == 3
        if r["solved"] == "True":
            assert int(r["best_length"]) <= int(r["first_length"])
            assert 0 <= float(r["first_solution_seconds"]) <= float(r["seconds"])
    report = (out / "report.md").read_text()
    assert report == stdout
    assert "| RNP-1 (4x4, 6 blocks) | prog2 |" in report and "| 6 |" in report  # the A* optimum
    assert "0.23 s / 28" in report  # Fast Downward on 2RNP-1, from the shared results
    assert (out / "convergence.png").read_bytes()[:4] == b"\x89PNG"
    assert "[10/10]" in err  # the progress lines


def test_experiments_reject_unknown_instances(run_cli, tmp_path):
    code, _, err = run_cli("experiments", "--table", "4", "--instances", "BP-1", "--out", str(tmp_path))
    assert code == 2 and "none of the instances BP-1" in err


def test_optima_come_from_the_exact_search_on_small_maps():
    rows = [row for row in experiments.TABLES["4"][1] if row.instance in ("RNP-2", "RNP-3")]
    rows += [row for row in experiments.TABLES["5"][1] if row.instance == "2RNP-4"]
    peers = experiments.Peers.load(rows)
    assert peers.optimum == {"RNP-2": "6", "RNP-3": "14", "2RNP-4": "28"}


def test_convergence_is_the_median_over_runs_that_are_still_going():
    def rec(best):
        return experiments.RunRecord("X", "e", 0, False, None, None, None, 1, 0.0, None, len(best), best, best)

    series = experiments.convergence([rec([5, 3, 1]), rec([7, 5]), rec([9, float("inf"), 0])], "best_fitness")
    assert series == [7, 4, 0.5]


def tiny_rnp1_experiments(run_cli, out):
    """RNP-1, seeds 0-2, 10 individuals x 2 generations, in-process (one worker), into ``out``."""
    return run_cli(
        "experiments", "--table", "4", "--instances", "RNP-1", "--seeds", "3", "--generations", "2",
        "--population", "10", "--workers", "1", "--out", str(out),
    )  # fmt: skip


def test_interrupted_experiments_write_the_runs_that_finished(run_cli, tmp_path, monkeypatch):
    real = experiments.run_one
    calls = []

    def interrupt_on_the_second(*args, **kwargs):
        calls.append(args)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(experiments, "run_one", interrupt_on_the_second)
    out = tmp_path / "ex"
    code, stdout, _ = tiny_rnp1_experiments(run_cli, out)
    assert code == 130
    with (out / "results.csv").open() as f:
        assert [r["seed"] for r in csv.DictReader(f)] == ["0"]
    assert "INTERRUPTED" in stdout and "/1 |" in stdout  # one run counted


def test_a_run_cut_short_by_ctrl_c_is_not_counted(run_cli, tmp_path, monkeypatch):
    real = experiments.run_one

    def interrupted_second(*args, **kwargs):
        record = real(*args, **kwargs)
        if args[3] == 1:  # seed 1: as if Ctrl-C reached the run inside solve()
            record.stopped = "interrupted"
        return record

    monkeypatch.setattr(experiments, "run_one", interrupted_second)
    out = tmp_path / "ex"
    out.mkdir()
    (out / "convergence.csv").write_text("an earlier invocation's curves\n")
    code, _, _ = tiny_rnp1_experiments(run_cli, out)
    assert code == 130
    with (out / "results.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [r["seed"] for r in rows] == ["0"] and rows[0]["stopped"] == "generations"
    assert "earlier" not in (out / "convergence.csv").read_text()


def test_a_failing_run_keeps_the_runs_done_and_exits_2(run_cli, tmp_path, monkeypatch):
    real = experiments.run_one

    def fail_on_seed_1(*args, **kwargs):
        if args[3] == 1:
            raise experiments.InputError("instance vanished", file="x.map")
        return real(*args, **kwargs)

    monkeypatch.setattr(experiments, "run_one", fail_on_seed_1)
    out = tmp_path / "ex"
    code, _, err = tiny_rnp1_experiments(run_cli, out)
    assert code == 2 and "x.map: instance vanished" in err
    with (out / "results.csv").open() as f:
        assert [r["seed"] for r in csv.DictReader(f)] == ["0"]


def test_unknown_encodings_are_refused(run_cli, tmp_path):
    code, _, err = run_cli("experiments", "--table", "6", "--encodings", "paper, typd", "--out", str(tmp_path))
    assert code == 2 and "unknown encoding(s) typd" in err
