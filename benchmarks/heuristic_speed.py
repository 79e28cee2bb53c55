"""Per-state cost of h_FF and h_add: the pure-Python reference against the compiled core, side by side.

    python benchmarks/heuristic_speed.py [--states 40] [--runs] [--seeds 3] [--only NAME ...] [--out FILE]

On the largest problem (by file size) of each shared IPC domain and on rnp-5…8.pddl: the
relaxed task is built once (its build time reported, the compiled core's share apart), then
random walks from the initial state (0-40 applicable actions, seeded) give the states, and on
each state the reference (:class:`sinergy.heuristics.ground.Reference`, the Python loop the
heuristics ran on before the core) and the core (:mod:`sinergy.heuristics._relaxed`) are timed
in turn, each call repeated until it has taken 2 ms, the fastest of :data:`ROUNDS` such turns
kept (the machine is shared); the values, helpful facts and relaxed plans
of the two are checked equal on every state. Reported: medians over the states in µs, and the
ratio reference / core. Written to ``benchmarks/results/speed/heuristics.md`` (``--out``).

``--runs``: also the whole-process wall time to a first plan of ``sinergy solve robot RNP-N``
(the Python robot domain) against ``sinergy solve rnp.pddl rnp-N.pddl`` (PDDL, h_FF through the
core), N = 5…8, ``--stop-at-first --workers 1``, seeds 0…``--seeds``-1, medians; and where the
PDDL run's time goes: reading and compiling the problem, building the relaxed task.
"""

from __future__ import annotations

import argparse
import os
import random
import statistics
import subprocess
import sys
import time
from pathlib import Path

from sinergy.gp.local import LocalSearch
from sinergy.gp.simulator import Simulator
from sinergy.heuristics import evaluator as evaluator_module
from sinergy.heuristics.evaluator import HeuristicEvaluator, state_key
from sinergy.heuristics.goals import GoalEvaluator
from sinergy.heuristics.ground import ADD, FF, RelaxedTask, compiled_core
from sinergy.io.instances import find_shared
from sinergy.solving.load import load

SHARED = Path(find_shared() or "/work/shared/benchmarks")
IPC = SHARED / "ipc"
PAPER = SHARED / "paper"


ROUNDS = 5
"""Each state's timings are the fastest of this many, the reference and the core in turn."""


def tasks() -> list[tuple[str, Path, Path]]:
    """(name, domain, problem): the largest problem of each IPC domain, then rnp-5…8."""
    out = []
    for folder in sorted(p for p in IPC.iterdir() if p.is_dir()):
        problems = [p for p in folder.glob("*.pddl") if "domain" not in p.name]
        if problems and (folder / "domain.pddl").exists():
            largest = max(problems, key=lambda p: (p.stat().st_size, p.name))
            out.append((f"{folder.name}/{largest.stem}", folder / "domain.pddl", largest))
    for n in range(5, 9):
        out.append((f"rnp-{n}", PAPER / "domains" / "rnp.pddl", PAPER / "rnp" / f"rnp-{n}.pddl"))
    return out


def walks(local: LocalSearch, n: int, rng: random.Random) -> list[bytes]:
    world = local.world
    out = []
    for _ in range(n):
        world.reset()
        state, cost = bytes(world.facts), world.cost
        for _ in range(rng.randrange(41)):
            children = local.successors(state, cost)
            if not children:
                break
            _, state, cost, _ = rng.choice(children)
        out.append(state)
    return out


def per_call(fn, *args) -> float:
    """Seconds per call of ``fn(*args)``, repeated until 2 ms have passed."""
    calls, start = 0, time.perf_counter()
    while True:
        fn(*args)
        calls += 1
        spent = time.perf_counter() - start
        if spent > 0.002:
            return spent / calls


def measure(name: str, domain: Path, problem: Path, n_states: int) -> dict:
    loaded = load(str(domain), str(problem))
    t = time.perf_counter()
    relaxed = RelaxedTask(loaded.task, compiled=False)
    build = time.perf_counter() - t
    core_class = compiled_core()
    if core_class is None:
        raise SystemExit("the compiled core is not built: python setup.py build_ext --inplace")
    t = time.perf_counter()
    core = core_class(*relaxed.tables.arguments())
    core_build = time.perf_counter() - t
    reference = relaxed.reference
    goals = [f for _, _, fids in loaded.task.goal.groups for f in fids]
    local = LocalSearch(loaded.encoding, Simulator(loaded.encoding, fitness="goals"))
    times: dict[tuple[str, int], list[float]] = {(w, k): [] for w in ("ref", "core") for k in (ADD, FF)}
    for state in walks(local, n_states, random.Random(0)):
        for kind in (ADD, FF):
            got = [(h := set(), p := set(), impl.evaluate(state, goals, kind, h, p)) for impl in (reference, core)]
            assert got[0] == got[1], f"{name}: the core and the reference differ"
            # the two in turn, ROUNDS times, the fastest of each kept: the machine is shared
            ref, fast = [], []
            for _ in range(ROUNDS):
                ref.append(per_call(reference.evaluate, state, goals, kind))
                fast.append(per_call(core.evaluate, state, goals, kind))
            times["ref", kind].append(min(ref))
            times["core", kind].append(min(fast))
    search, key = in_search(loaded.task, walks(local, n_states, random.Random(0)))
    med = {key: statistics.median(v) * 1e6 for key, v in times.items()}
    med["search"], med["key"] = search, key
    return {
        "name": name, "units": len(relaxed.units), "facts": relaxed.tables.n_facts, "build": build,
        "core_build": core_build, "core_bytes": core.nbytes(), "med": med,
    }  # fmt: skip


def in_search(task, states: list[bytes]) -> tuple[float, float]:
    """Medians in µs over ``states``: the fitness h_FF as a search asks it
    (:meth:`HeuristicEvaluator.evaluate` through the compiled core: the goal test, the estimate,
    the call's own overhead; its memo off) and the memo key it adds once the memo is on
    (:func:`state_key`); each the fastest of :data:`ROUNDS` turns."""
    saved = evaluator_module.MEMO_AFTER
    evaluator_module.MEMO_AFTER = float("inf")  # every call an estimate
    try:
        fitness = HeuristicEvaluator(task, "hff", GoalEvaluator(task.goal))
        world = task.world()
        search, key = [], []
        for state in states:
            world.reset(state, 0.0)
            search.append(min(per_call(fitness.evaluate, world) for _ in range(ROUNDS)))
            key.append(min(per_call(state_key, state) for _ in range(ROUNDS)))
    finally:
        evaluator_module.MEMO_AFTER = saved
    return statistics.median(search) * 1e6, statistics.median(key) * 1e6


def first_plan_seconds(args: list[str], seed: int) -> tuple[float, bool]:
    cmd = [sys.executable, "-m", "sinergy", "solve", *args, "--stop-at-first", "--workers", "1", "--seed", str(seed)]
    t = time.perf_counter()
    proc = subprocess.run([*cmd, "--no-progress"], capture_output=True, text=True, timeout=600)
    return time.perf_counter() - t, proc.returncode == 0 and "; cost" in proc.stdout


def phases(n: int) -> tuple[float, float, float]:
    """In this process: seconds to load (read, compile) robot RNP-``n`` and rnp-``n``.pddl, and to
    build the latter's relaxed task (where the PDDL run's time goes before its search)."""
    t = time.perf_counter()
    load("robot", f"RNP-{n}")
    python = time.perf_counter() - t
    t = time.perf_counter()
    loaded = load(str(PAPER / "domains" / "rnp.pddl"), str(PAPER / "rnp" / f"rnp-{n}.pddl"))
    pddl = time.perf_counter() - t
    t = time.perf_counter()
    RelaxedTask(loaded.task)
    return python, pddl, time.perf_counter() - t


def runs(seeds: int) -> list[str]:
    lines = [
        "",
        "## First plans: the Python robot domain against rnp.pddl",
        "",
        f"`sinergy solve … --stop-at-first --workers 1`, seeds 0-{seeds - 1}, whole-process wall, medians;"
        " then, measured apart in one process, the seconds to load each (read and compile) and to build"
        " the PDDL task's relaxation (h_FF's, before any search).",
        "",
        "| N | robot RNP-N (s) | rnp.pddl rnp-N (s) | PDDL / Python | solved (Python, PDDL)"
        " | load Python (s) | load PDDL (s) | relaxed task (s) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for n in range(5, 9):
        py, pddl, ok_py, ok_pddl = [], [], 0, 0
        for seed in range(seeds):  # the two side by side, seed by seed
            s, ok = first_plan_seconds(["robot", f"RNP-{n}"], seed)
            py.append(s)
            ok_py += ok
            s, ok = first_plan_seconds(
                [str(PAPER / "domains" / "rnp.pddl"), str(PAPER / "rnp" / f"rnp-{n}.pddl")], seed
            )
            pddl.append(s)
            ok_pddl += ok
        a, b = statistics.median(py), statistics.median(pddl)
        load_py, load_pddl, build = phases(n)
        lines.append(
            f"| {n} | {a:.2f} | {b:.2f} | {b / a:.2f} | {ok_py}/{seeds}, {ok_pddl}/{seeds}"
            f" | {load_py:.2f} | {load_pddl:.2f} | {build:.2f} |"
        )
        print(lines[-1], flush=True)
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--states", type=int, default=40)
    ap.add_argument("--runs", action="store_true")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--only", nargs="*", help="the tasks named (assembly/prob05, rnp-8, …) only")
    ap.add_argument("--out", default="benchmarks/results/speed/heuristics.md")
    args = ap.parse_args()
    load_before = os.getloadavg()
    lines = [
        "# Per-state cost of h_add and h_FF: the Python reference against the compiled core",
        "",
        f"Command: `python benchmarks/heuristic_speed.py {' '.join(sys.argv[1:])}`".rstrip(),
        "",
        f"Load average (1, 5, 15 min) at the start: {load_before[0]:.2f}, {load_before[1]:.2f}, {load_before[2]:.2f}"
        f" on {os.cpu_count()} cores.",
        "",
        f"{args.states} states per task (random walks of 0-40 actions from the initial state); per state the"
        f" fastest of {ROUNDS} turns of each (calls repeated for 2 ms); medians over the states in µs; the two"
        " agree on every state (values, helpful facts, relaxed plans). Build: the relaxed task in Python (s);"
        " core build: the compiled core made from its arrays (ms); core: its memory (kB). h_FF in a search:"
        " the fitness's own call on the same states (HeuristicEvaluator.evaluate through the core: goal test,"
        " estimate, overhead), and the memo key it adds per state once its memo is on; the last column is"
        " the reference's h_FF (the Python loop the heuristics ran before the core) over their sum.",
        "",
        "| task | units | facts | build (s) | core build (ms) | core (kB) | h_add ref | h_add C | ratio"
        " | h_FF ref | h_FF C | ratio | h_FF in a search | memo key | h_FF ref / (in a search + key) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, domain, problem in tasks():
        if args.only and name not in args.only:
            continue
        r = measure(name, domain, problem, args.states)
        m = r["med"]
        lines.append(
            f"| {name} | {r['units']:,} | {r['facts']:,} | {r['build']:.2f} | {r['core_build'] * 1e3:.1f}"
            f" | {r['core_bytes'] / 1024:,.0f} | {m['ref', ADD]:,.1f} | {m['core', ADD]:,.2f}"
            f" | {m['ref', ADD] / m['core', ADD]:.0f}× | {m['ref', FF]:,.1f} | {m['core', FF]:,.2f}"
            f" | {m['ref', FF] / m['core', FF]:.0f}× | {m['search']:,.2f} | {m['key']:,.2f}"
            f" | {m['ref', FF] / (m['search'] + m['key']):.0f}× |"
        )
        print(lines[-1], flush=True)
    if args.runs:
        lines += runs(args.seeds)
    after = os.getloadavg()
    lines += ["", f"Load average at the end: {after[0]:.2f}, {after[1]:.2f}, {after[2]:.2f}."]
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n")
    print(f"written to {out}")


if __name__ == "__main__":
    main()
