"""Anytime plan files (``sinergy solve … --anytime --plan-file PLAN``, LAMA's convention): each
strictly better plan written to PLAN.1, PLAN.2, … as found, whole or not at all, listed in the
JSON log; PLAN the best at the end; stale numbered files removed first; the same sequence
whatever the workers; an interrupt keeps every file written complete."""

from __future__ import annotations

import json
import signal
import time
from pathlib import Path

import pytest

from sinergy.app.signals import Signals
from sinergy.check.validate import validate_plan
from sinergy.model.plan import read_plan
from sinergy.solving.load import load
from tests.conftest import SINERGY, shared_path, spawned

# GP alone on BP-3: a dozen improvements within 60 generations (local search finds the short plans at once)
MANY = ["--seed", "1", "--population", "100", "--local-search", "0", "--growth", "0", "--no-progress"]


def _numbered(folder: Path, name: str = "plan") -> list[Path]:
    found = [p for p in folder.iterdir() if p.name.startswith(name + ".") and p.name[len(name) + 1 :].isdigit()]
    return sorted(found, key=lambda p: int(p.name[len(name) + 1 :]))


def _check_files_against_the_log(folder: Path, log: dict, task) -> list[tuple[float, int]]:
    """Every PLAN.N is the log's N-th improvement, a valid plan on re-simulation; (cost, length) of each."""
    files = _numbered(folder)
    improvements = log["improvements"]
    assert [Path(i["plan_file"]).name for i in improvements] == [f.name for f in files]
    qualities = []
    for entry, file in zip(improvements, files):
        text = file.read_text()
        assert text.endswith("\n") and text.splitlines()[-1].startswith("; cost = "), text  # whole
        steps = [line for line in text.splitlines() if line.startswith("(")]
        assert steps == entry["plan"] and len(steps) == entry["length"]
        check = validate_plan(task, read_plan(text))
        assert check.valid and check.cost == entry["cost"], check.reason
        assert {"seconds", "generation", "evaluations", "length", "cost"} <= set(entry)
        qualities.append((entry["cost"], entry["length"]))
    assert all(b < a for a, b in zip(qualities, qualities[1:])), qualities  # each strictly better
    times = [i["seconds"] for i in improvements]
    generations = [i["generation"] for i in improvements]
    assert times == sorted(times) and generations == sorted(generations)
    return qualities


def test_plan_files_match_the_json_log_each_strictly_better_and_plan_holds_the_best(run_cli, tmp_path):
    plan, log = tmp_path / "plan", tmp_path / "run.json"
    code, out, err = run_cli(
        "solve", "briefcase", "BP-3", *MANY, "--generations", "60", "--workers", "1",
        "--anytime", "--plan-file", str(plan), "--json", str(log),
    )  # fmt: skip
    assert code == 0, err
    data = json.loads(log.read_text())
    task = load("briefcase", "BP-3").task
    qualities = _check_files_against_the_log(tmp_path, data, task)
    assert len(qualities) >= 3
    files = _numbered(tmp_path)
    assert plan.read_text() == files[-1].read_text() == out  # the best at the end, as printed
    assert (data["plan_cost"], len(data["plan"])) == qualities[-1]
    assert not list(tmp_path.glob(".*tmp*"))  # no temporary file left


def test_anytime_without_a_plan_file_is_an_input_error(run_cli):
    code, out, err = run_cli("solve", "briefcase", "fig3", "--anytime", "--generations", "5")
    assert code == 2 and out == ""
    assert err.splitlines() == [
        "sinergy: error: --anytime needs --plan-file PLAN: it writes each better plan to PLAN.1, PLAN.2, ..."
    ]


def test_an_earlier_runs_numbered_plan_files_are_removed_before_the_run(run_cli, tmp_path):
    plan = tmp_path / "plan"
    for name in ("plan.1", "plan.2", "plan.40", "plan.x", "plan.1.bak", "other.3"):
        (tmp_path / name).write_text("; stale\n")
    code, _, err = run_cli(
        "solve", "briefcase", "fig3", "--seed", "1", "--generations", "30", "--workers", "1", "--no-progress",
        "--anytime", "--plan-file", str(plan), "--json", str(tmp_path / "run.json"),
    )  # fmt: skip
    assert code == 0, err
    written = json.loads((tmp_path / "run.json").read_text())["improvements"]
    assert [p.name for p in _numbered(tmp_path)] == [f"plan.{i}" for i in range(1, len(written) + 1)]
    assert all("; stale" not in p.read_text() for p in _numbered(tmp_path))
    assert all((tmp_path / n).read_text() == "; stale\n" for n in ("plan.x", "plan.1.bak", "other.3"))


def test_a_numbered_plan_file_that_is_an_input_is_refused_not_removed(run_cli, tmp_path):
    problem = tmp_path / "plan.3"
    problem.write_text(shared_path("paper/bp-adl/bp-1.pddl").read_text())
    code, _, err = run_cli(
        "solve", "briefcase", str(problem), "--anytime", "--plan-file", str(tmp_path / "plan"), "--generations", "5"
    )
    assert code == 2 and "is an input of this command" in err and len(err.splitlines()) == 1
    assert problem.exists()


def test_the_same_seed_writes_the_same_plan_files_whatever_the_workers(run_cli, tmp_path):
    runs = []
    for workers in (1, 2, 3):
        folder = tmp_path / str(workers)
        folder.mkdir()
        code, _, err = run_cli(
            "solve", "briefcase", "BP-3", *MANY, "--generations", "60", "--islands", "3", "--workers", str(workers),
            "--migration-interval", "5", "--anytime", "--plan-file", str(folder / "plan"),
            "--json", str(folder / "run.json"),
        )  # fmt: skip
        assert code == 0, err
        log = json.loads((folder / "run.json").read_text())
        _check_files_against_the_log(folder, log, load("briefcase", "BP-3").task)
        generations = [i["generation"] for i in log["improvements"]]
        runs.append(([p.read_text() for p in _numbered(folder)], generations, (folder / "plan").read_text()))
    assert len(runs[0][0]) >= 3
    assert runs[0] == runs[1] == runs[2]


@pytest.mark.parametrize("workers", [1, 2])
def test_an_interrupt_keeps_every_plan_file_written_complete(tmp_path, workers):
    plan, log = tmp_path / "plan", tmp_path / "run.json"
    args = [
        *SINERGY, "solve", "briefcase", "BP-6", *MANY, "--generations", "100000", "--time-limit", "300",
        "--workers", str(workers), "--anytime", "--plan-file", str(plan), "--json", str(log),
    ]  # fmt: skip
    with spawned(args) as proc:
        give_up = time.monotonic() + 240
        while not (tmp_path / "plan.2").exists() and proc.poll() is None:
            assert time.monotonic() < give_up, "no second plan in time"
            time.sleep(0.05)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    assert "stopped: interrupted" in err and "Traceback" not in err
    data = json.loads(log.read_text())
    qualities = _check_files_against_the_log(tmp_path, data, load("briefcase", "BP-6").task)
    assert len(qualities) >= 2
    assert plan.read_text() == _numbered(tmp_path)[-1].read_text() == out
    assert not list(tmp_path.glob(".*tmp*"))


def test_a_signal_during_a_deferred_step_ends_the_run_right_after_it():
    signals = Signals()
    with signals.running():
        done = []
        with pytest.raises(KeyboardInterrupt), signals.deferred():
            signals._handle(signal.SIGINT, None)  # as the handler would be called: no interrupt inside
            done.append("written")
        assert done == ["written"]
        with signals.deferred():  # a later step, after the run was asked to end: not interrupted again
            signals._handle(signal.SIGINT, None)
