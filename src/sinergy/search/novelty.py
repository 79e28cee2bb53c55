"""Novelty of states (Lipovetzky & Geffner): the size of the smallest set of facts true in a
state and in no state seen before it with the same key.

A state is given by the ids of its true facts (any integers below ``n_facts``: a compiled task's
fact ids, for a PDDL task or a Python domain alike — novelty needs nothing but a state's facts,
so it serves black-box simulators too: Francès et al., IJCAI 2017). :meth:`NoveltyTable.novelty`
records the state's facts (width 1) and pairs of facts (width 2) under its key and returns

* 1 if one of its facts is new under that key,
* 2 if none is but a pair is (only with ``width=2``),
* ``width + 1`` otherwise (the state is not novel).

The key partitions the table, BFWS style: novelty relative to the states with the same number
of goals achieved (and, for BFWS(R), the same number of relevant facts achieved).

Pairs are kept as one byte per ordered pair of fact ids (``n_facts ** 2`` bytes a key) while
that fits in ``pair_bytes`` for all keys together; the keys that come later get width 1 (their
states are 1 or not novel), so memory stays bounded whatever the task. With ``parent``, a state
whose parent had the same key needs only its facts the parent lacked (``added``) checked: every
other fact and pair was recorded with the parent (Powerlifted's novelty from the operator).

>>> table = NoveltyTable(4, width=2)
>>> table.novelty(0, [0, 1])          # the first state: every fact is new
1
>>> table.novelty(0, [0, 2])          # fact 2 is new
1
>>> table.novelty(0, [1, 2])          # no new fact, but the pair (1, 2) is new
2
>>> table.novelty(0, [0, 1])          # nothing new
3
>>> table.novelty(1, [0, 1])          # another key: new again
1

:func:`novelty_table` gives the compiled twin of :class:`NoveltyTable` (``sinergy.search._novelty``,
C: the same novelty on every state, so the same states pruned) where it is built, and this class,
the reference, where it is not or ``SINERGY_PURE_NOVELTY=1``. Both take a state's bytes too
(:meth:`NoveltyTable.state`): the compiled one finds the true facts itself, which listing them in
Python (a ``bytearray.find`` each) cost more than the novelty did on a large grid.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Hashable, Sequence
from typing import Any, Protocol

__all__ = ["PAIR_BYTES", "Novelty", "NoveltyTable", "compiled_table", "novelty_table"]

PAIR_BYTES = 256 << 20
"""The most bytes all keys' pair tables take together (one byte per ordered pair of facts)."""


class NoveltyTable:
    """Facts and pairs of facts seen, per key (see the module's docstring)."""

    def __init__(self, n_facts: int, width: int = 2, pair_bytes: int = PAIR_BYTES) -> None:
        if width not in (1, 2):
            raise ValueError("novelty width must be 1 or 2")
        self.n = max(n_facts, 1)
        self.width = width
        self._seen: dict[Hashable, bytearray] = {}  # per key: one byte per fact
        self._pairs: dict[Hashable, bytearray | None] = {}  # per key: n*n bytes, or None (width 1)
        self._pair_room = pair_bytes // (self.n * self.n) if width == 2 else 0  # keys that get pairs

    def _tables(self, key: Hashable) -> tuple[bytearray, bytearray | None]:
        seen = self._seen.get(key)
        if seen is None:
            seen = self._seen[key] = bytearray(self.n)
            pairs = None
            if len(self._pairs) < self._pair_room:
                pairs = bytearray(self.n * self.n)
            self._pairs[key] = pairs
        return seen, self._pairs[key]

    def novelty(self, key: Hashable, facts: Sequence[int], added: Sequence[int] | None = None) -> int:
        """The novelty of the state of true ``facts`` under ``key``, recorded. ``added``: its facts
        its parent lacked, when the parent was recorded under the same key (then only those are
        checked; the result is the same)."""
        seen, pairs = self._tables(key)
        new = added if added is not None else facts
        found = self.width + 1 if pairs is not None else 2
        for f in new:
            if not seen[f]:
                seen[f] = 1
                found = 1
        if pairs is None:
            return found
        n = self.n
        for f in new:
            row = f * n
            for g in facts:
                # one ordered pair per unordered one: the smaller id first
                i = row + g if f < g else g * n + f
                if f != g and not pairs[i]:
                    pairs[i] = 1
                    if found > 2:
                        found = 2
        return found

    def state(self, key: Hashable, state: bytes | bytearray, parent: bytes | bytearray | None = None) -> int:
        """:meth:`novelty` of the state whose bytes are ``state`` (one per fact: 1 when true, 0
        when not); ``parent``: its parent's bytes, when the parent was recorded under the same key."""
        if len(state) != self.n or (parent is not None and len(parent) != self.n):
            raise ValueError(f"a state of {self.n} facts is needed")
        facts = []
        k = state.find(1)
        while k >= 0:  # bytearray.find: at C speed between the true facts
            facts.append(k)
            k = state.find(1, k + 1)
        added = [f for f in facts if not parent[f]] if parent is not None else None
        return self.novelty(key, facts, added)

    @property
    def keys(self) -> int:
        """The keys seen."""
        return len(self._seen)

    def nbytes(self) -> int:
        """The bytes its tables take."""
        return sum(len(s) for s in self._seen.values()) + sum(len(p) for p in self._pairs.values() if p is not None)


class Novelty(Protocol):
    """What a width search needs of a novelty table: :class:`NoveltyTable` or its compiled twin."""

    def novelty(self, key: Hashable, facts: Sequence[int], added: Sequence[int] | None = None) -> int: ...

    def state(self, key: Hashable, state: bytes | bytearray, parent: bytes | bytearray | None = None) -> int: ...

    def nbytes(self) -> int: ...

    @property
    def keys(self) -> int: ...


@functools.cache
def compiled_table() -> Any:
    """The compiled table's class (``sinergy.search._novelty.Table``), or None where the extension
    is not built (an install without a C compiler: the reference then runs, as fast as a width
    search needed before) or ``SINERGY_PURE_NOVELTY=1`` asks for the reference (for measuring)."""
    if os.environ.get("SINERGY_PURE_NOVELTY") == "1":
        return None
    try:
        from ._novelty import Table
    except ImportError:
        return None
    return Table


def novelty_table(n_facts: int, width: int = 2, pair_bytes: int = PAIR_BYTES) -> Novelty:
    """A novelty table of ``n_facts`` facts: the compiled one where there is one, else the
    reference :class:`NoveltyTable` (the same novelty either way)."""
    table = compiled_table()
    if table is None:
        return NoveltyTable(n_facts, width, pair_bytes)
    result: Novelty = table(n_facts, width, pair_bytes)
    return result
