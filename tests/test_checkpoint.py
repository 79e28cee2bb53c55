"""Checkpoint and resume: a run stopped anywhere and resumed from its checkpoint ends exactly as
the run uninterrupted — the same plan, after the same evaluations and generations — with one
population or islands, on any number of workers; a checkpoint of another problem or other
settings, or a damaged one, is refused in one line (exit 2).

Every subprocess goes through :func:`tests.conftest.spawned` / :func:`tests.conftest.run_process`.
"""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import pytest

import sinergy
from sinergy.solving.checkpoint import read
from tests.conftest import SINERGY, run_process, shared_path, spawned

# small, quick runs that use local search and growth (the briefcase default) or neither (robot)
CASES = {
    "briefcase": ("briefcase", "BP-4", {"population": 60, "generations": 40}),
    "robot": ("robot", "RNP-3", {"generations": 60}),
}


def _same(a: sinergy.Result, b: sinergy.Result) -> None:
    assert b.plan_text() == a.plan_text()
    assert b.stats.evaluations == a.stats.evaluations
    assert b.stats.generations == a.stats.generations
    assert b.stats.first_solution_generation == a.stats.first_solution_generation


# -- the library ------------------------------------------------------------------------------
@pytest.mark.parametrize("case", sorted(CASES))
def test_a_run_resumed_from_its_checkpoint_ends_as_the_uninterrupted_run(tmp_path, case):
    domain, problem, settings = CASES[case]
    whole = sinergy.solve(domain, problem, seed=2, **settings)
    path = tmp_path / "run.ckpt"
    part = sinergy.solve(
        domain, problem, seed=2, checkpoint=path, checkpoint_every=7, **{**settings, "generations": 17}
    )
    assert part.stats.generations == 17 and read(str(path)).generation == 17  # the end, past the last multiple of 7
    resumed = sinergy.solve(domain, problem, seed=2, resume=path, **settings)
    _same(whole, resumed)
    assert part.stats.evaluations < resumed.stats.evaluations


def test_the_periodic_checkpoint_is_at_a_multiple_of_checkpoint_every(tmp_path):
    domain, problem, settings = CASES["robot"]
    path = tmp_path / "run.ckpt"
    seen: list[int] = []

    def spy(found: sinergy.Improvement) -> None:  # called as the run goes: the file so far
        if path.exists():
            seen.append(read(str(path)).generation)

    sinergy.solve(domain, problem, seed=1, checkpoint=path, checkpoint_every=10, callback=spy, **settings)
    assert all(g % 10 == 0 for g in seen)
    assert read(str(path)).generation == settings["generations"]


def test_a_checkpoint_written_at_the_time_limit_resumes_to_the_uninterrupted_run(tmp_path):
    """The generation the time limit cut into is not saved: the checkpoint is the end of the one
    before, whatever the clock did."""
    domain, problem, settings = CASES["briefcase"]
    whole = sinergy.solve(domain, problem, seed=4, **settings)
    path = tmp_path / "run.ckpt"
    # cut at a third of the whole run's time, whatever this machine's speed (a fixed 0.5 s let a
    # quick machine finish every generation)
    limit = whole.stats.seconds / 3
    cut = sinergy.solve(domain, problem, seed=4, checkpoint=path, **{**settings, "time_limit": limit})
    assert cut.stats.stopped == "time-limit"
    assert read(str(path)).generation <= cut.stats.generations
    _same(whole, sinergy.solve(domain, problem, seed=4, resume=path, **settings))


@pytest.mark.parametrize("workers", [1, 2])
def test_islands_resume_to_the_uninterrupted_run_on_any_number_of_workers(tmp_path, workers):
    domain, problem, _ = CASES["briefcase"]
    settings = {"population": 40, "generations": 30, "islands": 3, "migration_interval": 4, "seed": 3}
    whole = sinergy.solve(domain, problem, workers=1, **settings)
    path = tmp_path / "islands.ckpt"
    sinergy.solve(
        domain, problem, workers=workers, checkpoint=path, checkpoint_every=5, **{**settings, "generations": 14}
    )
    saved = read(str(path))
    assert saved.kind == "islands" and sorted(saved.state["islands"]) == [0, 1, 2]
    # written on 1 worker, resumed on 2, and the other way round
    resumed = sinergy.solve(domain, problem, workers=3 - workers, resume=path, **settings)
    _same(whole, resumed)


# -- the command line -------------------------------------------------------------------------
def _cli(*args: str, env: dict[str, str] | None = None) -> tuple[int, str, str]:
    proc = run_process([*SINERGY, "solve", *args, "--no-progress"], timeout=300, env=env)
    return proc.returncode, proc.stdout, proc.stderr


def test_the_command_line_resumes_in_another_process_to_the_same_plan(tmp_path):
    """Written by one process and resumed by another with another hash seed (states are
    remembered by a digest, not by the salted ``hash()``)."""
    run = ["briefcase", "BP-4", "--seed", "5", "--population", "60", "--workers", "1"]
    code, whole, whole_err = _cli(*run, "--generations", "40")
    assert code == 0, whole_err
    ckpt = str(tmp_path / "run.ckpt")
    code, _, err = _cli(*run, "--generations", "15", "--checkpoint", ckpt, "--checkpoint-every", "5")
    assert code == 0 and "stopped: generations" in err, err
    env = {**os.environ, "PYTHONHASHSEED": "12345"}
    code, out, err = _cli(*run, "--generations", "40", "--resume", ckpt, env=env)
    assert code == 0, err
    assert out == whole
    assert _counts(err) == _counts(whole_err)


def _counts(stderr: str) -> str:
    """The summary line's evaluations and generations (``…; 12,345 evaluations, 40 generations, 3.2 s …``)."""
    return stderr.strip().splitlines()[-1].split(";")[1].rsplit(",", 1)[0]


def _interrupted_then_resumed(tmp_path: Path, run: list[str], interrupt) -> None:
    """``run`` uninterrupted, and ``run`` interrupted by ``interrupt(proc)`` once its first
    checkpoint is written, then resumed: the same plan and summary counts."""
    code, whole, whole_err = _cli(*run)
    assert code == 0, whole_err
    ckpt = tmp_path / "run.ckpt"
    with spawned(
        [*SINERGY, "solve", *run, "--no-progress", "--checkpoint", str(ckpt), "--checkpoint-every", "5"]
    ) as proc:
        give_up = time.monotonic() + 120
        while not ckpt.exists() and proc.poll() is None and time.monotonic() < give_up:
            time.sleep(0.05)
        interrupt(proc)
        out, err = proc.communicate(timeout=120)
    assert "Traceback" not in err, err
    assert proc.returncode in (0, 1), err
    assert "stopped: interrupted" in err or "stopped: worker-died" in err, err  # mid-run
    saved = read(str(ckpt))
    assert saved.generation < int(run[run.index("--generations") + 1])
    code, resumed, resumed_err = _cli(*run, "--resume", str(ckpt))
    assert code == 0, resumed_err
    assert resumed == whole
    assert _counts(resumed_err) == _counts(whole_err)


@pytest.mark.parametrize("workers", [1, 2])
def test_a_run_interrupted_by_sigint_resumes_from_its_checkpoint_to_the_same_result(tmp_path, workers):
    run = ["briefcase", "BP-4", "--seed", "6", "--population", "50", "--generations", "80"]
    run += ["--workers", str(workers), "--islands", str(workers), "--migration-interval", "5"]
    _interrupted_then_resumed(tmp_path, run, lambda proc: proc.send_signal(signal.SIGINT))


def test_a_run_a_dying_worker_ended_resumes_from_its_checkpoint_to_the_same_result(tmp_path):
    from tests.test_process import _children

    def kill_a_worker(proc) -> None:
        os.kill(_children(proc.pid)[0], signal.SIGKILL)

    run = ["briefcase", "BP-4", "--seed", "7", "--population", "50", "--generations", "80"]
    run += ["--workers", "2", "--islands", "3", "--migration-interval", "5"]
    _interrupted_then_resumed(tmp_path, run, kill_a_worker)


# -- what is refused --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("checkpoint") / "bp4.ckpt"
    sinergy.solve("briefcase", "BP-4", seed=1, population=30, generations=3, checkpoint=path)
    return path


@pytest.mark.parametrize(
    "args, message",
    [
        (["briefcase", "BP-5", "--seed", "1", "--population", "30"], "a checkpoint of problem bp-4, not bp-5"),
        (["robot", "RNP-3", "--seed", "1", "--population", "30"], "a checkpoint of domain briefcase, not robot"),
        (["briefcase", "BP-4", "--seed", "2", "--population", "30"], "other settings: seed 1 (this run: 2)"),
        (["briefcase", "BP-4", "--seed", "1", "--population", "40"], "other settings: population 30 (this run: 40)"),
        (
            ["briefcase", "BP-4", "--seed", "1", "--population", "30", "--encoding", "typed"],
            "of encoding paper, not typed",
        ),
        (["briefcase", "BP-4", "--seed", "1", "--population", "30", "--islands", "2"], "islands 1 (this run: 2)"),
    ],
)
def test_a_checkpoint_of_another_problem_or_other_settings_is_refused(run_cli, checkpoint, args, message):
    code, out, err = run_cli("solve", *args, "--workers", "1", "--resume", str(checkpoint), "--no-progress")
    assert code == 2 and out == ""
    assert err.strip().splitlines() == [err.strip()] and err.startswith(f"sinergy: error: {checkpoint}: "), err
    assert message in err


def test_other_budgets_are_not_other_settings(run_cli, checkpoint):
    code, out, err = run_cli(
        "solve", "briefcase", "BP-4", "--seed", "1", "--population", "30", "--workers", "1", "--generations", "5",
        "--time-limit", "100", "--resume", str(checkpoint), "--no-progress",
    )  # fmt: skip
    assert code in (0, 1), err
    assert "5 generations" in err


def _damaged(path: Path, tmp_path: Path, how: str) -> Path:
    data = path.read_bytes()
    out = tmp_path / f"{how}.ckpt"
    if how == "truncated":
        out.write_bytes(data[: len(data) // 2])
    elif how == "corrupted":
        i = len(data) // 2
        out.write_bytes(data[:i] + bytes([data[i] ^ 0xFF]) + data[i + 1 :])
    elif how == "version":
        out.write_bytes(data.replace(b"sinergy-checkpoint 1 ", b"sinergy-checkpoint 99 ", 1))
    elif how == "garbage":
        out.write_bytes(b"\x80\x05not a checkpoint at all")
    elif how == "empty":
        out.write_bytes(b"")
    return out


@pytest.mark.parametrize(
    "how, message",
    [
        ("truncated", "truncated checkpoint"),
        ("corrupted", "corrupted checkpoint"),
        ("version", "format version 99; this sinergy reads version 1"),
        ("garbage", "not a sinergy checkpoint"),
        ("empty", "not a sinergy checkpoint"),
    ],
)
def test_a_damaged_checkpoint_is_one_line_and_exit_2(run_cli, checkpoint, tmp_path, how, message):
    bad = _damaged(checkpoint, tmp_path, how)
    code, out, err = run_cli("solve", "briefcase", "BP-4", "--seed", "1", "--population", "30", "--resume", str(bad))
    assert code == 2 and out == ""
    assert err.startswith(f"sinergy: error: {bad}: ") and message in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


@pytest.mark.parametrize(
    "args, message",
    [
        (["--resume", "no-such.ckpt"], "--resume no-such.ckpt: no such file"),
        (["--checkpoint", "/no/such/folder/run.ckpt"], "no such folder"),
        (["--checkpoint-every", "0", "--checkpoint", "x.ckpt"], "--checkpoint-every must be at least 1"),
        (["--checkpoint-every", "5"], "without --checkpoint FILE"),
    ],
)
def test_checkpoint_options_are_checked_before_the_run(run_cli, tmp_path, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    code, out, err = run_cli("solve", "briefcase", "BP-4", *args)
    assert code == 2 and out == "", err
    assert message in err and len(err.strip().splitlines()) == 1


def test_the_checkpoint_is_never_an_input_or_another_output(run_cli, tmp_path):
    plan = tmp_path / "plan.txt"
    code, _, err = run_cli("solve", "briefcase", "BP-4", "--plan-file", str(plan), "--checkpoint", str(plan))
    assert code == 2 and "is also the file of --plan-file" in err
    problem = tmp_path / "bp-3.pddl"
    problem.write_text(shared_path("paper/bp-adl/bp-3.pddl").read_text())
    before = problem.read_text()
    code, _, err = run_cli("solve", "briefcase", str(problem), "--checkpoint", str(problem))
    assert code == 2 and "is an input of this command" in err
    assert problem.read_text() == before


def test_remembered_states_are_named_alike_in_every_process():
    """The climbed states and re-opened segments a checkpoint carries are digests that another
    process (another ``hash()`` salt) computes alike for the same state."""
    code = "from sinergy.gp.run import state_digest; print(state_digest(bytes(range(200))).hex())"
    digests = {
        run_process([*SINERGY[:1], "-c", code], env={**os.environ, "PYTHONHASHSEED": seed}).stdout
        for seed in ("1", "2")
    }
    assert len(digests) == 1 and len(digests.pop().strip()) == 16
