"""Successor generation, this tree against a baseline tree, alternating in fresh processes, side by
side in one run: successors generated a CPU second, and the whole-process wall time of a search.

    python benchmarks/successor_speed.py --baseline /work/wt/merge/src [--repeats 5]
        [--problems depot/p05 ...] [--solves depot/p05 sokoban-sat08-strips/p05 ...]

Successors a second: per problem of the shared IPC selection (``ipc/<domain>/<problem>``), the
states of a seeded random walk (``--states``) are expanded as a search expands them — per PDDL
action, the lifted generator's candidates (:class:`sinergy.compile.successors.SuccessorGenerator`,
from each type's first object, as local search lists them) then the compiled body on each, the
world reset after each applied one — and the applied ones counted, over process CPU time. Both
trees must give the same successors (a digest of every successor's action and objects, in order).
Whole process: ``sinergy solve <domain> <problem> --workers 1 --search lama --stop-at-first
--time-limit 60`` wall time, and its plan length and evaluations (equal in both trees: the same
run). Figures are medians over ``--repeats``; the ratio is baseline / this tree (above 1: this
tree is faster). The baseline is a ``src`` folder with its compiled extensions built.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
IPC = Path(os.environ.get("SINERGY_BENCHMARKS", "/work/shared/benchmarks")) / "ipc"

WORKER = r"""
import hashlib, json, random, sys, time, warnings
warnings.simplefilter("ignore")
from sinergy.solving.load import load
from sinergy.compile.successors import SuccessorGenerator
domain, problem, n_states, loops = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
task = load(domain, problem).task
world = task.world()
ops = [(SuccessorGenerator(task, op.body.schema), task.body(op), tuple(task.objects(t)[0] for t in op.params))
       for op in task.operators if hasattr(op.body, "schema")]

def expand(facts):
    out = []
    for k, (gen, body, start) in enumerate(ops):
        world.reset(facts)
        for x in list(gen.candidates(world.facts, start)):
            if body(world, *x) is True:
                out.append((k, x, bytes(world.facts)))
                world.reset(facts)
            elif world.changes:
                world.reset(facts)
    return out

rng = random.Random(0)
states, facts = [], bytes(task.init)
while len(states) < n_states:  # a seeded random walk, restarted where it is stuck
    states.append(facts)
    children = expand(facts)
    facts = rng.choice(children)[2] if children else bytes(task.init)
digest = hashlib.md5()
t = time.process_time()
count = 0
for _ in range(loops):
    for s in states:
        children = expand(s)
        count += len(children)
        if _ == 0:
            digest.update(repr([(k, x) for k, x, _ in children]).encode())
seconds = time.process_time() - t
print(json.dumps({"per_s": count / seconds, "successors": count // loops, "digest": digest.hexdigest()[:12]}))
"""


def successors(src: Path, domain: Path, problem: Path, states: int, loops: int) -> dict:
    env = {**os.environ, "PYTHONPATH": str(src)}
    out = subprocess.run(
        [sys.executable, "-c", WORKER, str(domain), str(problem), str(states), str(loops)],
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    if out.returncode != 0:
        raise SystemExit(f"{src}: {problem} failed:\n{out.stderr}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def solve(src: Path, domain: Path, problem: Path) -> dict:
    env = {**os.environ, "PYTHONPATH": str(src)}
    args = [sys.executable, "-m", "sinergy", "solve", str(domain), str(problem)]
    args += ["--workers", "1", "--search", "lama", "--stop-at-first", "--time-limit", "60"]
    t = time.perf_counter()
    out = subprocess.run(args, env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t
    found = re.search(r"\(length (\d+)\), best plan length \d+[^;]*; ([\d,]+) evaluations", out.stdout + out.stderr)
    return {
        "wall": wall,
        "length": int(found.group(1)) if found else None,
        "evaluations": int(found.group(2).replace(",", "")) if found else None,
    }


def files(name: str) -> tuple[Path, Path]:
    folder, problem = name.split("/")
    return IPC / folder / "domain.pddl", IPC / folder / f"{problem}.pddl"


def _median(runs: list[dict], key: str) -> float:
    return statistics.median(r[key] for r in runs)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--baseline", type=Path, required=True, help="the baseline's src folder (extensions built)")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--states", type=int, default=200, help="states of the random walk expanded per measure")
    ap.add_argument("--loops", type=int, default=3, help="times those states are expanded per measure")
    ap.add_argument(
        "--problems",
        nargs="*",
        default=[
            "depot/p05",
            "sokoban-sat08-strips/p05",
            "visitall-sat11-strips/problem20",
            "logistics00/probLOGISTICS-6-1",
            "elevators-sat08-strips/p05",
        ],
    )
    ap.add_argument("--solves", nargs="*", default=["depot/p05", "sokoban-sat08-strips/p05"])
    args = ap.parse_args()
    here = REPO / "src"
    trees = {"branch": here, "baseline": args.baseline}
    print(f"branch: {here}  baseline: {args.baseline}  repeats: {args.repeats}  load: {os.getloadavg()}")
    print("\n| problem | successors/state | branch succ/s | baseline succ/s | ratio |")
    print("|---|---|---|---|---|")
    for name in args.problems:
        domain, problem = files(name)
        runs: dict[str, list[dict]] = {k: [] for k in trees}
        for _ in range(args.repeats):
            for key, src in trees.items():  # alternating
                runs[key].append(successors(src, domain, problem, args.states, args.loops))
        digests = {r["digest"] for rs in runs.values() for r in rs}
        if len(digests) != 1:
            raise SystemExit(f"{name}: the trees generate different successors ({digests})")
        b, a = _median(runs["branch"], "per_s"), _median(runs["baseline"], "per_s")
        per_state = runs["branch"][0]["successors"] / args.states
        print(f"| {name} | {per_state:.1f} | {b:,.0f} | {a:,.0f} | {b / a:.1f}x |", flush=True)
    print("\n| solve (lama, 1 worker) | plan length | evaluations | branch wall s | baseline wall s | ratio |")
    print("|---|---|---|---|---|---|")
    for name in args.solves:
        domain, problem = files(name)
        runs = {k: [] for k in trees}
        for _ in range(args.repeats):
            for key, src in trees.items():
                runs[key].append(solve(src, domain, problem))
        same = {(r["length"], r["evaluations"]) for rs in runs.values() for r in rs}
        if len(same) != 1:
            raise SystemExit(f"{name}: the trees' runs differ ({same})")
        length, evaluations = same.pop()
        b, a = _median(runs["branch"], "wall"), _median(runs["baseline"], "wall")
        print(f"| {name} | {length} | {evaluations} | {b:.2f} | {a:.2f} | {a / b:.1f}x |", flush=True)
    print(f"\nload after: {os.getloadavg()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
