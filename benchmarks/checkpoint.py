"""What checkpoints cost: file size, seconds per checkpoint, and the run's time with and without.

    python benchmarks/checkpoint.py                       # bp-m30 (briefcase) and RNP-5, seed 0
    python benchmarks/checkpoint.py --generations 40 --every 5

Each problem runs twice with the same seed and settings (one population, in this process):
without checkpoints, and with a checkpoint every ``--every`` generations; both must give the
same plan after the same evaluations (checkpoints change nothing), and the report prints the
checkpoints written, the file's size, the median and the largest time of a write (state,
pickle, fsync and rename), and the wall time of both runs side by side.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time

import sinergy
from sinergy.io.instances import find_shared
from sinergy.solving import checkpoint

PROBLEMS = {
    "bp-m30": ("briefcase", "paper/bp-adl/bp-m30.pddl"),
    "RNP-5": ("robot", "RNP-5"),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--generations", type=int, default=60)
    parser.add_argument("--every", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--problems", nargs="+", default=list(PROBLEMS))
    args = parser.parse_args()
    shared = find_shared()
    writes: list[float] = []
    original = checkpoint.Checkpoints.write

    def timed(self: checkpoint.Checkpoints, *a: object, **k: object) -> None:
        t = time.perf_counter()
        original(self, *a, **k)  # type: ignore[arg-type]
        writes.append(time.perf_counter() - t)

    checkpoint.Checkpoints.write = timed  # type: ignore[method-assign]
    print(
        "| problem | generations | evaluations | same run | checkpoints | file MB | write s median / max"
        " | run s without / with |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for name in args.problems:
        domain, problem = PROBLEMS[name]
        if "/" in problem:
            assert shared is not None, "shared/benchmarks not found: set SINERGY_SHARED"
            problem = str(shared / problem)
        settings = {"seed": args.seed, "generations": args.generations}
        t = time.perf_counter()
        plain = sinergy.solve(domain, problem, **settings)
        plain_s = time.perf_counter() - t
        writes.clear()
        with tempfile.TemporaryDirectory() as folder:
            path = os.path.join(folder, "run.ckpt")
            t = time.perf_counter()
            saved = sinergy.solve(domain, problem, checkpoint=path, checkpoint_every=args.every, **settings)
            saved_s = time.perf_counter() - t
            size = os.path.getsize(path) / 1e6
        same = saved.plan_text() == plain.plan_text() and saved.stats.evaluations == plain.stats.evaluations
        print(
            f"| {name} | {plain.stats.generations} | {plain.stats.evaluations:,} | {'yes' if same else 'NO'} |"
            f" {len(writes)} | {size:.1f} | {statistics.median(writes):.3f} / {max(writes):.3f} |"
            f" {plain_s:.1f} / {saved_s:.1f} |"
        )


if __name__ == "__main__":
    main()
