"""Issue 29, the command line's side: a found plan is never lost to a failing output, output
paths are checked before the run, bad values and inputs are one line and exit 2, signals at
any time end the command cleanly.

Each test runs the command in a process of its own, as a user would (closed or full streams,
file-size limits, signals need one). Nothing here touches the real ``/dev`` nodes but by
reading ``/dev/zero`` and ``/dev/urandom`` and writing to ``/dev/full`` through a stream the
test opens: the FIFOs and device nodes written to are made in the test's own folder.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import pickle
import resource
import shutil
import signal
import stat
import subprocess
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import pytest

import sinergy
from sinergy import InputError
from sinergy.app.output import write_atomically
from sinergy.solving.checkpoint import MAGIC, VERSION, Checkpoints
from tests.conftest import SINERGY, shared_path, spawned

BUDGET = ["--workers", "1", "--no-progress", "--generations", "30", "--seed", "1"]
"""A small solve of fig3 (it solves it: a plan of two steps)."""

FIG3_PLAN = "(put-in o1 b1)\n(move-briefcase b1 l2)\n"


@contextlib.contextmanager
def _started(args: Sequence[str], before: Callable[[], None] | None = None, **kwargs: Any) -> Iterator[Any]:
    """The command as :func:`tests.conftest.spawned` runs it, ``before`` run in the child first
    (close a stream, set a limit), no bytecode written (a file-size limit would stop that)."""
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1", **kwargs.pop("env", {})}
    with spawned(args, before, env=env, **kwargs) as proc:
        yield proc


def _run(args: Sequence[str], before: Callable[[], None] | None = None, timeout: float = 120, **kwargs: Any) -> Any:
    with _started(args, before, **kwargs) as proc:
        out, err = proc.communicate(timeout=timeout)
        return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


def _solve(*extra: str, before: Callable[[], None] | None = None, **kwargs: Any) -> Any:
    return _run([*SINERGY, "solve", "briefcase", "fig3", *BUDGET, *extra], before, **kwargs)


def _one_error_line(stderr: str | None) -> list[str]:
    """The ``sinergy: error:`` lines; no traceback anywhere."""
    assert stderr is not None
    assert "Traceback" not in stderr and "internal error" not in stderr, stderr
    return [line for line in stderr.splitlines() if line.startswith("sinergy: error:")]


# -- 1. a failing write at the end loses nothing else -----------------------------------------


def test_a_file_size_limit_fails_one_file_and_keeps_the_plan(tmp_path):
    """``ulimit -f``: the JSON log (over the limit) cannot be written; the plan is printed and
    in its file, one line names the JSON file, exit 4 (was: killed by SIGXFSZ, or exit 3)."""
    plan, log = tmp_path / "plan.txt", tmp_path / "run.json"

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (1024, 1024))

    out = _solve("--plan-file", str(plan), "--json", str(log), before=limit)
    assert out.returncode == 4, out.stderr
    assert out.stdout.startswith(FIG3_PLAN)
    assert plan.read_text() == out.stdout
    errors = _one_error_line(out.stderr)
    assert len(errors) == 1 and str(log) in errors[0] and "File too large" in errors[0], errors
    assert not log.exists() and sorted(os.listdir(tmp_path)) == ["plan.txt"]  # no temporary left


def test_a_folder_removed_during_the_run_fails_its_files_not_the_plan(tmp_path):
    """The output folder is removed once the run has found its first plan (``--anytime``'s
    PLAN.1 appears): the plan is still printed, each file is one line, exit 4."""
    folder = tmp_path / "out"
    folder.mkdir()
    plan, log = folder / "plan.txt", folder / "run.json"
    args = [*SINERGY, "solve", "briefcase", "fig3", "--workers", "1", "--no-progress", "--time-limit", "4"]
    with _started([*args, "--plan-file", str(plan), "--json", str(log), "--anytime"]) as proc:
        deadline = time.monotonic() + 60
        while not (folder / "plan.txt.1").exists() and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.02)
        assert (folder / "plan.txt.1").exists(), "no first plan"
        shutil.rmtree(folder)
        out, err = proc.communicate(timeout=120)
    assert proc.returncode == 4, err
    assert "(move-briefcase b1 l2)" in out
    errors = _one_error_line(err)
    assert any(str(plan) in e and "--plan-file" in e for e in errors), errors
    assert any(str(log) in e and "--json" in e for e in errors), errors


def test_closed_stdout_still_writes_the_plan_file(tmp_path):
    """``>&-``: no traceback, the plan file holds the plan, exit 4 (the plan was not printed)."""
    plan = tmp_path / "plan.txt"
    out = _solve("--plan-file", str(plan), before=lambda: os.close(1), stdout=None)
    assert out.returncode == 4, out.stderr
    assert plan.read_text().startswith(FIG3_PLAN)
    assert any("stdout" in e and "closed" in e for e in _one_error_line(out.stderr))


def test_full_stdout_still_writes_the_plan_file(tmp_path):
    """``>/dev/full``: no traceback, the plan file holds the plan, exit 4."""
    plan = tmp_path / "plan.txt"
    with open("/dev/full", "w") as full:  # a stream the test opens: the node is not touched
        out = _solve("--plan-file", str(plan), stdout=full)
    assert out.returncode == 4, out.stderr
    assert plan.read_text().startswith(FIG3_PLAN)
    assert any("stdout" in e and "No space left" in e for e in _one_error_line(out.stderr))


@pytest.mark.parametrize("how", ["closed", "full"])
def test_closed_or_full_stderr_loses_only_the_summary(tmp_path, how):
    """``2>&-``, ``2>/dev/full``: the plan printed and written, exit 0 (stderr only had the summary)."""
    plan = tmp_path / "plan.txt"
    with open("/dev/full", "w") as full:
        if how == "closed":
            out = _solve("--plan-file", str(plan), before=lambda: os.close(2), stderr=None)
        else:
            out = _solve("--plan-file", str(plan), stderr=full)
    assert out.returncode == 0
    assert out.stdout.startswith(FIG3_PLAN) and plan.read_text() == out.stdout


def test_validate_to_a_full_stdout_is_status_4(tmp_path):
    plan = tmp_path / "plan.txt"
    plan.write_text(FIG3_PLAN)
    with open("/dev/full", "w") as full:
        out = _run([*SINERGY, "validate", "briefcase", "fig3", str(plan)], stdout=full)
    assert out.returncode == 4 and _one_error_line(out.stderr), out.stderr


# -- 2, 14, 17, 18. output paths checked up front ----------------------------------------------


def _device(path: Path) -> bool:
    """A null device node made at ``path`` (root only; False if it cannot be made)."""
    try:
        os.mknod(path, stat.S_IFCHR | 0o666, os.makedev(1, 3))
    except (OSError, AttributeError):
        return False
    return True


@pytest.mark.parametrize("option", ["--plan-file", "--json", "--checkpoint"])
def test_a_fifo_is_refused_up_front_and_left_alone(tmp_path, option):
    """A FIFO with no reader: refused at once (was: a hang, deaf to signals, or replaced)."""
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    out = _solve(option, str(fifo), timeout=60)
    assert out.returncode == 2
    (error,) = _one_error_line(out.stderr)
    assert option in error and "FIFO" in error
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)


def test_a_checkpoint_never_replaces_a_device_node(tmp_path):
    """``--checkpoint DEVICE`` (as root, ``/dev/null`` would have been replaced for the whole
    machine): refused, the node stays a device. The node is the test's own, in its folder."""
    node = tmp_path / "null"
    if not _device(node):
        pytest.skip("cannot make a device node here (not root)")
    out = _solve("--checkpoint", str(node))
    assert out.returncode == 2 and "character device" in _one_error_line(out.stderr)[0]
    assert stat.S_ISCHR(os.lstat(node).st_mode)


def test_the_null_device_takes_a_plan_in_place(tmp_path):
    """A null device node is the one non-regular output allowed (thrown away), never replaced."""
    node = tmp_path / "null"
    if not _device(node):
        pytest.skip("cannot make a device node here (not root)")
    out = _solve("--plan-file", str(node), "--json", str(tmp_path / "run.json"))
    assert out.returncode == 0, out.stderr
    assert stat.S_ISCHR(os.lstat(node).st_mode)


def test_write_atomically_never_replaces_a_fifo_made_after_the_check(tmp_path):
    fifo = tmp_path / "plan.txt"
    os.mkfifo(fifo)
    with pytest.raises(OSError, match="FIFO"):
        write_atomically(fifo, lambda file: file.write_text("plan\n"))
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode) and os.listdir(tmp_path) == ["plan.txt"]


def test_a_checkpoint_write_never_replaces_a_fifo(tmp_path):
    fifo = tmp_path / "run.ckpt"
    os.mkfifo(fifo)
    checkpoints = Checkpoints(str(fifo))
    with pytest.warns(sinergy.SinergyWarning, match="cannot write"):
        checkpoints.write("run", 1, {}, 0.0)
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode) and os.listdir(tmp_path) == ["run.ckpt"]


def test_a_plan_file_ending_in_a_slash_is_refused(tmp_path):
    out = _solve("--plan-file", str(tmp_path / "newdir") + "/")
    assert out.returncode == 2 and "folder" in _one_error_line(out.stderr)[0]
    assert os.listdir(tmp_path) == []


def test_an_anytime_sibling_that_is_a_folder_is_refused_up_front(tmp_path):
    (tmp_path / "plan.txt.1").mkdir()
    out = _solve("--plan-file", str(tmp_path / "plan.txt"), "--anytime")
    assert out.returncode == 2
    (error,) = _one_error_line(out.stderr)
    assert "plan.txt.1" in error and "folder" in error


def test_a_removed_working_folder_is_one_line(tmp_path):
    gone = tmp_path / "gone"

    def leave() -> None:
        gone.mkdir()
        os.chdir(gone)
        os.rmdir(gone)

    src = str(Path(sinergy.__file__).parent.parent)  # the package, by an absolute path
    out = _solve("--plan-file", "plan.txt", before=leave, env={"PYTHONPATH": src})
    assert out.returncode == 2
    (error,) = _one_error_line(out.stderr)
    assert "working folder" in error
    out = _solve(before=leave, env={"PYTHONPATH": src})  # no file to write: it solves
    assert out.returncode == 0 and out.stdout.startswith(FIG3_PLAN), out.stderr


def _unwritable(tmp_path: Path) -> Path:
    """A folder that refuses new files, for root too (``/proc/self`` does)."""
    if os.geteuid() == 0:
        return Path("/proc/self")
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    return folder


@pytest.mark.parametrize("case", ["unwritable", "report-is-a-folder"])
def test_experiments_out_is_checked_before_any_run(tmp_path, case):
    if case == "unwritable":
        out_dir = _unwritable(tmp_path)
    else:
        out_dir = tmp_path / "out"
        (out_dir / "report.md").mkdir(parents=True)
    args = ["experiments", "--table", "6", "--instances", "BP-1", "--seeds", "1", "--generations", "2"]
    out = _run([*SINERGY, *args, "--workers", "1", "--out", str(out_dir)])
    assert out.returncode == 2, out.stderr
    (error,) = _one_error_line(out.stderr)
    assert "--out" in error
    assert "runs (" not in out.stderr  # refused before it said it starts the runs


def test_a_plan_file_in_an_unwritable_folder_is_refused(tmp_path):
    out = _solve("--plan-file", str(_unwritable(tmp_path) / "plan.txt"))
    assert out.returncode == 2 and "--plan-file" in _one_error_line(out.stderr)[0]


# -- 7, 19, 21. values of flags and arguments ----------------------------------------------


@pytest.mark.parametrize("value", ["nan", "1e308", "-1", "0", "-inf", "x"])
def test_a_bad_time_limit_is_one_line_exit_2(value):
    out = _solve("--time-limit", value)
    assert out.returncode == 2
    (error,) = _one_error_line(out.stderr)
    assert "--time-limit" in error and len(out.stderr.splitlines()) == 1


def test_an_infinite_time_limit_is_no_limit():
    out = _solve("--time-limit", "inf")
    assert out.returncode == 0 and out.stdout.startswith(FIG3_PLAN), out.stderr


@pytest.mark.parametrize(
    "flags",
    [["--population", "many"], ["--max-replans", "-1"], ["--address", "auto"], ["--seed", "1.5"]],
)
def test_a_bad_flag_is_one_line_exit_2(flags):
    out = _solve(*flags)
    assert out.returncode == 2
    assert len(out.stderr.splitlines()) == 1 and len(_one_error_line(out.stderr)) == 1, out.stderr


@pytest.mark.parametrize("value", [math.inf])
def test_the_library_takes_an_infinite_time_limit(value):
    result = sinergy.solve("briefcase", "fig3", seed=1, generations=30, time_limit=value)
    assert result.solved


@pytest.mark.parametrize("value", [math.nan, 1e308, -1.0, "5"])
def test_the_library_refuses_a_bad_time_limit(value):
    with pytest.raises(InputError, match="time.limit"):
        sinergy.solve("briefcase", "fig3", seed=1, generations=30, time_limit=value)


@pytest.mark.parametrize("bad", [None, 42, b"(define)", ["fig3"]])
def test_the_library_names_a_bad_domain_or_problem(bad):
    with pytest.raises(TypeError, match="problem must be"):
        sinergy.solve("briefcase", bad)
    with pytest.raises(TypeError, match="domain must be"):
        sinergy.solve(bad, "fig3")


def test_the_library_refuses_a_checkpoint_every_that_is_not_a_number(tmp_path):
    with pytest.raises(InputError, match="checkpoint_every"):
        sinergy.solve("briefcase", "fig3", generations=5, checkpoint=tmp_path / "c", checkpoint_every="5")


# -- 13, 21. signals -----------------------------------------------------------------------


def test_sigint_while_the_modules_are_imported_is_one_line():
    """A Ctrl-C while sinergy's modules load (made certain here: the import of the engine
    raises ``KeyboardInterrupt``, as the signal handler would) is one line, exit 130."""
    code = (
        "import sys\n"
        "sys.argv = ['sinergy', 'solve', 'briefcase', 'fig3']\n"
        "class Stop:\n"
        "    def find_spec(self, name, path, target=None):\n"
        "        if name == 'sinergy.gp.run':\n"
        "            raise KeyboardInterrupt\n"
        "sys.meta_path.insert(0, Stop())\n"
        "from sinergy.app.cli import main\n"
        "sys.exit(main())\n"
    )
    out = _run([sys.executable, "-c", code])
    assert out.returncode == 130 and out.stderr == "sinergy: interrupted\n", out.stderr


def test_sighup_during_the_run_prints_and_writes_the_best_plan(tmp_path):
    """SIGHUP (the terminal closed) is SIGTERM: the best plan so far printed and written."""
    plan = tmp_path / "plan.txt"
    args = [*SINERGY, "solve", "briefcase", "fig3", "--workers", "1", "--no-progress", "--time-limit", "60"]
    with _started([*args, "--plan-file", str(plan), "--anytime"]) as proc:
        deadline = time.monotonic() + 60
        while not (tmp_path / "plan.txt.1").exists() and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.02)
        proc.send_signal(signal.SIGHUP)
        out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    assert "(move-briefcase b1 l2)" in out and plan.read_text() == out
    assert "stopped: interrupted" in err


@pytest.mark.parametrize("delay", [0.3, 0.5, 0.7, 0.9, 1.1, 1.3])
@pytest.mark.parametrize("signum", [signal.SIGHUP, signal.SIGTERM])
def test_a_signal_while_workers_start_never_hangs_the_exit(tmp_path, delay, signum):
    """A SIGHUP or SIGTERM as the two workers are forked: the command ends (its workers too,
    though forked with the coordinator's handler: they die by it, they are not waited for
    forever), with a clean status."""
    args = [*SINERGY, "solve", "briefcase", "fig3", "--workers", "2", "--no-progress", "--time-limit", "2"]
    with _started([*args, "--plan-file", str(tmp_path / "plan.txt")]) as proc:
        time.sleep(delay)
        proc.send_signal(signum)
        out, err = proc.communicate(timeout=60)  # a hang fails here
    assert proc.returncode in (0, 1, 128 + signum, -signum), err
    assert "Traceback" not in err and "Exception ignored" not in err, err


# -- 21. an overflowing cost -------------------------------------------------------------------

_HUGE = "1" + "0" * 308  # 1e308: each cost is a float, their sum is not


def test_a_cost_that_overflows_the_floats_is_printed_exactly(tmp_path):
    domain = tmp_path / "d.pddl"
    domain.write_text(
        "(define (domain c) (:requirements :action-costs) (:predicates (a) (b) (c)) (:functions (total-cost))\n"
        f" (:action x :parameters () :precondition (a) :effect (and (b) (increase (total-cost) {_HUGE})))\n"
        f" (:action y :parameters () :precondition (b) :effect (and (c) (increase (total-cost) {_HUGE}))))\n"
    )
    problem = tmp_path / "p.pddl"
    problem.write_text("(define (problem p) (:domain c) (:init (a) (= (total-cost) 0)) (:goal (c))"
                       " (:metric minimize (total-cost)))\n")  # fmt: skip
    log = tmp_path / "run.json"
    out = _run([*SINERGY, "solve", str(domain), str(problem), *BUDGET, "--json", str(log)])
    assert out.returncode == 0, out.stderr
    exact = 2 * int(float(_HUGE))
    assert f"; cost = {exact} (general cost)" in out.stdout and "inf" not in out.stdout
    assert json.loads(log.read_text())["plan_cost"] == exact


# -- 15. inputs that are devices, forged and stale checkpoints -----------------------------------


def _at_most_2_gib() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))  # a reader of /dev/zero fails, not the machine


@pytest.mark.parametrize(
    "args",
    [
        ["solve", "briefcase", "/dev/zero"],
        ["solve", "/dev/urandom", "fig3"],
        ["solve", "briefcase", "fig3", "--resume", "/dev/zero"],
        ["solve", "briefcase", "fig3", "--resume", "/dev/urandom"],
        ["validate", "briefcase", "fig3", "/dev/zero"],
    ],
)
def test_a_device_as_an_input_is_refused_before_it_is_read(args):
    out = _run([*SINERGY, *args, *(BUDGET if args[0] == "solve" else [])], _at_most_2_gib, timeout=60)
    assert out.returncode == 2
    (error,) = _one_error_line(out.stderr)
    assert "/dev/" in error and "character device" in error


def test_a_fifo_as_a_problem_is_refused(tmp_path):
    fifo = tmp_path / "problem.pddl"
    os.mkfifo(fifo)
    out = _run([*SINERGY, "solve", "briefcase", str(fifo), *BUDGET], timeout=60)
    assert out.returncode == 2 and "FIFO" in _one_error_line(out.stderr)[0]


def _forge(path: Path, saved: dict[str, Any]) -> None:
    payload = pickle.dumps(saved)
    header = b"%s %d %s %d\n" % (MAGIC, VERSION, hashlib.sha256(payload).hexdigest().encode(), len(payload))
    path.write_bytes(header + payload)


@pytest.mark.parametrize("junk", ["state", "fields"])
def test_a_forged_checkpoint_with_a_right_checksum_is_refused(tmp_path, junk):
    """A checkpoint of this run, its state (or its fields) replaced by junk, the checksum made
    to match: exit 2, one line (was: exit 3)."""
    ckpt = tmp_path / "run.ckpt"
    first = _solve("--checkpoint", str(ckpt), "--islands", "1")
    assert first.returncode == 0, first.stderr
    data = ckpt.read_bytes()
    saved = pickle.loads(data.partition(b"\n")[2])
    if junk == "state":
        saved["state"] = {"population": [[1, 2, 3]], "junk": True}
    else:
        saved["generation"] = "many"
    _forge(ckpt, saved)
    out = _solve("--resume", str(ckpt), "--islands", "1")
    assert out.returncode == 2
    (error,) = _one_error_line(out.stderr)
    assert "unreadable checkpoint" in error


def test_a_checkpoint_of_a_domain_edited_since_is_refused(tmp_path):
    """An action's effect edited in the PDDL domain file after the checkpoint: another run."""
    domain = tmp_path / "domain.pddl"
    problem = tmp_path / "prob01.pddl"
    shutil.copy(shared_path("ipc/gripper/domain.pddl"), domain)
    shutil.copy(shared_path("ipc/gripper/prob01.pddl"), problem)
    ckpt = tmp_path / "run.ckpt"
    args = [*SINERGY, "solve", str(domain), str(problem), "--workers", "1", "--no-progress", "--islands", "1"]
    first = _run([*args, "--generations", "3", "--checkpoint", str(ckpt)])
    assert first.returncode in (0, 1) and ckpt.exists(), first.stderr
    same = _run([*args, "--generations", "4", "--resume", str(ckpt)])
    assert same.returncode in (0, 1), same.stderr  # the same files: it resumes
    text = domain.read_text()
    edited = text.replace("(and  (at-robby ?to)", "(and  (at-robby ?to) (at-robby ?from)", 1)
    assert edited != text
    domain.write_text(edited)
    out = _run([*args, "--generations", "4", "--resume", str(ckpt)])
    assert out.returncode == 2
    (error,) = _one_error_line(out.stderr)
    assert "edited" in error


# -- the campaign, a few cases of each class ------------------------------------------------------


def test_a_few_cases_of_each_class_of_the_io_campaign_pass():
    """``benchmarks/fuzz_io.py`` (output faults, path kinds, signals at random moments, flag
    values, device inputs), two cases of each: no internal error, hang, lost plan or wrong status."""
    script = Path(__file__).resolve().parent.parent / "benchmarks" / "fuzz_io.py"
    out = _run([sys.executable, str(script), "--cases", "10", "--seed", "7", "--hang", "120"], timeout=1200)
    assert out.returncode == 0, out.stdout[-3000:]
    assert "cases: 10 " in out.stdout
