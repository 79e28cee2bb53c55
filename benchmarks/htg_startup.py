"""What ``--fitness auto`` spends before the search starts on hard-to-ground tasks, side by side.

    python benchmarks/htg_startup.py --htg DIR [--repeats 3] [--states 8] [--tasks REL ...] [--out FILE.md]

Per task (``DIR``: a checkout of ``abcorrea/htg-domains``):

- **pre-test vs build**: the ground-size estimate (:func:`sinergy.heuristics.size.estimated_units`)
  against the ground relaxed task's build (:class:`sinergy.heuristics.ground.RelaxedTask`, refused
  past its cap, or built), wall seconds, median of ``--repeats``; the estimate and the build's
  verdict.
- **generation 1 scoring**: GP's initial population (the default settings, seed 0) scored by the
  fitness ``auto`` picks, with the evaluator's memo of estimates by state off and on
  (:data:`sinergy.heuristics.evaluator.MEMO_AFTER`): seconds, estimates computed, memo hits, and
  whether the two scorings agree program by program.
- **lifted early stop**: the lifted h_FF per state (ms, median over the initial state and the
  states of seeded random walks, each the median of ``--repeats``) popping the heap to the last
  goal (``stop_early = False``) and stopping once every fact left costs B - 1 or more; whether the
  values agree on every state.

Figures vary with the machine's load: the report's head gives ``uptime`` at the start and end.
"""

from __future__ import annotations

import argparse
import os
import random
import statistics
import sys
import time
import warnings
from pathlib import Path

from sinergy.errors import InputError
from sinergy.gp.local import LocalSearch
from sinergy.gp.run import Run
from sinergy.gp.settings import Settings
from sinergy.gp.simulator import Simulator
from sinergy.heuristics import evaluator as evaluator_module
from sinergy.heuristics.ground import MAX_UNITS, RelaxedTask
from sinergy.heuristics.lifted import LiftedRelaxation
from sinergy.heuristics.size import estimated_units
from sinergy.solving.load import load

TASKS = [
    "logistics-large-simple/goal-1/p-a1-c1-s1000-p10-t1-g1.pddl",
    "logistics-large-simple/goal-1/p-a1-c2-s1000-p10-t2-g1.pddl",
    "blocksworld-large-simple/goal-5/p-500-5.pddl",
    "blocksworld-large-simple/goal-2/p-1100-2.pddl",
    "rovers-large-simple/goal-2/p-r1-w1000-o1-1-g2.pddl",
    "childsnack-contents/parsize1-cham3/contentam1-p10.pddl",
]


def _timed(f):  # type: ignore[no-untyped-def]
    t = time.perf_counter()
    out = f()
    return time.perf_counter() - t, out


def pretest(task, repeats: int) -> tuple[float, int | None, float, str]:  # type: ignore[no-untyped-def]
    est = [_timed(lambda: estimated_units(task)) for _ in range(repeats)]
    builds = []
    verdict = ""
    for _ in range(repeats):

        def build() -> str:
            try:
                return f"built, {len(RelaxedTask(task).units):,} units after pruning"
            except InputError:
                return f"refused past {MAX_UNITS:,}"

        t, verdict = _timed(build)
        builds.append(t)
    return statistics.median(t for t, _ in est), est[0][1], statistics.median(builds), verdict


def generation_one(domain: str, problem: str, memo: bool) -> tuple[float, int, int, list[float]]:
    evaluator_module.MEMO_AFTER = 0.002 if memo else float("inf")
    enc = load(domain, problem).encoding
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        run = Run(enc, Settings(seed=0, fitness="auto"))
    run.population = run._initial()
    goal = run.simulator.goal
    t, _ = _timed(run._evaluate_population)
    computed = getattr(goal, "_computed", 0) + (len(goal._memo) if getattr(goal, "_memo", None) else 0)
    return t, computed, getattr(goal, "memo_hits", 0), [e.fitness for e in run.evals]


def early_stop(enc, n_states: int, repeats: int) -> tuple[float, float, bool]:  # type: ignore[no-untyped-def]
    task = enc.task
    local = LocalSearch(enc, Simulator(enc, fitness="goals"))
    rng = random.Random(0)
    states = [bytes(task.init)]
    while len(states) < n_states:
        facts, cost = bytes(task.init), 0.0
        for _ in range(rng.randrange(1, 6)):
            children = local.successors(facts, cost)
            if not children:
                break
            step, kept, cost, _ = rng.choice(children)
            facts = kept if kept is not None else bytes(local._at(facts, cost, (step,)).facts)
            states.append(facts)
    states = states[:n_states]
    goal = [f for _, _, fids in task.goal.groups for f in fids]
    early, full = LiftedRelaxation(task), LiftedRelaxation(task)
    full.stop_early = False
    times: dict[str, list[float]] = {"early": [], "full": []}
    same = True
    for s in states:
        each: dict[str, list[float]] = {"early": [], "full": []}
        values = {}
        for _ in range(repeats):  # in turn, so that the load falls on both alike
            for name, r in (("full", full), ("early", early)):
                t, values[name] = _timed(lambda r=r, s=s: r.h_add(s, goal, ff=True))
                each[name].append(t)
        same = same and values["early"] == values["full"]
        for name in times:
            times[name].append(statistics.median(each[name]))
    return statistics.median(times["full"]) * 1e3, statistics.median(times["early"]) * 1e3, same


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--htg", type=Path, default=os.environ.get("SINERGY_HTG"), help="htg-domains checkout")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--states", type=int, default=8, help="states for the lifted early-stop figures (8)")
    ap.add_argument("--tasks", nargs="+", default=TASKS)
    ap.add_argument("--out", type=Path)
    args = ap.parse_args(argv)
    if args.htg is None or not Path(args.htg).is_dir():
        print("no htg-domains checkout (--htg DIR or SINERGY_HTG): nothing to measure", file=sys.stderr)
        return 0
    lines = [
        f"`python benchmarks/htg_startup.py {' '.join(argv if argv is not None else sys.argv[1:])}`",
        "",
        f"load at start: `{os.popen('uptime').read().strip()}`",
        "",
        "| task | estimate (units) | estimate s | ground build s | build | ratio build/estimate |"
        " gen-1 s, memo off | gen-1 s, memo on | ratio | estimates off/on | memo hits | same fitness |"
        " lifted ms/state, full | early stop | ratio | same h |",
        "|---|---:|---:|---:|---|---:|---:|---:|---:|---|---:|---|---:|---:|---:|---|",
    ]
    for rel in args.tasks:
        problem = Path(args.htg) / rel
        if not problem.exists():
            print(f"{rel}: absent", file=sys.stderr)
            continue
        domain = problem.parent / "domain.pddl"
        enc = load(str(domain), str(problem)).encoding
        task = enc.task
        et, n, bt, verdict = pretest(task, args.repeats)
        lf, le, lsame = early_stop(enc, args.states, args.repeats)
        off = generation_one(str(domain), str(problem), memo=False)
        on = generation_one(str(domain), str(problem), memo=True)
        row = (
            f"| {rel} | {n:,} | {et:.3f} | {bt:.2f} | {verdict} | {bt / max(et, 1e-9):.0f} |"
            f" {off[0]:.2f} | {on[0]:.2f} | {off[0] / max(on[0], 1e-9):.1f} | {off[1]}/{on[1]} | {on[2]} |"
            f" {'yes' if off[3] == on[3] else 'NO'} | {lf:.1f} | {le:.1f} | {lf / max(le, 1e-9):.1f} |"
            f" {'yes' if lsame else 'NO'} |"
        )
        print(row, flush=True)
        lines.append(row)
    lines += ["", f"load at end: `{os.popen('uptime').read().strip()}`", ""]
    text = "\n".join(lines)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
