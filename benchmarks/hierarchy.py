"""Hierarchical solving against flat GP on the BRNP instances, with the same evaluation budget.

    python benchmarks/hierarchy.py [--instances BRNP-small BRNP-medium BRNP-large] [--seeds 10]
        [--budget small=100000 ...] [--time-limit 900] [--jobs 1] [--out benchmarks/results/hierarchy.md]
        [--resume]

For each built-in BRNP instance (``src/sinergy/instances/brnp-*.brnp``) and each seed 0 … seeds-1:

* **hierarchical**: :func:`sinergy.solving.hierarchy.solve_hierarchy` with the domain's levels and settings
  (delivery: 200 individuals; navigation: 25, moves before pushes), one island per GP run, at most
  the instance's evaluation budget in all and ``--time-limit`` seconds;
* **flat**: plain GP on the same lowest-level domain (move, push, put-in, take-out; its flat fitness),
  the domain's settings (200 individuals, tournaments of 7), one island, the same evaluation budget,
  going on 100 generations after its first solution, a program-size cap of 10 nodes per cell of the
  grid's width plus height per object (a plan visits every object and destination), and the same time limit.

Both plans are validated from the initial state (``validate_plan``), so "solved" means a valid plan.
The time limit is a safety net, set so that runs end by their evaluation budget; the report's
"how the runs ended" line says if one did not. Rows are appended to the CSV as runs end;
``--resume`` keeps the rows already there (same instance, method, seed and budget) and runs the rest.
Reported per instance and method: solved runs, median plan length (solved runs), median seconds and
evaluations (all runs), and for the hierarchy the GP runs, re-plans and failed refinements. Writes
the report to ``--out`` and one row per run to the CSV beside it.
"""

from __future__ import annotations

import argparse
import csv
import multiprocessing
import statistics
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import _peers as P  # benchmarks/_peers.py: the script's folder is on sys.path

from sinergy.compile import compile_task
from sinergy.domains.brnp import read_brnp
from sinergy.gp.encoding import make_encoding
from sinergy.gp.settings import Settings
from sinergy.io.domains import load_domain
from sinergy.io.instances import instance_path, load_instance
from sinergy.solving.hierarchy import solve_hierarchy
from sinergy.solving.planner import solve

ROOT = Path(__file__).resolve().parent.parent
BUDGETS = {"BRNP-small": 100_000, "BRNP-medium": 250_000, "BRNP-large": 250_000}


@dataclass
class Row:
    instance: str
    method: str
    seed: int
    solved: bool
    length: int | None
    seconds: float
    evaluations: int
    budget: int
    stopped: str
    gp_runs: int = 1
    replans: int = 0
    failures: int = 0
    first_generation: int | None = None


def run_one(job: tuple[str, str, int, int, float]) -> Row:
    instance, method, seed, budget, limit = job
    domain = load_domain("brnp")
    task = compile_task(domain, load_instance(instance, domain))
    start = time.perf_counter()
    if method == "hierarchical":
        s = solve_hierarchy(task, seed=seed, evaluations=budget, time_limit=limit)
        return Row(
            instance,
            method,
            seed,
            s.confirmed,
            len(s.plan) if s.confirmed else None,
            time.perf_counter() - start,
            s.evaluations,
            budget,
            s.stopped,
            s.runs,
            s.replans,
            s.failures,
        )
    m = read_brnp(instance_path(instance) or instance)
    width, height, objects = m.grid.width, m.grid.height, len(m.objects)
    settings = Settings(
        **domain.settings,
        seed=seed,
        generations=10**9,
        evaluations=budget,
        after_first=100,
        time_limit=limit,
        max_size=max(1000, 10 * (width + height) * objects),
    )
    solution = solve(make_encoding(task), settings, workers=1)
    r = solution.result
    return Row(
        instance,
        method,
        seed,
        solution.confirmed,
        len(solution.plan) if solution.confirmed else None,
        time.perf_counter() - start,
        r.evaluations,
        budget,
        r.stopped,
        first_generation=r.first_solution_generation,
    )


def _row(d: dict[str, str]) -> Row:
    def opt(x: str) -> int | None:
        return int(x) if x not in ("", "None") else None

    return Row(
        d["instance"],
        d["method"],
        int(d["seed"]),
        d["solved"] == "True",
        opt(d["length"]),
        float(d["seconds"]),
        int(d["evaluations"]),
        int(d["budget"]),
        d["stopped"],
        int(d["gp_runs"]),
        int(d["replans"]),
        int(d["failures"]),
        opt(d["first_generation"]),
    )


def _median(xs: list[float]) -> str:
    return (
        "–"
        if not xs
        else f"{statistics.median(xs):,.0f}"
        if statistics.median(xs) >= 100
        else f"{statistics.median(xs):.1f}"
    )


def report(rows: list[Row], instances: list[str], seeds: int, head: tuple[str, str], limit: float) -> str:
    lines = [
        "# Hierarchical solving against flat GP (BRNP)",
        "",
        head[0],
        "",
        head[1],
        "",
        f"Seeds 0-{seeds - 1} per instance and method (the solved column counts the runs made), the same"
        " evaluation budget for both (the budget column), at most"
        f" {limit:.0f} s per run, one island per GP run. Plans are validated from the initial state.",
        "",
        "| instance | budget | method | solved | median plan length (solved) | median s | median evaluations |"
        " GP runs (median) | re-plans (runs with any) | failed refinements (total) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for inst in instances:
        for method in ("hierarchical", "flat"):
            rs = sorted((r for r in rows if r.instance == inst and r.method == method), key=lambda r: r.seed)
            if not rs:
                continue
            solved = [r for r in rs if r.solved]
            hier = method == "hierarchical"
            lines.append(
                f"| {inst} | {rs[0].budget:,} | {method} | {len(solved)}/{len(rs)} |"
                f" {_median([r.length for r in solved if r.length is not None])} |"
                f" {_median([r.seconds for r in rs])} | {_median([r.evaluations for r in rs])} |"
                f" {_median([r.gp_runs for r in rs]) if hier else '1'} |"
                f" {sum(r.replans for r in rs) if hier else '–'} ({sum(1 for r in rs if r.replans) if hier else '–'}) |"
                f" {sum(r.failures for r in rs) if hier else '–'} |"
            )
    lines.append("")
    stops = sorted({(r.instance, r.method, r.stopped) for r in rows})
    counts = {k: sum(1 for r in rows if (r.instance, r.method, r.stopped) == k) for k in stops}
    lines.append("How the runs ended: " + "; ".join(f"{i} {m}: {s} ×{counts[(i, m, s)]}" for i, m, s in stops) + ".")
    return "\n".join(lines) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--instances", nargs="+", default=list(BUDGETS))
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--methods", nargs="+", default=["hierarchical", "flat"], choices=["hierarchical", "flat"])
    ap.add_argument("--budget", nargs="*", default=[], metavar="INSTANCE=N", help="evaluation budgets")
    ap.add_argument("--time-limit", type=float, default=900.0, help="seconds per run, a safety net (default 900)")
    ap.add_argument("--resume", action="store_true", help="keep the runs already in the CSV")
    ap.add_argument("--report-only", action="store_true", help="write the report from the CSV's runs, running nothing")
    ap.add_argument("--jobs", type=int, default=1, help="runs at the same time (default 1: timings undisturbed)")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "hierarchy.md"))
    args = ap.parse_args()
    budgets = dict(BUDGETS)
    for item in args.budget:
        name, _, n = item.partition("=")
        budgets[name if name.startswith("BRNP-") else f"BRNP-{name}"] = int(n)
    jobs = [
        (inst, method, seed, budgets[inst], args.time_limit)
        for inst in args.instances
        for method in args.methods
        for seed in range(args.seeds)
    ]
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    table = out.with_suffix(".csv")
    fields = list(Row.__dataclass_fields__)
    rows: list[Row] = []
    if (args.resume or args.report_only) and table.exists():
        with table.open() as f:
            rows = [_row(d) for d in csv.DictReader(f)]
        wanted = {j[:4] for j in jobs}
        rows = [r for r in rows if (r.instance, r.method, r.seed, r.budget) in wanted]
        done = {(r.instance, r.method, r.seed, r.budget) for r in rows}
        jobs = [j for j in jobs if j[:4] not in done]
        print(f"resuming: {len(rows)} runs kept, {len(jobs)} to run", file=sys.stderr)
    if args.report_only:
        jobs = []
    with table.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields)
        writer.writeheader()
        writer.writerows(asdict(r) for r in rows)
    t0 = time.perf_counter()
    with multiprocessing.get_context("fork").Pool(args.jobs) as pool:
        for row in pool.imap_unordered(run_one, jobs):
            rows.append(row)
            with table.open("a", newline="") as f:
                csv.DictWriter(f, fieldnames=fields).writerow(asdict(row))
            print(
                f"{row.instance} {row.method} seed {row.seed}: {'solved' if row.solved else 'not solved'}"
                f" length {row.length} {row.seconds:.1f} s {row.evaluations:,} evaluations ({row.stopped})"
                + (f", {row.gp_runs} GP runs, {row.replans} re-plans" if row.method == "hierarchical" else ""),
                file=sys.stderr,
                flush=True,
            )
    head = P.report_head("hierarchy.py", time.perf_counter() - t0)
    text = report(rows, args.instances, args.seeds, head, args.time_limit)
    out.write_text(text)
    sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
