"""Two source trees alternating on single tasks: CPU (user + system, to exit) of ``sinergy solve``
pinned to one core, medians over ``--reps``, with each tree's evaluations and plan length.

    python benchmarks/results/rnp-setup/onegoal_ab.py --before /tmp/rnp-src --after src --reps 3 \
        --tasks TASKS

(from the repository's root; ``TASKS``: one ``domain.pddl problem.pddl`` pair a line). Prints a
Markdown table row per task as it ends.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path


def run(src: str, domain: str, problem: str) -> tuple[float, int, int]:
    """(CPU seconds, evaluations, plan length) of one solve from the tree ``src``."""
    out = Path(tempfile.mkdtemp()) / "run.json"
    command = ["taskset", "-c", "1", sys.executable, "-m", "sinergy", "solve", domain, problem]
    command += ["--workers", "1", "--stop-at-first", "--no-progress", "--json", str(out)]
    env = dict(os.environ, PYTHONPATH=src)
    proc = subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    if status != 0:
        raise SystemExit(f"{problem} from {src}: exit status {status >> 8}")
    result = json.loads(out.read_text())
    return usage.ru_utime + usage.ru_stime, result["evaluations"], result["plan_length"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--before", required=True)
    ap.add_argument("--after", required=True)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--tasks", required=True)
    args = ap.parse_args()
    print("| task | evaluations before | after | length before | after | CPU before | after | ratio | load |")
    print("|---|---|---|---|---|---|---|---|---|")
    for line in Path(args.tasks).read_text().splitlines():
        domain, problem = line.split()
        runs: dict[str, list[tuple[float, int, int]]] = {"before": [], "after": []}
        for _ in range(args.reps):
            for tree in runs:
                runs[tree].append(run(getattr(args, tree), domain, problem))
        (a, b), name = (runs["before"], runs["after"]), "/".join(Path(problem).parts[-2:])
        ca, cb = statistics.median(r[0] for r in a), statistics.median(r[0] for r in b)
        cells = [name, f"{a[0][1]:,}", f"{b[0][1]:,}", a[0][2], b[0][2], f"{ca:.2f}", f"{cb:.2f}", f"{cb / ca:.2f}"]
        print("| " + " | ".join(map(str, cells)) + f" | {os.getloadavg()[0]:.1f} |", flush=True)


if __name__ == "__main__":
    main()
