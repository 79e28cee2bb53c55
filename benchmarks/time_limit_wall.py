"""How far past ``--time-limit`` the ``sinergy`` command ends, wall clock, from its process's
start to its exit, for one or more source trees side by side (this one and, say, main's).

    python benchmarks/time_limit_wall.py [--limit 5] [--runs 3] [--tree src] [--tree /work/main/src]

Each run is ``sinergy solve DOMAIN PROBLEM --time-limit L --workers 1`` as a fresh process (with
that tree on ``PYTHONPATH``); it prints each task's median wall time and overrun (wall - L) per
tree, and the ratio of the overruns. The machine's load is printed with them: the overrun is
absolute seconds, and a loaded machine slows the start-up that the command's limit now counts.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "src"))

from sinergy.io.instances import find_shared  # noqa: E402

TASKS = [
    ("briefcase", "fig3"),
    ("ipc/visitall-sat11-strips/domain.pddl", "ipc/visitall-sat11-strips/problem20.pddl"),
    ("ipc/elevators-sat08-strips/domain.pddl", "ipc/elevators-sat08-strips/p05.pddl"),
]


def wall(tree: str, domain: str, problem: str, limit: float) -> tuple[float, int]:
    env = {**os.environ, "PYTHONPATH": tree}
    args = [sys.executable, "-m", "sinergy", "solve", domain, problem, "--time-limit", str(limit)]
    start = time.perf_counter()
    done = subprocess.run([*args, "--workers", "1", "--no-progress"], env=env, capture_output=True, timeout=600)
    return time.perf_counter() - start, done.returncode


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--limit", type=float, default=5.0)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--tree", action="append", help="a source tree (default: this repository's src)")
    args = ap.parse_args()
    trees = args.tree or [str(ROOT / "src")]
    shared = find_shared()
    print(f"load before: {os.getloadavg()[0]:.1f}; --time-limit {args.limit:g}, {args.runs} runs, medians")
    for domain, problem in TASKS:
        if domain.endswith(".pddl"):
            if shared is None or not (shared / problem).is_file():
                continue
            domain, problem = str(shared / domain), str(shared / problem)
        overruns = []
        for tree in trees:
            times = []
            for _ in range(args.runs):  # interleaved would be fairer; trees in turn keep the figures readable
                seconds, status = wall(tree, domain, problem, args.limit)
                times.append(seconds)
            median = statistics.median(times)
            overruns.append(median - args.limit)
            print(f"  {Path(problem).name:16} {tree:32} wall {median:6.2f} s  overrun {median - args.limit:+.2f} s"
                  f"  (exit {status})")  # fmt: skip
        if len(overruns) == 2 and overruns[1] > 0:
            print(f"  {'':16} overrun ratio (first / second tree): {overruns[0] / overruns[1]:.2f}")
    print(f"load after: {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
