"""Simulation speed: executed steps per second per core, evaluations per second, and what each
optimisation gains on its own, side by side in one run.

    python benchmarks/speed.py [--repeats 5] [--generations 20] [--instances BP-7 RNP-8 ...]
        [--parallel-seconds 60] [--binding paper applicable] [--out FILE.md]

Per instance, one process, one core:

* **sample**: the programs evaluated in the last generation of a seeded GP run (seed 0, the
  domain's settings, 200 individuals, 5 generations): real programs, not random ones.
* **simulation** of that sample from the initial state (no checkpoint, no cache), by
  - the fast simulator (integer-coded state, compiled operators),
  - the same simulator running the operators' plain bodies (``Simulator(compiled=False)``),
  - the plain reference simulator (``sinergy.check.reference``: fact tuples, the domain's own bodies,
    no caching), on as much of the sample as fits in ``--reference-seconds``.
  Executed steps are operator calls (applied or refused: each one simulates a step); applied
  steps are those that changed the state. Figures are medians over ``--repeats``.
* **GP run** of ``--generations`` generations (seed 0): evaluations per second and seconds per
  generation with every optimisation, and with one of them turned off at a time — the
  evaluation cache (``cache_size=0``), incremental evaluation (``incremental=False``), compiled
  operators (``compiled=False``). Each configuration runs the identical search (same seed, same
  programs), so the times compare the same work.
* **workers**: two islands for ``--parallel-seconds`` (default 60) run by one process, then by
  two (``sinergy.parallel.evolve``): evaluations per second of each, and their ratio.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

from sinergy.check.reference import ReferenceSimulator
from sinergy.compile import compile_task
from sinergy.gp.encoding import Encoding, make_encoding
from sinergy.gp.run import Run
from sinergy.gp.settings import Settings
from sinergy.gp.simulator import Simulator
from sinergy.io.domains import load_domain
from sinergy.io.instances import find_shared, load_instance
from sinergy.io.pddl import read_domain
from sinergy.parallel import evolve

SHARED = find_shared()
INSTANCES = {
    "BP-7": ("briefcase", "BP-7"),
    "RNP-8": ("robot", "RNP-8"),
    "2RNP-5": ("two-robots", "2RNP-5"),
    "gripper-prob05": ("ipc/gripper/domain.pddl", "ipc/gripper/prob05.pddl"),
    "schedule-3-2": ("ipc/schedule/domain.pddl", "ipc/schedule/probschedule-3-2.pddl"),
}


def load(name: str, binding: str = "paper") -> tuple[Encoding, Settings]:
    domain_arg, problem_arg = INSTANCES[name]
    if domain_arg.endswith(".pddl"):
        assert SHARED is not None, "shared/benchmarks not found: set SINERGY_SHARED"
        domain = read_domain(SHARED / domain_arg)
        problem_arg = str(SHARED / problem_arg)
    else:
        domain = load_domain(domain_arg)
    enc = make_encoding(compile_task(domain, load_instance(problem_arg, domain)), binding=binding)
    # GP alone, with the goals' own fitness: what is measured is the simulator and the GP's
    # evaluation machinery (local search and h_FF evaluate states, not programs)
    return enc, Settings(**{**domain.settings, "seed": 0, "local_search": 0, "fitness": "goals"})


def sample(enc: Encoding, settings: Settings) -> list[list[int]]:
    """The programs evaluated in generation 5 of a seeded run."""
    run = Run(enc, replace(settings, generations=5, cache_size=0))
    seen: list[tuple[int, list[int]]] = []
    original = run.evaluate

    def spy(program, parent=None, shared=0):  # type: ignore[no-untyped-def]
        seen.append((run.generation, list(program)))
        return original(program, parent, shared)

    run.evaluate = spy  # type: ignore[method-assign]
    run.run()
    return [p for g, p in seen if g == run.generation]


def calls_of(enc: Encoding, program: list[int]) -> int:
    return sum(1 for c in program if c < enc.n_real_ops)


def simulate(sim: Simulator | ReferenceSimulator, programs: list[list[int]], budget: float | None = None) -> tuple:
    """(seconds, programs run, applied steps); stops early past ``budget`` seconds."""
    steps = 0
    t = time.perf_counter()
    n = 0
    for p in programs:
        steps += sim.evaluate(p).length
        n += 1
        if budget is not None and time.perf_counter() - t > budget:
            break
    return time.perf_counter() - t, n, steps


def gp_run(enc: Encoding, settings: Settings, compiled: bool = True) -> tuple[float, int, int]:
    run = Run(enc, settings, simulator=Simulator(enc, fitness=settings.fitness, compiled=compiled))
    t = time.perf_counter()
    result = run.run()
    return time.perf_counter() - t, result.evaluations, result.generations


def parallel(enc: Encoding, settings: Settings, seconds: float) -> str:
    """Evaluations per second of two islands on one worker, then on two, for ``seconds`` each."""
    two = replace(settings, islands=2, generations=10**9, time_limit=seconds)
    rates = []
    for workers in (1, 2):
        t = time.perf_counter()
        result = evolve(enc, two, workers=workers)
        rates.append(result.evaluations / (time.perf_counter() - t))
    return f"{rates[0]:,.0f} | {rates[1]:,.0f} | {rates[1] / rates[0]:.2f}×"


def median(xs: list[float]) -> float:
    return statistics.median(xs)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--instances", nargs="+", default=list(INSTANCES), choices=list(INSTANCES))
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--generations", type=int, default=20)
    ap.add_argument("--reference-seconds", type=float, default=5.0)
    ap.add_argument("--parallel-seconds", type=float, default=60.0, help="0: skip the workers comparison")
    ap.add_argument("--parallel-instances", nargs="+", default=["BP-7", "RNP-8"], choices=list(INSTANCES))
    ap.add_argument("--out", type=Path, help="also write the tables to this markdown file")
    ap.add_argument(
        "--binding",
        nargs="+",
        choices=["paper", "applicable"],
        default=["paper"],
        help="argument bindings, each instance measured under each, side by side (default paper; the workers"
        " comparison uses the first)",
    )
    args = ap.parse_args()
    sim_rows, gp_rows, par_rows = [], [], []
    for name, binding in [(n, b) for n in args.instances for b in args.binding]:
        enc, settings = load(name, binding)
        label = name if len(args.binding) == 1 else f"{name} ({binding})"
        programs = sample(enc, settings)
        calls = sum(calls_of(enc, p) for p in programs)
        fast_t, plain_t = [], []
        for _ in range(args.repeats):
            fast_t.append(simulate(Simulator(enc), programs)[0])
            plain_t.append(simulate(Simulator(enc, compiled=False), programs)[0])
        ref_rates = []
        for _ in range(max(1, args.repeats // 2)):
            secs, n, _ = simulate(ReferenceSimulator(enc), programs, args.reference_seconds)
            ref_rates.append(sum(calls_of(enc, p) for p in programs[:n]) / secs)
        applied = sum(Simulator(enc).evaluate(p).length for p in programs)
        fast = calls / median(fast_t)
        plain = calls / median(plain_t)
        ref = median(ref_rates)
        sim_rows.append(
            f"| {label} | {len(programs)} | {calls / len(programs):.0f} | {applied / calls:.0%} | {fast:,.0f} |"
            f" {applied / median(fast_t):,.0f} | {len(programs) / median(fast_t):,.0f} | {plain:,.0f} | {ref:,.0f}"
            f" | {fast / ref:.1f}× | {fast / plain:.2f}× |"
        )
        print(sim_rows[-1], flush=True)
        gp = replace(settings, generations=args.generations)
        configs = {
            "all": (gp, True),
            "no cache": (replace(gp, cache_size=0), True),
            "no incremental": (replace(gp, incremental=False), True),
            "plain bodies": (gp, False),
        }
        times: dict[str, list[float]] = {k: [] for k in configs}
        evals: dict[str, int] = {}
        for _ in range(args.repeats):
            for config, (s, compiled) in configs.items():
                secs, ev, gens = gp_run(enc, s, compiled)
                times[config].append(secs)
                evals[config] = ev
        base = median(times["all"])
        cells = [f"{evals['all'] / base:,.0f} evals/s, {base / args.generations * 1000:.1f} ms/gen"]
        for config in ("no cache", "no incremental", "plain bodies"):
            cells.append(f"{median(times[config]) / base:.2f}×")
        gp_rows.append(f"| {label} | " + " | ".join(cells) + " |")
        print(gp_rows[-1], flush=True)
    for name in args.parallel_instances if args.parallel_seconds else []:
        enc, settings = load(name, args.binding[0])
        par_rows.append(f"| {name} | {settings.population} | {parallel(enc, settings, args.parallel_seconds)} |")
        print(par_rows[-1], flush=True)
    text = "\n".join(
        [
            f"`python benchmarks/speed.py --repeats {args.repeats} --generations {args.generations}"
            f" --parallel-seconds {args.parallel_seconds:g} --binding {' '.join(args.binding)}`"
            f" (Python {sys.version.split()[0]}; medians over {args.repeats} repeats; one core)",
            "",
            "## Simulation of a generation-5 sample from the initial state",
            "",
            "| instance | programs | calls/program | applied | fast calls/s | fast applied steps/s | fast programs/s"
            " | plain bodies calls/s | reference calls/s | fast / reference | compiled / plain |",
            "|---|---|---|---|---|---|---|---|---|---|---|",
            *sim_rows,
            "",
            f"## GP run, {args.generations} generations: the gain of each optimisation on its own",
            "",
            "Time of the same run with one optimisation turned off, over the time with all of them.",
            "",
            "| instance | all optimisations | without the cache | without incremental evaluation"
            " | with plain operator bodies |",
            "|---|---|---|---|---|",
            *gp_rows,
            "",
            f"## Two islands for {args.parallel_seconds:g} s, run by one worker process and by two",
            "",
            "| instance | individuals per island | 1 worker: evals/s | 2 workers: evals/s | ratio |",
            "|---|---|---|---|---|",
            *par_rows,
            "",
        ]
    )
    print(text)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text)


if __name__ == "__main__":
    main()
