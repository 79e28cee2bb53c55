"""Shared fixtures: the paper's briefcase domain and instances, a CLI runner, and the one way
tests start subprocesses (:func:`spawned`, :func:`run_process`)."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import pytest

from sinergy.app.cli import main
from sinergy.compile import compile_task
from sinergy.gp.encoding import Encoding
from sinergy.io.domains import load_domain
from sinergy.io.instances import find_shared, load_instance

SHARED = find_shared()


def resumed_from_a_mark(encoding: Encoding, settings: Any, at: int = 2) -> tuple[Any, Any, dict[str, Any]]:
    """A run of ``settings`` from start to end, marking, and another restored from the mark (the
    :meth:`~sinergy.gp.state.Snapshot.layout` through pickle) the first one made at generation ``at``:
    (the uninterrupted run's result, the resumed run's, the mark). A resumed run must go on as
    the uninterrupted one did."""
    import pickle

    from sinergy.gp.run import Driver, Run

    marks = []

    def keep(mark: Any) -> None:
        if mark.generation == at:
            marks.append(mark.layout())

    a = Driver(Run(encoding, settings), marking=True, on_mark=keep).complete()
    assert marks, f"no mark at generation {at}"
    again = Run(encoding, settings)
    again.restore(pickle.loads(pickle.dumps(marks[0])))
    return a, again.run(), marks[0]


def shared_path(relative: str) -> Path:
    """A file of the shared benchmark folder (tests need it: CI has ../shared beside the repo)."""
    assert SHARED is not None, "shared/benchmarks not found: set SINERGY_SHARED"
    return SHARED / relative


@pytest.fixture
def local_ray() -> Iterator[Any]:
    """Ray started on this machine for the test (2 CPUs, no dashboard, its files in a short
    folder of its own: Ray's socket paths live under it), shut down after it."""
    import shutil
    import tempfile

    import ray  # in the test dependencies

    folder = tempfile.mkdtemp(prefix="ray-", dir="/tmp")
    try:
        ray.init(
            num_cpus=2,
            include_dashboard=False,
            _temp_dir=folder,
            _node_ip_address="127.0.0.1",
            logging_level="ERROR",
            log_to_driver=False,
        )
        yield ray
    finally:
        ray.shutdown()
        shutil.rmtree(folder, ignore_errors=True)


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

SINERGY = [sys.executable, "-m", "sinergy"]
"""The command line, as a fresh process runs it."""


def _default_signals() -> None:
    """In the child, before it runs: SIGINT and SIGTERM at their defaults, whatever pytest was
    started with (a background job of a non-interactive shell has SIGINT ignored, and a child
    inherits that)."""
    for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(signum, signal.SIG_DFL)


@contextlib.contextmanager
def spawned(
    args: Sequence[str], before: Callable[[], None] | None = None, **kwargs: Any
) -> Iterator[subprocess.Popen[str]]:
    """A subprocess for a test, in a session of its own with SIGINT, SIGTERM and SIGHUP at
    their defaults (then ``before`` run in the child: close a stream, set a limit); when the
    test ends (passed, failed or interrupted), it and every process it started (its process
    group) are killed if still running. Text pipes for stdout and stderr unless told otherwise."""

    def child() -> None:
        _default_signals()
        if before is not None:
            before()

    kwargs = {"stdout": subprocess.PIPE, "stderr": subprocess.PIPE, "text": True, **kwargs}
    proc = subprocess.Popen(list(args), preexec_fn=child, start_new_session=True, **kwargs)
    try:
        yield proc
    finally:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, signal.SIGKILL)  # the group: its workers too
        with contextlib.suppress(Exception):
            proc.communicate(timeout=30)


def run_process(args: Sequence[str], *, timeout: float = 600, **kwargs: Any) -> subprocess.CompletedProcess[str]:
    """:func:`subprocess.run` for a test, through :func:`spawned`: killed with what it started
    if it outlives ``timeout`` or the test."""
    with spawned(args, **kwargs) as proc:
        out, err = proc.communicate(timeout=timeout)
        return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)
