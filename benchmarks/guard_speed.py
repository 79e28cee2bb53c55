"""What guarding domain code costs: the simulator's hot loop and a GP run with local search, the
working tree against another commit, alternating in fresh processes, side by side in one run.

    python benchmarks/guard_speed.py [--base REV] [--repeats 5] [--instances BP-7 RNP-8 ...]

Every call into a domain's code is guarded (:func:`sinergy.model.language.fatal`): the simulator
by one ``try`` around a whole program, local search and applicable binding by a ``try`` around
each call (free unless it raises, since Python 3.11). Per instance of ``speed.py``: the programs
of a seeded run's fifth generation simulated ``--loops`` times (operator calls a CPU second), and
a seeded GP run of ``--generations`` generations with the domain's settings, local search on
(CPU seconds). Both trees must compute the same (the evaluations' digest); figures are medians
over ``--repeats`` of process CPU time (a process descheduled on a busy host loses none), with
the ratio new / base (above 1: the new tree is faster).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent

WORKER = r"""
import hashlib, json, sys, time, warnings
warnings.simplefilter("ignore")
sys.path.insert(0, sys.argv[1])
import speed
from dataclasses import replace
from sinergy.gp.run import Run
from sinergy.gp.settings import Settings
from sinergy.gp.simulator import Simulator
name, loops, generations = sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
enc, settings = speed.load(name)
programs = speed.sample(enc, settings)
sim = Simulator(enc)
calls = sum(speed.calls_of(enc, p) for p in programs) * loops
t = time.process_time()
for _ in range(loops):
    evals = [sim.evaluate(p) for p in programs]
sim_seconds = time.process_time() - t
gp = replace(Settings(**enc.task.domain.settings), seed=0, generations=generations)
t = time.process_time()
result = Run(enc, gp).run()
gp_seconds = time.process_time() - t
digest = hashlib.md5(repr([(e.fitness, e.length) for e in evals] + [result.program]).encode()).hexdigest()[:12]
print(json.dumps({"calls_per_s": calls / sim_seconds, "gp_seconds": gp_seconds, "digest": digest,
                  "evaluations": result.evaluations}))
"""


def measure(src: Path, name: str, loops: int, generations: int) -> dict:
    env = {**os.environ, "PYTHONPATH": str(src)}
    args = [sys.executable, "-c", WORKER, str(HERE), name, str(loops), str(generations)]
    out = subprocess.run(args, env=env, capture_output=True, text=True, check=False)
    if out.returncode != 0:
        raise SystemExit(f"{src}: {name} failed:\n{out.stderr}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--base", default="main", help="the commit to compare with (default main)")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--loops", type=int, default=20, help="times the sample is simulated per measure")
    ap.add_argument("--generations", type=int, default=10)
    ap.add_argument("--instances", nargs="+", default=["BP-7", "RNP-8", "gripper-prob05"])
    ap.add_argument("--base-src", type=Path, help="the base's src folder as it is (no worktree checked out)")
    args = ap.parse_args()
    rev = subprocess.run(["git", "rev-parse", "--short", args.base], cwd=REPO, capture_output=True, text=True)
    if rev.returncode != 0:
        raise SystemExit(f"unknown commit {args.base}")
    head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True, text=True)
    rows = []
    with tempfile.TemporaryDirectory(prefix="guard-speed-") as tmp:
        tree = Path(tmp) / "base"
        if args.base_src is None:
            subprocess.run(
                ["git", "worktree", "add", "--detach", "-q", str(tree), rev.stdout.strip()], cwd=REPO, check=True
            )
        base_src = args.base_src or tree / "src"
        try:
            for name in args.instances:
                runs: dict[str, list[dict]] = {"base": [], "new": []}
                for _ in range(args.repeats):  # alternating: the host's drift falls on both
                    runs["base"].append(measure(base_src, name, args.loops, args.generations))
                    runs["new"].append(measure(REPO / "src", name, args.loops, args.generations))
                same = len({r["digest"] for r in runs["base"] + runs["new"]}) == 1
                calls = {k: statistics.median(r["calls_per_s"] for r in v) for k, v in runs.items()}
                gp = {k: statistics.median(r["gp_seconds"] for r in v) for k, v in runs.items()}
                ratios = [n["calls_per_s"] / b["calls_per_s"] for b, n in zip(runs["base"], runs["new"])]
                rows.append(
                    f"| {name} | {'yes' if same else '**no**'} | {calls['base']:,.0f} | {calls['new']:,.0f}"
                    f" | {calls['new'] / calls['base']:.3f}× (pairs {min(ratios):.2f}–{max(ratios):.2f}) |"
                    f" {gp['base']:.2f} | {gp['new']:.2f} | {gp['base'] / gp['new']:.3f}× |"
                )
                print(rows[-1], flush=True)
        finally:
            if args.base_src is None:
                subprocess.run(["git", "worktree", "remove", "--force", str(tree)], cwd=REPO, check=False)
    print(
        f"\n`python benchmarks/guard_speed.py --base {args.base} --repeats {args.repeats}`: {rev.stdout.strip()} (base)"
        f" against {head.stdout.strip()} (new), alternating in fresh processes; CPU time, medians; load"
        f" {os.getloadavg()[0]:.1f}.\n\n| instance | same results | base calls/s | new calls/s | new / base |"
        " base GP s | new GP s | base / new |\n|---|---|---|---|---|---|---|---|\n" + "\n".join(rows)
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
