"""How far past ``--time-limit`` the ``sinergy`` command ends, wall clock, from its process's
start to its exit, for one or more source trees side by side (this one and, say, main's).

    python benchmarks/time_limit_wall.py [--limit 5 --limit 10] [--workers 1 --workers 2]
        [--mode plain --mode first] [--runs 1] [--tree src] [--tree /work/main/src] [--only NAME]

Each run is ``sinergy solve DOMAIN PROBLEM --time-limit T --workers W [--stop-at-first]`` as a
fresh process (with that tree on ``PYTHONPATH``), over a spread of tasks the command cannot
solve within T, or whose set-up is slow: hard IPC tasks (depot, sokoban), hard-to-ground ones
whose reading and relaxed task are large (blocksworld and logistics with 500-2000 objects, from
``$SINERGY_HTG``, default ``/tmp/htg-full``), a briefcase with 50 goals (``$SINERGY_PF2``,
default ``/tmp/pf2``), a paper instance (BP-s50); tasks whose files are missing are skipped.
It prints wall - T for every run, then per tree the median and the largest of them (and
whether any passed T + 1 s), with the machine's load before and after: the overrun is absolute
seconds, and a loaded machine slows the start-up that the command's limit counts too.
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

HTG = Path(os.environ.get("SINERGY_HTG", "/tmp/htg-full"))
PF2 = Path(os.environ.get("SINERGY_PF2", "/tmp/pf2"))


def tasks(shared: Path | None) -> list[tuple[str, str, str]]:
    """(name, domain, problem) of the tasks whose files are here."""
    ipc = shared / "ipc" if shared is not None else None
    paper = shared / "paper" if shared is not None else None
    bw, lg = HTG / "blocksworld-large-simple" / "goal-2", HTG / "logistics-large-simple" / "goal-1"
    candidates: list[tuple[str, Path | None, Path | None]] = [
        ("depot-p05", ipc and ipc / "depot/domain.pddl", ipc and ipc / "depot/p05.pddl"),
        ("sokoban-p05", ipc and ipc / "sokoban-sat08-strips/domain.pddl", ipc and ipc / "sokoban-sat08-strips/p05.pddl"),  # noqa: E501
        ("bw-large-p500", bw / "domain.pddl", bw / "p-500-2.pddl"),
        ("bw-large-p1900", bw / "domain.pddl", bw / "p-1900-2.pddl"),
        ("log-large-s1000", lg / "domain.pddl", lg / "p-a1-c1-s1000-p10-t1-g1.pddl"),
        ("log-large-c2-s1750", lg / "domain.pddl", lg / "p-a1-c2-s1750-p10-t2-g1.pddl"),
        ("bp-adl-50-50", paper and paper / "domains/bp-adl.pddl", PF2 / "bp-adl-50-50-1.pddl"),
        ("paper-bp-s50", paper and paper / "domains/bp-adl.pddl", paper and paper / "bp-adl/bp-s50.pddl"),
    ]  # fmt: skip
    return [(n, str(d), str(p)) for n, d, p in candidates if d and p and d.is_file() and p.is_file()]


def wall(tree: str, domain: str, problem: str, limit: float, workers: int, first: bool) -> tuple[float, int, str]:
    """Seconds from the process's start to its exit, its exit status, and how it ended: ``limit``
    (the time limit ended the run, or passed before it began), ``solved`` (``--stop-at-first``:
    before the limit), or the summary line itself."""
    env = {**os.environ, "PYTHONPATH": tree}
    args = [sys.executable, "-m", "sinergy", "solve", domain, problem, "--time-limit", str(limit)]
    args += ["--workers", str(workers), "--no-progress", *(["--stop-at-first"] if first else [])]
    start = time.perf_counter()
    done = subprocess.run(args, env=env, capture_output=True, text=True, timeout=limit + 120)
    seconds = time.perf_counter() - start
    lines = done.stderr.strip().splitlines() or ["(nothing on stderr)"]
    if "(stopped: time-limit)" in lines[-1] or "passed before the run began" in lines[-1]:
        how = "limit" + ("" if done.stdout.strip() else ", no plan")
    elif "(stopped: first-solution)" in lines[-1]:
        how = "solved"
    else:
        how = lines[-1][:80]
    return seconds, done.returncode, how


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--limit", type=float, action="append", help="--time-limit T (default: 5 and 10)")
    ap.add_argument("--workers", type=int, action="append", help="--workers W (default: 1 and 2)")
    ap.add_argument("--mode", choices=("plain", "first"), action="append", help="first: --stop-at-first (default both)")
    ap.add_argument("--runs", type=int, default=1)
    ap.add_argument("--tree", action="append", help="a source tree (default: this repository's src)")
    ap.add_argument("--only", action="append", help="only the tasks of these names")
    args = ap.parse_args()
    trees = args.tree or [str(ROOT / "src")]
    limits, workers, modes = args.limit or [5.0, 10.0], args.workers or [1, 2], args.mode or ["plain", "first"]
    chosen = [t for t in tasks(find_shared()) if not args.only or t[0] in args.only]
    print(f"load before: {' '.join(f'{x:.2f}' for x in os.getloadavg())} (1, 5, 15 min)")
    print(f"{len(chosen)} tasks x --time-limit {limits} x --workers {workers} x {modes} x {args.runs} run(s)")
    overruns: dict[str, list[float]] = {tree: [] for tree in trees}  # the runs the time limit ended
    early: dict[str, int] = {tree: 0 for tree in trees}  # --stop-at-first runs that solved before T
    for name, domain, problem in chosen:
        for limit in limits:
            for w in workers:
                for mode in modes:
                    for _ in range(args.runs):
                        for tree in trees:  # interleaved: the load drifts alike for every tree
                            seconds, status, how = wall(tree, domain, problem, limit, w, mode == "first")
                            if how == "solved":
                                early[tree] += 1
                            else:
                                overruns[tree].append(seconds - limit)
                            print(f"  {name:18} T={limit:<4g} w={w} {mode:5} {tree:26} wall {seconds:6.2f} s"
                                  f"  wall-T {seconds - limit:+.2f} s  exit {status} ({how})", flush=True)  # fmt: skip
    for tree, values in overruns.items():
        if values:
            late = sum(v > 1.0 for v in values)
            print(f"{tree}: wall - T over the {len(values)} runs the time limit ended:"
                  f" median {statistics.median(values):+.2f} s, max {max(values):+.2f} s; past T + 1 s: {late}"
                  f" ({early[tree]} --stop-at-first runs solved before T, not counted)")  # fmt: skip
    print(f"load after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
