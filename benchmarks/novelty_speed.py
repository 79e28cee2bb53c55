"""Width searches with the compiled novelty tables against the pure-Python reference, side by side.

    python benchmarks/novelty_speed.py [--budget 4000] [--rounds 3] [--out FILE]

Per case (a task and the width search ``auto`` or the portfolio runs there), one
:class:`~sinergy.search.width.WidthSearch` from the initial state for ``--budget`` states
generated, once with the reference tables (``SINERGY_PURE_NOVELTY``'s path) and once with the
compiled ones, in turn, ``--rounds`` times; the two must find the same way and generate the same
states (asserted). Reported: the search's states generated per second, medians over the rounds,
and their ratio; then the novelty alone — every (key, state, parent) the search asked about,
recorded once, replayed into a fresh table of each kind — in µs per state, and its ratio.
Written to ``benchmarks/results/speed/novelty.md`` (``--out``).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

from sinergy.gp.local import LocalSearch
from sinergy.gp.simulator import Simulator
from sinergy.io.instances import find_shared
from sinergy.search import WidthSearch
from sinergy.search import novelty as novelty_module
from sinergy.search.novelty import NoveltyTable, compiled_table
from sinergy.solving.load import load

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data"
SHARED = Path(find_shared() or "/work/shared/benchmarks")

CASES = [
    ("trucks-20 (Python)", DATA / "trucks_user.py", DATA / "trucks-user-20.pddl", "bfws-r", "goals"),
    ("blocks-16 (Python)", DATA / "blocks_user.py", DATA / "blocks-user-16.pddl", "bfws", "goals"),
    ("visitall problem20", SHARED / "ipc/visitall-sat11-strips/domain.pddl",
     SHARED / "ipc/visitall-sat11-strips/problem20.pddl", "alt-bfws", "auto"),
    ("grid prob02", SHARED / "ipc/grid/domain.pddl", SHARED / "ipc/grid/prob02.pddl", "alt-bfws", "auto"),
    ("rnp-8", SHARED / "paper/domains/rnp.pddl", SHARED / "paper/rnp/rnp-8.pddl", "bfws", "goals"),
]  # fmt: skip


class Recorder:
    """A reference table that keeps every question asked of it (to replay the novelty alone)."""

    def __init__(self, table: NoveltyTable) -> None:
        self.table, self.asked = table, []

    def state(self, key, state, parent=None):
        self.asked.append((key, bytes(state), parent))
        return self.table.state(key, state, parent)

    def __getattr__(self, name):
        return getattr(self.table, name)


def search_once(loaded, kind: str, fitness: str, budget: int, pure: bool, record: bool = False):
    compiled = compiled_table()
    novelty_module_table = (lambda: None) if pure else (lambda: compiled)
    saved = novelty_module.compiled_table
    novelty_module.compiled_table = novelty_module_table  # type: ignore[assignment]
    try:
        local = LocalSearch(loaded.encoding, Simulator(loaded.encoding, fitness=fitness), kind)
        search = WidthSearch(local.width, bytes(loaded.task.init), 0.0, kind)
    finally:
        novelty_module.compiled_table = saved  # type: ignore[assignment]
    if record:
        search.novelty = Recorder(search.novelty)  # type: ignore[assignment]
    t = time.perf_counter()
    found = search.run(budget)
    return time.perf_counter() - t, found, search


def replay(asked, n: int, width: int, make) -> float:
    table = make(n, width)
    t = time.perf_counter()
    for key, state, parent in asked:
        table.state(key, state, parent)
    return time.perf_counter() - t


def measure(name, domain, problem, kind, fitness, budget, rounds) -> str:
    loaded = load(str(domain), str(problem))
    n = len(loaded.task.init)
    _, _, recorded = search_once(loaded, kind, fitness, budget, pure=True, record=True)
    asked = recorded.novelty.asked
    rates = {True: [], False: []}
    alone = {True: [], False: []}
    found = {}
    for _ in range(rounds):
        for pure in (True, False):
            spent, result, search = search_once(loaded, kind, fitness, budget, pure)
            rates[pure].append(result.evaluations / spent)
            found[pure] = (result, list(search.parents))
            make = NoveltyTable if pure else compiled_table()
            alone[pure].append(replay(asked, n, recorded.novelty.width, make) / max(1, len(asked)) * 1e6)
    assert found[True] == found[False], f"{name}: the two tables gave different searches"
    ref, fast = statistics.median(rates[True]), statistics.median(rates[False])
    a_ref, a_fast = statistics.median(alone[True]), statistics.median(alone[False])
    result = found[False][0]
    return (
        f"| {name} | {kind} | {n:,} | {result.evaluations:,} | {'yes' if result.solved else 'no'}"
        f" | {ref:,.0f} | {fast:,.0f} | {fast / ref:.2f}× | {a_ref:.1f} | {a_fast:.2f} | {a_ref / a_fast:.0f}× |"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--budget", type=int, default=4000)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--out", default="benchmarks/results/speed/novelty.md")
    args = ap.parse_args()
    if compiled_table() is None:
        raise SystemExit("the compiled novelty tables are not built: python setup.py build_ext --inplace")
    before = os.getloadavg()
    lines = [
        "# Width searches: the compiled novelty tables against the pure-Python reference",
        "",
        f"Command: `python benchmarks/novelty_speed.py {' '.join(sys.argv[1:])}`".rstrip(),
        "",
        f"Load average (1, 5, 15 min) at the start: {before[0]:.2f}, {before[1]:.2f}, {before[2]:.2f}"
        f" on {os.cpu_count()} cores.",
        "",
        f"One width search from the initial state per case, {args.budget:,} states generated (or solved"
        f" before), the reference and the compiled tables in turn, {args.rounds} rounds, medians; the two"
        " find the same way through the same states (asserted). Search: states generated per second."
        " Novelty alone: every question the search asked its table (key, state, parent), replayed into"
        " a fresh table of each kind, µs per state.",
        "",
        "| case | search | facts | states | solved | search ref (states/s) | search C (states/s) | ratio"
        " | novelty ref (µs) | novelty C (µs) | ratio |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    print("\n".join(lines), flush=True)
    for case in CASES:
        lines.append(measure(*case, args.budget, args.rounds))
        print(lines[-1], flush=True)
    after = os.getloadavg()
    lines += ["", f"Load average at the end: {after[0]:.2f}, {after[1]:.2f}, {after[2]:.2f}."]
    Path(args.out).write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
