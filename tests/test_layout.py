"""The layout of the code: every module imports on its own, nothing imports in a circle, and
every sub-package imports only the layers below it.

Imports are read from the source: every ``import`` and ``from … import``, inside functions too.
Those under ``if TYPE_CHECKING:`` (for the type checker only) count for the sub-packages: a
type-only import up the layers is a dependency a reader must follow as much as a run-time one.
Between the modules of one sub-package, type-only imports may go both ways (``Domain`` names
``Problem`` and ``Problem`` names ``Domain``); their run-time imports form no cycle.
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


Edge = tuple[str, int, bool]  # (module imported, line, under ``if TYPE_CHECKING:``)


def _imports(name: str, path: Path) -> list[Edge]:
    """The sinergy modules ``name`` imports, each with its line and whether it is for the type
    checker only."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: list[Edge] = []

    def visit(node: ast.AST, typing_only: bool) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            for child in node.body:
                visit(child, True)
            for child in node.orelse:
                visit(child, typing_only)
            return
        if isinstance(node, ast.Import):
            found.extend((a.name, node.lineno, typing_only) for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            found.append((module, node.lineno, typing_only))
            # `from . import x` names a module
            found.extend((f"{module}.{a.name}", node.lineno, typing_only) for a in node.names)
        for child in ast.iter_child_nodes(node):
            visit(child, typing_only)

    visit(ast.parse(path.read_text()), False)
    return [e for e in found if e[0] in MODULES and e[0] != name]


EDGES = {name: _imports(name, path) for name, path in MODULES.items()}
GRAPH = {name: {m for m, _, typing_only in edges if not typing_only} for name, edges in EDGES.items()}  # run time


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


FACADES = {"sinergy", "sinergy.__main__", *ALIASES}
"""Modules outside the layers: the top level re-exports from every package (lazily: it loads the
domain language only, see the test below), ``python -m sinergy`` runs the command line, and the
aliases re-export moved modules."""

LAYERS = (
    "sinergy.errors",
    "sinergy.deadline",  # the command's one deadline (engineer deadline's branch): errors only
    "sinergy._startup",
    "sinergy.model",
    "sinergy.compile",
    "sinergy.heuristics",
    "sinergy.search",
    "sinergy.gp",
    "sinergy.io",
    "sinergy.check",
    "sinergy.parallel",
    "sinergy.solving",
    "sinergy.domains",
    "sinergy.api",
    "sinergy.app",
    "sinergy.up",
)
"""The sub-packages (and top-level modules) from the bottom up: each may import only those
before it. The domain language (model) knows nothing of the engine; the task is compiled from it
(compile); the heuristics and the search core work on compiled tasks; the GP engine (gp) uses
them; the front ends' readers (io), the plan checks (check), the islands (parallel) and the
solvers built on all of it (solving, hierarchy included) come after; the shipped domains, the
library's API, the command line (app) and the unified-planning engine (up) sit on top."""


def _package_edges() -> dict[str, list[tuple[str, str, int]]]:
    """Per sub-package, its imports of other sub-packages: (importing module, imported module,
    line), type-only imports included."""
    out: dict[str, list[tuple[str, str, int]]] = {}
    for module, edges in EDGES.items():
        if module in FACADES:
            continue
        own = _package(module)
        out.setdefault(own, [])
        out[own].extend((module, m, line) for m, line, _ in edges if _package(m) not in (own, *FACADES))
    return out


PACKAGE_EDGES = _package_edges()
PACKAGES = {p: {_package(m) for _, m, _ in edges} for p, edges in PACKAGE_EDGES.items()}


def test_the_module_import_graph_has_no_cycle():
    # a package imports its own modules in its __init__; a module importing its package's
    # __init__ would be a cycle through it, and is one here
    assert _cycle(GRAPH) is None, " -> ".join(_cycle(GRAPH) or [])


def test_the_sub_packages_depend_on_each_other_without_a_cycle():
    """Type-only imports included: across sub-packages no import, not even one for the type
    checker, closes a circle (so no cycle of modules through two sub-packages either)."""
    assert _cycle(PACKAGES) is None, " -> ".join(_cycle(PACKAGES) or [])
    # the pipeline's direction: nothing below the command line imports it, the domain language
    # imports nothing of the engine, the GP engine nothing of the front ends
    assert not any("sinergy.app" in deps for p, deps in PACKAGES.items() if p != "sinergy.app")
    assert PACKAGES["sinergy.model"] <= {"sinergy.errors"}
    assert not PACKAGES["sinergy.gp"] & {"sinergy.io", "sinergy.solving", "sinergy.parallel", "sinergy.check"}
    # the heuristics sit between compile and gp: gp imports them, never the other way round
    assert "sinergy.heuristics" in PACKAGES["sinergy.gp"]
    assert PACKAGES["sinergy.heuristics"] <= {"sinergy.errors", "sinergy.model", "sinergy.compile"}


def _upward(edges: dict[str, list[tuple[str, str, int]]], layers: tuple[str, ...]) -> list[str]:
    """Every import of ``edges`` that does not point down ``layers``, as ``module:line imports
    module (layer above layer)``."""
    rank = {p: i for i, p in enumerate(layers)}  # every package has one: the test above checks it
    return [
        f"{module}:{line} imports {target} ({_package(target)} is not below {package})"
        for package, found in sorted(edges.items())
        for module, target, line in found
        if rank[_package(target)] >= rank[package]
    ]


def test_every_sub_package_is_in_the_declared_order():
    """A new sub-package is placed in :data:`LAYERS`."""
    packages = {_package(m) for m in MODULES} - FACADES
    assert sorted(packages - set(LAYERS)) == [], "place these in LAYERS"


def test_sub_packages_import_only_the_layers_below_them():
    """The layering rule: a sub-package imports only those before it in :data:`LAYERS`, at run
    time or for the type checker (a Protocol in the lower layer names what it needs of a type
    above it, as ``model.language.Levels`` does for the solver's hierarchy)."""
    offending = _upward(PACKAGE_EDGES, LAYERS)
    assert not offending, "imports up the layers:\n" + "\n".join(offending)


def test_the_layering_check_names_an_upward_import():
    """The check can fail: with the layers read the other way round every import is upward,
    and one the source has is named with its module and line."""
    offending = _upward(PACKAGE_EDGES, LAYERS[::-1])
    module, target, line = PACKAGE_EDGES["sinergy.gp"][0]
    assert f"{module}:{line} imports {target} ({_package(target)} is not below sinergy.gp)" in offending
    assert len(offending) == sum(map(len, PACKAGE_EDGES.values()))


def test_the_domain_language_does_not_load_the_engine():
    """``from sinergy import Domain`` (a domain file's first line) loads the language only."""
    code = "import sys, sinergy; print(sorted(m for m in sys.modules if m.startswith('sinergy.')))"
    out = run_process([sys.executable, "-c", code], timeout=60)
    assert out.returncode == 0, out.stderr
    loaded = set(eval(out.stdout))
    assert loaded and all(m.startswith(("sinergy.model", "sinergy.errors", "sinergy._startup")) for m in loaded), loaded


def test_ranking_programs_loads_no_heuristics():
    """``sinergy.gp.selection`` ranks evaluations it is given: it loads the domain language and
    itself, not the simulator or the heuristics (h_FF) the evaluations came from."""
    code = "import sys, sinergy.gp.selection; print(sorted(m for m in sys.modules if m.startswith('sinergy.')))"
    out = run_process([sys.executable, "-c", code], timeout=60)
    assert out.returncode == 0, out.stderr
    loaded = set(eval(out.stdout))
    assert "sinergy.gp.selection" in loaded
    allowed = ("sinergy.model", "sinergy.errors", "sinergy._startup", "sinergy.gp.selection")
    assert all(m.startswith(allowed) or m == "sinergy.gp" for m in loaded), loaded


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
