"""Three domains a new user wrote from the README alone (``tests/data/newcomer_*.py``: a gripper,
a logistics with subconcepts and ``Object`` as any object, a ferry with a zero-argument
predicate, a fitness of its own, a ``candidates`` hook and a quantified effect), each solved by
``sinergy solve`` as the README runs it and its plan re-checked from the initial state by
``sinergy validate``; the two that ``docs/domains.md`` shows are these files byte for byte; and
what each mistake of a domain file looks like (one line naming the file and line, exit status 2,
no traceback; an operator that raises during the run fails that call with a warning)."""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

import pytest

import sinergy
from tests.conftest import run_process

ROOT = Path(__file__).resolve().parent.parent
DATA = Path(__file__).parent / "data"
DOMAINS = {
    "gripper": ("newcomer_gripper.py", "newcomer-gripper-10.pddl"),
    "logistics": ("newcomer_logistics.py", "newcomer-logistics-2c4p.pddl"),
    "ferry": ("newcomer_ferry.py", "newcomer-ferry-6.pddl"),
}


def sinergy_command(*args: str, cwd: Path | None = None):
    env = {**os.environ, "PYTHONPATH": str(Path(sinergy.__file__).resolve().parent.parent)}
    return run_process([sys.executable, "-m", "sinergy", *args], cwd=cwd, env=env, timeout=300)


@pytest.mark.parametrize("name", DOMAINS)
def test_a_domain_written_from_the_readme_solves_and_its_plan_validates(name, tmp_path):
    domain, problem = (str(DATA / f) for f in DOMAINS[name])
    plan = tmp_path / "plan.txt"
    done = sinergy_command("solve", domain, problem, "--stop-at-first", "--plan-file", str(plan), "--no-progress")
    assert done.returncode == 0 and "Traceback" not in done.stderr and "warning" not in done.stderr, done.stderr
    assert "(stopped: first-solution)" in done.stderr
    checked = sinergy_command("validate", domain, problem, str(plan))
    assert checked.returncode == 0 and checked.stdout.startswith("valid: "), checked.stdout + checked.stderr
    assert plan.read_text() == done.stdout  # the plan printed is the plan checked


def test_the_domains_docs_shows_are_the_tested_files_byte_for_byte():
    text = (ROOT / "docs" / "domains.md").read_text(encoding="utf-8")
    shown = re.findall(r"^```python\n(.*?)^```$", text, re.S | re.M)
    files = [(DATA / DOMAINS[n][0]).read_text(encoding="utf-8") for n in ("logistics", "ferry")]
    assert shown == files


GRIPPER = (DATA / "newcomer_gripper.py").read_text()

MISTAKES = {
    "raises": (
        GRIPPER.replace('at = domain.predicate("at", Ball, Room)', 'at = domain.predicate("at", Ball, Rom)'),
        r":21: domain file raised NameError: name 'Rom' is not defined$",
    ),
    "not a concept": (
        GRIPPER.replace('free = domain.predicate("free", Gripper)', 'free = domain.predicate("free", int)'),
        r":22: int is not a concept of domain gripper \(its concepts: room, ball, gripper; declare one",
    ),
    "unknown concept name": (
        GRIPPER.replace('free = domain.predicate("free", Gripper)', 'free = domain.predicate("free", "hand")'),
        r":22: unknown concept hand of domain gripper \(its concepts: room, ball, gripper;",
    ),
    "annotation": (
        GRIPPER.replace("def move(w: World, frm: Room, to: Room)", "def move(w: World, frm: str, to: Room)"),
        r":26: operator move: cannot read its parameter types: frm: str is not a concept of domain gripper",
    ),
    "not an Object": (
        GRIPPER.replace("class Ball(Object): ...", "class Ball: ..."),
        r":12: concept Ball must be a subclass of sinergy.Object: class Ball\(Object\)$",
    ),
}


@pytest.mark.parametrize("mistake", MISTAKES)
def test_a_mistake_in_a_domain_file_is_one_line_naming_the_file_and_line(mistake, tmp_path):
    text, expected = MISTAKES[mistake]
    assert text != GRIPPER
    (tmp_path / "my_gripper.py").write_text(text)
    problem = str(DATA / "newcomer-gripper-10.pddl")
    done = sinergy_command("solve", "my_gripper.py", problem, "--stop-at-first", "--no-progress", cwd=tmp_path)
    assert done.returncode == 2 and done.stdout == "", done.stderr
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("sinergy: error: my_gripper.py:"), done.stderr
    assert re.search(expected, lines[0]), lines[0]


def test_object_itself_is_any_object():
    from sinergy import Domain, Object, World

    domain = Domain("anything")

    @domain.concept
    class Box(Object): ...

    here = domain.predicate("here", Object)

    @domain.operator
    def mark(w: World, x: Object) -> bool:
        return False

    assert here.params == ("object",) and domain.operators["mark"].params == ("object",)


@pytest.mark.parametrize(
    ("wrong", "said"),
    [
        ("w.is_fact(fre, g)", "raised NameError: name 'fre' is not defined"),  # a typo
        ("w.is_fact(free, g, r)", "raised TypeError: free() takes 1 positional argument but 2 were given"),
    ],
)
@pytest.mark.parametrize("workers", ["1", "2"])
def test_an_operator_that_raises_during_the_run_fails_that_call_with_a_warning(wrong, said, workers, tmp_path):
    # every search (the width search's relaxed runs and probes too) takes the call as failed and
    # the run goes on to its end: not solved, the best plan printed, no internal error
    (tmp_path / "my_gripper.py").write_text(GRIPPER.replace("w.is_fact(free, g)", wrong))
    problem = str(DATA / "newcomer-gripper-10.pddl")
    args = ["solve", "my_gripper.py", problem, "--generations", "3", "--workers", workers, "--no-progress"]
    done = sinergy_command(*args, cwd=tmp_path)
    assert done.returncode == 1 and "Traceback" not in done.stderr and "internal error" not in done.stderr, done.stderr
    warned = [line for line in done.stderr.splitlines() if line.startswith("sinergy: warning: operator (pick ")]
    assert 1 <= len(warned) <= int(workers), done.stderr  # once per worker
    assert said in warned[0] and "my_gripper.py:35)" in warned[0], warned[0]
    assert "; not a solution" in done.stdout, done.stdout
