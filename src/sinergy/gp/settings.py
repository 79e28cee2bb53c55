"""The settings of a run, and the one way they are layered: defaults < recommendations < options.

:class:`Settings` holds every parameter of a GP run (population, budgets, variation rates,
islands, fitness). :func:`layered` builds one from layers of overrides — a domain's
recommendation, a hierarchy level's, the options a user gave — each winning over the ones
before it; every caller (the command line's commands, the library's :func:`sinergy.solve`,
experiments, hierarchical solving) builds its settings with it, and ``time_decides`` is the
one statement of the rule that a time limit without a generation cap lets the run use its time.

>>> layered({"population": 25, "tournament_size": 7}, {"population": 50}, seed=3).population
50
>>> layered({"population": 1})
Traceback (most recent call last):
...
sinergy.errors.InputError: bad settings: population must be at least 2
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ..errors import InputError
from ..heuristics.registry import names as fitness_names
from ..search.registry import check as check_search
from .selection import SELECTION

__all__ = ["DEFAULTS", "PAPER_SETUP", "Settings", "layered"]


MAX_PROGRAMS = 1_000_000
"""Programs a run may hold, all islands together (about 2 KB each, ~2.5 GB in all): more is
refused up front, not found out by running out of memory."""
MAX_ISLANDS = 1_000
MAX_TOURNAMENT = 10_000
"""A larger tournament only picks the best more surely, and costs that many draws per parent
(between two checks of the time limit, 32 children are bred)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Settings:
    """Parameters of a run: the paper's 200 individuals × 1000 generations, and GP settings
    measured on the paper's briefcase instances (where Koza's depth limit 17, ramped depths
    2–6, tournaments of 7 and no mutation left BP-4 unsolved; ``docs/measurements.md``): deep
    random initial programs (depths
    4–10), a size cap of 1000 nodes and no practical depth cap (a plan is a deep chain of
    operators), tournaments of 3 (7 converged within ~30 generations), subtree mutation 0.1.
    Local search inside GP (``local_search``, :mod:`sinergy.gp.local`) and ``fitness="auto"``
    (h_FF for PDDL domains) are on by default: they solved every instance of the shared IPC
    selection's first three per domain and BP-4 … BP-7, where GP alone solved half
    (``benchmarks/results/ablation/``, ``benchmarks/results/pddl_coverage/``).
    Goal-by-goal growth (``growth``, :mod:`sinergy.gp.growth`) commits the plan a goal at a time
    where a climb cannot reach every goal at once (``benchmarks/results/ablation/growth/``).
    The paper's own set-up: ``selection="proportionate", mutation_rate=0, local_search=0,
    growth=0, fitness="goals"`` (``--paper``).
    """

    population: int = 200
    generations: int | None = 1000  # None: no cap (the time limit or the evaluation budget ends the run)
    max_size: int = 1000
    max_depth: int = 1000
    init_min_depth: int = 4
    init_max_depth: int = 10
    selection: str = "tournament"
    tournament_size: int = 3
    crossover_rate: float = 0.9
    mutation_rate: float = 0.1
    internal_bias: float = 0.9
    elitism: int = 1
    seed: int = 0
    time_limit: float | None = None
    stop_at_first: bool = False
    # more budgets: stop once the run has made ``evaluations`` program evaluations (checked
    # between generations; with islands, each island stops at its share, ``evaluations //
    # islands``), and ``after_first`` generations after the first solution (the anytime
    # shortening, bounded; 0 is ``stop_at_first``)
    evaluations: int | None = None
    after_first: int | None = None
    cache_size: int = 100_000  # programs remembered as evaluated, at most ...
    cache_megabytes: int = 32  # ... and at most this much of their packed codes (cache_size 0: no cache)
    incremental: bool = True  # a child resumes from its parent's state before the replaced subtree
    # islands (sinergy.parallel.islands): sub-populations of ``population`` each, in a ring; every
    # ``migration_interval`` generations each sends copies of its ``migrants`` best programs to
    # the next, where they replace the worst. The run depends on these, not on how many
    # processes (workers) run the islands.
    islands: int = 1
    migration_interval: int = 10
    migrants: int = 2
    # fitness of PDDL problems: "goals" (unsatisfied goal atoms), "hadd", "hff" or "hmax" (relaxed-plan
    # estimates; the names: sinergy.heuristics.registry), "auto" (hff where a relaxation can be built);
    # Python domains use their predicates' fitness functions ("goals"; "auto" is that too)
    fitness: str = "auto"
    # local search (sinergy.gp.local): each generation, enforced hill-climbing from the final
    # state of the best program not tried yet, at most this many states evaluated; the actions
    # found are written back into the program (0: off, the paper's GP)
    local_search: int = 500
    # the search local search runs (sinergy.search.registry.SEARCHES), or one per island (a
    # portfolio: "portfolio", or a comma list, island i running the (i mod n)-th): "auto" is
    # bfws-r,bfws on a Python domain of plain operators (no hooks) and no fitness functions,
    # the portfolio ehc-lama,alt-bfws on PDDL, else "ehc" (one island: the first)
    search: str = "auto"
    # goal-by-goal growth (sinergy.gp.growth): the best program's plan up to its best point is
    # committed (programs start after it) once it reaches this many more goals (0: off); the
    # last committed segment is re-opened after ``backtrack`` generations without improvement
    growth: int = 1
    backtrack: int = 50

    def __post_init__(self) -> None:
        checks = [
            (self.population >= 2, "population must be at least 2"),
            (self.population <= MAX_PROGRAMS, f"population must be at most {MAX_PROGRAMS:,}"),
            (self.generations is None or self.generations >= 1, "generations must be at least 1"),
            (
                self.generations is not None or self.time_limit is not None or self.evaluations is not None,
                "a run without a generation cap needs a time limit or an evaluation budget",
            ),
            (self.max_size >= 1, "max size must be at least 1"),
            (1 <= self.init_min_depth <= self.init_max_depth, "need 1 <= init min depth <= init max depth"),
            (
                self.init_max_depth <= self.max_depth,
                f"max depth {self.max_depth} is below the depth of the initial programs ({self.init_max_depth})",
            ),
            (self.selection in SELECTION, f"selection must be one of {', '.join(SELECTION)}"),
            (self.tournament_size >= 1, "tournament size must be at least 1"),
            (self.tournament_size <= MAX_TOURNAMENT, f"tournament size must be at most {MAX_TOURNAMENT:,}"),
            (0 <= self.crossover_rate <= 1 and 0 <= self.mutation_rate <= 1, "rates must be in [0, 1]"),
            (0 <= self.elitism < self.population, "elitism must be in [0, population)"),
            (self.time_limit is None or self.time_limit > 0, "time limit must be positive"),
            (self.evaluations is None or self.evaluations >= 1, "evaluations must be at least 1"),
            (self.after_first is None or self.after_first >= 0, "after-first generations must not be negative"),
            (self.cache_size >= 0 and self.cache_megabytes >= 0, "cache sizes must not be negative"),
            (self.islands >= 1, "islands must be at least 1"),
            (self.islands <= MAX_ISLANDS, f"islands must be at most {MAX_ISLANDS:,}"),
            (
                self.islands * self.population <= MAX_PROGRAMS,
                f"population x islands must be at most {MAX_PROGRAMS:,} programs in all"
                f" (here {self.population:,} x {self.islands:,})",
            ),
            (self.migration_interval >= 1, "migration interval must be at least 1"),
            (self.migrants >= 0, "migrants must not be negative"),
            (self.islands == 1 or self.migrants < self.population, "migrants must be fewer than the population"),
            (self.fitness in fitness_names(), f"fitness must be one of {', '.join(fitness_names())}"),
            (self.local_search >= 0, "local search budget must not be negative"),
            (check_search(self.search) is None, check_search(self.search) or ""),
            (self.growth >= 0, "growth goals must not be negative"),
            (self.backtrack >= 1, "backtrack generations must be at least 1"),
        ]
        for ok, message in checks:
            if not ok:
                raise ValueError(message)


_FIELDS = frozenset(f.name for f in dataclasses.fields(Settings))

PAPER_SETUP: dict[str, Any] = {
    "selection": "proportionate",
    "mutation_rate": 0.0,
    "population": 200,
    "generations": 1000,
    "local_search": 0,
    "growth": 0,
    "fitness": "goals",
}
"""The paper's GP set-up: ``solve --paper`` layers it over the domain's recommendations (with the
domain's ``paper`` encoding and paper binding), and ``sinergy experiments`` runs it by default."""


DEFAULTS = Settings()
"""The default settings (what the command line's help quotes)."""


def layered(*layers: Mapping[str, Any] | None, where: str = "", time_decides: bool = False, **fixed: Any) -> Settings:
    """:class:`Settings` from ``layers`` of overrides, each winning over the ones before it (the
    defaults first), then ``fixed``. A value ``None`` in a layer means "not given" and overrides
    nothing. An unknown name or a bad value is an :class:`InputError` (``where`` before it).

    ``time_decides`` (``sinergy solve`` and :func:`sinergy.solve`): a time limit that no layer
    gives a generation cap with lifts the default cap (``generations=None``), so the run uses
    its time; a cap given anywhere (the domain's, ``--paper``'s, the user's) stays.

    >>> layered({"time_limit": 5}, time_decides=True).generations is None
    True
    >>> layered({"generations": 300}, {"time_limit": 5}, time_decides=True).generations
    300
    """
    values: dict[str, Any] = {}
    for layer in (*layers, fixed):
        values.update((k, v) for k, v in (layer or {}).items() if v is not None)
    prefix = f"{where}: " if where else ""
    unknown = sorted(set(values) - _FIELDS)
    if unknown:
        raise InputError(f"{prefix}unknown setting(s) {', '.join(unknown)} (settings: {', '.join(sorted(_FIELDS))})")
    if time_decides and "time_limit" in values and "generations" not in values:
        values["generations"] = None
    # a max depth below the initial programs' depth (not given) bounds it too: --max-depth 5
    if "max_depth" in values and "init_max_depth" not in values:
        values["init_max_depth"] = max(1, min(DEFAULTS.init_max_depth, values["max_depth"]))
        if "init_min_depth" not in values:
            values["init_min_depth"] = min(DEFAULTS.init_min_depth, values["init_max_depth"])
    try:
        return Settings(**values)
    except (TypeError, ValueError) as error:
        raise InputError(f"{prefix}bad settings: {error}") from None
