"""Parse and compile time of large PDDL problems, and peak memory of a run on BP 50/50/1.

    python benchmarks/pddl_scale.py [--repeats 3] [--bp-time-limit 120] [--seeds 1]

Each measurement runs in a fresh process, so its peak RSS (``ru_maxrss``) is its own.

* ``parse``: reading the domain and the problem file (the ``pddl`` grammar on Lark, our checks);
  ``compile``: the integer-coded task, the encoding and the compiled action schemas;
  ``first eval``: one simulator built and one random program run. Instances: a generated
  ``visitall`` grid of 20,000 cells (shared IPC domain), and a generated briefcase problem with
  19,000 objects, 1,000 locations and 1 briefcase (20,001 objects; the paper's ``bp-adl`` domain).
* BP 50/50/1 (``shared/benchmarks/paper/bp-adl/bp-s50.pddl``, where Fast Downward's lama-first
  timed out at 120 s with 195 MB): sinergy on the PDDL domain, until the time limit.
"""

from __future__ import annotations

import argparse
import json
import random
import statistics
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

from sinergy.io.instances import find_shared


def visitall(n_rows: int, n_cols: int) -> str:
    cells = [f"c{r}-{c}" for r in range(n_rows) for c in range(n_cols)]
    conn = []
    for r in range(n_rows):
        for c in range(n_cols):
            for dr, dc in ((0, 1), (1, 0), (0, -1), (-1, 0)):
                rr, cc = r + dr, c + dc
                if 0 <= rr < n_rows and 0 <= cc < n_cols:
                    conn.append(f"(connected c{r}-{c} c{rr}-{cc})")
    return textwrap.dedent(f"""\
        (define (problem visitall-{n_rows}x{n_cols}) (:domain grid-visit-all)
        (:objects {" ".join(cells)} - place)
        (:init (at-robot c0-0) (visited c0-0) {" ".join(conn)})
        (:goal (and {" ".join(f"(visited {c})" for c in cells)})))
        """)


def briefcase(n_objects: int, n_locations: int, seed: int = 0) -> str:
    rng = random.Random(seed)
    objs = [f"o{i}" for i in range(1, n_objects + 1)]
    locs = [f"l{i}" for i in range(1, n_locations + 1)]
    init = [f"(at {o} {rng.choice(locs)})" for o in objs] + ["(at b1 l1)"]
    goal = [f"(at {o} {rng.choice(locs)})" for o in objs] + ["(at b1 l1)"]
    return textwrap.dedent(f"""\
        (define (problem bp-{n_objects}-{n_locations}) (:domain briefcase)
        (:objects {" ".join(objs)} - obj {" ".join(locs)} - location b1 - briefcase)
        (:init {" ".join(init)})
        (:goal (and {" ".join(goal)})))
        """)


CHILD = r"""
import json, random, resource, sys, time
from sinergy.io.domains import load_domain
from sinergy.io.instances import load_instance
from sinergy.gp.encoding import make_encoding
from sinergy.compile import compile_task
from sinergy.gp.simulator import Simulator
from sinergy.gp.programs import random_program
t0 = time.perf_counter()
domain = load_domain(sys.argv[1])
problem = load_instance(sys.argv[2], domain)
t1 = time.perf_counter()
task = compile_task(domain, problem)
enc = make_encoding(task)
t2 = time.perf_counter()
sim = Simulator(enc)
program = random_program(random.Random(0), enc, 6, full=False)
sim.evaluate(program)
t3 = time.perf_counter()
print(json.dumps({"parse": t1 - t0, "compile": t2 - t1, "first_eval": t3 - t2, "objects": len(task.names),
                  "facts": task.n_facts, "static": len(task.static_facts),
                  "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""

SOLVE = r"""
import json, resource, sys
from sinergy.io.domains import load_domain
from sinergy.io.instances import load_instance
from sinergy.gp.encoding import make_encoding
from sinergy.gp.settings import Settings
from sinergy.solving.planner import solve
from sinergy.compile import compile_task
domain = load_domain(sys.argv[1])
task = compile_task(domain, load_instance(sys.argv[2], domain))
s = solve(make_encoding(task), Settings(seed=int(sys.argv[4]), time_limit=float(sys.argv[3]), generations=10**6))
r = s.result
print(json.dumps({"solved": s.confirmed, "first_s": r.first_solution_seconds, "first_len": r.first_solution_length,
                  "best_len": len(s.plan) if s.confirmed else None, "generations": r.generations,
                  "fitness": r.evaluation.fitness, "facts": task.n_facts,
                  "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def child(script: str, *args: str) -> dict[str, float]:
    out = subprocess.run([sys.executable, "-c", script, *args], capture_output=True, text=True, check=True)
    result: dict[str, float] = json.loads(out.stdout.strip().splitlines()[-1])
    return result


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--bp-time-limit", type=float, default=120.0)
    ap.add_argument("--seeds", type=int, default=1)
    args = ap.parse_args()
    shared = find_shared()
    if shared is None:
        print("shared/benchmarks not found (set SINERGY_SHARED)", file=sys.stderr)
        return 2
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        cases = [
            ("visitall 100x200 (20,000 places)", shared / "ipc/visitall-sat11-strips/domain.pddl", visitall(100, 200)),
            ("briefcase 19,000 obj / 1,000 loc / 1 bc", shared / "paper/domains/bp-adl.pddl", briefcase(19_000, 1_000)),
        ]
        for name, domain, text in cases:
            problem = Path(tmp) / "problem.pddl"
            problem.write_text(text)
            runs = [child(CHILD, str(domain), str(problem)) for _ in range(args.repeats)]
            med = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
            rows.append((name, med, len(text)))
    print(f"Parse and compile, median of {args.repeats} fresh processes:\n")
    print(
        "| instance | file size | objects | state facts | static facts | parse s | compile s | first eval s"
        " | peak RSS MB |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for name, m, size in rows:
        print(
            f"| {name} | {size / 1e6:.1f} MB | {int(m['objects']):,} | {int(m['facts']):,} | {int(m['static']):,}"
            f" | {m['parse']:.2f} | {m['compile']:.2f} | {m['first_eval']:.3f} | {m['rss_mb']:.0f} |"
        )
    print(f"\nBP 50 obj / 50 loc / 1 bc (bp-adl/bp-s50.pddl), {args.bp_time_limit:g} s per run:\n")
    print("| seed | solved | s to first plan | first length | best length | generations | facts | peak RSS MB |")
    print("|---|---|---|---|---|---|---|---|")
    for seed in range(args.seeds):
        r = child(
            SOLVE,
            str(shared / "paper/domains/bp-adl.pddl"),
            str(shared / "paper/bp-adl/bp-s50.pddl"),
            str(args.bp_time_limit),
            str(seed),
        )
        first = f"{r['first_s']:.1f}" if r["first_s"] is not None else "-"
        print(
            f"| {seed} | {r['solved']} | {first} | {r['first_len']} | {r['best_len']} | {r['generations']}"
            f" | {r['facts']:,} | {r['rss_mb']:.0f} |"
        )
    print("\nFast Downward lama-first on bp-s50 (shared RESULTS.md): timeout at 120 s, 195 MB.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
