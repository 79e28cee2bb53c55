"""Selection and ranking: which programs breed.

A program's :func:`key_of` ranks it (lower is better): solving first, then goal fitness; among
solving programs, plan cost, plan length, then program size. The :data:`SELECTION` registry
holds the selection schemes: tournament (default) and fitness-proportionate (the paper's).
"""

from __future__ import annotations

import bisect
import random
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

from ..model.language import WORST

if TYPE_CHECKING:
    from .settings import Settings
    from .simulator import Evaluation  # the type only: selection needs no simulator (nor h_FF)

__all__ = ["SELECTION", "Key", "key_of", "proportionate", "tournament"]

Key = tuple[int, float, int, int]


def key_of(ev: Evaluation, size: int = 0) -> Key:
    """Sort key, lower is better: solving first, then fitness, then — among solving programs
    only — plan cost (PDDL action costs; the length under unit costs), plan length, then program
    size (parsimony once solved: a shorter program with the same plan is cheaper to run and to
    breed; unsolved programs get no size pressure, which stalls the search before the first
    solution). Solving programs all have fitness 0, so their second place holds the cost."""
    return (0, ev.cost, ev.length, size) if ev.solved else (1, ev.fitness, 0, 0)


def tournament(rng: random.Random, keys: Sequence[Key], settings: Settings, _weights: Any) -> int:
    """The best of ``tournament_size`` individuals drawn uniformly (with replacement)."""
    n = len(keys)
    best = rng.randrange(n)
    for _ in range(settings.tournament_size - 1):
        j = rng.randrange(n)
        if keys[j] < keys[best]:
            best = j
    return best


def proportionate(rng: random.Random, keys: Sequence[Key], settings: Settings, cumulative: Any) -> int:
    """Fitness-proportionate (roulette) on adjusted fitness ``1/(1+f)``; a solving program
    weighs ``1 + 1/(1+length)``, more than any program that does not solve."""
    x = rng.random() * cumulative[-1]
    return min(bisect.bisect_right(cumulative, x), len(keys) - 1)


def _cumulative_weights(keys: Sequence[Key]) -> list[float]:
    total = 0.0
    out = []
    for unsolved, fitness, length, _ in keys:
        w = 1.0 / (1.0 + fitness) if unsolved else 1.0 + 1.0 / (1.0 + length)
        total += w if fitness != WORST else 0.0
        out.append(total)
    if total == 0.0:  # every program raised: uniform
        out = [float(i + 1) for i in range(len(keys))]
    return out


SELECTION: dict[str, Callable[[random.Random, Sequence[Key], Settings, Any], int]] = {
    "tournament": tournament,
    "proportionate": proportionate,
}
