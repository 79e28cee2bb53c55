"""One island: a sub-population with its own seed, advanced epoch by epoch (:mod:`sinergy.parallel`)."""

from __future__ import annotations

import pickle
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

from ..deadline import Deadline
from ..gp.encoding import Encoding
from ..gp.programs import Program
from ..gp.run import Driver, GenerationStats, Run, Snapshot, Stop
from ..gp.selection import Key
from ..gp.settings import Settings
from ..gp.simulator import Evaluation
from ..search.registry import per_island

__all__ = ["Island", "Report", "island_seed"]


def island_seed(seed: int, index: int) -> int:
    """Island ``index``'s seed: the run's own for island 0, distinct derived ones after it."""
    return seed if index == 0 else (seed * 0x9E3779B1 + index * 0x85EBCA77) % (1 << 63)


@dataclass(slots=True)
class Report:
    """What an island tells after an epoch."""

    index: int
    stopped: Stop | None
    generation: int
    evaluations: int
    best: tuple[Key, Program, Evaluation] | None
    emigrants: list[Program]
    history: list[GenerationStats]  # the generations since the last report
    first_solution: tuple[int, int, float] | None  # generation, length, seconds since the island started
    local_search: dict[str, int] | None = None  # the island's local search counts so far (Run)
    growth: dict[str, int] | None = None  # the island's growth counts so far (Run)
    state: tuple[int, bytes] | None = None  # with checkpoints: (epoch, the island pickled as it ended it)


class Island:
    """One sub-population: a :class:`Run` with its own seed, advanced epoch by epoch by its
    :class:`~sinergy.gp.run.Driver` (marking, with checkpoints, at the end of each generation).

    ``stop``: asked between generations; when it returns true the island stops where it is
    (what runs the island sets it: a shared event, a flag set by another thread).
    ``deadline``: the command's (:class:`~sinergy.deadline.Deadline`), which the island's run
    reads: an island started late (more islands than workers) gets what is left of it.
    ``checkpoint_every``: with checkpoints, every how many epochs the island sends its state
    (:attr:`Report.state`), which it also sends, as it was at the end of its last epoch, when it
    stops (0: never)."""

    def __init__(
        self,
        encoding: Encoding,
        settings: Settings,
        index: int,
        deadline: Deadline | None = None,
        checkpoint_every: int = 0,
    ) -> None:
        self.index = index
        self.settings = settings
        # a portfolio (Settings.search) gives each island its own search, by its index alone, and
        # the seed of its rank among the islands of that search: the first island of each search
        # starts as that search's run alone would (the run's own seed), so that the portfolio
        # holds each search's own run, not a run of another seed (depot p05: alt-BFWS solves it
        # with seeds 0 and 1, not 2)
        searches = per_island(settings.search, encoding.task, settings.fitness, index + 1)
        seed = island_seed(settings.seed, searches.count(searches[index]) - 1)
        self.run = Run(encoding, replace(settings, seed=seed, search=searches[index]), deadline=deadline)
        self.driver = Driver(self.run, marking=checkpoint_every > 0)
        self.deadline = deadline
        self.stop: Callable[[], bool] = lambda: False
        self._reported = 0
        self.every = checkpoint_every
        self._ended: tuple[int, Snapshot] | None = None  # (epoch, the run's mark) of its last epoch
        self._sent = -1  # the epoch of the last state sent

    def start(self) -> Report:
        return self._report(self.driver.advance(1))  # generation 1, and the stop rules after it

    def restore(self, state: dict[str, Any]) -> None:
        """Go on from ``state`` (an island's :attr:`Report.state`, unpickled): the island at the
        end of that epoch, ready for the next one."""
        self.driver.restore(state["run"])
        self._reported = state["reported"]
        self._sent = state["epoch"]
        if self.driver.mark is not None:
            self._ended = (state["epoch"], self.driver.mark)

    def _state(self) -> tuple[int, bytes]:
        assert self._ended is not None
        epoch, mark = self._ended
        self._sent = epoch
        state = {"run": mark.layout(), "reported": mark.reported, "epoch": epoch}
        return epoch, pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL)

    def epoch(self, until: int, immigrants: Sequence[Program]) -> Report:
        """Take in ``immigrants``, then breed up to generation ``until``."""
        if self.stop():
            return self.interrupted()
        self.run.immigrate(immigrants)
        return self._report(self.driver.advance(until, self.stop))

    def interrupted(self) -> Report:
        """What the island has, as it stops."""
        return self._report(Stop.INTERRUPTED)

    def overtime(self, stopped: Stop = Stop.TIME_LIMIT) -> Report:
        """What the island has when an evaluation ran too far past the time limit and was cut
        short (its last whole generation, and the best program evaluated); ``stopped``
        ``memory-limit``: when the process ran out of memory."""
        run = self.run
        state = run.state
        if len(state.evals) != len(state.population):  # cut short in its first generation: none is whole
            state.population, state.evals, run.checkpoints = [], [], []
        return self._report(stopped)

    def _report(self, stopped: Stop | None) -> Report:
        run, state, mark = self.run, self.run.state, self.driver.mark
        blob = None
        if self.every:
            if stopped is None:  # an epoch ended, on a mark (the time limit would have stopped it)
                epoch = (state.generation - 1) // self.settings.migration_interval
                assert mark is not None and mark.generation == state.generation
                self._ended = (epoch, mark)
                if epoch % self.every == 0:
                    blob = self._state()
            elif self._ended is not None and self._ended[0] != self._sent:
                blob = self._state()
        history = state.history[self._reported :]
        self._reported = len(state.history)
        first = None
        if state.first_solution_generation is not None:
            assert state.first_solution_length is not None and state.first_solution_seconds is not None
            first = (state.first_solution_generation, state.first_solution_length, state.first_solution_seconds)
        return Report(
            self.index,
            stopped,
            state.generation,
            state.evaluations,
            state.best,
            run.emigrants(self.settings.migrants),
            history,
            first,
            run.local_stats(),
            run.growth_stats(),
            blob,
        )
