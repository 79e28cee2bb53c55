"""The compiled novelty tables (sinergy.search._novelty, C) against their pure-Python reference
(sinergy.search.novelty.NoveltyTable): the same novelty on random states, from fact ids and from
a state's bytes, with and without the parent's facts, past the pairs' memory bound; and the same
width searches (so the same states pruned) with either."""

from __future__ import annotations

import os
import random
from pathlib import Path

import pytest

from sinergy.gp.local import LocalSearch
from sinergy.gp.simulator import Simulator
from sinergy.search import WidthSearch
from sinergy.search import novelty as novelty_module
from sinergy.search.novelty import NoveltyTable, compiled_table, novelty_table
from sinergy.solving.load import load

from .conftest import shared_path

DATA = Path(__file__).parent / "data"


@pytest.fixture
def compiled():
    table = compiled_table()
    if table is None:
        pytest.skip("the compiled novelty tables are not built")
    return table


def test_ci_builds_the_compiled_tables_and_the_searches_use_them():
    """In CI the extension must be built by ``pip install -e .``, so the comparisons below test the C."""
    if os.environ.get("CI") != "true":
        pytest.skip("CI only (outside CI an install without a compiler falls back to the reference)")
    table = compiled_table()
    assert table is not None and table.__module__ == "sinergy.search._novelty"
    assert isinstance(novelty_table(10), table)


def _random_state(rng: random.Random, n: int, density: float) -> bytearray:
    return bytearray(1 if rng.random() < density else 0 for _ in range(n))


@pytest.mark.parametrize("width", [1, 2])
@pytest.mark.parametrize("n, density, pair_bytes", [(12, 0.4, 1 << 20), (60, 0.2, 3 * 60 * 60), (400, 0.05, 1 << 20)])
def test_the_compiled_table_gives_the_references_novelty_on_random_states(compiled, width, n, density, pair_bytes):
    rng = random.Random(n * 10 + width)
    reference, table = NoveltyTable(n, width, pair_bytes), compiled(n, width, pair_bytes)
    seen = {1: 0, 2: 0, 3: 0}
    parent: dict[int, bytearray] = {}  # per key: the last state recorded under it
    for i in range(600):
        key = (rng.randrange(6), 0)  # more keys than the smaller pair bound has room for
        state = _random_state(rng, n, density)
        if key in parent and rng.random() < 0.7:  # a child: its parent's state, a few facts flipped or dropped
            state = bytearray(parent[key])
            if rng.random() < 0.5:
                for f in rng.sample(range(n), 3):
                    state[f] ^= 1
            else:
                true = [f for f in range(n) if state[f]]
                for f in rng.sample(true, min(2, len(true))):
                    state[f] = 0
        facts = [f for f in range(n) if state[f]]
        up = parent.get(key) if rng.random() < 0.8 else None
        if i % 2:  # from the state's bytes
            got, want = table.state(key, bytes(state), up), reference.state(key, state, up)
        else:  # from fact ids, the added ones given where the parent was recorded under the key
            added = [f for f in facts if not up[f]] if up is not None else None
            got, want = table.novelty(key, facts, added), reference.novelty(key, facts, added)
        assert got == want, (i, key)
        seen[want] += 1
        parent[key] = state
    assert table.keys == reference.keys and table.nbytes() == reference.nbytes()
    assert seen[1] and seen[width + 1]  # novel states and states pruned were both compared
    if width == 2 and pair_bytes >= 6 * n * n:
        assert seen[2]


def test_the_compiled_table_rejects_what_the_reference_rejects(compiled):
    table, reference = compiled(5, 2), NoveltyTable(5, 2)
    for t in (table, reference):
        with pytest.raises(IndexError):
            t.novelty(0, [1, 5])
        with pytest.raises(ValueError, match="5 facts"):
            t.state(0, bytes(4))
        with pytest.raises(ValueError, match="5 facts"):
            t.state(0, bytes(5), bytes(6))
    for bad in (0, 3):
        with pytest.raises(ValueError, match="width"):
            compiled(5, bad)
        with pytest.raises(ValueError, match="width"):
            NoveltyTable(5, bad)


def test_pure_novelty_env_switch_gives_the_reference(monkeypatch):
    compiled_table.cache_clear()
    try:
        monkeypatch.setenv("SINERGY_PURE_NOVELTY", "1")
        assert compiled_table() is None
        assert isinstance(novelty_table(10), NoveltyTable)
    finally:
        compiled_table.cache_clear()


CASES = [
    (str(DATA / "trucks_user.py"), str(DATA / "trucks-user-4.pddl"), "goals"),
    (str(DATA / "blocks_user.py"), str(DATA / "blocks-user-6.pddl"), "goals"),
    ("ipc/logistics00/domain.pddl", "ipc/logistics00/probLOGISTICS-4-0.pddl", "goals"),
    ("ipc/visitall-sat11-strips/domain.pddl", "ipc/visitall-sat11-strips/problem12.pddl", "auto"),
]


@pytest.mark.parametrize("kind", ["bfws", "bfws-r", "alt-bfws"])
@pytest.mark.parametrize("domain, problem, fitness", CASES)
def test_width_searches_run_the_same_with_either_table(compiled, monkeypatch, kind, domain, problem, fitness):
    if not domain.startswith("/"):
        domain, problem = str(shared_path(domain)), str(shared_path(problem))
    loaded = load(domain, problem)
    found = []
    for pure in (False, True):
        monkeypatch.setattr(novelty_module, "compiled_table", (lambda: None) if pure else (lambda: compiled))
        local = LocalSearch(loaded.encoding, Simulator(loaded.encoding, fitness=fitness), kind)
        assert local.width is not None
        search = WidthSearch(local.width, bytes(loaded.task.init), 0.0, kind)
        assert isinstance(search.novelty, NoveltyTable if pure else compiled)
        result = search.run(3000)
        found.append((result, search.novelty.keys, search.novelty.nbytes(), list(search.parents)))
    assert found[0] == found[1]  # the same states generated, in the same order, the same way found
