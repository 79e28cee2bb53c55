"""The ground evaluation of derived predicates after a step: incremental against from scratch.

    python benchmarks/axioms_speed.py CHECKOUT [--steps 2000] [--repeat 5]
        [--problems optical-telegraphs/p05-opt6.pddl psr-large/p05-s71-n5-l3-f70.pddl ...]
        [--baseline OTHER/src/sinergy/compile/axioms.py]

A random walk of applied steps per problem (each step: an applicable action's child, by the
lifted successor generator, with its parent's derived facts; a reset to the initial state now
and then, as between programs), recorded as the states the rules are evaluated on.
Then, on the same states in the same order: ``GroundAxioms.close`` as it runs (a stratum whose
inputs did not change is kept; each rule's failing outside literals counted incrementally) and
from scratch (every stratum evaluated, every rule's literals checked). Both must give the same
facts. Printed: microseconds per step, median of ``--repeat`` runs, the ratio, and the share
of strata kept. ``CHECKOUT``: a downward-benchmarks clone or bare mirror (as ``ipc_sweep.py``).
``--baseline``: another version of ``sinergy/compile/axioms.py`` (a checkout of an older commit),
loaded beside this one: its rules ground and evaluated on the same states (incremental), both
timed in the same run (grounding: median seconds; evaluation: µs/step; ratios baseline / this).
"""

from __future__ import annotations

import argparse
import importlib.util
import random
import statistics
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).parent))

from _peers import load_average  # noqa: E402
from ipc_sweep import domain_for, folders  # noqa: E402

from sinergy.compile import compile_task  # noqa: E402
from sinergy.compile.axioms import GroundAxioms  # noqa: E402
from sinergy.gp.encoding import make_encoding  # noqa: E402
from sinergy.gp.local import LocalSearch  # noqa: E402
from sinergy.gp.simulator import Simulator  # noqa: E402
from sinergy.io.pddl import read_domain, read_problem  # noqa: E402

PROBLEMS = [
    "philosophers/p05-phil6.pddl",
    "optical-telegraphs/p05-opt6.pddl",
    "psr-middle/p05-s34-n3-l2-f50.pddl",
    "psr-large/p05-s71-n5-l3-f70.pddl",
]


def walk(task, steps: int, seed: int) -> list[bytes]:
    """The states after each applied step, before the rules run on them: a random walk of
    applicable actions (the lifted successor generator's), each child's derived facts still its
    parent's (as the world holds them when the rules run), back to the initial state now and
    then, as between programs."""
    encoding = make_encoding(task)
    local = LocalSearch(encoding, Simulator(encoding, fitness="goals"))
    ground = task.axioms
    ranges = [r for stratum in ground.strata for r in stratum.ranges]
    rng = random.Random(seed)
    local.world.reset()
    start = state = bytes(local.world.facts)
    out: list[bytes] = []
    while len(out) < steps:
        children = local.successors(state, 0.0)
        if not children or rng.random() < 0.05:
            state = start
            continue
        child = bytearray(rng.choice(children)[1])
        for a, b in ranges:
            child[a:b] = state[a:b]
        out.append(bytes(child))
        ground.close(child)
        state = bytes(child)
    return out


def baseline_module(path: Path) -> Any:
    """Another version of ``sinergy.compile.axioms``, imported beside this one (its relative
    imports resolve against this package: the two must share the rest of the code's interface)."""
    spec = importlib.util.spec_from_file_location("sinergy.compile._baseline_axioms", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def timed(task, states: list[bytes], incremental: bool, kind: Any = GroundAxioms) -> tuple[float, list[bytes], float]:
    ground = kind(task)
    results = []
    start = time.perf_counter()
    for state in states:
        facts = bytearray(state)
        if not incremental:
            ground._last = None
        ground.close(facts)
        results.append(bytes(facts))
    took = (time.perf_counter() - start) / len(states) * 1e6
    kept = ground.skipped / max(1, ground.skipped + ground.evaluations)
    return took, results, kept


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("checkout", type=Path)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--problems", nargs="*", default=PROBLEMS)
    ap.add_argument("--baseline", type=Path)
    args = ap.parse_args()
    print(f"load average at the start {load_average()}")
    if args.baseline is not None:
        return against(args, baseline_module(args.baseline))
    wanted = {p.split("/")[0]: [] for p in args.problems}
    for p in args.problems:
        wanted[p.split("/")[0]].append(p.split("/")[1])
    print("| problem | steps | incremental µs/step | from scratch µs/step | ratio | strata kept |")
    print("|---|---|---|---|---|---|")
    for name, root, _ in folders(args.checkout, list(wanted)):
        for file in wanted[name]:
            problem = root / file
            domain = domain_for(problem)
            assert domain is not None
            task = compile_task(read_domain(domain), read_problem(problem))
            states = walk(task, args.steps, 0)
            fast, slow, kept = [], [], 0.0
            for _ in range(args.repeat):
                a, got_a, kept = timed(task, states, True)
                b, got_b, _ = timed(task, states, False)
                assert got_a == got_b, f"{file}: incremental and from-scratch evaluation differ"
                fast.append(a)
                slow.append(b)
            f, s = statistics.median(fast), statistics.median(slow)
            print(f"| {name}/{file} | {len(states)} | {f:.1f} | {s:.1f} | {s / f:.2f} | {kept:.0%} |", flush=True)
    print(f"load average at the end {load_average()}")
    return 0


def against(args: argparse.Namespace, old: Any) -> int:
    """This version's ground rules against ``old``'s: grounding time, and incremental evaluation
    on the same states (both must give the same facts)."""
    print("| problem | steps | ground s (baseline) | ground s | ratio | µs/step (baseline) | µs/step | ratio |")
    print("|---|---|---|---|---|---|---|---|")
    for name, root, _ in folders(args.checkout, sorted({p.split("/")[0] for p in args.problems})):
        for file in [p.split("/")[1] for p in args.problems if p.split("/")[0] == name]:
            problem = root / file
            domain = domain_for(problem)
            assert domain is not None
            task = compile_task(read_domain(domain), read_problem(problem))
            states = walk(task, args.steps, 0)
            build: dict[str, list[float]] = {"old": [], "new": []}
            step: dict[str, list[float]] = {"old": [], "new": []}
            for _ in range(args.repeat):
                for key, kind in (("old", old.GroundAxioms), ("new", GroundAxioms)):
                    start = time.perf_counter()
                    kind(task)
                    build[key].append(time.perf_counter() - start)
                    took, got, _ = timed(task, states, True, kind)
                    step[key].append(took)
                    if key == "old":
                        want = got
                    assert got == want, f"{file}: the two versions' facts differ"
            b0, b1 = statistics.median(build["old"]), statistics.median(build["new"])
            s0, s1 = statistics.median(step["old"]), statistics.median(step["new"])
            print(f"| {name}/{file} | {len(states)} | {b0:.3f} | {b1:.3f} | {b0 / b1:.2f} | {s0:.1f} | {s1:.1f}"
                  f" | {s0 / s1:.2f} |", flush=True)  # fmt: skip
    print(f"load average at the end {load_average()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
