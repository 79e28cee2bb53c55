"""Which PDDL parser reads every file of the shared benchmarks (groundwork for the PDDL issue).

For every ``.pddl`` file under ``shared/benchmarks/`` (domains and problems), side by side in
one run:

* ``pddl``: the ``pddl`` package's own ``parse_domain`` / ``parse_problem``, on the file as is;
* ``lark``: the ``pddl`` package's grammar run by Lark's LALR parser on the lowercased text
  (PDDL is case-insensitive), building the parse tree only — what ``sinergy.io.pddl`` builds on;
* ``tarski``: ``tarski.io.PDDLReader``, if tarski is installed (``pip install tarski``).

Prints per parser the files it rejects (with the first line of the error) and the median and
largest parse times.

    python benchmarks/pddl_parsers.py
"""

from __future__ import annotations

import re
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

from sinergy.io.instances import find_shared


def _is_domain(text: str) -> bool:
    return re.search(r"\(\s*define\s*\(\s*domain\b", text, re.IGNORECASE) is not None


def _pddl_package() -> Callable[[Path, Path | None], object]:
    import pddl

    def parse(path: Path, _domain: Path | None) -> object:
        return (pddl.parse_domain if _is_domain(path.read_text()) else pddl.parse_problem)(str(path))

    return parse


def _lark_grammar() -> Callable[[Path, Path | None], object]:
    from lark import Lark
    from pddl.parser import GRAMMAR_FILE

    grammar = GRAMMAR_FILE.read_text()
    parsers = {start: Lark(grammar, parser="lalr", start=start) for start in ("domain", "problem")}

    def parse(path: Path, _domain: Path | None) -> object:
        text = path.read_text().lower()
        return parsers["domain" if _is_domain(text) else "problem"].parse(text)

    return parse


def _tarski() -> Callable[[Path, Path | None], object] | None:
    try:
        from tarski.io import PDDLReader
    except ImportError:
        return None

    def parse(path: Path, domain: Path | None) -> object:
        reader = PDDLReader(raise_on_error=True)
        if domain is None:
            return reader.parse_domain(str(path))
        reader.parse_domain(str(domain))
        return reader.parse_instance(str(path))

    return parse


def _domain_of(problem: Path, domains: list[Path]) -> Path | None:
    """The domain file beside a problem: ``domain.pddl`` in its folder, or the paper's by family."""
    own = problem.parent / "domain.pddl"
    if own.is_file():
        return own
    family = problem.parent.name  # paper/bp-adl, paper/rnp, ...
    for d in domains:
        if d.stem == family:
            return d
    return None


def main() -> int:
    shared = find_shared()
    if shared is None:
        print("no shared/benchmarks folder (set SINERGY_SHARED)", file=sys.stderr)
        return 2
    files = sorted(shared.rglob("*.pddl"))
    domains = [f for f in files if _is_domain(f.read_text())]
    parsers: dict[str, Callable[[Path, Path | None], object] | None] = {
        "pddl": _pddl_package(),
        "lark": _lark_grammar(),
        "tarski": _tarski(),
    }
    print(f"{len(files)} files ({len(domains)} domains) under {shared}\n")
    for name, parse in parsers.items():
        if parse is None:
            print(f"## {name}: not installed\n")
            continue
        failures: list[tuple[Path, str]] = []
        times: list[tuple[float, Path]] = []
        for f in files:
            domain = None if f in domains else _domain_of(f, domains)
            start = time.perf_counter()
            try:
                parse(f, domain)
            except Exception as error:  # a parser's rejection, whatever its type
                first = (str(error).strip().splitlines() or [type(error).__name__])[0]
                failures.append((f, f"{type(error).__name__}: {first[:110]}"))
                continue
            times.append((time.perf_counter() - start, f))
        print(f"## {name}: {len(files) - len(failures)}/{len(files)} parsed")
        if times:
            slowest = max(times)
            print(
                f"median {statistics.median(t for t, _ in times) * 1000:.1f} ms per file;"
                f" slowest {slowest[0]:.2f} s ({slowest[1].relative_to(shared)})"
            )
        for f, why in failures:
            print(f"- {f.relative_to(shared)}: {why}")
        print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
