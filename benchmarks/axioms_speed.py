"""The ground evaluation of derived predicates after a step: incremental against from scratch.

    python benchmarks/axioms_speed.py CHECKOUT [--steps 2000] [--repeat 5]
        [--problems optical-telegraphs/p05-opt6.pddl psr-large/p05-s71-n5-l3-f70.pddl ...]

A random walk of applied steps per problem (each step: random instantiations of a random
action tried until one applies, its compiled body without the rules; a reset to the initial
state now and then, as between programs), recorded as the states the rules are evaluated on.
Then, on the same states in the same order: ``GroundAxioms.close`` as it runs (a stratum whose
inputs did not change is kept; each rule's failing outside literals counted incrementally) and
from scratch (every stratum evaluated, every rule's literals checked). Both must give the same
facts. Printed: microseconds per step, median of ``--repeat`` runs, the ratio, and the share
of strata kept. ``CHECKOUT``: a downward-benchmarks clone or bare mirror (as ``ipc_sweep.py``).
"""

from __future__ import annotations

import argparse
import random
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from _peers import load_average  # noqa: E402
from ipc_sweep import domain_for, folders  # noqa: E402

from sinergy.compile import compile_task  # noqa: E402
from sinergy.compile.axioms import GroundAxioms  # noqa: E402
from sinergy.io.pddl import read_domain, read_problem  # noqa: E402

PROBLEMS = [
    "philosophers/p05-phil6.pddl",
    "optical-telegraphs/p05-opt6.pddl",
    "psr-middle/p05-s34-n3-l2-f50.pddl",
    "psr-large/p05-s71-n5-l3-f70.pddl",
]


def walk(task, steps: int, seed: int) -> list[bytes]:
    """The states after each applied step, before the rules run on them."""
    rng = random.Random(seed)
    raw = [op.compile(task) if op.compile else op.body for op in task.operators]
    world = task.world()
    out: list[bytes] = []
    tries = 0
    while len(out) < steps and tries < 200 * steps:
        tries += 1
        k = rng.randrange(len(raw))
        args = [rng.choice(task.objects(t)) for t in task.operators[k].params]
        if raw[k](world, *args) is True:
            out.append(bytes(world.facts))
            task.axioms.close(world.facts)
            if rng.random() < 0.05:
                world.reset()
    return out


def timed(task, states: list[bytes], incremental: bool) -> tuple[float, list[bytes], float]:
    ground = GroundAxioms(task)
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
    args = ap.parse_args()
    print(f"load average at the start {load_average()}")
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


if __name__ == "__main__":
    sys.exit(main())
