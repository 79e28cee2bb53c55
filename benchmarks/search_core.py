"""The search core against Fast Downward lama-first, from a harness sweep's ``runs.csv``.

    python -m benchmarks.search_core ratios benchmarks/results/search-core/runs.csv [--peer fd-lama-first]
    python -m benchmarks.search_core startup [--first 1] [--search auto]

``ratios``: per sinergy row, coverage, and on the instances it and the peer both solve the
median of sinergy's time to its first plan over the peer's (whole process, as the harness
measures it) and the median of its first plan's length over the peer's (with the quartiles).

``startup``: how much of a whole-process time is start-up (interpreter, imports, reading and
compiling the task, the relaxed task; writing and checking the plan) rather than the run (GP's
first population and the searches, from which the run's clock counts): for the first
``--first`` problems of each shared IPC domain, the wall of ``sinergy solve --workers 1
--stop-at-first`` against its ``--json`` ``seconds`` (the run itself, from the first
generation) and ``first_solution_seconds``; printed per problem with the load, then medians.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

from sinergy.io.instances import find_shared


def _quartiles(xs: list[float]) -> str:
    if len(xs) < 2:
        return f"{xs[0]:.2f}" if xs else "-"
    q = statistics.quantiles(xs, n=4)
    return f"{statistics.median(xs):.2f} (quartiles {q[0]:.2f}-{q[2]:.2f})"


def ratios(path: Path, peer: str) -> str:
    """The coverage and median ratios table (markdown) of every sinergy row of ``path``."""
    with path.open(newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["suite"] == "ipc"]
    by: dict[str, dict[tuple[str, str], dict[str, str]]] = defaultdict(dict)
    for r in rows:
        by[r["planner"]][(r["domain"], r["problem"])] = r
    tasks = sorted({(r["domain"], r["problem"]) for r in rows})
    theirs = by.get(peer, {})
    out = [
        f"| planner | solved of {len(tasks)} | both solve | first-plan time / {peer} (median) "
        f"| plan length / {peer} (median) | sinergy faster on |",
        "|---|---|---|---|---|---|",
    ]
    for planner in sorted(by, key=lambda p: (p == peer, p)):
        ours = by[planner]
        solved = [t for t in tasks if ours.get(t, {}).get("status") == "solved"]
        both = [t for t in solved if theirs.get(t, {}).get("status") == "solved"]
        time_ratio = [float(ours[t]["first_plan_s"]) / float(theirs[t]["first_plan_s"]) for t in both]
        length_ratio = [int(ours[t]["first_length"]) / max(int(theirs[t]["first_length"]), 1) for t in both]
        faster = sum(x < 1 for x in time_ratio)
        out.append(
            f"| {planner} | {len(solved)} | {len(both)} | {_quartiles(time_ratio)} | {_quartiles(length_ratio)} "
            f"| {faster} |"
        )
    return "\n".join(out)


def _load() -> float:
    return os.getloadavg()[0]


def startup(first: int, search: str) -> str:
    """Start-up against search time (markdown), measured now (see the module's docstring)."""
    shared = find_shared()
    if shared is None:
        sys.exit("shared/benchmarks not found (set SINERGY_SHARED)")
    ipc = Path(shared) / "ipc"
    lines = ["| problem | wall s | run s (--json seconds) | start-up s (wall - run) | start-up share | load |"]
    lines.append("|---|---|---|---|---|---|")
    shares, ups = [], []
    for domain in sorted(d for d in ipc.iterdir() if d.is_dir()):
        problems = sorted(p for p in domain.glob("*.pddl") if "domain" not in p.name)[:first]
        for problem in problems:
            with tempfile.TemporaryDirectory() as tmp:
                out = Path(tmp) / "run.json"
                cmd = [sys.executable, "-m", "sinergy", "solve", str(domain / "domain.pddl"), str(problem)]
                cmd += ["--workers", "1", "--stop-at-first", "--time-limit", "60", "--no-progress"]
                cmd += ["--search", search, "--json", str(out)]
                load = _load()
                start = time.perf_counter()
                subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
                wall = time.perf_counter() - start
                run = json.loads(out.read_text())["seconds"] if out.exists() else float("nan")
            up = wall - run
            if run == run:  # not nan: the run wrote its JSON
                shares.append(up / wall)
                ups.append(up)
            lines.append(
                f"| {domain.name}/{problem.stem} | {wall:.2f} | {run:.2f} | {up:.2f} | {up / wall:.0%} | {load:.1f} |"
            )
    lines.append(f"\nMedian start-up {statistics.median(ups):.2f} s, {statistics.median(shares):.0%} of the wall.")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.search_core", description=__doc__)
    sub = ap.add_subparsers(dest="what", required=True)
    r = sub.add_parser("ratios")
    r.add_argument("runs", type=Path)
    r.add_argument("--peer", default="fd-lama-first")
    s = sub.add_parser("startup")
    s.add_argument("--first", type=int, default=1)
    s.add_argument("--search", default="auto")
    args = ap.parse_args(argv)
    print(ratios(args.runs, args.peer) if args.what == "ratios" else startup(args.first, args.search))
    return 0


if __name__ == "__main__":
    sys.exit(main())
