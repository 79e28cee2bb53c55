"""The IPC folders of shared/benchmarks/ipc read as a user would: every domain file, and the first,
middle and last problem of each folder (each paired with its domain file by Fast Downward's
naming rule), checked against its domain and compiled. ``benchmarks/ipc_sweep.py`` does the
same on a whole downward-benchmarks checkout."""

from __future__ import annotations

import warnings

import pytest

from sinergy.compile import compile_task
from sinergy.errors import SinergyWarning
from sinergy.io.pddl import domain_for, read_domain, read_problem
from sinergy.model.problem import check_problem

from .conftest import shared_path

IPC = shared_path("ipc")
FOLDERS = sorted(p.name for p in IPC.iterdir() if p.is_dir() and any(p.glob("*.pddl")))


@pytest.mark.parametrize("folder", FOLDERS)
def test_every_domain_file_and_sampled_problems_are_read_and_compiled(folder):
    root = IPC / folder
    files = sorted(root.glob("*.pddl"))
    domains = [p for p in files if "domain" in p.name]
    problems = [p for p in files if "domain" not in p.name]
    assert domains and problems
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SinergyWarning)  # the liberal readings' notes
        read = {d: read_domain(d) for d in domains}
        picks = sorted({0, len(problems) // 2, len(problems) - 1})
        for problem_path in [problems[i] for i in picks]:
            domain_path = domain_for(problem_path)
            assert domain_path in read, f"{problem_path.name}: no domain file by FD's rule"
            problem = read_problem(problem_path)
            check_problem(read[domain_path], problem)
            task = compile_task(read[domain_path], problem, check=False)
            assert len(task.init) == task.n_facts
