"""The paper's briefcase experiments (Table 6): BP-1 … BP-7 over several seeds.

Prints, per instance: solved rate, median (min–max) first-solution generation beside the
paper's, median first and best plan length beside the optimum (where known) and Fast
Downward lama-first's length from the shared results, and median seconds.

    python benchmarks/paper_bp.py                       # 10 seeds, 200 x 1000, all cores
    python benchmarks/paper_bp.py --seeds 3 --instances BP-1 BP-4 --generations 500
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from sinergy.domains import load_domain
from sinergy.encoding import Encoding
from sinergy.evolution import Settings
from sinergy.instances import find_shared, load_instance
from sinergy.planner import solve
from sinergy.task import compile_task

PAPER_GENERATION = {"BP-1": 59, "BP-2": 42, "BP-3": 42, "BP-4": 66, "BP-5": 68, "BP-6": 136, "BP-7": None}


def one_run(instance: str, seed: int, settings: dict) -> dict:
    domain = load_domain("briefcase")
    task = compile_task(domain, load_instance(instance, domain))
    start = time.perf_counter()
    solution = solve(Encoding(task), Settings(seed=seed, **settings))
    seconds = time.perf_counter() - start
    result, plan, valid = solution.result, solution.plan, solution.confirmed
    return {
        "instance": instance,
        "seed": seed,
        "solved": bool(result.solved and valid),
        "first_generation": result.first_solution_generation,
        "first_length": result.first_solution_length,
        "best_length": len(plan) if valid else None,
        "evaluations": result.evaluations,
        "seconds": seconds,
        "first_seconds": next((h.seconds for h in result.history if h.best_solved), None),
    }


def peers() -> dict[str, dict]:
    """Optimal lengths (meta.json) and FD lama-first lengths (RESULTS.md) for the bp-adl files."""
    shared = find_shared()
    out: dict[str, dict] = {}
    if shared is None:
        return out
    meta = json.loads((shared / "paper" / "meta.json").read_text())
    for i in range(1, 8):
        out[f"BP-{i}"] = {"opt": meta.get(f"bp/bp-{i}", {}).get("opt_adl")}
    for line in (shared / "paper" / "RESULTS.md").read_text().splitlines():
        cells = [c.strip() for c in line.split("|")]
        if len(cells) > 5 and cells[2] == "bp-adl" and re.fullmatch(r"bp-\d", cells[1]):
            m = re.match(r"([\d.]+)s / (\d+)", cells[5])
            if m:
                out[f"BP-{cells[1][3:]}"].update(fd_seconds=float(m.group(1)), fd_length=int(m.group(2)))
    return out


def med(values: list, fmt: str = "{:.0f}") -> str:
    values = [v for v in values if v is not None]
    if not values:
        return "–"
    return fmt.format(statistics.median(values))


def span(values: list) -> str:
    values = [v for v in values if v is not None]
    if not values:
        return "–"
    return f"{statistics.median(values):.0f} ({min(values)}–{max(values)})"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--instances", nargs="*", default=[f"BP-{i}" for i in range(1, 8)])
    ap.add_argument("--population", type=int, default=200)
    ap.add_argument("--generations", type=int, default=1000)
    ap.add_argument("--time-limit", type=float, default=None, help="seconds per run")
    ap.add_argument("--stop-at-first", action="store_true")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--json", help="write every run as JSON here")
    args = ap.parse_args()
    settings = {
        "population": args.population,
        "generations": args.generations,
        "time_limit": args.time_limit,
        "stop_at_first": args.stop_at_first,
    }
    jobs = [(inst, seed) for inst in args.instances for seed in range(args.seeds)]
    runs: list[dict] = []
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        futures = [pool.submit(one_run, inst, seed, settings) for inst, seed in jobs]
        for n, fut in enumerate(as_completed(futures), 1):
            r = fut.result()
            runs.append(r)
            print(
                f"[{n}/{len(jobs)}] {r['instance']} seed {r['seed']}: solved={r['solved']}"
                f" gen={r['first_generation']} len={r['best_length']} {r['seconds']:.1f}s",
                file=sys.stderr,
            )
    if args.json:
        Path(args.json).write_text(json.dumps(runs, indent=1))
    peer = peers()
    print(
        f"# BP-1 … BP-7: {args.seeds} seeds, {args.population} x {args.generations}"
        f"{f', time limit {args.time_limit} s' if args.time_limit else ''}; wall {time.perf_counter() - t0:.0f} s\n"
    )
    print(
        "| instance | solved | first-solution gen, median (min–max) | paper | first len | best len | optimum |"
        " FD lama-first len (s) | median s | median s to first |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for inst in args.instances:
        rs = [r for r in runs if r["instance"] == inst]
        solved = [r for r in rs if r["solved"]]
        p = peer.get(inst, {})
        fd = f"{p['fd_length']} ({p['fd_seconds']} s)" if "fd_length" in p else "–"
        print(
            f"| {inst} | {len(solved)}/{len(rs)} | {span([r['first_generation'] for r in solved])} |"
            f" {PAPER_GENERATION.get(inst) or '–'} | {med([r['first_length'] for r in solved])} |"
            f" {med([r['best_length'] for r in solved])} | {p.get('opt') or '?'} | {fd} |"
            f" {med([r['seconds'] for r in rs], '{:.1f}')} | {med([r['first_seconds'] for r in solved], '{:.1f}')} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
