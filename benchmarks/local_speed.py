"""Local-search speed: states a second of the best-first search, the working tree against
another commit, side by side in one run.

    python benchmarks/local_speed.py [--base REV] [--repeats 3] [--cases NAME ...] [--out FILE.md]

Per case, the best-first search of :mod:`sinergy.gp.local` (:meth:`LocalSearch.best_first`)
from the instance's initial state, with a fixed budget of states, in a fresh process for each
source tree: the working tree's ``src`` and ``--base``'s (checked out into a temporary git
worktree), alternating (base, new, base, new, …) so that the shared host's drift falls on
both. Time is the process's CPU time (one descheduled on a busy host loses none); figures are
medians over ``--repeats``. Both trees must run the identical search (the same
states evaluated, the same fitness reached, the same way: its digest); the table says whether
they did, so a ratio compares the same work.

The briefcase instances are ``scale.py``'s (``bp-m``: n objects, n locations, 5 briefcases),
generated into a temporary folder; the others are in ``shared/benchmarks`` (``SINERGY_SHARED``).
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

import scale

from sinergy.io.instances import find_shared

HERE = Path(__file__).resolve().parent
REPO = HERE.parent

# name: (domain, problem, fitness, state budget, search by the goal count)
CASES = {
    "bp-m100 (Python)": ("briefcase", "bp-m100", "goals", 300_000, False),
    "bp-m50 (Python)": ("briefcase", "bp-m50", "goals", 200_000, False),
    "bp-adl m30, goal count": ("bp-adl", "bp-m30", "hff", 100_000, True),
    "bp-adl m10, h_FF": ("bp-adl", "bp-m10", "hff", 4_000, False),
    "sokoban p05, h_FF": (
        "ipc/sokoban-sat08-strips/domain.pddl",
        "ipc/sokoban-sat08-strips/p05.pddl",
        "hff",
        3_000,
        False,
    ),
    "visitall problem20, h_FF": (
        "ipc/visitall-sat11-strips/domain.pddl",
        "ipc/visitall-sat11-strips/problem20.pddl",
        "hff",
        3_000,
        False,
    ),
    "gripper prob08, h_FF": ("ipc/gripper/domain.pddl", "ipc/gripper/prob08.pddl", "hff", 3_000, False),
}

WORKER = r"""
import hashlib, json, sys, time, warnings
warnings.simplefilter("ignore")
from sinergy.solving.load import load
from sinergy.gp.local import LocalSearch
from sinergy.gp.simulator import Simulator
domain, problem, fitness, budget, counted = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4]), sys.argv[5] == "1"
loaded = load(domain, problem)
local = LocalSearch(loaded.encoding, Simulator(loaded.encoding, fitness=fitness))
world = local.world
world.reset()
goal = local.exact if counted else None
start = (goal or local.goal).evaluate(world)[0]
facts = bytes(world.facts)
t = time.process_time()
found = local.best_first(facts, 0.0, start, budget, goal=goal)
seconds = time.process_time() - t
print(json.dumps({"seconds": seconds, "states": found.evaluations, "fitness": found.fitness, "solved": found.solved,
                  "length": len(found.steps), "digest": hashlib.md5(repr(found.steps).encode()).hexdigest()[:12]}))
"""


def resolve(domain: str, problem: str, shared: Path, generated: scale.Generated) -> tuple[str, str]:
    """The domain and problem arguments of a case (the briefcase instances generated)."""
    if problem.startswith("bp-m"):
        n = int(problem[4:])
        python, path = generated.sinergy(scale.FAMILIES["bp-m"], n, "python" if domain == "briefcase" else "pddl")
        return python, str(path)
    return str(shared / domain), str(shared / problem)


def measure(src: Path, args: list[str]) -> dict:
    env = {**os.environ, "PYTHONPATH": str(src)}
    out = subprocess.run([sys.executable, "-c", WORKER, *args], env=env, capture_output=True, text=True, check=False)
    if out.returncode != 0:
        raise SystemExit(f"{src}: {' '.join(args)} failed:\n{out.stderr}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--base", default="HEAD", help="the commit to compare with (default HEAD)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--cases", nargs="+", choices=list(CASES), default=list(CASES), metavar="NAME")
    ap.add_argument("--out", type=Path, help="also write the table here (markdown)")
    args = ap.parse_args()
    shared = find_shared()
    if shared is None:
        raise SystemExit("shared/benchmarks not found: set SINERGY_SHARED")
    base = subprocess.run(["git", "rev-parse", "--short", args.base], cwd=REPO, capture_output=True, text=True)
    if base.returncode != 0:
        raise SystemExit(f"unknown commit {args.base}")
    rev = base.stdout.strip()
    head = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True, text=True
    ).stdout.strip()
    dirty = subprocess.run(["git", "status", "--porcelain", "src"], cwd=REPO, capture_output=True, text=True).stdout
    new_name = f"{head}{' + changes' if dirty.strip() else ''}"
    rows = []
    with tempfile.TemporaryDirectory(prefix="local-speed-") as tmp:
        tree = Path(tmp) / "base"
        subprocess.run(["git", "worktree", "add", "--detach", "-q", str(tree), rev], cwd=REPO, check=True)
        try:
            generated = scale.Generated(Path(tmp) / "instances", shared / "paper", {})
            for name in args.cases:
                domain, problem, fitness, budget, counted = CASES[name]
                d, p = resolve(domain, problem, shared, generated)
                call = [d, p, fitness, str(budget), "1" if counted else "0"]
                runs: dict[str, list[dict]] = {"base": [], "new": []}
                for _ in range(args.repeats):
                    runs["base"].append(measure(tree / "src", call))
                    runs["new"].append(measure(REPO / "src", call))
                same = all(
                    {k: r[k] for k in ("states", "fitness", "digest")}
                    == {k: runs["base"][0][k] for k in ("states", "fitness", "digest")}
                    for r in runs["base"] + runs["new"]
                )
                rate = {k: statistics.median(r["states"] / r["seconds"] for r in v) for k, v in runs.items()}
                first = runs["new"][0]
                rows.append(
                    f"| {name} | {first['states']:,} | {first['fitness']:g}{' (solved)' if first['solved'] else ''} "
                    f"| {'yes' if same else '**no**'} | {rate['base']:,.0f} | {rate['new']:,.0f} "
                    f"| {rate['new'] / rate['base']:.2f}× |"
                )
                print(rows[-1], flush=True)
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(tree)], cwd=REPO, check=False)
    text = (
        f"`python benchmarks/local_speed.py --base {args.base} --repeats {args.repeats}`: best-first search from the"
        f" initial state, {rev} (base) against {new_name} (new), alternating in fresh processes; states a CPU second,"
        f" medians over {args.repeats} runs each.\n\n"
        "| case | states | fitness reached | identical search | base states/s | new states/s | new / base |\n"
        "|---|---|---|---|---|---|---|\n" + "\n".join(rows) + "\n"
    )
    print()
    print(text)
    if args.out:
        args.out.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
