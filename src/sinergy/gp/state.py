"""A run's state as one object: everything its future depends on, and snapshots of it.

:class:`RunState` is what a :class:`~sinergy.gp.run.Run` reads and writes as it evolves: the
population and its evaluations, the random generator, the cache of evaluations, the best
program, the first solution, the counts, the statistics, and what local search and growth
remember between generations. The run's other attributes (its encoding, settings, simulator,
the simulator's checkpoints of prefixes) are rebuilt from the settings or only save time.

A :class:`Snapshot` is the state at the end of a whole generation, taken cheaply enough to take
at every one: the population's lists are copied; the cache, the climbed states and the
statistics only grow (or are replaced by new ones), so the snapshot keeps them with their
lengths. :meth:`Snapshot.layout` is the dict a checkpoint pickles
(:mod:`sinergy.solving.checkpoint`), one entry per field of :class:`RunState` and the memories
of local search and growth; :meth:`Snapshot.read` reads it back, and also the layout of the
checkpoints written before this module (the same entries, five of them named with a leading
underscore).
"""

from __future__ import annotations

import dataclasses
import random
from dataclasses import dataclass, field
from itertools import islice
from typing import TYPE_CHECKING, Any

from .growth import Step
from .programs import Program
from .selection import Key
from .simulator import Evaluation

if TYPE_CHECKING:
    from .run import GenerationStats

__all__ = ["RunState", "Snapshot"]

NO_LOCAL_SEARCH: dict[str, Any] = {"widened": 1, "led": (0, 0), "width": None}
"""What the layout says of a run without local search (:meth:`LocalSearch.memory`'s entries)."""


@dataclass(slots=True, eq=False)
class RunState:
    """Everything a run's future depends on (see the module's docstring). Programs are never
    changed in place; ``cache`` and ``climbed`` only grow, or are replaced by new dicts."""

    rng: random.Random
    generation: int = 0
    evaluations: int = 0
    population: list[Program] = field(default_factory=list)
    evals: list[Evaluation] = field(default_factory=list)
    history: list[GenerationStats] = field(default_factory=list)
    best: tuple[Key, Program, Evaluation] | None = None
    first_solution_generation: int | None = None
    first_solution_length: int | None = None
    first_solution_seconds: float | None = None
    # programs already evaluated, keyed by their codes packed in 2 (4, 8) bytes each
    # (:func:`sinergy.gp.run.program_packer`), and the bytes of their keys
    cache: dict[bytes, Evaluation] = field(default_factory=dict)
    cache_bytes: int = 0
    # local search: digests of the final states already climbed from (in order), the last best
    # program redundant actions were removed from, and the counts
    climbed: dict[bytes, None] = field(default_factory=dict)
    shortened: Program | None = None
    local_climbs: int = 0  # hill-climbs made
    local_improvements: int = 0  # ... that found a better state (a program written back)
    local_evaluations: int = 0  # states they evaluated (also counted in ``evaluations``)
    # growth: the best program's own part and the committed steps it ran after, the
    # generations since the population's best improved or the start moved, and that best
    best_suffix: tuple[Program, list[Step]] = ([], [])
    stalled: int = 0
    population_best: Key | None = None

    def snapshot(self, local: dict[str, Any] | None, growth: dict[str, Any] | None, elapsed: float) -> Snapshot:
        """This state now (shallow: see :class:`Snapshot`), with the memories of the run's local
        search and growth (None: it has none) and its time so far."""
        copied = dataclasses.replace(
            self, rng=_copy_of(self.rng), population=list(self.population), evals=list(self.evals)
        )
        sizes = (len(self.history), len(self.cache), len(self.climbed))
        return Snapshot(copied, sizes, local, growth, elapsed)


def _copy_of(rng: random.Random) -> random.Random:
    copy = random.Random()
    copy.setstate(rng.getstate())
    return copy


_GROWING = ("history", "cache", "climbed")
"""The fields a snapshot shares with the live state, with their lengths when it was taken."""


@dataclass(frozen=True, slots=True, eq=False)
class Snapshot:
    """A run's state at the end of a whole generation (:meth:`RunState.snapshot`): ``state``
    shares :data:`_GROWING` with the live run, whose lengths then were ``sizes``."""

    state: RunState
    sizes: tuple[int, int, int]
    local: dict[str, Any] | None  # the local search's memory (LocalSearch.memory), None without one
    growth: dict[str, Any] | None  # growth's (Growth.state), None without it
    elapsed: float  # the run's seconds at the snapshot

    @property
    def generation(self) -> int:
        return self.state.generation

    @property
    def reported(self) -> int:
        """How many generations' statistics the run had recorded (its history's length)."""
        return self.sizes[0]

    def layout(self) -> dict[str, Any]:
        """The dict a checkpoint pickles: each field of :class:`RunState` (the generator as its
        state), the local search's memory, growth's, and the run's time (``elapsed``)."""
        state = self.state
        out = {f.name: getattr(state, f.name) for f in dataclasses.fields(RunState)}
        out["rng"] = state.rng.getstate()
        history, cache, climbed = self.sizes
        out["history"] = state.history[:history]
        out["cache"] = dict(islice(state.cache.items(), cache))
        out["climbed"] = dict(islice(state.climbed.items(), climbed))
        return {**out, **(self.local or NO_LOCAL_SEARCH), "growth": self.growth, "elapsed": self.elapsed}

    @classmethod
    def read(cls, layout: dict[str, Any]) -> Snapshot:
        """The snapshot a :meth:`layout` describes (a new state, sharing nothing with it); also the
        layout of older checkpoints (``_cache_bytes`` for ``cache_bytes``, …; ``led`` and
        ``width`` missing). A layout of another shape raises (``KeyError``, ``TypeError``)."""
        given = {name.lstrip("_"): value for name, value in layout.items()}
        values = {f.name: given[f.name] for f in dataclasses.fields(RunState)}
        rng = random.Random()
        rng.setstate(values["rng"])
        state = RunState(
            **{
                **values,
                "rng": rng,
                "population": list(values["population"]),
                "evals": list(values["evals"]),
                "history": list(values["history"]),
                "cache": dict(values["cache"]),
                "climbed": dict(values["climbed"]),
            }
        )
        local = {name: given.get(name, default) for name, default in NO_LOCAL_SEARCH.items()}
        sizes = (len(state.history), len(state.cache), len(state.climbed))
        return cls(state, sizes, local, given["growth"], given["elapsed"])
