"""The composition root: from what a user named to a compiled task and its encoding.

Every caller — the command line (``solve``, ``program``, ``validate``), the experiments harness,
hierarchical solving, and the islands' rebuild in a Ray actor (:class:`Source`) — goes through
:func:`load`: the domain (a built-in name, a Python file, a PDDL file, or a :class:`Domain`), the
problem (a built-in instance, a file, or a :class:`Problem`), checked and compiled into a
:class:`~sinergy.compile.task.Task` (PDDL actions with the types their static preconditions imply),
and the encoding the domain names.

>>> loaded = load("briefcase", "fig3")
>>> loaded.task.problem.name, loaded.encoding.n_terminals
('fig3', 6)
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from pathlib import Path

from ..compile.task import Task, compile_task
from ..gp.encoding import Encoding, make_encoding
from ..io.domains import load_domain
from ..io.instances import load_instance
from ..model.language import Domain
from ..model.problem import Problem

__all__ = ["Loaded", "Source", "load"]


class Loaded:
    """A domain and problem as loaded: the domain as given (:attr:`domain`), the compiled task
    (:attr:`task`; its ``task.domain`` may be a copy with inferred types) and, built when first
    asked for, the encoding named at :func:`load` (:attr:`encoding`)."""

    def __init__(self, domain: Domain, task: Task, encoding: str | None, binding: str | None = None) -> None:
        self.domain = domain
        self.task = task
        self.encoding_name = encoding
        self.binding = binding

    @functools.cached_property
    def encoding(self) -> Encoding:
        return make_encoding(self.task, self.encoding_name, binding=self.binding)


def load(
    domain: str | Domain,
    problem: str | Problem,
    *,
    encoding: str | None = None,
    binding: str | None = None,
    infer_types: bool = True,
    check: bool = True,
) -> Loaded:
    """Load ``domain`` and ``problem`` (names, files, or objects) and compile them (see the
    module's docstring). ``encoding``: the domain's encoding to use (None: its default);
    ``binding``: ``paper`` or ``applicable`` (None: the encoding's, else the default,
    :data:`~sinergy.gp.binding.DEFAULT_BINDING`); ``infer_types`` and ``check``: as
    :func:`~sinergy.compile.task.compile_task`."""
    d = load_domain(domain) if isinstance(domain, str) else domain
    p = load_instance(problem, d) if isinstance(problem, str) else problem
    task = compile_task(d, p, check=check, infer_types=infer_types)
    return Loaded(d, task, encoding, binding)


@dataclass(frozen=True, slots=True)
class Source:
    """How to rebuild a run's encoding in another process or on another machine: the domain
    and problem as given on the command line (built-in names or files, whose text travels
    along, so a cluster's nodes need not share a file system) and the encoding's name."""

    domain: str
    problem: str
    encoding: str | None = None
    files: tuple[tuple[str, str], ...] = field(default=())  # (argument, file text) for file arguments
    binding: str | None = None

    @classmethod
    def of(cls, domain: str, problem: str, encoding: str | None = None, binding: str | None = None) -> Source:
        files = tuple(
            (arg, Path(arg).read_text(encoding="utf-8-sig", errors="replace"))
            for arg in (domain, problem)
            if Path(arg).is_file()
        )
        return cls(domain, problem, encoding, files, binding)

    def load(self) -> Encoding:
        import tempfile  # here: tempfile (with shutil) is 3-4 ms of a start that never rebuilds a source

        args = {self.domain: self.domain, self.problem: self.problem}
        with tempfile.TemporaryDirectory(prefix="sinergy-source-") as folder:
            for i, (arg, text) in enumerate(self.files):
                if Path(arg).is_file() and Path(arg).read_text(encoding="utf-8-sig", errors="replace") == text:
                    continue  # the same file is here
                path = Path(folder) / str(i) / Path(arg).name
                path.parent.mkdir()
                path.write_text(text)
                args[arg] = str(path)
            loaded = load(args[self.domain], args[self.problem], encoding=self.encoding, binding=self.binding)
            return loaded.encoding
