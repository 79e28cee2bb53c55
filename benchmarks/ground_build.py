"""Seconds to build the ground relaxed task (``RelaxedTask``, what h_add / h_FF / h_max run on) for
source trees side by side, and a hash of what each built: the same hash means the same units,
tables, actions and not- facts.

    python benchmarks/ground_build.py [--runs 3] [--tree src] [--tree /path/to/other/src] [--no-rnp]

Every run is a fresh process (the task loaded and compiled first, outside the time), runs
alternating tree by tree, medians printed with the first tree's over each other's (above 1: faster
than the first); the machine's load is printed with the figures.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _peers import load_average  # noqa: E402

from sinergy.io.instances import find_shared  # noqa: E402

TASKS = [
    ("ipc/blocks/domain.pddl", "ipc/blocks/probBLOCKS-4-0.pddl"),
    ("ipc/gripper/domain.pddl", "ipc/gripper/prob01.pddl"),
    ("ipc/depot/domain.pddl", "ipc/depot/p01.pddl"),
    ("ipc/elevators-sat08-strips/domain.pddl", "ipc/elevators-sat08-strips/p01.pddl"),
    ("ipc/elevators-sat08-strips/domain.pddl", "ipc/elevators-sat08-strips/p02.pddl"),
]
RNP = [("paper/domains/rnp.pddl", f"paper/rnp/rnp-{k}.pddl") for k in (5, 6, 7, 8)]

BUILD = r"""
import hashlib, json, sys, time
from sinergy.io.domains import load_domain
from sinergy.io.instances import load_instance
from sinergy.compile.task import compile_task
from sinergy.heuristics.ground import RelaxedTask
d = load_domain(sys.argv[1]); task = compile_task(d, load_instance(sys.argv[2], d))
task.static_index  # built with the task (the successor generator reads it too)
t = time.perf_counter()
r = RelaxedTask(task)
seconds = time.perf_counter() - t
h = hashlib.sha256()
for table in r.tables.arguments()[2:]:
    h.update(bytes(table))
h.update(repr((r.tables.n_facts, r.tables.n_actions, list(r.actions), r._neg.facts, r._negated_goals)).encode())
print(json.dumps({"seconds": seconds, "hash": h.hexdigest()[:16], "units": len(r.tables.action)}))
"""


def _run(tree: str, domain: Path, problem: Path) -> dict[str, object]:
    env = {**os.environ, "PYTHONPATH": tree}
    out = subprocess.run(
        [sys.executable, "-c", BUILD, str(domain), str(problem)], env=env, capture_output=True, text=True, check=True
    )
    return dict(json.loads(out.stdout.strip().splitlines()[-1]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--tree", action="append", help="a source tree (repeatable; default: this one's)")
    parser.add_argument("--no-rnp", action="store_true", help="leave out rnp-5 ... rnp-8")
    args = parser.parse_args()
    trees = args.tree or [str(ROOT / "src")]
    base = find_shared()
    if base is None:
        sys.exit("the shared benchmarks folder was not found (set SINERGY_SHARED)")
    tasks = TASKS + ([] if args.no_rnp else RNP)
    print(f"load (1 min) {load_average():.1f}; {args.runs} runs each, alternating trees, medians")
    for i, tree in enumerate(trees, 1):
        print(f"T{i} = {tree}")
    head = " | ".join(f"T{i} s" for i in range(1, len(trees) + 1))
    ratios = " | ".join(f"T1/T{i}" for i in range(2, len(trees) + 1))
    print(f"| task | units | {head} | {ratios} | same hash |")
    print("|---|---|" + "---|" * (2 * len(trees)))
    for domain, problem in tasks:
        seconds: list[list[float]] = [[] for _ in trees]
        hashes: set[object] = set()
        units = 0
        for _ in range(args.runs):
            for k, tree in enumerate(trees):
                found = _run(tree, base / domain, base / problem)
                seconds[k].append(float(found["seconds"]))  # type: ignore[arg-type]
                hashes.add(found["hash"])
                units = int(found["units"])  # type: ignore[call-overload]
        medians = [statistics.median(s) for s in seconds]
        cells = " | ".join(f"{m:.3f}" for m in medians)
        rel = " | ".join(f"{medians[0] / m:.2f}" for m in medians[1:])
        print(
            f"| {problem.split('/')[-1]} ({domain.split('/')[-2]}) | {units:,} | {cells} | {rel} | {len(hashes) == 1} |"
        )
    print(f"load (1 min) at the end {load_average():.1f}")


if __name__ == "__main__":
    main()
