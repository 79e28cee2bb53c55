"""Built-in problem instances, by name.

``fig3`` (the paper's Fig. 3) and ``demo`` ship with the package, and so do the hierarchical
BRNP instances ``BRNP-small``, ``BRNP-medium`` and ``BRNP-large`` (:mod:`sinergy.domains.brnp`,
written by ``benchmarks/make_brnp.py``) and the dynamic robot maps with mobile blocks ``DRNP-3``,
``DRNP-8`` and ``DRNP-corridor`` (generated from the shared RNP maps by
``benchmarks/make_dynamic_maps.py``). So do the paper's benchmark instances (``RNP-1`` …
``RNP-8``, ``2RNP-1`` … ``2RNP-5`` as text maps, ``BP-1`` … ``BP-7`` in PDDL, Tables 4–6) and the
folder's ``meta.json`` and ``RESULTS.md`` (the optima and the peers of ``sinergy
experiments``): copies, byte for byte, of ``shared/benchmarks/paper/`` (the tests check it),
in this package's ``paper/`` folder, read through :mod:`importlib.resources`, so the built-in
names work from any directory after a plain ``pip install``.

The rest of the shared benchmark folder (the PDDL twins of the maps, the scaling series) stays
there: :func:`find_shared` finds it through ``$SINERGY_SHARED``, or by looking for a ``shared``
folder next to the working directory, the package, or one of their parents.

>>> instance_path("RNP-8").name, instance_path("bp-7").name
('rnp-8.map', 'bp-7.pddl')
"""

from __future__ import annotations

import atexit
import contextlib
import dataclasses
import os
from dataclasses import dataclass
from pathlib import Path

from ...errors import InputError
from ...model.language import Domain
from ...model.problem import Problem
from ..files import check_input
from ..pddl import is_pddl_file, read_problem

__all__ = ["BUILTIN", "find_shared", "instance_path", "load_instance", "load_problem", "packaged_file"]

_HERE = Path(__file__).parent
_FILES = contextlib.ExitStack()  # files extracted from a zipped install, removed at exit
atexit.register(_FILES.close)


def packaged_file(relative: str) -> Path:
    """A data file of this package (``relative`` to it, ``/``-separated), as a path on disk:
    the file itself in an ordinary install, a temporary copy kept until exit in a zipped one.
    (importlib.resources, with the tempfile and shutil it imports, 4-8 ms, is imported here:
    a run on a problem file never needs it.)"""
    from importlib import resources

    resource = resources.files(__name__).joinpath(*relative.split("/"))
    if not resource.is_file():
        raise InputError(f"the package's file {relative} is missing: reinstall sinergy")
    if isinstance(resource, Path):
        return resource
    return _FILES.enter_context(resources.as_file(resource))


@dataclass(frozen=True, slots=True)
class Instance:
    name: str
    domain: str
    packaged: str  # path in this package (the paper's: a copy of shared/benchmarks/'s)
    description: str = ""


_BP_SIZES = {
    1: "4 objects, 5 locations, 1 briefcase",
    2: "5 objects, 5 locations, 1 briefcase",
    3: "5 objects, 5 locations, 5 briefcases",
    4: "10 objects, 10 locations, 1 briefcase",
    5: "10 objects, 10 locations, 2 briefcases",
    6: "10 objects, 10 locations, 5 briefcases",
    7: "10 objects, 10 locations, 10 briefcases",
}

BUILTIN: dict[str, Instance] = {
    "fig3": Instance("fig3", "briefcase", packaged="fig3.pddl", description="the paper's Fig. 3"),
    "demo": Instance("demo", "briefcase", packaged="demo.pddl", description="6 objects, 6 locations, 2 briefcases"),
    **{
        f"BP-{i}": Instance(f"BP-{i}", "briefcase", packaged=f"paper/bp-adl/bp-{i}.pddl", description=d)
        for i, d in _BP_SIZES.items()
    },
    **{f"RNP-{i}": Instance(f"RNP-{i}", "robot", packaged=f"paper/maps/rnp-{i}.map") for i in range(1, 9)},
    **{f"2RNP-{i}": Instance(f"2RNP-{i}", "two-robots", packaged=f"paper/maps/2rnp-{i}.map") for i in range(1, 6)},
    **{
        f"BRNP-{size}": Instance(f"BRNP-{size}", "brnp", packaged=f"brnp-{size}.brnp", description=d)
        for size, d in (
            ("small", "8x8, 6 blocks, 3 objects"),
            ("medium", "20x20, 60 blocks, 5 objects"),
            ("large", "100x100, RNP-8's 18 blocks, 10 objects"),
        )
    },
    # the README's example domain (sinergy.domains.blocks), copies of tests/data/blocks-user-*.pddl
    "BLOCKS-6": Instance("BLOCKS-6", "blocks", packaged="blocks-6.pddl", description="6 blocks, 3 goals"),
    "BLOCKS-16": Instance("BLOCKS-16", "blocks", packaged="blocks-16.pddl", description="16 blocks"),
    # dynamic environments (mobile blocks), made by benchmarks/make_dynamic_maps.py
    "DRNP-3": Instance("DRNP-3", "robot", packaged="drnp-3.map", description="RNP-3 with 3 mobile blocks"),
    "DRNP-8": Instance("DRNP-8", "robot", packaged="drnp-8.map", description="RNP-8 with 5 mobile blocks"),
    "DRNP-corridor": Instance(
        "DRNP-corridor", "robot", packaged="drnp-corridor.map", description="a corridor crossed by 2 mobile blocks"
    ),
}


def _lookup(name: str) -> Instance | None:
    folded = {k.lower(): v for k, v in BUILTIN.items()}
    return folded.get(name.lower())


def find_shared() -> Path | None:
    """The shared ``benchmarks`` folder, or ``None`` if it cannot be found."""
    env = os.environ.get("SINERGY_SHARED")
    if env:
        p = Path(env)
        return p / "benchmarks" if (p / "benchmarks").is_dir() else p
    for start in (Path.cwd(), _HERE):
        for folder in (start, *start.parents):
            candidate = folder / "shared" / "benchmarks"
            if (candidate / "paper").is_dir():
                return candidate
    return None


def instance_path(name: str) -> Path | None:
    """The file of a built-in instance, or ``None`` if ``name`` is not one."""
    inst = _lookup(name)
    if inst is None:
        return None
    return packaged_file(inst.packaged)


def load_problem(path: Path, domain: Domain) -> Problem:
    """Read a problem file for ``domain``: in a format of its own (``domain.readers``, by
    suffix in any case: the grid domains' text maps, BRNP's files), else PDDL. A file with no
    known suffix is in the domain's format when the domain has one and the file does not read
    as PDDL (``(define`` first)."""
    reader = domain.readers.get(path.suffix.lower())
    if reader is None and path.suffix.lower() not in (".pddl", *domain.readers) and len(domain.readers) == 1:
        # a file without a known suffix: the domain's own format unless it reads as PDDL
        (only,) = domain.readers.values()
        reader = None if is_pddl_file(path) else only
    if reader is not None:
        return reader(path, domain)
    return read_problem(path, domain)


def load_instance(name_or_path: str, domain: Domain) -> Problem:
    """A built-in instance by name, or a PDDL problem file. A built-in instance read by its own
    domain is that domain's (the paper's BP files name their domain ``briefcase-adl``, which
    the built-in ``briefcase`` is: no warning that the problem is for another domain)."""
    path = instance_path(name_or_path)
    if path is None:
        path = Path(name_or_path)
        if not path.exists():
            if path.suffix or len(path.parts) > 1:  # a file name, not an instance name
                raise InputError(f"no such file: {name_or_path}")
            names = ", ".join(BUILTIN)
            raise InputError(f"unknown problem {name_or_path!r}: give a PDDL file or a built-in instance ({names})")
        check_input(path, "problem file")  # a device or a FIFO: refused before anything reads it
        return load_problem(path, domain)
    problem = load_problem(path, domain)
    inst = _lookup(name_or_path)
    if inst is not None and inst.domain == domain.name and problem.domain_name not in ("", domain.name):
        problem = dataclasses.replace(problem, domain_name=domain.name)
    return problem
