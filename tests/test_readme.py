"""The README as a new user meets it: every example in it runs as written, and what it documents
is what the program does.

* every ``sinergy …`` line of its ``sh`` blocks runs, in README order, in an empty folder holding
  only the files the README names (``domain.pddl`` and ``problem.pddl``: the paper's briefcase;
  ``my_blocks.py`` and ``my-problem.pddl``: the README's own blocks), and exits 0;
* every ``python`` block runs (the domain file is also the shipped ``sinergy.domains.blocks``,
  byte for byte, so ``sinergy solve blocks`` runs what the README shows);
* the ``--json`` table names every field ``--json`` writes, the exit-status table every status.

CI runs this file a second time from the installed wheel (``.ci/run``, with
``SINERGY_README_INSTALLED=1``: then ``sinergy`` must not come from this checkout's ``src/``).
"""

from __future__ import annotations

import json
import os
import re
import shlex
import sys
import warnings
from pathlib import Path

import pytest

import sinergy
import sinergy.domains.blocks as blocks
from sinergy.app import cli
from sinergy.compile import compile_task
from sinergy.io.domains import load_domain
from sinergy.io.instances import load_instance

from .conftest import run_process, shared_path

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
TEXT = README.read_text(encoding="utf-8")
BLOCKS = re.findall(r"^```(\w*)\n(.*?)^```$", TEXT, re.S | re.M)  # (language, code), in order
INSTALL = ("python3 -m venv", "pip install")  # what CI runs itself (.ci/run), before this file
HASH = r"\b(?=[0-9a-f]*\d)(?=[0-9a-f]*[a-f])[0-9a-f]{7,40}\b"  # a commit hash
PAGES = [README, *sorted((ROOT / "docs").glob("*.md"))]


def section(heading: str) -> str:
    """The README's text from ``heading`` to the next heading of its level or above."""
    level = heading.split(" ", 1)[0]
    start = TEXT.index("\n" + heading + "\n")
    rest = TEXT[start + len(heading) + 2 :]
    ends = [m.start() for m in re.finditer(rf"^#{{1,{len(level)}}} ", rest, re.M)]
    return rest[: ends[0]] if ends else rest


def commands() -> list[list[str]]:
    """The ``sinergy`` command lines of the README's ``sh`` blocks, comments removed."""
    found = []
    for language, code in BLOCKS:
        if language != "sh":
            continue
        for line in code.splitlines():
            if line.startswith(INSTALL):
                continue
            words = shlex.split(line, comments=True)
            assert words and words[0] == "sinergy", f"a README command this test does not run: {line}"
            found.append(words)
    return found


@pytest.fixture
def folder(tmp_path, monkeypatch):
    """An empty folder with the files the README's examples name, the working directory."""
    (tmp_path / "domain.pddl").write_text(shared_path("paper/domains/bp-adl.pddl").read_text())
    (tmp_path / "problem.pddl").write_text(shared_path("paper/bp-adl/bp-1.pddl").read_text())
    (tmp_path / "my_blocks.py").write_text(domain_block())
    (tmp_path / "my-problem.pddl").write_text(next(code for language, code in BLOCKS if language == "lisp"))
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("SINERGY_SHARED", raising=False)  # built-in names must work without it
    return tmp_path


def domain_block() -> str:
    code = re.search(r"^```python\n(.*?)^```$", section("## Writing a domain"), re.S | re.M)
    assert code is not None
    return code.group(1)


def test_the_readme_is_a_short_page_without_commit_hashes():
    assert len(TEXT.splitlines()) <= 300
    assert not re.findall(HASH, TEXT)
    assert TEXT.count("PLACEHOLDER") <= 1  # at most the one section the lead fills in


def test_the_install_and_test_commands_are_the_ones_ci_runs():
    quick = section("## Quick start (a fresh machine, Python ≥ 3.11)")
    assert "python3 -m venv .venv && . .venv/bin/activate && pip install . && sinergy demo" in quick
    test_command = "pip install -e '.[test]' && pytest"
    assert test_command in quick
    assert test_command + "\n" in (ROOT / ".ci" / "run").read_text()


def test_the_example_domain_is_the_shipped_one_byte_for_byte():
    assert domain_block() == Path(blocks.__file__).read_text(encoding="utf-8")
    assert load_domain("blocks") is blocks.domain


def test_every_sinergy_command_of_the_readme_runs(folder):
    found = commands()
    assert len(found) >= 7
    env = {**os.environ, "PYTHONPATH": str(Path(sinergy.__file__).resolve().parent.parent)}
    for words in found:
        done = run_process([sys.executable, "-m", *words], cwd=folder, env=env, timeout=120)
        assert done.returncode == 0, (words, done.stderr[-2000:])
        assert "Traceback" not in done.stderr
    assert (folder / "plan.txt").read_text().startswith("(")  # validated by the next command
    result = json.loads((folder / "run.json").read_text())
    assert result["solved"] and result["domain"] == "my_blocks.py"


def test_every_python_block_of_the_readme_runs(folder, capsys):
    python = [code for language, code in BLOCKS if language == "python"]
    assert len(python) == 3  # From Python, From unified-planning, Writing a domain
    for code in python:
        # the domain block as the file it is saved as (operators note the file and line they are on)
        file = folder / "my_blocks.py" if code == domain_block() else README
        with warnings.catch_warnings():
            warnings.simplefilter("error", sinergy.SinergyWarning)
            exec(compile(code, str(file), "exec"), {"__name__": "readme_example"})
    out = capsys.readouterr().out
    assert out.startswith("True ") and "better plan:" in out
    assert "bad input: <problem text> 1 syntax error" in out
    assert re.search(r"^\s*put-in\(o\d+, b\d+\)$", out, re.M), out  # the unified-planning plan


def documented(heading: str) -> set[str]:
    """Every backquoted name in the first column of the table under ``heading``, and the
    backquoted names of the other columns (the nested fields)."""
    names = set()
    for row in re.findall(r"^\|(.*)\|$", section(heading), re.M):
        names |= set(re.findall(r"`([a-z_]+)`", row))
    return names


def test_the_json_table_names_every_field_json_writes(folder):
    env = {**os.environ, "PYTHONPATH": str(Path(sinergy.__file__).resolve().parent.parent)}
    runs = {
        "run.json": ["briefcase", "fig3", "--anytime", "--plan-file", "plan.txt", "--generations", "5"],
        "h.json": ["brnp", "BRNP-small", "--evaluations", "2000"],
    }
    names = documented("### `--json`: the fields")
    for file, args in runs.items():
        done = run_process([sys.executable, "-m", "sinergy", "solve", *args, "--json", file], cwd=folder, env=env)
        assert done.returncode in (0, 1), done.stderr
        result = json.loads((folder / file).read_text())
        fields = set(result)
        for key in ("local_search", "growth", "hierarchy"):
            fields |= set(result.get(key) or ())
        for key in ("history", "improvements"):
            fields |= {k for entry in result.get(key) or () for k in entry}
        assert fields - names == set(), file


def test_the_exit_status_table_names_every_status():
    table = section("### Exit statuses")
    statuses = {int(s) for row in re.findall(r"^\| ([\d, ;]+) \|", table, re.M) for s in re.findall(r"\d+", row)}
    codes = (cli.EXIT_SOLVED, cli.EXIT_NOT_SOLVED, cli.EXIT_BAD_INPUT, cli.EXIT_INTERNAL_ERROR, cli.EXIT_NOT_WRITTEN)
    assert set(codes) <= statuses
    assert {130, 143, 129, 141} <= statuses


def test_every_linked_file_exists():
    for page in PAGES:
        for target in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", page.read_text(encoding="utf-8")):
            if not target.startswith("http"):
                assert (page.parent / target).exists(), (page.name, target)


def test_docs_name_a_commit_only_as_where_a_result_was_measured():
    for page in PAGES[1:]:
        text = page.read_text(encoding="utf-8")
        for found in re.finditer(HASH, text):
            before = " ".join(text[max(0, found.start() - 20) : found.start()].split())
            assert before.endswith("at commit"), (page.name, found.group())


# -- the example domain itself ---------------------------------------------------------------
def test_the_example_solves_its_instances_from_their_names():
    for instance in ("BLOCKS-6", "BLOCKS-16"):
        result = sinergy.solve("blocks", instance, seed=0, time_limit=60, stop_at_first=True, workers=1)
        assert result.solved and result.stats.stopped == "first-solution", instance


def test_the_example_refuses_one_block_bound_to_both_parameters():
    """``(stack b1 b1)`` in a world where b1 is held and clear (no plan reaches it, but a state
    a search or a problem file gives is not checked for that): refused, nothing changed."""
    task = compile_task(blocks.domain, load_instance("BLOCKS-6", blocks.domain))
    world = task.world()
    b1 = world.object_named("b1")
    world.add_fact(blocks.holding, b1)
    world.add_fact(blocks.clear, b1)
    before = bytes(world.facts)
    assert blocks.stack(world, b1, b1) is False and blocks.unstack(world, b1, b1) is False
    assert bytes(world.facts) == before


def test_the_instances_are_the_test_data_s_twins_under_the_domain_s_name():
    for n in (6, 16):
        shipped = (Path(blocks.__file__).parent.parent / "io" / "instances" / f"blocks-{n}.pddl").read_text()
        twin = (ROOT / "tests" / "data" / f"blocks-user-{n}.pddl").read_text()
        assert shipped == twin.replace("blocks-user", "blocks")


def test_experiments_help_gives_the_paper_s_defaults():
    text = " ".join(cli.build_parser()._subparsers._group_actions[0].choices["experiments"].format_help().split())
    assert "selection (default proportionate: the paper's set-up; with --sinergy-gp tournament" in text
    assert "mutation probability (default 0.0: the paper's set-up; with --sinergy-gp 0.1" in text
    assert "(default 0: the paper's set-up, --sinergy-gp too)" in text


def test_installed_when_ci_says_so():
    """Under ``SINERGY_README_INSTALLED=1`` (.ci/run's wheel check) the examples ran on the wheel."""
    if os.environ.get("SINERGY_README_INSTALLED") == "1":
        assert ROOT / "src" not in Path(sinergy.__file__).resolve().parents
