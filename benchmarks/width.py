"""Width-based search (sinergy.search) against the search it replaces, side by side in one run.

    python benchmarks/width.py [--seeds 3] [--time-limit 60] [--before /work/main/src]
        [--searches bfws alt-bfws ehc] [--pddl] [--pddl-searches alt-bfws] [--no-python]
        [--out benchmarks/results/search]

Cases: the Python domains written the README's way under tests/data/ (no hooks, no fitness of
their own: ``trucks_user.py`` with 4 trucks, 20 packages, 20 cities on a sparse road map, and
``blocks_user.py`` with 16 blocks) and, for Fast Downward lama-first, their PDDL twins. Every
run is ``sinergy solve DOMAIN PROBLEM --workers 1 --stop-at-first --time-limit T`` through
:func:`_peers.run_sinergy` (its own process group; wall time of the whole process), default
flags unless the configuration says otherwise. Configurations, run one after the other for every
seed so that a loaded spell of the machine falls on all of them: ``before`` (the sinergy of
``--before``, a source folder put first on PYTHONPATH: main's), ``after`` (this checkout's
defaults), then ``after --search NAME`` for each of ``--searches``; FD lama-first three times per
twin. With ``--pddl``, a handful of the shared IPC problems, before and after at their defaults
(the search there is unchanged: the same plans and evaluations are expected) and after with
each of ``--pddl-searches`` (on the three problems sinergy misses at 60 s, and the others).
Prints and writes ``DIR/width.md`` (command and load at its top, the load at each run in
``DIR/runs.csv``): per case and configuration, the solved seeds, the median wall time to the
first plan, the median first plan length, the median evaluations, and the median wall over
``after``'s.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import _peers as P  # benchmarks/_peers.py: the script's folder is on sys.path

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data"
PYTHON_CASES = [
    ("trucks-20 (Python)", DATA / "trucks_user.py", DATA / "trucks-user-20.pddl", DATA / "trucks-user.pddl"),
    ("blocks-16 (Python)", DATA / "blocks_user.py", DATA / "blocks-user-16.pddl", DATA / "blocks-user.pddl"),
]
PDDL_CASES = [
    "gripper/prob04.pddl",
    "logistics00/probLOGISTICS-6-0.pddl",
    "blocks/probBLOCKS-6-0.pddl",
    "depot/p03.pddl",
    "elevators-sat08-strips/p03.pddl",
    "sokoban-sat08-strips/p02.pddl",
    "depot/p05.pddl",
    "sokoban-sat08-strips/p04.pddl",
    "sokoban-sat08-strips/p05.pddl",
]
FIELDS = ["case", "config", "seed", "status", "seconds", "wall", "length", "evaluations", "peak_mb", "valid", "load"]


def run(domain: str, problem: Path, seed: int, limit: float, flags: list[str], src: Path) -> dict:
    """One sinergy run with ``src`` first on PYTHONPATH (which sinergy runs)."""
    old = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = str(src) + (os.pathsep + old if old else "")
    try:
        check = None
        if problem.parent.parent.name == "ipc":  # a PDDL case: VAL checks the plan
            check = lambda text: P.val_check(Path(domain), problem, text, 60.0)  # noqa: E731
        row = P.run_sinergy(domain, problem, seed, limit, ["--workers", "1", *flags], 30.0, 8000, check)
    finally:
        if old is None:
            del os.environ["PYTHONPATH"]
        else:
            os.environ["PYTHONPATH"] = old
    return row


def median(xs: list[float], digits: int = 2) -> str:
    return f"{statistics.median(xs):,.{digits}f}" if xs else "–"


def table(rows: list[dict], seeds: int) -> list[str]:
    out = [
        "| case | configuration | solved | wall to first plan (s, median) | first length (median) |"
        " evaluations (median) | wall / after's |",
        "|---|---|---|---|---|---|---|",
    ]
    cases = list(dict.fromkeys(r["case"] for r in rows))
    for case in cases:
        mine = [r for r in rows if r["case"] == case]
        configs = list(dict.fromkeys(r["config"] for r in mine))
        base = [float(r["wall"]) for r in mine if r["config"] == "after" and r["status"] == "solved"]
        for config in configs:
            rs = [r for r in mine if r["config"] == config]
            solved = [r for r in rs if r["status"] == "solved"]
            walls = [float(r["wall"]) for r in solved]
            lengths = [float(r["length"]) for r in solved if r.get("length") not in (None, "")]
            evals = [float(r["evaluations"]) for r in solved if r.get("evaluations") not in (None, "")]
            ratio = (
                f"{statistics.median(walls) / statistics.median(base):.2f}"
                if walls and base and config != "after"
                else "–"
            )
            out.append(
                f"| {case} | {config} | {len(solved)}/{len(rs)} | {median(walls)} | {median(lengths, 0)} |"
                f" {median(evals, 0)} | {ratio} |"
            )
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--before", type=Path, default=Path("/work/main/src"), help="the sinergy source to compare to")
    ap.add_argument("--searches", nargs="*", default=["bfws", "alt-bfws", "ehc"])
    ap.add_argument("--pddl", action="store_true", help="also a handful of the shared IPC problems")
    ap.add_argument("--no-python", action="store_true", help="not the Python cases (with --pddl: only the IPC ones)")
    ap.add_argument(
        "--pddl-all", action="store_true", help="with --pddl: every problem of the shared IPC selection, not a handful"
    )
    ap.add_argument("--no-before", action="store_true", help="with --pddl: not the --before sinergy on PDDL")
    ap.add_argument("--pddl-searches", nargs="*", default=["alt-bfws"])
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "search")
    args = ap.parse_args()
    after = ROOT / "src"
    started = time.time()
    load_start = P.load_average()
    log = P.RunLog(args.out / "runs.csv", FIELDS, resume=False)
    configs = [("before", args.before, []), ("after", after, [])]
    configs += [(f"after --search {s}", after, ["--search", s]) for s in args.searches]
    for case, domain, problem, twin in [] if args.no_python else PYTHON_CASES:
        for seed in range(args.seeds):
            for name, src, flags in configs:
                row = run(str(domain), problem, seed, args.time_limit, flags, src)
                row.update(case=case, config=name, seed=seed, load=P.load_average())
                print(f"{case} {name} seed {seed}: {P.said(row)} (load {row['load']})", flush=True)
                log.add(row)
            fd = P.run_fd(twin, problem, args.time_limit, 8000, True)
            fd.update(case=case, config="FD lama-first (PDDL twin)", seed=seed, load=P.load_average())
            print(f"{case} FD seed {seed}: {P.said(fd)}", flush=True)
            log.add(fd)
    if args.pddl:
        from sinergy.io.instances import find_shared

        shared = find_shared()
        if shared is None:
            print("width.py: shared benchmarks not found (set SINERGY_SHARED)", file=sys.stderr)
            return 2
        ipc = shared / "ipc"
        pddl_configs = [] if args.no_before else [("before", args.before, [])]
        pddl_configs.append(("after", after, []))
        pddl_configs += [(f"after --search {s}", after, ["--search", s]) for s in args.pddl_searches]
        cases = PDDL_CASES
        if args.pddl_all:
            cases = [
                f"{d.name}/{p.name}"
                for d in sorted(x for x in ipc.iterdir() if x.is_dir())
                for p in sorted(d.glob("*.pddl"))
                if "domain" not in p.name
            ]
        for rel in cases:
            problem = ipc / rel
            domain = problem.parent / "domain.pddl"
            for name, src, flags in pddl_configs:
                row = run(str(domain), problem, 0, args.time_limit, flags, src)
                row.update(case=rel, config=name, seed=0, load=P.load_average())
                print(f"{rel} {name}: {P.said(row)} (load {row['load']})", flush=True)
                log.add(row)
    log.close()
    head, machine = P.report_head("width.py", time.time() - started)
    text = [
        "# Width-based search against the search it replaces",
        "",
        head,
        "",
        machine,
        f"Load average (1 min) at the start {load_start}, at the end {P.load_average()} (each run's in runs.csv).",
        "",
        *table(log.rows, args.seeds),
        "",
    ]
    (args.out / "width.md").write_text("\n".join(text))
    print("\n".join(text))
    return 0


if __name__ == "__main__":
    sys.exit(main())
