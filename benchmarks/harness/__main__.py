"""The peer harness: sinergy and every peer run the same way, on the same clock, limits and core.

    python -m benchmarks.harness --suite ipc [--domains gripper blocks] [--problems prob01] [--first N]
        [--planners sinergy fd-lama-first pl-alt-bfws1-ff lapkt-dual-bfws pyperplan ...]
        [--time-limit 60] [--memory-limit 4096] [--cpu 0] [--seeds 3]
        [--max-load 1.5] [--retries 2] [--load-wait 60] [--out DIR] [--resume] [--note TEXT]

(from the repository's root). Each run is a subprocess (sinergy as the ``sinergy`` command),
pinned to ``--cpu``, one at a time, killed with its process group at the time limit, under an
address-space cap (sinergy's modules compiled to bytecode once first, as an installed package
has them); every plan it writes is checked by VAL (by ``sinergy validate`` where VAL's parser
cannot read the problem file, the 100x100 grids and larger: the report says so); ``DIR/runs.csv``
gets a row per run as it ends and ``DIR/report.md`` (with its PNGs) is written at the end
(``--report-only``: only that, from the rows there). Planners (``--list``) that are not installed
are reported as missing.
``--suite paper-rnp`` / ``paper-bp`` / ``scale-bp`` (the many-goal briefcase series) / ``scale-grid``
(the series' grids, empty and with RNP-3's pockets, ``--grid-sizes 10 20 50 100 200 300 500``) /
``python-twins`` (the user-written Python domains of ``tests/data``) run sinergy on the Python
domain and on its PDDL twin; the peers run the PDDL.
``--suite htg --htg DIR`` samples the hard-to-ground collection (``--first N`` a family; skipped,
exit 0, when there is no checkout).
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
from pathlib import Path

from sinergy.io.instances import find_shared

from .planners import catalogue
from .report import write_report
from .runner import Limits
from .sweep import RunLog, SweepConfig, commit, sweep
from .tasks import SUITES, find_htg, suite_tasks

DEFAULT_PLANNERS = ["sinergy", "fd-lama-first", "pl-alt-bfws1-ff", "lapkt-dual-bfws", "pyperplan"]


def parse(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(
        prog="python -m benchmarks.harness", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--suite", nargs="+", default=["ipc"], choices=SUITES)
    ap.add_argument("--domains", nargs="+", help="ipc: only these domain folders; htg: these families")
    ap.add_argument(
        "--htg", type=Path, metavar="DIR", help="a checkout of abcorrea/htg-domains (else $SINERGY_HTG) for --suite htg"
    )
    ap.add_argument("--problems", nargs="+", help="only these problems (prob01; rnp-3 or 3)")
    ap.add_argument("--first", type=int, help="only the first N problems of each domain")
    ap.add_argument(
        "--grid-sizes", type=int, nargs="+", metavar="N", help="scale-grid: these sides (10 20 50 100 200 300 500)"
    )
    ap.add_argument("--planners", nargs="+", default=DEFAULT_PLANNERS, help="planner keys (see --list)")
    ap.add_argument("--list", action="store_true", help="list the planners, whether each is installed, and exit")
    ap.add_argument("--time-limit", type=float, default=60.0, help="wall seconds per run, the whole process (60)")
    ap.add_argument(
        "--memory-limit", type=int, default=4096, metavar="MB", help="address space per run (4096; 0: none)"
    )
    ap.add_argument("--cpu", type=int, default=0, help="the core every single-core run is pinned to (0)")
    ap.add_argument("--seeds", type=int, default=1, help="sinergy seeds 0..N-1 (the peers run once)")
    ap.add_argument("--max-load", type=float, default=1.5, help="redo a run started above this 1-minute load (1.5)")
    ap.add_argument("--retries", type=int, default=2, help="redos at most per run (2)")
    ap.add_argument("--load-wait", type=float, default=60.0, help="seconds to wait for the load before a run (60)")
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results/harness"), metavar="DIR")
    ap.add_argument("--resume", action="store_true", help="continue DIR's sweep (the same settings and commit only)")
    ap.add_argument("--keep-plans", action="store_true", help="copy every plan to DIR/plans/")
    ap.add_argument("--note", default="", help="a line for the report's head (e.g. what the sweep demonstrates)")
    ap.add_argument("--report-only", action="store_true", help="write DIR/report.md from DIR/runs.csv and exit")
    return ap.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    cores = os.cpu_count() or 1
    known = catalogue(cores)
    if args.list:
        for key, p in known.items():
            why = p.missing()
            print(f"{key:20} {'MISSING: ' + why if why else 'ok'} - {p.label}")
        return 0
    unknown = [p for p in args.planners if p not in known]
    if unknown:
        print(f"unknown planners: {' '.join(unknown)} (known: {' '.join(known)})", file=sys.stderr)
        return 2
    planners = [known[p] for p in args.planners]
    labels = {p.key: p.label for p in planners}
    if args.report_only:
        import csv

        with (args.out / "runs.csv").open(newline="") as f:
            rows = list(csv.DictReader(f))
        print(write_report(args.out, rows, labels, args.note))
        return 0
    shared = find_shared()
    if shared is None:
        print("shared/benchmarks not found (set SINERGY_SHARED)", file=sys.stderr)
        return 2
    htg = find_htg(args.htg)
    if "htg" in args.suite and htg is None:
        print("htg: no htg-domains checkout (give --htg DIR or set SINERGY_HTG): suite skipped", file=sys.stderr)
        if args.suite == ["htg"]:
            return 0
    tasks = [
        t
        for s in args.suite
        for t in suite_tasks(s, shared, args.domains, args.problems, args.first, htg, args.grid_sizes)
    ]
    if not tasks:
        print("no tasks: check --domains / --problems", file=sys.stderr)
        return 2
    limits = Limits(args.time_limit, args.memory_limit, (args.cpu,))
    config = SweepConfig(
        tuple(args.planners),
        tuple(t.key for t in tasks),
        args.time_limit,
        args.memory_limit,
        limits.cpus,
        args.seeds,
        args.max_load,
        commit(),
    )
    command = "python -m benchmarks.harness " + " ".join(
        shlex.quote(a) for a in (argv if argv is not None else sys.argv[1:])
    )
    versions = {p.key: (p.missing() and "missing: " + str(p.missing())) or p.version() for p in planners}
    log = RunLog(args.out, config, command, args.resume, versions)
    for p in planners:
        if not p.missing():
            p.prepare()  # sinergy's bytecode written, as an installed package has it
    try:
        rows = sweep(
            planners,
            tasks,
            limits,
            args.seeds,
            log,
            max_load=args.max_load,
            retries=args.retries,
            load_wait=args.load_wait,
            all_cores=Limits(args.time_limit, args.memory_limit, tuple(range(cores))),
            plans_dir=args.out / "plans" if args.keep_plans else None,
        )
    finally:
        log.close()
    print(write_report(args.out, rows, labels, args.note))
    print(json.dumps({"runs": len(rows), "solved": sum(r["status"] == "solved" for r in rows)}))
    return 1 if any(r["status"] == "invalid" for r in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
