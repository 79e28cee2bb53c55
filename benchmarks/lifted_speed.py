"""Lifted against ground delete relaxation: build time and per-state h_FF / h_add / h_max cost,
side by side in one run.

    python benchmarks/lifted_speed.py [--states 20] [--repeats 3] [--htg DIR] [--out FILE.md]

Per task: the ground relaxed task (:class:`sinergy.gp.heuristics.RelaxedTask`, refused past its
size limit) and the lifted one (:class:`sinergy.heuristics.lifted.LiftedRelaxation`) are built,
then both evaluate the same states — the initial state and the states along seeded random walks
of applicable actions — each state ``--repeats`` times in turn (ground, lifted, ground, …), the
median kept; the table gives the median over the states of those per-state times (ms, CPU time
of this process) and the ratio ground / lifted. ``agree``: on how many states the two h_add
values are equal (they differ only where the ground relaxation keeps the atoms common to the
alternatives of an ``or`` / ``exists``, where the lifted one is exact, hence larger).

The tasks: the largest problem of each folder of the shared IPC selection, rnp-8 and bp-7 of
the paper's PDDL; ``--htg DIR`` (a checkout of ``abcorrea/htg-domains``) adds some of the
hard-to-ground collection's instances, where only the lifted relaxation exists.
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

from sinergy.gp.heuristics import RelaxedTask
from sinergy.gp.local import LocalSearch
from sinergy.gp.simulator import Simulator
from sinergy.heuristics.lifted import LiftedRelaxation
from sinergy.io.instances import find_shared
from sinergy.solving.load import load

HTG = [
    "logistics-large-simple/goal-1/domain.pddl logistics-large-simple/goal-1/p-a1-c1-s1000-p10-t1-g1.pddl",
    "logistics-large-simple/goal-3/domain.pddl logistics-large-simple/goal-3/p-a1-c2-s2000-p10-t2-g3.pddl",
    "blocksworld-large-simple/goal-2/domain.pddl blocksworld-large-simple/goal-2/p-500-2.pddl",
    "blocksworld-large-simple/goal-2/domain.pddl blocksworld-large-simple/goal-2/p-1100-2.pddl",
    "rovers-large-simple/goal-2/domain.pddl rovers-large-simple/goal-2/p-r1-w1000-o1-1-g2.pddl",
    "childsnack-contents/parsize1-cham3/domain.pddl childsnack-contents/parsize1-cham3/contentam1-p10.pddl",
    "visitall-multidimensional/3-dim-visitall-CLOSE-g1/domain.pddl"
    " visitall-multidimensional/3-dim-visitall-CLOSE-g1/p9.pddl",
    "organic-synthesis-alkene/domain.pddl organic-synthesis-alkene/p10.pddl",
]


def cases(shared: Path, htg: Path | None) -> list[tuple[str, Path, Path]]:
    out = []
    for folder in sorted((shared / "ipc").iterdir()):
        problems = sorted(
            (p for p in folder.glob("*.pddl") if "domain" not in p.name),
            key=lambda p: (len(p.name), p.name),
        )
        if problems:
            out.append((f"{folder.name} {problems[-1].stem}", folder / "domain.pddl", problems[-1]))
    paper = shared / "paper"
    out.append(("rnp-8", paper / "domains/rnp.pddl", paper / "rnp/rnp-8.pddl"))
    out.append(("bp-adl bp-7", paper / "domains/bp-adl.pddl", paper / "bp-adl/bp-7.pddl"))
    for line in HTG if htg else ():
        domain, problem = (htg / x for x in line.split())  # type: ignore[operator]
        if problem.exists():
            out.append((f"htg {problem.relative_to(htg).parts[0]} {problem.stem}", domain, problem))
    return out


def states(task_loaded, n: int, seed: int) -> list[bytes]:
    """The initial state and the last states of ``n - 1`` random walks (1-14 steps), each step
    one of the first 50 applicable actions (the world is reset for each action tried, and a
    hard-to-ground task's state has millions of facts: only the chosen child is copied)."""
    enc = task_loaded.encoding
    local = LocalSearch(enc, Simulator(enc, fitness="goals"))
    rng = random.Random(seed)
    out = [bytes(enc.task.init)]
    while len(out) < n:
        facts = out[0]
        for _ in range(rng.randrange(1, 15)):
            chosen = None
            for seen, _step in enumerate(local._applied(facts, 0.0, {}), 1):
                if rng.randrange(seen) == 0:
                    chosen = bytes(local.world.facts)
                if seen == 50:
                    break
            if chosen is None:
                break
            facts = chosen
        out.append(facts)
    return out


def timed(f, *args, **kwargs) -> tuple[float, float]:
    t = time.process_time()
    value = f(*args, **kwargs)
    return time.process_time() - t, value


def measure(name: str, domain: Path, problem: Path, n: int, repeats: int) -> list[str]:
    t0 = time.process_time()
    loaded = load(str(domain), str(problem))
    task = loaded.encoding.task
    compile_s = time.process_time() - t0
    try:
        ground_s, ground = timed(RelaxedTask, task)
    except Exception as error:  # refused: too large
        ground, ground_s = None, time.process_time() - t0 - compile_s
        print(f"  {name}: ground refused ({str(error)[:80]})", file=sys.stderr)
    goals = [f for _, _, fids in task.goal.groups for f in fids]
    t = time.process_time()
    lifted = LiftedRelaxation(task)
    lifted._program(goals)  # the rules' code, generated for the goal's predicates on first use
    lifted_s = time.process_time() - t
    per: dict[str, list[float]] = {k: [] for k in ("g_ff", "l_ff", "g_add", "l_add", "l_max")}
    agree = 0
    for facts in states(loaded, n, seed=1):
        runs: dict[str, list[float]] = {k: [] for k in per}
        for _ in range(repeats):
            if ground is not None:
                runs["g_ff"].append(timed(ground.h_add, facts, goals, ff=True)[0])
                runs["g_add"].append(timed(ground.h_add, facts, goals)[0])
            runs["l_ff"].append(timed(lifted.h_add, facts, goals, ff=True)[0])
            runs["l_add"].append(timed(lifted.h_add, facts, goals)[0])
            runs["l_max"].append(timed(lifted.h_max, facts, goals)[0])
        for k, v in runs.items():
            if v:
                per[k].append(statistics.median(v))
        if ground is not None:
            agree += ground.h_add(facts, goals) == lifted.h_add(facts, goals)

    def ms(key: str) -> str:
        return f"{statistics.median(per[key]) * 1000:.2f}" if per[key] else "—"

    def ratio(a: str, b: str) -> str:
        if not per[a] or not per[b]:
            return "—"
        return f"{statistics.median(per[a]) / max(statistics.median(per[b]), 1e-9):.2f}"

    ground_build = f"{ground_s:.2f}" if ground is not None else f"refused ({ground_s:.1f})"
    agreed = f"{agree}/{n}" if ground is not None else "—"
    return [name, f"{compile_s:.2f}", ground_build, f"{lifted_s:.3f}", ms("g_ff"), ms("l_ff"), ratio("g_ff", "l_ff"),
            ms("g_add"), ms("l_add"), ratio("g_add", "l_add"), ms("l_max"), agreed]  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--states", type=int, default=20)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--htg", type=Path, help="a checkout of abcorrea/htg-domains")
    parser.add_argument("--only", nargs="*", help="the tasks whose name contains one of these")
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    shared = find_shared()
    assert shared is not None, "shared/benchmarks not found: set SINERGY_SHARED"
    header = ["task", "load s", "ground build s", "lifted build s", "ground h_FF ms", "lifted h_FF ms",
              "ground/lifted", "ground h_add ms", "lifted h_add ms", "ground/lifted", "lifted h_max ms",
              "h_add agree"]  # fmt: skip
    rows = []
    for name, domain, problem in cases(shared, args.htg):
        if args.only and not any(x in name for x in args.only):
            continue
        row = measure(name, domain, problem, args.states, args.repeats)
        print(" | ".join(row), file=sys.stderr)
        rows.append(row)
    load_avg = os.getloadavg()
    lines = [
        "# Lifted vs ground delete relaxation: build and per-state cost",
        "",
        "```",
        "python " + " ".join([Path(sys.argv[0]).as_posix(), *sys.argv[1:]]),
        "```",
        "",
        f"Load average at the end: {load_avg[0]:.2f} {load_avg[1]:.2f} {load_avg[2]:.2f} (2 cores, shared host).",
        f"Per state: median of {args.repeats} runs; per task: median over {args.states} states (the initial"
        " state and random-walk states, seed 1). CPU time of one process.",
        "",
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
        *("| " + " | ".join(r) + " |" for r in rows),
        "",
    ]
    text = "\n".join(lines)
    print(text)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text)


if __name__ == "__main__":
    main()
