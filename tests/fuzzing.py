"""Mutated inputs for the command line: real PDDL files, maps, plan files and programs, changed
by Hypothesis, each run in-process through :func:`sinergy.app.cli.main` on a small budget.

A case passes when the command loads and solves (exit 0 or 1), or refuses its input with exit
2 and one error line on stderr (warnings aside); never a traceback, never a hang. Used by
``tests/test_fuzz.py`` (a few dozen cases) and ``benchmarks/fuzz.py`` (as many as its time
allows).
"""

from __future__ import annotations

import contextlib
import io
import signal
import tempfile
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

from hypothesis import strategies as st

from sinergy.app.cli import main
from sinergy.io.instances import find_shared

BUDGET = ["--generations", "1", "--population", "10", "--workers", "1", "--no-progress", "--time-limit", "5"]
"""Every solve's budget: one generation of ten programs, one process."""

HANG_SECONDS = 30
"""A case still running after this long is a hang."""

PDDL = [  # (domain, problem, a valid plan) under shared/benchmarks
    ("ipc/gripper/domain.pddl", "ipc/gripper/prob01.pddl", "(pick ball1 rooma left)\n(move rooma roomb)\n"),
    ("ipc/blocks/domain.pddl", "ipc/blocks/probBLOCKS-4-0.pddl", "(pick-up b)\n"),
    ("ipc/miconic-simpleadl/domain.pddl", "ipc/miconic-simpleadl/s1-0.pddl", "(up f0 f1)\n"),
    ("ipc/miconic-fulladl/domain.pddl", "ipc/miconic-fulladl/f1-0.pddl", "(up f0 f1)\n"),
    ("ipc/movie/domain.pddl", "ipc/movie/prob01.pddl", "(rewind-movie)\n(reset-counter)\n"),
    ("ipc/schedule/domain.pddl", "ipc/schedule/probschedule-2-0.pddl", ""),
    ("paper/domains/bp-adl.pddl", "paper/bp-adl/bp-1.pddl", ""),
]
MAPS = [("robot", "paper/maps/rnp-1.map"), ("two-robots", "paper/maps/2rnp-1.map"), ("robot", "paper/maps/rnp-3.map")]
PROGRAMS = [
    ("briefcase", "fig3", "(move-briefcase (put-in t1 t2) t2)"),
    ("briefcase", "fig3", "(take-out (move-briefcase (put-in t1 t2) t2) t3)"),
    ("robot", "RNP-1", "(prog2 (move-north) (move-east))"),
    ("two-robots", "2RNP-1", "(move-north (move-east t1))"),
]

TOKENS = [
    "(", ")", "((", "))", "(and", "(or", "(not", "(exists (?z - object)", "(forall (?z)", "(when", "(imply",
    "(increase (total-cost) 1)", "?x", "?", "-", " - ", "either", ":action", ":parameters", ":precondition",
    ":effect", ":requirements", ":adl", ":durative-actions", ":types", ":objects", ":init", ":goal", "=",
    "0", "1.2.3", "9" * 400, "-1", "1e9", "\u0663", "t\u00b2", "t0", "t" + "9" * 30, "\ufeff", ";", "\n", "\t",
    "#", ".", "R", "G", "S", "H", "a line 1 0", "G " + "1" * 4400 + " 0", "a cycle 0 0", "\x00", "\u00e9",
    "define", "domain", "problem", "object", "ball1", "rooma", "b1", "o1", "l1", "t1", "t7", "move-north",
]  # fmt: skip
"""Pieces mutations insert: PDDL syntax, the numbers and digits issue 17 found, map marks."""


@st.composite
def mutated(draw: st.DrawFn, text: str) -> bytes:
    """``text`` after one to four edits: a span deleted, duplicated or wrapped in a connective
    many times over, a token inserted, lines swapped, the end cut, case changed; sometimes a
    byte-order mark in front, or bytes that are not UTF-8."""
    out = text
    for _ in range(draw(st.integers(1, 4))):
        n = len(out)
        i = draw(st.integers(0, n))
        j = draw(st.integers(i, min(n, i + 200)))
        kind = draw(st.sampled_from(["delete", "duplicate", "insert", "insert", "wrap", "swap", "cut", "case"]))
        if kind == "delete":
            out = out[:i] + out[j:]
        elif kind == "duplicate":
            out = out[:j] + out[i:j] * draw(st.integers(1, 50)) + out[j:]
        elif kind == "insert":
            out = out[:i] + draw(st.sampled_from(TOKENS)) + out[i:]
        elif kind == "wrap":
            depth = draw(st.sampled_from([1, 3, 70, 300]))
            head = draw(st.sampled_from(["(and ", "(or ", "(not ", "(and (not ", "(exists (?w - object) "]))
            close = ")" * (head.count("(") * depth)
            out = out[:i] + head * depth + out[i:j] + close + out[j:]
        elif kind == "swap":
            lines = out.splitlines(keepends=True)
            if len(lines) > 1:
                a = draw(st.integers(0, len(lines) - 1))
                b = draw(st.integers(0, len(lines) - 1))
                lines[a], lines[b] = lines[b], lines[a]
                out = "".join(lines)
        elif kind == "cut":
            out = out[:i]
        else:
            out = out[:i] + out[i:j].upper() + out[j:]
    data = out.encode("utf-8")
    extra = draw(st.sampled_from(["", "", "", "bom", "latin1"]))
    if extra == "bom":
        data = b"\xef\xbb\xbf" + data
    elif extra == "latin1":
        k = draw(st.integers(0, len(data)))
        data = data[:k] + b"\xff\xfe" + data[k:]
    return data


@dataclass(frozen=True)
class Case:
    """One command line, with the files it reads (name -> bytes)."""

    args: tuple[str, ...]
    files: tuple[tuple[str, bytes], ...]


def _shared(relative: str) -> str:
    root = find_shared()
    assert root is not None, "shared/benchmarks not found: set SINERGY_SHARED"
    return (root / relative).read_text()


KINDS = ("domain", "problem", "plan", "program", "map", "builtin-program")
"""What a case mutates: a PDDL domain or problem (solve), a plan file (validate), a program on
a PDDL domain or a built-in one (program), a map (solve)."""


@st.composite
def cases(draw: st.DrawFn, kind: str) -> Case:
    """A real input with one of its files (or its program) mutated as ``kind`` says, and the
    command that reads it."""
    if kind in ("domain", "problem", "plan", "program"):
        domain, problem, plan = draw(st.sampled_from(PDDL))
        files = {"d.pddl": _shared(domain).encode(), "p.pddl": _shared(problem).encode(), "plan.txt": plan.encode()}
        if kind == "domain":
            files["d.pddl"] = draw(mutated(_shared(domain)))
        elif kind == "problem":
            files["p.pddl"] = draw(mutated(_shared(problem)))
        elif kind == "plan":
            files["plan.txt"] = draw(mutated(plan or "(nothing)\n"))
        if kind == "plan":
            args: tuple[str, ...] = ("validate", "d.pddl", "p.pddl", "plan.txt")
        elif kind == "program":
            program = draw(mutated("(prog2 t1 t2)")).decode("utf-8", errors="replace")
            args = ("program", "d.pddl", "p.pddl", program)
        else:
            args = ("solve", "d.pddl", "p.pddl", *BUDGET)
        return Case(args, tuple(files.items()))
    if kind == "map":
        domain, path = draw(st.sampled_from(MAPS))
        name = draw(st.sampled_from(["m.map", "m.MAP", "m"]))
        return Case(("solve", domain, name, *BUDGET), ((name, draw(mutated(_shared(path)))),))
    domain, instance, program = draw(st.sampled_from(PROGRAMS))
    text = draw(mutated(program)).decode("utf-8", errors="replace")
    return Case(("program", domain, instance, text), ())


@dataclass
class Outcome:
    code: int | None
    stdout: str
    stderr: str
    failure: str | None  # why the case fails (None: it passed)
    seconds: float


class _Hang(BaseException):
    pass


def _alarm(signum: int, frame: object) -> None:
    raise _Hang


def run_case(case: Case, folder: Path | None = None, hang_seconds: float = HANG_SECONDS) -> Outcome:
    """Run ``case`` through the CLI's main in ``folder`` (a fresh temporary one by default)."""
    with contextlib.ExitStack() as stack:
        if folder is None:
            folder = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="sinergy-fuzz-")))
        for name, data in case.files:
            (folder / name).write_bytes(data)
        args = [str(folder / a) if any(a == n for n, _ in case.files) else a for a in case.args]
        out, err = io.StringIO(), io.StringIO()
        previous = signal.signal(signal.SIGALRM, _alarm)
        signal.setitimer(signal.ITIMER_REAL, hang_seconds)
        start = time.perf_counter()
        code: int | None = None
        failure: str | None = None
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                try:
                    code = main(args)
                except SystemExit as exit_:  # argparse: a bad flag
                    code = exit_.code if isinstance(exit_.code, int) else 2
        except _Hang:
            failure = f"hang: still running after {hang_seconds:g} s"
        except BaseException:  # noqa: BLE001 - a traceback is what the fuzz looks for
            failure = "traceback:\n" + traceback.format_exc()
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)
        seconds = time.perf_counter() - start
        stderr = err.getvalue()
        if failure is None:
            failure = _judge(code, stderr)
        return Outcome(code, out.getvalue(), stderr, failure, seconds)


def _judge(code: int | None, stderr: str) -> str | None:
    """Why an outcome fails: a traceback, another exit status, or an exit 2 whose stderr is not
    one error line (warnings aside; argparse's usage line and its error line count as one)."""
    if "Traceback" in stderr:
        return "traceback on stderr:\n" + stderr
    if code == 3:  # the command line's status for an internal error (its traceback in a file)
        return "traceback: internal error (exit 3):\n" + stderr
    if code not in (0, 1, 2):
        return f"exit status {code}"
    if code == 2:
        lines = [line for line in stderr.splitlines() if not line.startswith("sinergy: warning: ")]
        if lines and lines[0].startswith("usage: "):
            lines = [line for line in lines if not line.startswith(("usage: ", " "))]
            if len(lines) == 1 and ": error: " in lines[0]:
                return None
        if len(lines) != 1 or not lines[0].startswith("sinergy: error: "):
            return "exit 2 without exactly one error line:\n" + stderr
    return None
