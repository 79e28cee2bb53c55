"""What limits plain GP on large briefcase problems: generations, the program-size cap, or a
fitness plateau. Each configuration runs ``sinergy solve`` for the same wall budget.

    python benchmarks/bp_limits.py [--instances bp-s20 bp-s30 bp-m20 bp-m30] [--time-limit 120]
        [--seed 0] [--workers 2] [--out benchmarks/results/bp_limits.md]

Configurations, on ``shared/benchmarks/paper/bp-adl/INSTANCE.pddl``:

* ``goals, cap 1000``: the Python briefcase domain as it ships (unsatisfied goals, 1000 nodes);
* ``goals, cap 4000``: the same with programs up to 4000 nodes;
* ``hff, cap 1000``: the PDDL domain ``bp-adl.pddl`` with the relaxed-plan fitness.

No generation cap (the time limit ends a run). Per run: generations reached, evaluations per
second, the best fitness (open goals, or h_FF) at a quarter, half and all of the budget, and the
mean program size at the end against the cap — a population at the cap is bound by it, a best
fitness that stops falling is a plateau, a fitness still falling when time runs out is short of
generations.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

from sinergy.io.instances import find_shared

CONFIGS = {
    "goals, cap 1000": ("briefcase", []),
    "goals, cap 4000": ("briefcase", ["--max-size", "4000"]),
    "hff, cap 1000": ("paper/domains/bp-adl.pddl", ["--fitness", "hff"]),
}


def best_at(history: list[dict], seconds: float) -> float | None:
    seen = [h["best_fitness"] for h in history if h["seconds"] <= seconds]
    return seen[-1] if seen else None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--instances", nargs="+", default=["bp-s20", "bp-s30", "bp-m20", "bp-m30"])
    ap.add_argument("--time-limit", type=float, default=120.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results/bp_limits.md"))
    args = ap.parse_args()
    shared = find_shared()
    assert shared is not None, "shared/benchmarks not found: set SINERGY_SHARED"
    rows = []
    for name in args.instances:
        problem = shared / "paper" / "bp-adl" / f"{name}.pddl"
        for label, (domain, flags) in CONFIGS.items():
            domain_arg = str(shared / domain) if domain.endswith(".pddl") else domain
            with tempfile.TemporaryDirectory() as tmp:
                out = Path(tmp) / "run.json"
                cmd = [sys.executable, "-m", "sinergy", "solve", domain_arg, str(problem), "--seed", str(args.seed)]
                cmd += ["--workers", str(args.workers), "--time-limit", f"{args.time_limit:g}", "--stop-at-first"]
                cmd += ["--generations", "100000000", "--no-progress", "--json", str(out), *flags]
                subprocess.run(cmd, capture_output=True, text=True)
                data = json.loads(out.read_text())
            h, t = data["history"], data["seconds"]
            cap = int(flags[1]) if "--max-size" in flags else 1000
            marks = [best_at(h, t * f) for f in (0.25, 0.5, 1.0)]
            solved = f"yes, {data['first_solution_seconds']:.1f} s" if data["solved"] else "no"
            rows.append(
                f"| {name} | {label} | {solved} | {data['generations']:,} | {data['evaluations'] / t:,.0f} | "
                + " / ".join("-" if m is None else f"{m:g}" for m in marks)
                + f" | {h[-1]['mean_size']:.0f} of {cap} |"
            )
            print(rows[-1], flush=True)
    text = "\n".join(
        [
            f"`python benchmarks/bp_limits.py --time-limit {args.time_limit:g} --seed {args.seed}"
            f" --workers {args.workers} --instances {' '.join(args.instances)}`",
            "",
            "| instance | configuration | solved | generations | evals/s | best fitness at ¼ / ½ / all of the time"
            " | mean program size at the end |",
            "|---|---|---|---|---|---|---|",
            *rows,
            "",
        ]
    )
    print(text)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)


if __name__ == "__main__":
    main()
