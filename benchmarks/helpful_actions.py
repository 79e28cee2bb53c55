"""lama's preferred successors by helpful *actions* (the relaxed plan's actions applicable in the
state: FD's preferred operators, the default) against by helpful *facts* (a child holding a fact
of the relaxed plan's first layer: what lama used before), side by side in one process.

    python benchmarks/helpful_actions.py [--htg DIR] [--time-limit 40] [--runs 1] [NAME ...]

Each instance of the hard-to-ground sample whose name (``family/problem``) contains one of the
NAMEs (all when none is given) is searched by :class:`sinergy.search.bestfirst.BestFirstSearch`
(lazy, as ``--search lama`` runs it, without GP) from the initial state until solved or the time
limit, once per mode per run, the modes alternating. Prints per instance and mode: solved runs,
median search seconds (load and relaxation built before the clock starts), states expanded and
generated, and the share of the children queued that were preferred.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(HERE / "src"))
sys.path.insert(0, str(HERE))

from benchmarks.harness.tasks import htg_tasks  # noqa: E402
from sinergy.gp.local import LocalSearch  # noqa: E402
from sinergy.gp.simulator import Simulator  # noqa: E402
from sinergy.heuristics.evaluator import HeuristicEvaluator  # noqa: E402
from sinergy.search.bestfirst import BestFirstSearch  # noqa: E402
from sinergy.solving.load import load  # noqa: E402


def search(domain: str, problem: str, actions: bool, limit: float) -> dict[str, float]:
    """One lama search; ``actions`` False: the evaluator names no helpful actions, so the space
    hands the helpful facts to the preferred test."""
    loaded = load(domain, problem)
    local = LocalSearch(loaded.encoding, Simulator(loaded.encoding, fitness="auto"), "lama")
    goal = local.goal
    if not actions and isinstance(goal, HeuristicEvaluator):
        goal.helpful_actions = None
        goal._operator_level = False
    assert local.width is not None
    bfs = BestFirstSearch(local.width, bytes(loaded.task.init), 0.0)
    pushed = [0, 0]
    push = bfs._push

    def counting(node: int, h: float, g: float, preferred: bool, rank: int = 0) -> None:
        pushed[0] += 1
        pushed[1] += preferred
        push(node, h, g, preferred, rank)

    bfs._push = counting  # type: ignore[method-assign]
    local.width.replay(bfs.root, 0.0, ())
    goal.evaluate(local.world)  # the relaxation built (and its first estimate) before the clock
    start = time.perf_counter()
    end = start + limit
    found = bfs.run(1, lambda: time.perf_counter() > end)
    while not (found.solved or found.exhausted) and time.perf_counter() < end:
        found = bfs.run(200, lambda: time.perf_counter() > end)
    seconds = time.perf_counter() - start
    counts = bfs.counts()
    return {
        "solved": float(found.solved),
        "seconds": seconds,
        "expanded": counts["expanded"],
        "generated": counts["generated"],
        "preferred": pushed[1] / pushed[0] if pushed[0] else 0.0,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("names", nargs="*")
    ap.add_argument("--htg", type=Path, default=Path(os.environ.get("SINERGY_HTG", "/tmp/htg-full")))
    ap.add_argument("--time-limit", type=float, default=40.0)
    ap.add_argument("--runs", type=int, default=1)
    args = ap.parse_args()
    print(f"load at start: {os.getloadavg()[0]:.2f}; limit {args.time_limit:g} s a search", flush=True)
    print("| instance | preferred by | solved | median s | expanded | generated | preferred share |")
    print("|---|---|---|---|---|---|---|")
    ratios = []
    for task in htg_tasks(args.htg, None, None, None):
        name = f"{task.domain}/{task.problem}"
        if args.names and not any(n in name for n in args.names):
            continue
        results: dict[bool, list[dict[str, float]]] = {True: [], False: []}
        for _ in range(args.runs):
            for mode in (True, False):
                results[mode].append(search(task.domain_arg, task.problem_arg, mode, args.time_limit))
        medians = {}
        for mode in (True, False):
            rs = results[mode]
            solved = sum(int(r["solved"]) for r in rs)
            med = {k: statistics.median(r[k] for r in rs) for k in ("seconds", "expanded", "generated", "preferred")}
            medians[mode] = (solved, med["seconds"])
            print(
                f"| {name} | {'actions' if mode else 'facts'} | {solved}/{len(rs)} | {med['seconds']:.2f} |"
                f" {med['expanded']:,.0f} | {med['generated']:,.0f} | {med['preferred']:.3f} |",
                flush=True,
            )
        if medians[True][0] == medians[False][0] == args.runs:
            ratios.append(medians[True][1] / medians[False][1])
    if ratios:
        print(
            f"\nactions' search seconds over facts' where both solve every run: median {statistics.median(ratios):.2f}"
            f" ({min(ratios):.2f}-{max(ratios):.2f}, {len(ratios)} instances); load at end {os.getloadavg()[0]:.2f}"
        )


if __name__ == "__main__":
    main()
