"""The built-in instances ship with the package: the paper's maps and briefcase problems are
byte-for-byte copies of ``shared/benchmarks/paper/`` (the tests' source of truth), resolved
inside the package from any working directory, and listed in the wheel's package data."""

from __future__ import annotations

import fnmatch
import os
import sys
import tomllib
from pathlib import Path

import pytest

import sinergy.io.instances as instances
from sinergy.io.instances import BUILTIN, instance_path, packaged_file

from .conftest import run_process, shared_path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "src" / "sinergy"
PAPER = [name for name, inst in BUILTIN.items() if inst.packaged.startswith("paper/")]


def test_the_paper_instances_are_all_packaged():
    assert sorted(PAPER) == sorted(
        [f"BP-{i}" for i in range(1, 8)] + [f"RNP-{i}" for i in range(1, 9)] + [f"2RNP-{i}" for i in range(1, 6)]
    )


@pytest.mark.parametrize("relative", [BUILTIN[n].packaged for n in PAPER] + ["paper/meta.json", "paper/RESULTS.md"])
def test_packaged_copies_equal_the_shared_files(relative):
    packaged = packaged_file(relative)
    shared = shared_path(relative)
    assert packaged.read_bytes() == shared.read_bytes(), f"{packaged} differs from {shared}: copy it again"


def test_the_packaged_folder_holds_nothing_else():
    """Only what a built-in name stands for (and the experiments' tables) ships: no stale copy."""
    folder = Path(instances.__file__).parent / "paper"
    shipped = {p.relative_to(folder.parent).as_posix() for p in folder.rglob("*") if p.is_file()}
    assert shipped == {BUILTIN[n].packaged for n in PAPER} | {"paper/meta.json", "paper/RESULTS.md"}


def test_every_packaged_file_is_in_the_package_data():
    globs = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]["sinergy"]
    for inst in BUILTIN.values():
        relative = f"io/instances/{inst.packaged}"
        assert (PACKAGE / relative).is_file()
        assert any(fnmatch.fnmatchcase(relative, g) and relative.count("/") == g.count("/") for g in globs), relative


def test_instances_resolve_inside_the_package_without_a_shared_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("SINERGY_SHARED", str(tmp_path / "nowhere"))
    for name in PAPER:
        path = instance_path(name)
        assert path is not None and path.is_file()
        assert Path(instances.__file__).parent in path.parents


def test_cli_solves_a_paper_instance_from_an_empty_folder(tmp_path):
    """``sinergy solve briefcase BP-3`` from an empty directory, with no shared folder to be
    found above it: exit 0 and a plan (before this, exit 2: "no shared folder was found")."""
    env = {k: v for k, v in os.environ.items() if k != "SINERGY_SHARED"}
    env["PYTHONPATH"] = str(ROOT / "src")
    args = [sys.executable, "-m", "sinergy", "solve", "briefcase", "BP-3", "--seed", "1", "--stop-at-first"]
    proc = run_process([*args, "--no-progress"], timeout=120, cwd=tmp_path, env=env)
    out, err = proc.stdout, proc.stderr
    assert proc.returncode == 0, err
    assert "(put-in " in out and "; cost = " in out, out
    assert "solved:" in err, err
