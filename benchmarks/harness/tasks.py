"""The tasks a sweep runs: a PDDL domain and problem, or a Python domain with its PDDL twin.

A :class:`Task` says how sinergy is given it (``domain_arg``, ``problem_arg``: files, or a
built-in domain and instance) and what VAL checks a plan against (``val_domain``,
``val_problem``, and for a Python domain the translation of its plan into the twin's actions).
Peers run only the PDDL formulation; sinergy runs both, and ``twin`` links them, so that a Python
domain compared with a PDDL peer always has sinergy's own PDDL row beside it.

Suites (``--suite``):

``ipc``        the shared IPC selection (``shared/benchmarks/ipc/<domain>/``)
``paper-rnp``  the paper's robot instances: ``robot RNP-k`` (Python) and ``rnp.pddl rnp-k.pddl``
``paper-bp``   the paper's briefcase instances: ``briefcase BP-k`` (Python) and ``bp-adl.pddl bp-k.pddl``
``scale-bp``   the many-goal briefcase series: n objects over n locations with 1 briefcase (``bp-s``,
               n = 5 … 50) or 5 (``bp-m``, n = 5 … 100), drawn as ``benchmarks/scale.py`` draws them
               (the sizes the shared folder has are its files byte for byte); ``briefcase`` (Python)
               and ``bp-adl.pddl`` on the same problem file, see :func:`scale_bp_tasks`
``scale-grid`` the many-goal series' grids: an empty n x n grid (``rnp-e``) and RNP-3's two pockets
               of blocks moved to the corners (``rnp-p``), n = 10 … 500, start and destination at
               opposite corners, drawn as ``benchmarks/scale.py`` draws them; ``robot`` (Python) on the
               text map and ``rnp.pddl`` on the matching problem, see :func:`scale_grid_tasks`
``python-twins`` domains written in Python as a user writes them (``tests/data/blocks_user.py``,
               ``trucks_user.py``) on their PDDL problems, beside the PDDL twin of each domain, see
               :func:`python_twin_tasks`
``htg``        a sample of the hard-to-ground collection (a checkout of ``abcorrea/htg-domains``:
               ``--htg DIR`` or ``SINERGY_HTG``; the suite is skipped when there is none), see
               :func:`htg_tasks`
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from benchmarks._peers import bp_layout, bp_problem, grid_blocks, grid_map, parse_map, rnp_plan, rnp_problem


@dataclass(frozen=True)
class Task:
    suite: str
    domain: str  # the name in tables: the IPC folder, or "rnp" / "bp"
    problem: str  # prob01, rnp-3, ...
    formulation: str  # "pddl" or "python"
    domain_arg: str
    problem_arg: str
    val_domain: str = ""
    val_problem: str = ""
    rnp_start: tuple[int, int] | None = None  # a robot plan: the start cell its steps are followed from

    @property
    def key(self) -> str:
        return f"{self.suite}/{self.domain}/{self.problem}/{self.formulation}"

    @property
    def twin(self) -> str:
        """What the two formulations of one instance share."""
        return f"{self.suite}/{self.domain}/{self.problem}"

    def to_val(self) -> Callable[[str], str] | None:
        """A plan's text as a plan of ``val_domain`` (None: no PDDL to check it against)."""
        if not self.val_domain:
            return None
        start = self.rnp_start
        if start is not None:
            return lambda text: rnp_plan(text, start)
        return lambda text: text


def ipc_tasks(
    root: Path, domains: Sequence[str] | None, problems: Sequence[str] | None, first: int | None
) -> list[Task]:
    """The shared IPC selection: every ``<domain>/<problem>.pddl`` (or the named ones, or the first N of each)."""
    out = []
    for folder in sorted(p for p in root.iterdir() if p.is_dir()):
        if domains and folder.name not in domains:
            continue
        found = sorted(p for p in folder.glob("*.pddl") if "domain" not in p.name)
        if problems:
            found = [p for p in found if p.stem in problems]
        for problem in found[:first] if first else found:
            domain = folder / "domain.pddl"
            if not domain.exists():
                domain = folder / f"domain-{problem.name}"
            out.append(
                Task("ipc", folder.name, problem.stem, "pddl", str(domain), str(problem), str(domain), str(problem))
            )
    return out


def _numbers(problems: Sequence[str] | None, default: Sequence[int]) -> list[int]:
    if not problems:
        return list(default)
    return [int(re.sub(r"\D", "", p)) for p in problems]


def paper_rnp_tasks(paper: Path, problems: Sequence[str] | None) -> list[Task]:
    """RNP-k as sinergy's Python ``robot`` domain and as ``rnp.pddl``; VAL checks both against the PDDL."""
    out = []
    domain = paper / "domains" / "rnp.pddl"
    for k in _numbers(problems, range(1, 9)):
        pddl = paper / "rnp" / f"rnp-{k}.pddl"
        start = parse_map((paper / "maps" / f"rnp-{k}.map").read_text())[2]
        name = f"rnp-{k}"
        out.append(Task("paper-rnp", "rnp", name, "python", "robot", f"RNP-{k}", str(domain), str(pddl), start))
        out.append(Task("paper-rnp", "rnp", name, "pddl", str(domain), str(pddl), str(domain), str(pddl)))
    return out


def paper_bp_tasks(paper: Path, problems: Sequence[str] | None) -> list[Task]:
    """BP-k as sinergy's Python ``briefcase`` domain and as ``bp-adl.pddl`` (the built-in BP-k are the shared
    files, and the Python domain's actions are bp-adl's, names and arities); VAL checks both against bp-adl."""
    out = []
    domain = paper / "domains" / "bp-adl.pddl"
    for k in _numbers(problems, range(1, 8)):
        pddl = paper / "bp-adl" / f"bp-{k}.pddl"
        name = f"bp-{k}"
        out.append(Task("paper-bp", "bp", name, "python", "briefcase", f"BP-{k}", str(domain), str(pddl)))
        out.append(Task("paper-bp", "bp", name, "pddl", str(domain), str(pddl), str(domain), str(pddl)))
    return out


SCALE_BP = {"bp-s": (1, 5000, (5, 10, 20, 30, 50)), "bp-m": (5, 6000, (5, 10, 20, 30, 50, 100))}
"""``scale-bp``'s families: briefcases, the generator's seed base (``random.Random(base + n)``, as
``benchmarks/scale.py`` and the shared generator draw them), the sizes n."""


def scale_bp_tasks(paper: Path, problems: Sequence[str] | None, folder: Path | None = None) -> list[Task]:
    """The many-goal briefcase series (:data:`SCALE_BP`), each size as sinergy's Python ``briefcase``
    domain and as ``bp-adl.pddl`` on one ``bp-adl`` problem file: the shared folder's where it has
    the size (``bp-m30.pddl``), else generated into ``folder`` (default: a ``sinergy-harness``
    folder of the temporary directory, the same bytes each time); ``problems``: names (``bp-m100``)."""
    import tempfile

    folder = folder or Path(tempfile.gettempdir()) / "sinergy-harness" / "scale-bp"
    domain = paper / "domains" / "bp-adl.pddl"
    out = []
    for family, (briefcases, base, sizes) in SCALE_BP.items():
        for n in sizes:
            name = f"{family}{n}"
            if problems and name not in problems:
                continue
            pddl = paper / "bp-adl" / f"{name}.pddl"
            if not pddl.exists():
                pddl = folder / f"{name}.pddl"
                text = bp_problem(name, "adl", n, *bp_layout(n, n, briefcases, base + n))
                if not pddl.exists() or pddl.read_text() != text:
                    pddl.parent.mkdir(parents=True, exist_ok=True)
                    pddl.write_text(text)
            out.append(Task("scale-bp", family, name, "python", "briefcase", str(pddl), str(domain), str(pddl)))
            out.append(Task("scale-bp", family, name, "pddl", str(domain), str(pddl), str(domain), str(pddl)))
    return out


def _drawn(shared: Path, folder: Path, text: str) -> Path:
    """``shared`` where the shared folder has the file, else ``text`` written to ``folder`` (only when it
    differs from what is there, so that a sweep's files keep their bytes and times)."""
    if shared.exists():
        return shared
    folder.parent.mkdir(parents=True, exist_ok=True)
    if not folder.exists() or folder.read_text() != text:
        folder.write_text(text)
    return folder


SCALE_GRID = {
    "rnp-e": ("empty", (10, 20, 50, 100, 200, 300, 500)),
    "rnp-p": ("pockets", (10, 20, 50, 100, 200, 300, 500)),
}
"""``scale-grid``'s families: the blocks' layout (:func:`benchmarks._peers.grid_blocks`) and the sides n
(``benchmarks/scale.py``'s ``--grid-sizes``)."""


def grid_optimal(paper: Path, name: str, layout: str, n: int) -> str:
    """The optimal length a grid's map header states, as ``benchmarks/scale.py`` writes it: 2(n-1) on an
    empty grid (closed form), ``meta.json``'s A* optimum where the shared folder has a pocket grid, else
    the Manhattan bound ``>= 2(n-1)``."""
    import json

    if layout == "empty":
        return str(2 * (n - 1))
    meta = paper / "meta.json"
    m = json.loads(meta.read_text()).get(f"rnp/{name}") if meta.exists() else None
    return str(m["opt"]) if m is not None and m.get("opt") is not None else f">= {2 * (n - 1)}"


def scale_grid_tasks(
    paper: Path, problems: Sequence[str] | None, folder: Path | None = None, sizes: Sequence[int] | None = None
) -> list[Task]:
    """The many-goal series' grids (:data:`SCALE_GRID`), each side as sinergy's Python ``robot`` domain on
    the text map and as ``rnp.pddl`` on the matching problem: the shared folder's files where it has the
    size (``maps/rnp-p100.map``, ``rnp/rnp-p100.pddl``: the generator's bytes), else generated into
    ``folder`` (default: a ``sinergy-harness`` folder of the temporary directory). The robot starts at
    the south-west corner, the destination is the north-east one; VAL checks both formulations'
    plans against ``rnp.pddl`` (the robot's steps written with their cells). ``problems``: names
    (``rnp-e200``); ``sizes``: other sides than the families' own."""
    import tempfile

    folder = folder or Path(tempfile.gettempdir()) / "sinergy-harness" / "scale-grid"
    domain = paper / "domains" / "rnp.pddl"
    out = []
    for family, (layout, own) in SCALE_GRID.items():
        for n in sizes or own:
            name = f"{family}{n}"
            if problems and name not in problems:
                continue
            blocks, start, goal = grid_blocks(n, layout), (0, 0), (n - 1, n - 1)
            optimal = grid_optimal(paper, name, layout, n)
            map_text = grid_map(name, n, blocks, start, goal, optimal)
            drawn = _drawn(paper / "maps" / f"{name}.map", folder / "maps" / f"{name}.map", map_text)
            pddl_text = rnp_problem(name, n, blocks, start, goal)
            pddl = _drawn(paper / "rnp" / f"{name}.pddl", folder / "rnp" / f"{name}.pddl", pddl_text)
            out.append(Task("scale-grid", family, name, "python", "robot", str(drawn), str(domain), str(pddl), start))
            out.append(Task("scale-grid", family, name, "pddl", str(domain), str(pddl), str(domain), str(pddl)))
    return out


PYTHON_TWINS = {"blocks-user": ("blocks_user.py", ("16",)), "trucks-user": ("trucks_user.py", ("20",))}
"""``python-twins``' domains: the Python file (its PDDL twin is ``<domain>.pddl`` beside it) and the
problems' sizes (``<domain>-<size>.pddl``), those of ``benchmarks/width.py``."""


def python_twin_tasks(data: Path, problems: Sequence[str] | None, sizes: Sequence[str] | None = None) -> list[Task]:
    """Each :data:`PYTHON_TWINS` problem as sinergy's Python domain file and as the domain's PDDL twin, the
    same problem file; VAL checks both against the twin (the Python domains' actions are its actions,
    names and arguments). ``problems``: names (``blocks-user-16``); ``sizes``: other sizes than the own."""
    out = []
    for name, (python, own) in PYTHON_TWINS.items():
        twin = data / f"{name}.pddl"
        for size in sizes or own:
            problem = data / f"{name}-{size}.pddl"
            if (problems and problem.stem not in problems) or not problem.exists():
                continue
            args = (str(twin), str(problem))
            out.append(Task("python-twins", name, problem.stem, "python", str(data / python), str(problem), *args))
            out.append(Task("python-twins", name, problem.stem, "pddl", *args, *args))
    return out


HTG_REQUIRED = {
    "logistics-large-simple": "goal-1/p-a1-c1-s1000-p10-t1-g1.pddl",
    "blocksworld-large-simple": "goal-5/p-500-5.pddl",
}
"""The instances of issue 28's done-when, always in the ``htg`` sample of their family."""


def htg_families(root: Path) -> dict[str, list[Path]]:
    """The collection's families — its top-level folders, each of ``gnad-et-al-aaai19-large-instances``'
    sub-folders a family of its own (they are different domains) — and their problems: every
    ``*.pddl`` but ``domain.pddl`` in a folder that has a ``domain.pddl``."""
    out: dict[str, list[Path]] = {}
    for domain in sorted(root.rglob("domain.pddl")):
        rel = domain.parent.relative_to(root).parts
        if not rel or rel[0].startswith("."):
            continue
        family = "/".join(rel[:2]) if rel[0].startswith("gnad") and len(rel) > 1 else rel[0]
        out.setdefault(family, []).extend(sorted(p for p in domain.parent.glob("*.pddl") if p.name != "domain.pddl"))
    return out


def htg_sample(problems: Sequence[Path], per: int) -> list[Path]:
    """``per`` problems of a family, evenly spaced between the 25th and 75th percentile of file size
    (the smallest are easy for every planner, the largest for none; the same files every run)."""
    ranked = sorted(problems, key=lambda p: (p.stat().st_size, str(p)))
    n = len(ranked)
    if n <= per:
        return ranked
    lo, hi = n // 4, max(n // 4, (3 * n) // 4 - 1)
    picks = sorted({lo + round(i * (hi - lo) / max(1, per - 1)) for i in range(per)} if per > 1 else {lo})
    return [ranked[i] for i in picks]


def htg_tasks(
    root: Path | None, domains: Sequence[str] | None, problems: Sequence[str] | None, first: int | None
) -> list[Task]:
    """The ``htg`` sample: ``first`` (1) problems of each family (:func:`htg_sample`), plus the
    :data:`HTG_REQUIRED` ones; ``domains`` keeps the families named (or whose name starts with one
    given), ``problems`` the problems whose stem is named (any family's, sampled or not). Empty
    when ``root`` is None or not a directory."""
    if root is None or not root.is_dir():
        return []
    out = []
    for family, found in htg_families(root).items():
        if domains and not any(family == d or family.startswith(d) for d in domains):
            continue
        if problems:
            chosen = [p for p in found if p.stem in problems]
        else:
            chosen = htg_sample(found, first or 1)
            required = HTG_REQUIRED.get(family)
            if required is not None and (root / family / required).exists():
                chosen = [root / family / required, *(p for p in chosen if p != root / family / required)]
        for problem in chosen:
            domain = problem.parent / "domain.pddl"
            name = "/".join(problem.relative_to(root / family).with_suffix("").parts)
            out.append(Task("htg", family, name, "pddl", str(domain), str(problem), str(domain), str(problem)))
    return out


def find_htg(given: Path | None = None) -> Path | None:
    """The htg-domains checkout: ``given``, else ``$SINERGY_HTG``; None when neither is a directory."""
    for candidate in (given, os.environ.get("SINERGY_HTG")):
        if candidate and Path(candidate).is_dir():
            return Path(candidate)
    return None


def suite_tasks(
    suite: str,
    shared: Path,
    domains: Sequence[str] | None,
    problems: Sequence[str] | None,
    first: int | None,
    htg: Path | None = None,
    sizes: Sequence[int] | None = None,
) -> list[Task]:
    if suite == "ipc":
        return ipc_tasks(shared / "ipc", domains, problems, first)
    if suite == "paper-rnp":
        return paper_rnp_tasks(shared / "paper", problems)[: 2 * first if first else None]
    if suite == "paper-bp":
        return paper_bp_tasks(shared / "paper", problems)[: 2 * first if first else None]
    if suite == "scale-bp":
        return scale_bp_tasks(shared / "paper", problems)
    if suite == "scale-grid":
        return scale_grid_tasks(shared / "paper", problems, sizes=sizes)
    if suite == "python-twins":
        return python_twin_tasks(Path(__file__).resolve().parents[2] / "tests" / "data", problems)
    if suite == "htg":
        return htg_tasks(htg, domains, problems, first)
    raise ValueError(f"unknown suite {suite!r} ({', '.join(SUITES)})")


SUITES = ("ipc", "paper-rnp", "paper-bp", "scale-bp", "scale-grid", "python-twins", "htg")
