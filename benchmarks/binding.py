"""The search's switches side by side in one run: argument binding (sinergy.gp.binding) × fitness
× local search (sinergy.gp.local) × goal-by-goal growth (sinergy.gp.growth).

    python benchmarks/binding.py [--seeds 3] [--time-limit 20] [--jobs 2] [--cases NAME ...]
        [--bindings paper applicable] [--local-search 0 500] [--growth 0 1] [--anytime]
        [--out benchmarks/results/binding]

Per case (the paper's Python and PDDL instances, the README-style gripper of ``tests/data``, the
30- and 50-object briefcase problems of ``shared/benchmarks/paper``) and configuration (binding ×
fitness × local search budget × growth), ``--seeds`` runs of one island in one process each (``--jobs``
at a time), stopping at the first plan or at the time limit (``--anytime``: at the time limit,
the run shortening its plan after the first), with the domain's recommended settings and no
generation cap: solved runs, the median seconds to the first plan, its median length (with
``--anytime`` also the median length of the best plan at the time limit), and the evaluations
per second. Every plan is re-simulated by sinergy (a solution is
reported only then) and, for PDDL files, checked by VAL. Writes ``runs.csv`` and ``NAME.md`` into
``--out DIR`` (NAME the folder's name). ``--bindings default`` is the domain's recommendation.
"""

from __future__ import annotations

import argparse
import csv
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path

from sinergy.check.val import val_validate
from sinergy.gp.settings import layered
from sinergy.io.instances import find_shared
from sinergy.model.plan import format_plan
from sinergy.solving.load import load
from sinergy.solving.planner import solve

SHARED = find_shared()
DATA = Path(__file__).resolve().parent.parent / "tests" / "data"


def _shared(path: str) -> str:
    assert SHARED is not None, "shared/benchmarks not found: set SINERGY_SHARED"
    return str(SHARED / path)


# name -> (domain, problem, encoding, fitnesses)
CASES: dict[str, tuple[str, str, str | None, tuple[str, ...]]] = {
    "BP-4": ("briefcase", "BP-4", None, ("goals",)),
    "BP-5": ("briefcase", "BP-5", None, ("goals",)),
    "BP-6": ("briefcase", "BP-6", None, ("goals",)),
    "BP-7": ("briefcase", "BP-7", None, ("goals",)),
    "2RNP-4 (argument)": ("two-robots", "2RNP-4", "argument", ("goals",)),
    "gripper-user-4": (str(DATA / "gripper_user.py"), str(DATA / "gripper-user-4.pddl"), None, ("goals",)),
    "gripper-user-20": (str(DATA / "gripper_user.py"), str(DATA / "gripper-user-20.pddl"), None, ("goals",)),
    "bp-adl bp-4": ("paper/domains/bp-adl.pddl", "paper/bp-adl/bp-4.pddl", None, ("goals", "hff")),
    "bp-adl bp-6": ("paper/domains/bp-adl.pddl", "paper/bp-adl/bp-6.pddl", None, ("goals", "hff")),
    "rnp-3.pddl": ("paper/domains/rnp.pddl", "paper/rnp/rnp-3.pddl", None, ("goals", "hff")),
    "2rnp-2.pddl": ("paper/domains/2rnp.pddl", "paper/2rnp/2rnp-2.pddl", None, ("goals", "hff")),
    **{f"RNP-{n}": ("robot", f"RNP-{n}", None, ("goals",)) for n in range(5, 9)},
    **{
        f"rnp-{n}.pddl": ("paper/domains/rnp.pddl", f"paper/rnp/rnp-{n}.pddl", None, ("goals", "hff"))
        for n in range(5, 9)
    },
    "2RNP-5": ("two-robots", "2RNP-5", None, ("goals",)),
    "2RNP-5 (argument)": ("two-robots", "2RNP-5", "argument", ("goals",)),
    "2rnp-5.pddl": ("paper/domains/2rnp.pddl", "paper/2rnp/2rnp-5.pddl", None, ("goals", "hff")),
    **{f"bp-{k} (Python)": ("briefcase", f"paper/bp-adl/bp-{k}.pddl", None, ("goals",)) for k in ("s30", "m30", "s50")},
    **{
        f"bp-adl bp-{k}": ("paper/domains/bp-adl.pddl", f"paper/bp-adl/bp-{k}.pddl", None, ("hff",))
        for k in ("s30", "m30")
    },
}


@dataclass
class Row:
    case: str
    binding: str
    fitness: str
    seed: int
    solved: bool
    seconds: float  # to the first plan (the whole run when unsolved)
    length: int | None
    evaluations: int
    evals_per_second: float
    val: str  # PDDL: VAL's verdict on the plan ("valid", "invalid ..."); "" otherwise
    error: str = ""
    local: int = 0  # Settings.local_search
    growth: int = 0  # Settings.growth
    best_length: int | None = None  # --anytime: the best plan's length at the time limit


Job = tuple[str, str, str, int, float, int, int, bool]
"""case, binding, fitness, seed, time limit, local search budget, growth, anytime."""


def run(job: Job) -> Row:
    case, binding, fitness, seed, limit, local, growth, anytime = job
    domain, problem, encoding, _ = CASES[case]
    pddl = domain.endswith(".pddl")
    if pddl:
        domain, problem = _shared(domain), _shared(problem)
    elif problem.endswith(".pddl"):  # a Python domain on a shared problem file
        problem = _shared(problem)
    try:
        loaded = load(domain, problem, encoding=encoding, binding=None if binding == "default" else binding)
        binding = loaded.encoding.binding
        settings = layered(
            loaded.domain.settings,
            seed=seed,
            fitness=fitness,
            time_limit=limit,
            stop_at_first=not anytime,
            islands=1,
            local_search=local,
            growth=growth,
        )
        settings = replace(settings, generations=None)
        solution = solve(loaded.encoding, settings)
    except Exception as error:  # reported, not fatal to the sweep
        why = f"{type(error).__name__}: {error}"
        return Row(case, binding, fitness, seed, False, 0.0, None, 0, 0.0, "", why, local, growth)
    r = solution.result
    verdict = ""
    if solution.confirmed and pddl:
        cost = solution.cost if loaded.task.has_costs else None
        check = val_validate(domain, problem, format_plan(solution.plan, cost))
        verdict = "valid" if check.valid else "invalid: " + check.report.splitlines()[0]
    seconds = r.first_solution_seconds if solution.confirmed and r.first_solution_seconds is not None else r.seconds
    return Row(
        case,
        binding,
        fitness,
        seed,
        solution.confirmed,
        seconds,
        r.first_solution_length if solution.confirmed else None,
        r.evaluations,
        r.evaluations / r.seconds if r.seconds > 0 else 0.0,
        verdict,
        local=local,
        growth=growth,
        best_length=len(solution.plan) if solution.confirmed and anytime else None,
    )


def _row(r: dict[str, str]) -> Row:
    """A row of runs.csv read back."""
    return Row(
        r["case"],
        r["binding"],
        r["fitness"],
        int(r["seed"]),
        r["solved"] == "True",
        float(r["seconds"]),
        int(r["length"]) if r["length"] not in ("", "None") else None,
        int(r["evaluations"]),
        float(r["evals_per_second"]),
        r["val"],
        r["error"],
        int(r.get("local") or 0),
        int(r.get("growth") or 0),
        int(r["best_length"]) if r.get("best_length") not in (None, "", "None") else None,
    )


def _median(xs: list[float], digits: int = 2) -> str:
    return f"{statistics.median(xs):.{digits}f}" if xs else "–"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--time-limit", type=float, default=20.0)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--cases", nargs="+", choices=list(CASES), default=list(CASES))
    ap.add_argument(
        "--bindings", nargs="+", choices=["paper", "applicable", "default"], default=["paper", "applicable"]
    )
    ap.add_argument("--local-search", nargs="+", type=int, default=[0], metavar="N", help="budgets (0: none)")
    ap.add_argument("--growth", nargs="+", type=int, default=[0], metavar="K", help="growth goals (0: none)")
    ap.add_argument(
        "--anytime", action="store_true", help="run to the time limit, and report the best plan's length too"
    )
    ap.add_argument("--out", default="benchmarks/results/binding", metavar="DIR")
    ap.add_argument("--resume", action="store_true", help="keep the runs of DIR/runs.csv, run the others")
    args = ap.parse_args()
    jobs = [
        (case, binding, fitness, seed, args.time_limit, local, growth, args.anytime)
        for case in args.cases
        for fitness in CASES[case][3]
        for binding in args.bindings
        for local in args.local_search
        for growth in args.growth
        for seed in range(args.seeds)
    ]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    rows: list[Row] = []
    path = out / "runs.csv"
    resumed = args.resume and path.exists()
    if resumed:  # the runs already made (of the cases asked for), as rows; only the others run
        with path.open() as f:
            rows = [_row(r) for r in csv.DictReader(f) if r["case"] in args.cases]
        done = {(r.case, r.fitness, r.seed, r.local, r.growth): r.binding for r in rows}

        def finished(job: Job) -> bool:
            binding = done.get((job[0], job[2], job[3], job[5], job[6]))
            return binding is not None and job[1] in ("default", binding)

        jobs = [j for j in jobs if not finished(j)]
    with path.open("a" if resumed else "w", newline="") as log, ProcessPoolExecutor(args.jobs) as pool:
        writer = csv.DictWriter(log, fieldnames=[f.name for f in fields(Row)])
        if not resumed:
            writer.writeheader()
        for i, row in enumerate(pool.map(run, jobs), 1):
            rows.append(row)
            writer.writerow(asdict(row))
            log.flush()
            state = "solved" if row.solved else ("ERROR " + row.error if row.error else "unsolved")
            what = f"{row.case} {row.binding} {row.fitness} ls{row.local} g{row.growth} seed {row.seed}"
            print(f"[{i}/{len(jobs)}] {what}: {state} {row.seconds:.2f} s {row.val}", file=sys.stderr, flush=True)
    lines = [
        f"`python benchmarks/binding.py --seeds {args.seeds} --time-limit {args.time_limit:g} --jobs {args.jobs}"
        f" --cases {' '.join(repr(c) if ' ' in c else c for c in args.cases)} --bindings {' '.join(args.bindings)}"
        f" --local-search {' '.join(map(str, args.local_search))} --growth {' '.join(map(str, args.growth))}"
        f"{' --anytime' if args.anytime else ''}`"
        f" — {len(jobs)} runs in {time.perf_counter() - start:.0f} s; one island per run, the domain's"
        " recommended settings, no generation cap, "
        + (
            "each run going on to its time limit after its first plan (best length: the plan at the end)."
            if args.anytime
            else "each run stopped at its first plan."
        ),
        "",
        "| case | fitness | binding | local search | growth | solved | median s to first plan | median first length"
        + (" | median best length" if args.anytime else "")
        + (" | median evaluations (whole run)" if args.anytime else " | median evaluations")
        + " | median evals/s | VAL |",
        "|---|---|---|---|---|---|---|---|---|---|---|" + ("---|" if args.anytime else ""),
    ]
    groups: dict[tuple[str, str, str, int, int], list[Row]] = {}
    for row in rows:
        groups.setdefault((row.case, row.fitness, row.binding, row.local, row.growth), []).append(row)
    for (case, fitness, binding, local, growth), rs in groups.items():
        ok = [r for r in rs if r.solved]
        checked = [r for r in ok if r.val]
        val = f"{sum(r.val == 'valid' for r in checked)}/{len(checked)}" if checked else "–"
        lines.append(
            f"| {case} | {fitness} | {binding} | {local or 'off'} | {growth or 'off'} | {len(ok)}/{len(rs)}"
            f" | {_median([r.seconds for r in ok])}"
            f" | {_median([float(r.length) for r in ok if r.length is not None], 0)}"
            + (
                f" | {_median([float(r.best_length) for r in ok if r.best_length is not None], 0)}"
                if args.anytime
                else ""
            )
            + f" | {_median([float(r.evaluations) for r in ok], 0)}"
            f" | {_median([r.evals_per_second for r in rs], 0)} | {val} |"
        )
    errors = [r for r in rows if r.error]
    if errors:
        lines += [
            "",
            "Errors:",
            *(f"- {r.case} {r.binding} {r.fitness} ls{r.local} g{r.growth} seed {r.seed}: {r.error}" for r in errors),
        ]
    text = "\n".join(lines) + "\n"
    (out / f"{out.name}.md").write_text(text)
    print(text)
    return 1 if any(r.val.startswith("invalid") for r in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
