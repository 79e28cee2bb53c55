"""How far past ``--time-limit`` the ``sinergy`` command ends, wall clock, from its process's
start to its exit, on every benchmark task the project reports on, for one or more source trees
side by side (this one and, say, main's).

    python benchmarks/time_limit_wall.py [--suite ipc --suite htg ...] [--limit 2] [--workers 1 --workers 2]
        [--mode plain --mode first] [--runs 1] [--tree src] [--tree /work/main/src] [--only KEY-PART]
        [--htg DIR]

The tasks are the harness's (``benchmarks/harness/tasks.py``): the shared IPC selection, the
paper's robot and briefcase instances in both formulations (the Python domain and its PDDL twin),
the many-goal briefcase series ``scale-bp``, the hard-to-ground sample ``htg`` (a checkout:
``--htg``, ``$SINERGY_HTG``, default ``/tmp/htg-full``; skipped when there is none), and ``large``:
the two hard-to-ground tasks whose reading and relaxed task are the largest the project has timed
(blocksworld of 1900 blocks, logistics of 1750 places in 2 cities). Each run is
``sinergy solve DOMAIN PROBLEM --time-limit T --workers W [--stop-at-first]`` as a fresh process
(with that tree on ``PYTHONPATH``). ``plain`` runs use their whole budget, so the limit ends every
one of them; ``first`` (``--stop-at-first``) runs that solve before T are listed but not counted.
It prints wall - T for every run, then per suite and tree the median and the largest of them and
how many passed T + 1 s, with the machine's load before and after: the overrun is absolute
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
sys.path.insert(0, str(ROOT))

from benchmarks.harness.tasks import SUITES, find_htg, htg_tasks, suite_tasks  # noqa: E402
from sinergy.io.instances import find_shared  # noqa: E402

LARGE = ("p-1900-2", "p-a1-c2-s1750-p10-t2-g1")
"""``large``: the hard-to-ground problems (by stem) with the slowest set-up measured."""


def tasks(suites: list[str], htg: Path | None) -> list[tuple[str, str, str, str]]:
    """(suite, key, domain, problem) of the harness's tasks in ``suites`` whose files are here."""
    shared = find_shared()
    out = []
    for suite in suites:
        if suite == "large":
            found = [t for t in htg_tasks(htg, None, LARGE, None)] if htg else []
        elif suite == "htg":
            found = htg_tasks(htg, None, None, None)
        elif shared is None:
            found = []
        else:
            found = suite_tasks(suite, shared, None, None, None, htg)
        out += [(suite, t.key, t.domain_arg, t.problem_arg) for t in found]
    return out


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
        how += ", re-check cut short" if "re-check was cut short" in lines[-1] else ""
    elif "(stopped: first-solution)" in lines[-1]:
        how = "solved"
    else:
        how = lines[-1][:80]
    return seconds, done.returncode, how


def summary(label: str, values: list[float], early: int) -> str:
    late = sum(v > 1.0 for v in values)
    if not values:
        return f"{label}: no run ended by the time limit ({early} --stop-at-first runs solved before T)"
    return (
        f"{label}: wall - T over the {len(values)} runs the time limit ended:"
        f" median {statistics.median(values):+.2f} s,"
        f" max {max(values):+.2f} s; past T + 1 s: {late} ({early} --stop-at-first runs solved before T, not counted)"
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--suite", choices=(*SUITES, "large"), action="append", help="default: all of them")
    ap.add_argument("--limit", type=float, action="append", help="--time-limit T (default: 2)")
    ap.add_argument("--workers", type=int, action="append", help="--workers W (default: 1 and 2)")
    ap.add_argument(
        "--mode", choices=("plain", "first"), action="append", help="first: --stop-at-first (default plain)"
    )
    ap.add_argument("--runs", type=int, default=1)
    ap.add_argument("--tree", action="append", help="a source tree (default: this repository's src)")
    ap.add_argument("--only", action="append", help="only the tasks whose key contains one of these")
    ap.add_argument("--htg", type=Path, help="the htg-domains checkout (default: $SINERGY_HTG, else /tmp/htg-full)")
    args = ap.parse_args()
    trees = args.tree or [str(ROOT / "src")]
    limits, workers, modes = args.limit or [2.0], args.workers or [1, 2], args.mode or ["plain"]
    htg = find_htg(args.htg) or find_htg(Path("/tmp/htg-full"))
    chosen = [
        t for t in tasks(args.suite or [*SUITES, "large"], htg) if not args.only or any(o in t[1] for o in args.only)
    ]
    print(f"load before: {' '.join(f'{x:.2f}' for x in os.getloadavg())} (1, 5, 15 min); htg: {htg}")
    print(f"{len(chosen)} tasks x --time-limit {limits} x --workers {workers} x {modes} x {args.runs} run(s)")
    overruns: dict[tuple[str, str], list[float]] = {}  # (suite, tree): wall - T of the runs the limit ended
    early: dict[tuple[str, str], int] = {}  # --stop-at-first runs that solved before T
    for suite, key, domain, problem in chosen:
        for limit in limits:
            for w in workers:
                for mode in modes:
                    for _ in range(args.runs):
                        for tree in trees:  # interleaved: the load drifts alike for every tree
                            seconds, status, how = wall(tree, domain, problem, limit, w, mode == "first")
                            if how == "solved":
                                early[suite, tree] = early.get((suite, tree), 0) + 1
                            else:
                                overruns.setdefault((suite, tree), []).append(seconds - limit)
                            print(f"  {key:58} T={limit:<3g} w={w} {mode:5} {tree:18} wall {seconds:6.2f} s"
                                  f"  wall-T {seconds - limit:+.2f} s  exit {status} ({how})", flush=True)  # fmt: skip
    for tree in trees:
        suites = dict.fromkeys(s for s, _, _, _ in chosen)
        for suite in suites:
            print(summary(f"{tree} {suite}", overruns.get((suite, tree), []), early.get((suite, tree), 0)))
        every = [v for s in suites for v in overruns.get((s, tree), [])]
        print(summary(f"{tree} all", every, sum(early.get((s, tree), 0) for s in suites)))
    print(f"load after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
