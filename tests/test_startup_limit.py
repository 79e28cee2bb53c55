"""``sinergy solve --time-limit S`` counts Python's start-up and sinergy's imports: a limit that
passes while the modules are still being imported (several seconds of wall clock on a loaded
machine) ends the command then, with the line and the exit status the command gives when its
limit passes during its set-up (:mod:`sinergy._startup`)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from sinergy import _startup
from tests.conftest import SINERGY, run_process

DATA = Path(__file__).parent / "data"


def test_a_limit_shorter_than_the_imports_ends_the_command_with_one_line():
    # the imports before the command's own deadline exists take longer than 0.05 s
    args = [*SINERGY, "solve", str(DATA / "gripper_user.py"), str(DATA / "gripper-user-4.pddl")]
    done = run_process([*args, "--time-limit", "0.05", "--no-progress", "--json", "/dev/null"], timeout=120)
    assert done.returncode == 1 and done.stdout == "", done.stderr
    assert done.stderr == "sinergy: not solved: the time limit (0.05 s) passed before the run began\n"


def test_the_watch_is_handed_over_to_the_command():
    # the same command with time to spare: solved, the watch taken back before the run
    args = [*SINERGY, "solve", str(DATA / "gripper_user.py"), str(DATA / "gripper-user-4.pddl")]
    done = run_process([*args, "--time-limit", "60", "--stop-at-first", "--no-progress", "--workers", "1"])
    assert done.returncode == 0 and "(stopped: first-solution)" in done.stderr, done.stderr


@pytest.mark.parametrize("limit", ["1e308", "inf", "nan", "-1", "0", "5s"])
def test_a_limit_the_command_line_refuses_is_left_to_it(limit):
    assert _startup._time_limit(["solve", "d", "p", "--time-limit", limit]) == limit
    done = run_process([*SINERGY, "solve", "briefcase", "fig3", "--time-limit", limit, "--generations", "1"])
    assert "Traceback" not in done.stderr and done.returncode in (0, 2), done.stderr
    assert done.returncode == 0 or done.stderr.startswith("sinergy: error: ") or "usage:" in done.stderr


def test_a_program_importing_sinergy_keeps_its_timer():
    code = "import signal, sinergy; print(signal.getitimer(signal.ITIMER_REAL)[0])"
    done = run_process([sys.executable, "-c", code, "solve", "--time-limit", "5"], timeout=120)
    assert done.returncode == 0 and done.stdout.strip() == "0.0", done.stderr


@pytest.mark.parametrize(
    ("args", "limit"),
    [
        (["solve", "d.pddl", "p.pddl", "--time-limit", "5"], "5"),
        (["--debug", "solve", "d.py", "p.pddl", "--time-limit=2.5"], "2.5"),
        (["solve", "--time-limit", "5", "d", "p", "--time-limit", "7"], "7"),  # the last one, as argparse
        (["experiments", "--time-limit", "5"], None),  # each run's limit, not the command's
        (["solve", "d", "p"], None),
    ],
)
def test_the_time_limit_read_before_the_command_line_is(args, limit):
    assert _startup._time_limit(args) == limit
