"""Shared fixtures: the paper's briefcase domain and instances, and a CLI runner."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from sinergy.app.cli import main
from sinergy.compile import compile_task
from sinergy.gp.encoding import Encoding
from sinergy.io.domains import load_domain
from sinergy.io.instances import find_shared, load_instance

SHARED = find_shared()


def shared_path(relative: str) -> Path:
    """A file of the shared benchmark folder (tests need it: CI has ../shared beside the repo)."""
    assert SHARED is not None, "shared/benchmarks not found: set SINERGY_SHARED"
    return SHARED / relative


@pytest.fixture(scope="session")
def briefcase():
    return load_domain("briefcase")


@pytest.fixture(scope="session")
def fig3(briefcase):
    return Encoding(compile_task(briefcase, load_instance("fig3", briefcase)))


@pytest.fixture
def run_cli(capsys):
    """Run the CLI in-process: returns (exit status, stdout, stderr)."""

    def run(*args: str) -> tuple[int, str, str]:
        code = main(list(args))
        out, err = capsys.readouterr()
        return code, out, err

    return run


@pytest.fixture(autouse=True)
def _no_tty_progress(monkeypatch):
    monkeypatch.setenv("TQDM_DISABLE", "1")
    yield


os.environ.setdefault("PYTHONHASHSEED", "0")
