"""rnp-5…8 before and after, alternating: sinergy from two source trees (``--before``, ``--after``,
each with its C extensions built and its bytecode writable), on the Python robot domain and on its
PDDL twin, one run after the other in turn, pinned to one core; whole-process wall and CPU time
(user + system, to exit) per run, medians per instance, and the PDDL/Python ratios.

    python benchmarks/results/rnp-setup/ab.py --before /tmp/main-src --after src --reps 5 [--cpu 1]

(from the repository's root; the shared paper instances found as the harness finds them).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

PAPER = Path(os.environ.get("SINERGY_SHARED", "/work/shared/benchmarks")) / "paper"


def run(src: str, args: list[str], cpu: int, plan: Path) -> tuple[float, float]:
    """(wall, CPU) seconds of one ``sinergy solve`` with ``src`` first on the path."""
    env = dict(os.environ, PYTHONPATH=src)
    command = ["taskset", "-c", str(cpu), sys.executable, "-m", "sinergy", "solve", *args]
    command += ["--workers", "1", "--stop-at-first", "--no-progress", "--plan-file", str(plan)]
    start = time.perf_counter()
    proc = subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    if status != 0:
        raise SystemExit(f"{' '.join(args)} from {src}: exit status {status >> 8}")
    return time.perf_counter() - start, usage.ru_utime + usage.ru_stime


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--before", required=True)
    ap.add_argument("--after", required=True)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--cpu", type=int, default=1)
    ap.add_argument("--problems", nargs="+", default=["5", "6", "7", "8"])
    args = ap.parse_args()
    trees = {"before": args.before, "after": args.after}
    plan = Path(tempfile.mkdtemp()) / "plan"
    print("| instance | before: python | before: pddl | ratio | after: python | after: pddl | ratio | load |")
    print("|---|---|---|---|---|---|---|---|")
    for k in args.problems:
        forms = {
            "python": ["robot", f"RNP-{k}"],
            "pddl": [str(PAPER / "domains" / "rnp.pddl"), str(PAPER / "rnp" / f"rnp-{k}.pddl")],
        }
        runs: dict[tuple[str, str], list[tuple[float, float]]] = {}
        for _ in range(args.reps):
            for tree, src in trees.items():
                for form, cli in forms.items():
                    runs.setdefault((tree, form), []).append(run(src, cli, args.cpu, plan))
        cells = []
        for tree in trees:
            wall = {f: statistics.median(w for w, _ in runs[tree, f]) for f in forms}
            cpu = {f: statistics.median(c for _, c in runs[tree, f]) for f in forms}
            cells += [
                f"{wall['python']:.2f} s ({cpu['python']:.2f} cpu)",
                f"{wall['pddl']:.2f} s ({cpu['pddl']:.2f} cpu)",
                f"{wall['pddl'] / wall['python']:.2f}× ({cpu['pddl'] / cpu['python']:.2f}× cpu)",
            ]
        print(f"| rnp-{k} | {' | '.join(cells)} | {os.getloadavg()[0]:.1f} |", flush=True)


if __name__ == "__main__":
    main()
