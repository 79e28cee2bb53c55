"""The layout of the code: every module imports on its own, and nothing imports in a circle.

Imports are read from the source (every ``import`` and ``from … import``, inside functions too,
but not those under ``if TYPE_CHECKING:``, which are for the type checker only): the modules must
form no cycle, and neither must the sub-packages (``sinergy.model``, ``sinergy.gp``, …) they
belong to — so each sub-package can be read knowing only the ones it imports.
"""

from __future__ import annotations

import ast
import os
import sys
import warnings
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

import sinergy
from tests.conftest import run_process

SRC = Path(sinergy.__file__).parent
ALIASES = {"sinergy.task", "sinergy.encoding"}  # the one-release re-exports of moved modules


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(SRC.rglob("*.py")):
        parts = path.relative_to(SRC.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


MODULES = _modules()


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(name: str, path: Path) -> set[str]:
    """The sinergy modules ``name`` imports (run-time imports only)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            found.add(module)
            found.update(f"{module}.{a.name}" for a in node.names)  # `from . import x` names a module
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(ast.parse(path.read_text()))
    return {m for m in found if m in MODULES and m != name}


GRAPH = {name: _imports(name, path) for name, path in MODULES.items()}


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """A cycle of ``graph``, or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return stack[stack.index(nxt) :] + [nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


def _package(module: str) -> str:
    parts = module.split(".")
    return ".".join(parts[:2]) if len(parts) > 1 else module


def test_the_module_import_graph_has_no_cycle():
    # a package imports its own modules in its __init__; a module importing its package's
    # __init__ would be a cycle through it, and is one here
    assert _cycle(GRAPH) is None, " -> ".join(_cycle(GRAPH) or [])


def test_the_sub_packages_depend_on_each_other_without_a_cycle():
    packages: dict[str, set[str]] = {}
    for module, imported in GRAPH.items():
        if module == "sinergy" or module in ALIASES or module == "sinergy.__main__":
            continue  # the top level re-exports from every package
        own = _package(module)
        packages.setdefault(own, set()).update(p for p in map(_package, imported) if p != own)
    assert _cycle(packages) is None, " -> ".join(_cycle(packages) or [])
    # the pipeline's direction: nothing below the command line imports it, the domain language
    # imports nothing of the engine, the GP engine nothing of the front ends
    assert not any("sinergy.app" in deps for p, deps in packages.items() if p != "sinergy.app")
    assert packages["sinergy.model"] <= {"sinergy.errors"}
    assert not packages["sinergy.gp"] & {"sinergy.io", "sinergy.solving", "sinergy.parallel", "sinergy.check"}
    # the heuristics sit between compile and gp: gp imports them, never the other way round
    assert "sinergy.heuristics" in packages["sinergy.gp"]
    assert packages["sinergy.heuristics"] <= {"sinergy.errors", "sinergy.model", "sinergy.compile"}


def test_the_domain_language_does_not_load_the_engine():
    """``from sinergy import Domain`` (a domain file's first line) loads the language only."""
    code = "import sys, sinergy; print(sorted(m for m in sys.modules if m.startswith('sinergy.')))"
    out = run_process([sys.executable, "-c", code], timeout=60)
    assert out.returncode == 0, out.stderr
    loaded = set(eval(out.stdout))
    assert loaded and all(m.startswith(("sinergy.model", "sinergy.errors", "sinergy._startup")) for m in loaded), loaded


def _import_alone(name: str) -> tuple[str, int, str]:
    proc = run_process([sys.executable, "-W", "error::SyntaxWarning", "-c", f"import {name}"], timeout=120)
    return name, proc.returncode, proc.stderr


def test_every_module_imports_on_its_own_in_a_fresh_interpreter():
    names = [n for n in MODULES if not n.endswith("__main__")]
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
        results = list(pool.map(_import_alone, names))
    failed = [(n, err.strip().splitlines()[-1:]) for n, code, err in results if code != 0]
    assert not failed, failed


@pytest.mark.parametrize("alias", sorted(ALIASES))
def test_the_moved_modules_still_import_for_one_release(alias):
    """Domains whose ``compile=`` hooks import ``sinergy.task`` or ``sinergy.encoding`` keep
    working, with a DeprecationWarning naming the new place."""
    sys.modules.pop(alias, None)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DeprecationWarning)
        module = __import__(alias, fromlist=["compile_task"])
    assert any("moved to" in str(w.message) for w in caught if issubclass(w.category, DeprecationWarning))
    from sinergy.compile import compile_task

    assert module.compile_task is compile_task
    if alias == "sinergy.task":
        from sinergy.compile import FastWorld, Task

        assert module.FastWorld is FastWorld and module.Task is Task
