"""How a GP run makes programs (:mod:`sinergy.gp.run`): the initial population, ramped
half-and-half over depths ``init_min_depth … init_max_depth``; subtree crossover and mutation,
with the prefix each child shares with its parent (incremental evaluation resumes there); and
one generation's offspring, by selection (:data:`~sinergy.gp.selection.SELECTION`) and elitism.

The run's one random generator is passed in: the breeder keeps no state of its own.
"""

from __future__ import annotations

import contextlib
import random
from collections.abc import Callable

from .encoding import Encoding
from .programs import Program, ProgramTooLarge, depth, random_program, subtree_start
from .selection import SELECTION, _cumulative_weights, key_of
from .settings import Settings
from .simulator import Checkpoint, Evaluation

__all__ = ["Bred", "Breeder"]

Bred = tuple[list[Program], list[Evaluation], list[list[Checkpoint] | None]]
"""A generation: its programs, their evaluations and their simulator checkpoints."""

Evaluate = Callable[[Program, list[Checkpoint] | None, int], tuple[Evaluation, list[Checkpoint] | None]]
"""How a child is evaluated (:meth:`sinergy.gp.run.Run.evaluate`): from its parent's checkpoints
and the length of the prefix they share."""


class Breeder:
    """The initial population and the generations after it, for one encoding and settings."""

    def __init__(self, encoding: Encoding, settings: Settings) -> None:
        self.encoding = encoding
        self.settings = settings
        self._n_ops = encoding.n_ops
        self._arity = encoding.arity
        self._select = SELECTION[settings.selection]

    def initial(self, rng: random.Random, out_of_time: Callable[[], bool]) -> list[Program]:
        """The initial population; smaller when the time limit passes while it grows."""
        s = self.settings
        depths = list(range(s.init_min_depth, s.init_max_depth + 1))
        out = []
        # a tree past the size cap is abandoned while it grows: at twice the cap where operators
        # take three GP arguments or more (a full tree of depth 10 over PDDL actions of arity 4
        # has a million nodes, and growing the trees to abandon took 7 s of depot's first
        # generation); at 100 caps for binary ones, which leaves the random stream of the
        # paper's domains as it was
        widest = max((self.encoding.arity[c] for c in self.encoding.functions), default=0)
        give_up = (100 if widest <= 2 else 2) * s.max_size
        for i in range(s.population):
            if i >= 2 and i % 64 == 0 and out_of_time():
                break  # the time limit holds while the programs are grown too: a smaller first generation
            d = depths[i % len(depths)]
            full = (i // len(depths)) % 2 == 0
            prog: Program | None = None
            with contextlib.suppress(ProgramTooLarge):
                prog = random_program(rng, self.encoding, d, full=full, give_up=give_up)
            while prog is None or len(prog) > s.max_size:
                try:
                    prog = random_program(rng, self.encoding, s.init_min_depth, full=False, give_up=s.max_size)
                except ProgramTooLarge:
                    prog = None
            out.append(prog)
        return out

    def _point(self, rng: random.Random, program: Program) -> int:
        """A crossover point: an internal node with probability ``internal_bias``, else a leaf
        (uniform among them: drawn at random until one is of the kind wanted, which takes a
        few draws, instead of listing them all)."""
        n_ops, arity = self._n_ops, self._arity
        internal = rng.random() < self.settings.internal_bias
        n = len(program)
        for _ in range(16):
            i = rng.randrange(n)
            c = program[i]
            if (c < n_ops and arity[c] > 0) == internal:
                return i
        points = [i for i, c in enumerate(program) if (c < n_ops and arity[c] > 0) == internal]
        if not points:
            return rng.randrange(len(program))
        return points[rng.randrange(len(points))]

    def _fits(self, program: Program) -> bool:
        s = self.settings
        if len(program) > s.max_size:
            return False
        # a program is no deeper than it is long: the depth needs computing only past that
        return len(program) <= s.max_depth or depth(program, self._n_ops, self._arity) <= s.max_depth

    def crossover(self, rng: random.Random, a: Program, b: Program) -> tuple[tuple[Program, int], tuple[Program, int]]:
        """Swap a random subtree of ``a`` with one of ``b``.

        Returns each child with the length of the prefix it shares with its first parent
        (``a`` for the first child, ``b`` for the second); an oversized child is that parent
        itself, with the whole of it shared.
        """
        ea = self._point(rng, a)
        sa = subtree_start(a, ea, self._n_ops, self._arity)
        eb = self._point(rng, b)
        sb = subtree_start(b, eb, self._n_ops, self._arity)
        c1 = a[:sa] + b[sb : eb + 1] + a[ea + 1 :]
        c2 = b[:sb] + a[sa : ea + 1] + b[eb + 1 :]
        return ((c1, sa) if self._fits(c1) else (a, len(a))), ((c2, sb) if self._fits(c2) else (b, len(b)))

    def mutate(self, rng: random.Random, a: Program) -> tuple[Program, int]:
        """Replace a random subtree by a random one grown to depth ≤ 4 (with the shared prefix)."""
        ea = self._point(rng, a)
        sa = subtree_start(a, ea, self._n_ops, self._arity)
        child = a[:sa] + random_program(rng, self.encoding, 4, full=False) + a[ea + 1 :]
        return (child, sa) if self._fits(child) else (a, len(a))

    def breed(
        self, rng: random.Random, parents: Bred, evaluate: Evaluate, out_of_time: Callable[[], bool] | None
    ) -> Bred | None:
        """The next generation of ``parents``: the ``elitism`` best, then children of selected
        parents (a mutation, a crossover's two, or a parent reproduced), each evaluated from its
        parent's checkpoints. None when ``out_of_time()`` (asked every 32 children; None: never)
        says the time limit passed."""
        population, evals, checkpoints = parents
        s = self.settings
        select = self._select
        keys = [key_of(e, len(p)) for e, p in zip(evals, population)]
        weights = _cumulative_weights(keys) if s.selection == "proportionate" else None
        order = sorted(range(len(population)), key=keys.__getitem__)
        new_pop: list[Program] = [population[i] for i in order[: s.elitism]]
        new_evals: list[Evaluation] = [evals[i] for i in order[: s.elitism]]
        new_cps: list[list[Checkpoint] | None] = [checkpoints[i] for i in order[: s.elitism]]

        def add(child: Program, parent: int, shared: int) -> None:
            if child is population[parent]:
                ev, cps = evals[parent], checkpoints[parent]
            else:
                ev, cps = evaluate(child, checkpoints[parent], shared)
            new_pop.append(child)
            new_evals.append(ev)
            new_cps.append(cps)

        while len(new_pop) < s.population:
            if s.mutation_rate and rng.random() < s.mutation_rate:
                i = select(rng, keys, s, weights)
                child, shared = self.mutate(rng, population[i])
                add(child, i, shared)
            elif rng.random() < s.crossover_rate:
                i = select(rng, keys, s, weights)
                j = select(rng, keys, s, weights)
                (c1, s1), (c2, s2) = self.crossover(rng, population[i], population[j])
                add(c1, i, s1)
                if len(new_pop) < s.population:
                    add(c2, j, s2)
            else:
                i = select(rng, keys, s, weights)
                add(population[i], i, len(population[i]))
            if out_of_time is not None and len(new_pop) % 32 == 0 and out_of_time():
                return None
        return new_pop, new_evals, new_cps
