"""Goal-by-goal growth: a plan grown in committed prefixes, with backtracking.

GP evolves whole plans from the initial state, and a problem with many goals needs a plan
longer than a program of the size cap can hold (100 briefcase deliveries are some 300 steps),
which every evaluation re-simulates from the start. Growth (``Settings.growth``) lets the
population work on the rest of the plan only:

* **commit**: when the best program's plan, cut at its best point (the state along it with the
  lowest fitness), reaches at least ``growth`` more goals than where programs start and a lower
  fitness, its steps up to there are committed as a *segment*: the state they reach becomes the
  start of every program (:attr:`Simulator.base <sinergy.gp.simulator.Simulator.base>`; the
  population is evaluated again from there, and plans count the committed steps in their length);
* **backtrack**: when the population's best has not improved for ``backtrack`` generations
  since the last commit (a later goal cannot be reached from the committed state, or not within
  reach of the search), the last segment is re-opened: programs start where it started again,
  and its end state is never committed again;
* the program reported (:meth:`Growth.full`) is the committed steps followed by the best
  program, ``(prog2 (prog2 s1 (prog2 s2 …)) PROGRAM)``, each step ``(op t_i …)`` written with
  the terminals ``convert_to`` maps onto exactly its objects — an ordinary program of the
  encoding, re-simulated from the initial state like any other.

Growth stops once a program reaches every goal (the run goes on shortening the plan; redundant
steps of the committed prefix are removed by elimination, :meth:`Growth.rebase`). Encodings
whose operators take an object from the turn (the paper's 2RNP) do not grow.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Sequence
from typing import Any

from .encoding import Encoding
from .fitness import goal_counter
from .simulator import Simulator

__all__ = ["Growth", "Step", "state_digest"]


def state_digest(facts: bytes | bytearray) -> bytes:
    """A state's 8-byte digest, the same in every process (``hash()`` of bytes is salted per
    process, and a resumed run must recognise the states its earlier part remembered)."""
    return hashlib.blake2b(facts, digest_size=8).digest()


Step = tuple[int, tuple[int, ...]]
"""An action: (operator code, objects)."""


class Growth:
    """The committed segments of a run and the start they give its programs."""

    def __init__(
        self,
        encoding: Encoding,
        simulator: Simulator,
        write: Callable[[Sequence[Step]], list[int]],
        group: int,
        backtrack: int,
    ) -> None:
        """``write``: the program running steps in order (``LocalSearch.sequence``); ``group``:
        goals a segment must add; ``backtrack``: generations without improvement that re-open
        the last segment."""
        self.encoding = encoding
        self.simulator = simulator
        self.write = write
        self.group = group
        self.backtrack_after = backtrack
        self.enabled = encoding.turns is None
        self.segments: list[list[Step]] = []
        self._bases: list[tuple[bytes, float, int]] = []  # the start after each segment
        self._failed: set[bytes] = set()  # digests of the end states of re-opened segments
        self._written: list[int] = []  # the committed steps as a program
        self.commits = 0
        self.backtracks = 0
        goal = encoding.task.goal
        self._missing = goal_counter([f for _, _, fids in goal.groups for f in fids])
        self._negative = [fid for _, fid in goal.negative]

    @property
    def steps(self) -> list[Step]:
        """Every committed step, in order."""
        return [step for segment in self.segments for step in segment]

    def open_goals(self, facts: bytes | bytearray) -> int:
        """The goal atoms ``facts`` does not satisfy (a disjunctive goal is not counted)."""
        return self._missing(facts) + sum(facts[f] for f in self._negative)

    def commit(self, plan: Sequence[Step]) -> bool:
        """Commit ``plan`` (applied steps from the current start) up to its best point, if that
        reaches ``group`` more goals at a lower fitness than the start, and is no state a
        re-opened segment ended in. Sets the simulator's start; returns whether it committed."""
        sim = self.simulator
        # a best point past the start has a lower fitness than the start (best_point keeps the first lowest)
        kept, facts, cost, _ = sim.best_point(plan)
        if kept == 0 or state_digest(facts) in self._failed:
            return False
        length = sim.reset()
        if self.open_goals(sim.world.facts) - self.open_goals(facts) < self.group:
            return False
        self.segments.append(list(plan[:kept]))
        self._bases.append((facts, cost, length + kept))
        sim.base = self._bases[-1]
        self._changed()
        self.commits += 1
        return True

    def _changed(self) -> None:
        steps = self.steps
        self._written = self.write(steps) if steps else []

    @property
    def size(self) -> int:
        """The codes the committed steps add to a program (:meth:`full`)."""
        return len(self._written) + 1 if self._written else 0

    def backtrack(self) -> bool:
        """Re-open the last segment (its end state is not committed again); False when there is none."""
        if not self.segments:
            return False
        facts, _, _ = self._bases.pop()
        self._failed.add(state_digest(facts))
        self.segments.pop()
        self.simulator.base = self._bases[-1] if self._bases else None
        self._changed()
        self.backtracks += 1
        return True

    def rebase(self, prefix: Sequence[Step]) -> None:
        """Replace the committed segments by one of ``prefix`` (steps applying in order from the
        initial state: the committed plan without its redundant steps)."""
        sim = self.simulator
        sim.base = None
        self.segments, self._bases = [], []
        if prefix:
            world, task, ops = sim.world, sim.task, self.encoding.operators
            sim.reset()
            for code, objects in prefix:
                if task.body(ops[code])(world, *objects) is not True:
                    raise AssertionError("a committed step does not apply")
            self.segments = [list(prefix)]
            self._bases = [(bytes(world.facts), world.cost, len(prefix))]
            sim.base = self._bases[-1]
        self._changed()

    def state(self) -> dict[str, Any]:
        """What a checkpoint keeps of growth (:meth:`restore`): copies of its segments, the starts
        they give, the re-opened states, and the counts."""
        return {
            "segments": list(self.segments),  # the segments themselves are never changed in place
            "bases": list(self._bases),
            "failed": set(self._failed),
            "commits": self.commits,
            "backtracks": self.backtracks,
        }

    def restore(self, state: dict[str, Any]) -> None:
        """Growth as :meth:`state` found it, the simulator's start included."""
        self.segments = list(state["segments"])
        self._bases = list(state["bases"])
        self._failed = set(state["failed"])
        self.commits, self.backtracks = state["commits"], state["backtracks"]
        self.simulator.base = self._bases[-1] if self._bases else None
        self._changed()

    def full(self, program: Sequence[int]) -> list[int]:
        """The program that runs the committed steps and then ``program`` from the initial state."""
        if not self._written:
            return list(program)
        return [*self._written, *program, self.encoding.sequence]

    def stats(self) -> dict[str, int]:
        """``--json``'s ``growth``: commits, backtracks, and the segments and steps committed at the end."""
        return {
            "commits": self.commits,
            "backtracks": self.backtracks,
            "segments": len(self.segments),
            "committed_steps": sum(len(s) for s in self.segments),
        }
