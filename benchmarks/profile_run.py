"""cProfile of a GP run: where the time goes (the note's "before" and "after" tables).

    python benchmarks/profile_run.py robot RNP-8 [--generations 20] [--population N] [--encoding NAME] [--top 14]

One island, seed 0, the domain's settings (``--population`` overrides its recommendation);
prints the run's time and evaluations, then the profile's top entries by own time.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time
from dataclasses import replace

from sinergy.gp.run import Run
from sinergy.gp.settings import Settings
from sinergy.solving.load import load


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("domain")
    ap.add_argument("problem")
    ap.add_argument("--encoding")
    ap.add_argument("--generations", type=int, default=20)
    ap.add_argument("--top", type=int, default=14)
    ap.add_argument("--population", type=int)
    args = ap.parse_args()
    loaded = load(args.domain, args.problem, encoding=args.encoding)
    task, encoding = loaded.task, loaded.encoding
    settings = replace(Settings(**task.domain.settings), seed=0, generations=args.generations)
    if args.population:
        settings = replace(settings, population=args.population)
    run = Run(encoding, settings)
    profile = cProfile.Profile()
    t = time.perf_counter()
    profile.enable()
    result = run.run()
    profile.disable()
    print(f"{time.perf_counter() - t:.2f} s under the profiler, {result.evaluations} evaluations")
    pstats.Stats(profile).sort_stats("tottime").print_stats(args.top)


if __name__ == "__main__":
    main()
