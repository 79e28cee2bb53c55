"""Processes, signals, exit statuses and files: what a killed, interrupted or crashing run leaves.

Every subprocess goes through :func:`tests.conftest.spawned` (SIGINT at its default in the child
whatever pytest was started with, and the child's process group killed when the test ends).
"""

from __future__ import annotations

import json
import os
import re
import signal
import tempfile
import time
from pathlib import Path

import pytest

from sinergy.app.output import write_atomically
from tests.conftest import SINERGY, shared_path, spawned

BP7 = str(shared_path("paper/bp-adl/bp-7.pddl"))
GRIPPER = Path(__file__).parent / "data" / "gripper_user.py"
GRIPPER_4 = Path(__file__).parent / "data" / "gripper-user-4.pddl"


# -- processes, as /proc shows them ------------------------------------------------------------
def _stat(pid: int) -> list[str] | None:
    """The fields of /proc/PID/stat after the command name (state first), or None."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return text[text.rindex(")") + 2 :].split()


def _alive(pid: int) -> bool:
    """Running (a zombie waiting for init to reap it is dead)."""
    fields = _stat(pid)
    return fields is not None and fields[0] not in ("Z", "X")


def _children(pid: int) -> list[int]:
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            fields = _stat(int(entry.name))
            if fields is not None and int(fields[1]) == pid and _alive(int(entry.name)):
                out.append(int(entry.name))
    return sorted(out)


def _wait_for(condition, timeout: float, what: str) -> None:
    give_up = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < give_up, f"timed out waiting for {what}"
        time.sleep(0.05)


def _workers_up(proc, n: int) -> list[int]:
    """The coordinator's ``n`` worker processes, once forked, and 2 s into the run."""
    _wait_for(lambda: len(_children(proc.pid)) >= n or proc.poll() is not None, 120, f"{n} workers")
    workers = _children(proc.pid)
    assert len(workers) >= n, proc.communicate()
    time.sleep(2)
    return workers


def _long_run(tmp_path: Path, workers: int, *extra: str) -> list[str]:
    return [
        *SINERGY, "solve", "briefcase", BP7, "--generations", "100000", "--time-limit", "300",
        "--workers", str(workers), "--no-progress",
        "--plan-file", str(tmp_path / "plan.txt"), "--json", str(tmp_path / "run.json"), *extra,
    ]  # fmt: skip


def _plan_kept(tmp_path: Path, out: str, err: str) -> None:
    """The best plan printed, and written to both files, the same."""
    assert "Traceback" not in err, err
    assert out.strip().splitlines()[-1].startswith("; cost = "), (out, err)
    assert (tmp_path / "plan.txt").read_text() == out
    steps = [line for line in out.splitlines() if line.startswith("(")]
    assert json.loads((tmp_path / "run.json").read_text())["plan"] == steps


# -- the coordinator killed -------------------------------------------------------------------
@pytest.mark.parametrize("workers", [1, 2])
def test_sigterm_ends_a_run_as_ctrl_c_does(tmp_path, workers):
    """terminate(): the best plan printed and written, the exit status of an interrupted run,
    and communicate() returns with no worker left."""
    with spawned(_long_run(tmp_path, workers)) as proc:
        kids = _workers_up(proc, workers) if workers > 1 else (time.sleep(6) or [])
        proc.terminate()
        out, err = proc.communicate(timeout=60)
    assert proc.returncode in (0, 1), err
    assert "stopped: interrupted" in err
    _plan_kept(tmp_path, out, err)
    assert json.loads((tmp_path / "run.json").read_text())["stopped"] == "interrupted"
    _wait_for(lambda: not any(map(_alive, kids)), 5, "the workers to end")


def test_sigkill_of_the_coordinator_takes_its_workers_with_it(tmp_path):
    (tmp_path / "plan.txt").write_text("an earlier run's plan\n")
    with spawned(_long_run(tmp_path, 2)) as proc:
        kids = _workers_up(proc, 2)
        proc.kill()
        proc.communicate(timeout=10)  # returns: no orphan holds the pipes
        _wait_for(lambda: not any(map(_alive, kids)), 5, "the workers to end")
    assert proc.returncode == -signal.SIGKILL
    assert not (tmp_path / "plan.txt").exists()  # removed at the start: never read as this run's


# -- a worker killed --------------------------------------------------------------------------
@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGTERM])
def test_a_dying_worker_ends_the_run_with_the_best_plan(tmp_path, how):
    with spawned(_long_run(tmp_path, 2)) as proc:
        kids = _workers_up(proc, 2)
        os.kill(kids[0], how)
        out, err = proc.communicate(timeout=60)
    assert proc.returncode in (0, 1), err
    _plan_kept(tmp_path, out, err)
    assert "stopped: worker-died" in err
    warning = [line for line in err.splitlines() if "worker process" in line]
    assert warning == [
        f"sinergy: warning: worker process {kids[0]} (island 0) was killed by {how.name}:"
        " the run ends with the best plan found so far"
    ]
    assert json.loads((tmp_path / "run.json").read_text())["stopped"] == "worker-died"
    assert not any(map(_alive, kids))


def _none_domain(tmp_path: Path) -> Path:
    """The user's gripper with an operator that returns None (a broken domain contract)."""
    path = tmp_path / "none_gripper.py"
    path.write_text(GRIPPER.read_text().replace("    return True", "    return None"))
    return path


def test_a_workers_input_error_reaches_the_user_as_in_one_process(run_cli, tmp_path):
    domain = _none_domain(tmp_path)
    errors = []
    for workers in ("1", "2"):
        code, out, err = run_cli("solve", str(domain), str(GRIPPER_4), "--workers", workers, "--generations", "3")
        assert code == 2 and out == "" and "Traceback" not in err, err
        errors.append(err)
    for err in errors:  # which operator fails first depends on the islands, not how it is said
        assert re.fullmatch(
            r"sinergy: error: operator \w+ \(.*none_gripper.py:\d+\) returned None: it must return True"
            r" when it applied and False when its preconditions failed\n",
            err,
        ), err


# -- internal errors --------------------------------------------------------------------------
def test_an_internal_error_exits_3_with_one_line_and_the_traceback_in_a_file(run_cli, monkeypatch, tmp_path):
    import sinergy.app.cli as cli

    def broken(*args, **kwargs):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(cli, "solve", broken)
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    code, out, err = run_cli("solve", "briefcase", "fig3", "--workers", "1")
    assert code == 3 and out == ""
    (line,) = err.splitlines()
    assert line.startswith("sinergy: internal error: ZeroDivisionError: a bug (the traceback is in ")
    (crash,) = tmp_path.glob("sinergy-crash-*.txt")
    assert str(crash) in line and "in broken" in crash.read_text()
    code, _, err = run_cli("solve", "briefcase", "fig3", "--workers", "1", "--debug")
    assert code == 3 and "Traceback (most recent call last)" in err and "in broken" in err
    assert err.splitlines()[-1] == "sinergy: internal error: ZeroDivisionError: a bug"


def test_an_internal_error_in_a_worker_exits_3_with_the_workers_traceback(run_cli, monkeypatch, tmp_path):
    from sinergy.parallel.island import Island

    def broken(self):
        raise ZeroDivisionError("a bug in a worker")

    monkeypatch.setattr(Island, "start", broken)  # inherited by the forked workers
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    code, out, err = run_cli("solve", "briefcase", "fig3", "--workers", "2", "--generations", "3")
    assert code == 3 and out == "", err
    assert err.startswith("sinergy: internal error: WorkerFailed: an island's worker failed: ZeroDivisionError")
    (crash,) = tmp_path.glob("sinergy-crash-*.txt")
    assert "in the worker:" in crash.read_text() and "a bug in a worker" in crash.read_text()


# -- signals: twice, and before the run -------------------------------------------------------
@pytest.mark.parametrize("workers", [1, 2])
def test_a_second_ctrl_c_right_after_the_first_keeps_the_plan(tmp_path, workers):
    with spawned(_long_run(tmp_path, workers)) as proc:
        _workers_up(proc, workers) if workers > 1 else time.sleep(6)
        for _ in range(3):
            proc.send_signal(signal.SIGINT)
            time.sleep(0.1)
        out, err = proc.communicate(timeout=60)
    assert proc.returncode in (0, 1), err
    assert "stopped: interrupted" in err
    _plan_kept(tmp_path, out, err)


def _slow_domain(tmp_path: Path, seconds: float) -> Path:
    """The user's gripper, taking ``seconds`` to load."""
    path = tmp_path / "slow_gripper.py"
    path.write_text(f"import time\ntime.sleep({seconds})\n" + GRIPPER.read_text())
    return path


def test_sigterm_while_reading_stops_at_once_with_143(tmp_path):
    plan = tmp_path / "plan.txt"
    plan.write_text("an earlier run's plan\n")
    args = [*SINERGY, "solve", str(_slow_domain(tmp_path, 60)), str(GRIPPER_4), "--plan-file", str(plan)]
    with spawned(args) as proc:
        time.sleep(3)
        proc.terminate()
        out, err = proc.communicate(timeout=30)
    assert proc.returncode == 143 and out == "" and err == "sinergy: terminated\n"
    assert not plan.exists()


# -- files ------------------------------------------------------------------------------------
def _bad_outputs(tmp_path: Path) -> list[tuple[list[str], str]]:
    problem = tmp_path / "gripper-4.pddl"
    problem.write_text(GRIPPER_4.read_text())
    return [
        (["--plan-file", str(tmp_path / "no" / "plan.txt")], "--plan-file: .*: no such folder"),
        (["--json", str(tmp_path)], "--json: .* is a folder, not a file"),
        (["--plan-file", str(problem)], "--plan-file: .* is an input of this command"),
        (["--plan-file", str(tmp_path / "x"), "--json", str(tmp_path / "x")], "--json: .* is also the file of"),
        (["--plan-file", "/proc/sinergy-plan.txt"], "--plan-file: cannot write /proc/sinergy-plan.txt"),
    ]


@pytest.mark.parametrize("case", range(5))
def test_output_paths_are_checked_before_the_run(run_cli, tmp_path, case):
    flags, message = _bad_outputs(tmp_path)[case]
    start = time.perf_counter()
    code, out, err = run_cli(
        "solve", str(GRIPPER), str(tmp_path / "gripper-4.pddl"), "--workers", "1", "--time-limit", "60", *flags
    )
    assert code == 2 and out == "" and time.perf_counter() - start < 30
    (line,) = err.splitlines()
    assert re.match("sinergy: error: " + message, line), line


def test_an_earlier_runs_files_never_outlive_a_failed_run(run_cli, tmp_path):
    plan, data = tmp_path / "plan.txt", tmp_path / "run.json"
    files = ["--plan-file", str(plan), "--json", str(data)]
    code, _, _ = run_cli("solve", "briefcase", "fig3", "--generations", "3", *files)
    assert code == 0 and plan.exists() and data.exists()
    bad = tmp_path / "bad.pddl"
    bad.write_text("(define (problem p) (:domain briefcase) (:objects")
    code, _, err = run_cli("solve", "briefcase", str(bad), *files)
    assert code == 2 and "bad.pddl" in err
    assert not plan.exists() and not data.exists()


def test_a_file_is_written_whole_or_not_at_all(tmp_path):
    path = tmp_path / "plan.txt"
    path.write_text("old\n")

    def half(file: Path) -> None:
        file.write_text("half a pl")
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        write_atomically(path, half)
    assert path.read_text() == "old\n" and os.listdir(tmp_path) == ["plan.txt"]
    write_atomically(path, lambda file: file.write_text("new\n"))
    assert path.read_text() == "new\n" and os.listdir(tmp_path) == ["plan.txt"]
    write_atomically("/dev/null", lambda file: file.write_text("into the void\n"))  # in place, not replaced
    assert Path("/dev/null").is_char_device()


def test_a_closed_stdout_still_gets_the_plan_file_written(tmp_path):
    plan = tmp_path / "plan.txt"
    args = [*SINERGY, "solve", "briefcase", "BP-4", "--generations", "20", "--workers", "2", "--plan-file", str(plan)]
    with spawned(args) as proc:
        proc.stdout.close()  # `sinergy solve … | head -0`: the reader is gone before the plan comes
        err = proc.stderr.read()
        proc.wait(timeout=300)
    assert proc.returncode in (0, 1) and "Traceback" not in err and "BrokenPipe" not in err, err
    assert plan.read_text().strip().splitlines()[-1].startswith("; cost = ")


def test_a_closed_stdout_is_no_traceback_for_the_other_commands():
    with spawned([*SINERGY, "program", "briefcase", "fig3", "(move-briefcase (put-in t1 t2) t2)"]) as proc:
        proc.stdout.close()
        err = proc.stderr.read()
        proc.wait(timeout=120)
    assert proc.returncode == 141 and err == ""


# -- the time limit ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("flag", "value", "message"),
    [
        ("--tournament-size", "1000000000", "tournament size must be at most 10,000"),
        ("--population", "10000000", "population must be at most 1,000,000"),
        ("--islands", "100000", "islands must be at most 1,000"),
        ("--islands", "500", "population x islands must be at most 1,000,000 programs in all (here 20,000 x 500)"),
    ],
)
def test_absurd_settings_are_refused_up_front(run_cli, flag, value, message):
    extra = ["--population", "20000"] if value == "500" else []
    code, out, err = run_cli("solve", "briefcase", "fig3", flag, value, *extra, "--time-limit", "5")
    assert code == 2 and out == "" and err == f"sinergy: error: bad settings: {message}\n"


def test_the_time_limit_bounds_islands_started_late(run_cli, monkeypatch):
    """8 islands of 10,000 on 2 workers: each worker starts 4 islands in turn, and those
    started late share the command's time limit: they stop at once, and the command ends within
    a second of its limit. (Each island with a time limit of its own from its start, the bug
    this test is for, made the command take 10 s at ``--time-limit 2``: each late island's start
    grew and evaluated its 10,000 programs past the limit.)

    The rule that kills a worker silent for :data:`~sinergy.parallel.runners.STUCK` past the time
    limit (test_sandbox stops a worker to test it) is set aside here: on a loaded machine it
    could kill a worker slow to answer (``stopped: worker-died``), and it would cut short the
    islands that overran the command's deadline, which must show as the command's length."""
    from sinergy.parallel import runners

    monkeypatch.setattr(runners, "STUCK", 60.0)
    limit = 3.0
    start = time.perf_counter()
    code, _, err = run_cli(
        "solve", "briefcase", "BP-4", "--islands", "8", "--workers", "2", "--population", "10000",
        "--time-limit", f"{limit:g}", "--no-progress",
    )  # fmt: skip
    wall = time.perf_counter() - start
    assert code in (0, 1) and "stopped: time-limit" in err, err
    assert wall < limit + 1 + SLACK, f"{wall:.2f} s at --time-limit {limit:g}"


def test_the_time_limit_bounds_growing_the_first_population(fig3):
    from sinergy.gp.run import Run, Stop
    from sinergy.gp.settings import Settings

    run = Run(fig3, Settings(population=1_000_000, generations=None, time_limit=0.5, local_search=0))
    start = time.perf_counter()
    result = run.run()
    assert time.perf_counter() - start < 5 and result.stopped == Stop.TIME_LIMIT
    assert 2 <= len(run.population) < 1_000_000


def test_the_time_limit_counts_reading_the_problem(run_cli, tmp_path):
    plan = tmp_path / "plan.txt"
    start = time.perf_counter()
    code, out, err = run_cli(
        "solve", str(_slow_domain(tmp_path, 30)), str(GRIPPER_4), "--time-limit", "1", "--plan-file", str(plan)
    )
    assert code == 1 and out == "" and time.perf_counter() - start < 10
    assert err == "sinergy: not solved: the time limit (1 s) passed before the run began\n"
    assert not plan.exists()


def _tower(tmp_path: Path, blocks: int) -> Path:
    """A blocksworld problem of ``blocks`` blocks on the table to stack into one tower: its
    relaxed task (2 * blocks^2 stack and unstack actions, within the ground cap) takes most of a
    second to build."""
    names = [f"b{i}" for i in range(blocks)]
    init = " ".join(f"(clear {b}) (ontable {b})" for b in names)
    goal = " ".join(f"(on {a} {b})" for a, b in zip(names, names[1:]))
    path = tmp_path / f"tower-{blocks}.pddl"
    path.write_text(
        f"(define (problem tower-{blocks}) (:domain BLOCKS)\n(:objects {' '.join(names)})\n"
        f"(:init (handempty) {init})\n(:goal (and {goal})))\n"
    )
    return path


SLACK = 1.0
"""Seconds a subprocess test allows past T + 1 s for a loaded machine (the ``sinergy`` command
itself is measured by ``benchmarks/time_limit_wall.py``)."""


@pytest.mark.parametrize(
    ("slow", "flags"),
    [
        ("relaxed task", ["--workers", "1"]),
        ("relaxed task", ["--workers", "2", "--stop-at-first"]),
        ("reading", ["--workers", "2"]),
    ],
)
def test_a_command_whose_set_up_is_slow_ends_within_a_second_of_its_time_limit(tmp_path, slow, flags):
    """The whole command, as a process, from its start to its exit: the time limit counts the
    set-up (reading the domain, building the islands' relaxed task: the 500-block tower's set-up
    ends some 0.8 s after the interpreter's start at a load of 4-5, since its pruning and layout
    are compiled, hence a limit of 0.4 s there), and the deadline cuts it short there, with 1
    worker or 2, and the process ends at once (no teardown of the task)."""
    limit = 1.0 if slow == "reading" else 0.4
    if slow == "reading":
        domain, problem = _slow_domain(tmp_path, 30), GRIPPER_4
    else:
        domain, problem = shared_path("ipc/blocks/domain.pddl"), _tower(tmp_path, 500)
    plan = tmp_path / "plan.txt"
    args = [*SINERGY, "solve", str(domain), str(problem), "--time-limit", f"{limit:g}", "--plan-file", str(plan)]
    start = time.monotonic()
    with spawned([*args, *flags, "--no-progress"]) as proc:
        out, err = proc.communicate(timeout=120)
    wall = time.monotonic() - start
    assert proc.returncode == 1 and out == "" and not plan.exists(), err
    assert err.endswith(f"sinergy: not solved: the time limit ({limit:g} s) passed before the run began\n"), err
    assert wall < limit + 1 + SLACK, f"{wall:.2f} s at --time-limit {limit:g}"


def _looping_domain(tmp_path: Path) -> Path:
    """The user's gripper with an operator that never returns."""
    path = tmp_path / "looping_gripper.py"
    looping = "def drop(w: World, b: Ball) -> bool:\n    while True:\n        pass\n"
    path.write_text(GRIPPER.read_text().replace("def drop(w: World, b: Ball) -> bool:\n", looping))
    return path


@pytest.mark.parametrize("workers", [("--workers", "1"), ("--workers", "1", "--islands", "2"), ("--workers", "2")])
def test_an_operator_that_never_returns_cannot_hold_a_run_past_its_time_limit(run_cli, tmp_path, workers):
    start = time.perf_counter()
    code, out, err = run_cli("solve", str(_looping_domain(tmp_path)), str(GRIPPER_4), "--time-limit", "2", *workers)
    assert code == 1 and "stopped: time-limit" in err and "Traceback" not in err, err
    assert out.strip().splitlines()[-1].startswith("; cost = ")
    assert time.perf_counter() - start < 2 + 2 + 6


# -- Ray --------------------------------------------------------------------------------------
def test_ray_at_an_address_where_nothing_answers_fails_at_once(run_cli):
    pytest.importorskip("ray")
    start = time.perf_counter()
    code, out, err = run_cli("solve", "robot", "RNP-3", "--backend", "ray", "--address", "127.0.0.1:1")
    assert code == 2 and out == "" and time.perf_counter() - start < 30
    assert err == "sinergy: error: --address 127.0.0.1:1: no Ray cluster answers there (Connection refused)\n"


def _session(sid: int) -> list[tuple[int, str]]:
    """The live processes of session ``sid``, with their command lines."""
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit() and (fields := _stat(int(entry.name))) and int(fields[3]) == sid:
            with_cmd = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
            if _alive(int(entry.name)):
                out.append((int(entry.name), with_cmd))
    return out


def test_a_killed_ray_actor_ends_the_run_with_the_best_plan_and_ray_keeps_off_stdout(tmp_path):
    pytest.importorskip("ray")
    args = [
        *SINERGY, "solve", "robot", "RNP-8", "--backend", "ray", "--workers", "2", "--generations", "100000",
        "--time-limit", "300", "--no-progress", "--plan-file", str(tmp_path / "plan.txt"),
    ]  # fmt: skip
    with spawned(args) as proc:

        def actors() -> list[int]:
            return [pid for pid, cmd in _session(proc.pid) if cmd.startswith("ray::RayIslands")]

        _wait_for(lambda: len(actors()) >= 2 or proc.poll() is not None, 180, "the Ray actors")
        time.sleep(3)
        os.kill(actors()[0], signal.SIGKILL)
        out, err = proc.communicate(timeout=120)
    assert proc.returncode in (0, 1), err
    assert "stopped: worker-died" in err and "Traceback" not in err
    assert all(line.startswith(("(", ";")) for line in out.splitlines()), out  # the plan, nothing of Ray's
    assert (tmp_path / "plan.txt").read_text() == out


def test_a_sigkilled_ray_coordinator_leaves_no_ray_process_behind(tmp_path):
    """Ray's raylet, GCS, actors, and its dashboard and runtime-env agents (which outlived the
    driver by over a minute on their own), and sinergy's watchdog of them: all gone 5 s later."""
    pytest.importorskip("ray")
    args = [
        *SINERGY, "solve", "robot", "RNP-8", "--backend", "ray", "--workers", "2", "--generations", "100000",
        "--time-limit", "300", "--no-progress",
    ]  # fmt: skip
    with spawned(args) as proc:

        def actors() -> list[int]:
            return [pid for pid, cmd in _session(proc.pid) if cmd.startswith("ray::RayIslands")]

        _wait_for(lambda: len(actors()) >= 2 or proc.poll() is not None, 180, "the Ray actors")
        time.sleep(2)
        ray = {pid: cmd for pid, cmd in _session(proc.pid) if pid != proc.pid}
        assert any("DashboardAgent" in cmd for cmd in ray.values()) and any("raylet" in c for c in ray.values()), ray
        watchdog = [pid for pid in _children(proc.pid) if b"_ray_watchdog" in Path(f"/proc/{pid}/cmdline").read_bytes()]
        assert len(watchdog) == 1
        proc.kill()
        proc.communicate(timeout=30)
        _wait_for(lambda: not any(map(_alive, [*ray, *watchdog])), 5, "Ray's processes to end")


# -- sinergy experiments: its pool of worker processes -----------------------------------------
def _experiments(tmp_path: Path, seeds: int) -> list[str]:
    return [
        *SINERGY, "experiments", "--table", "6", "--instances", "BP-4", "--encodings", "paper",
        "--seeds", str(seeds), "--workers", "2", "--generations", "100000", "--time-limit", "4",
        "--no-progress", "--out", str(tmp_path / "out"),
    ]  # fmt: skip


def test_a_killed_experiments_worker_loses_its_run_and_the_others_finish(tmp_path):
    with spawned(_experiments(tmp_path, 3)) as proc:
        kids = _workers_up(proc, 2)
        os.kill(kids[0], signal.SIGKILL)
        out, err = proc.communicate(timeout=120)
    assert proc.returncode == 1, err
    assert "Traceback" not in err
    assert "sinergy: 1 run(s) lost: a worker process died" in err
    assert re.search(r"warning: the worker process of BP-4 paper seed \d was killed by SIGKILL: the run is lost", err)
    rows = (tmp_path / "out" / "results.csv").read_text().splitlines()[1:]
    assert len(rows) == 3  # the other two ran to their end
    assert sum(row.endswith(",worker-died") for row in rows) == 1
    assert sum(row.endswith(",time-limit") for row in rows) == 2
    assert "LOST: 1 run(s) whose worker process died, not counted" in (tmp_path / "out" / "report.md").read_text()
    assert not any(map(_alive, kids))


@pytest.mark.parametrize("how", [signal.SIGTERM, signal.SIGKILL])
def test_killing_the_experiments_coordinator_leaves_no_worker_behind(tmp_path, how):
    with spawned(_experiments(tmp_path, 4)) as proc:
        kids = _workers_up(proc, 2)
        os.kill(proc.pid, how)
        out, err = proc.communicate(timeout=60)  # returns: no worker holds the pipes
        _wait_for(lambda: not any(map(_alive, kids)), 5, "the workers to end")
    if how == signal.SIGTERM:  # as Ctrl-C: the runs done are written
        assert proc.returncode == 143, err
        assert "sinergy: interrupted" in err and "Traceback" not in err
        assert (tmp_path / "out" / "results.csv").exists()
    else:
        assert proc.returncode == -signal.SIGKILL


# -- the test suite itself --------------------------------------------------------------------
def test_every_test_subprocess_goes_through_the_conftest_helpers():
    """No test starts a process but through :func:`tests.conftest.spawned`."""
    import ast

    starters = {("subprocess", n) for n in ("run", "Popen", "call", "check_call", "check_output")}
    starters |= {("os", n) for n in ("system", "popen", "fork", "spawnv", "execv")}
    for path in sorted(Path(__file__).parent.glob("*.py")):
        if path.name == "conftest.py":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
                owner = node.func.value
                if isinstance(owner, ast.Name) and (owner.id, node.func.attr) in starters:
                    pytest.fail(f"{path.name}:{node.lineno}: {owner.id}.{node.func.attr} (use tests.conftest.spawned)")
