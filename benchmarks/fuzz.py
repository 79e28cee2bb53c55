"""Fuzz the command line for longer than the test suite does: mutated real PDDL files, maps,
plan files and programs (``tests/fuzzing.py``), each run in-process through the CLI's main.

    python benchmarks/fuzz.py [--cases 3000] [--seconds 300] [--seed 0] [--hang 30]
    python benchmarks/fuzz.py --domain-code [--jobs 2] [--only CLASS ...]   (fuzz_domain_code.py)

Prints the number of cases run, by command and exit status, the tracebacks and the hangs
(every failing case's command line and stderr, its files in ``--keep DIR`` if given). Exit
status 1 when any case failed.
"""

from __future__ import annotations

import argparse
import collections
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))  # the repository's tests package

import fuzz_domain_code  # noqa: E402  (beside this file)
from hypothesis import (  # noqa: E402
    HealthCheck,
    Phase,  # noqa: E402
    given,
    seed,
    settings,
)

from tests.fuzzing import KINDS, Case, cases, run_case  # noqa: E402

ROUND = 20
"""Cases of each kind per round."""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", type=int, default=3000, help="cases to generate at most (default %(default)s)")
    ap.add_argument(
        "--seconds", type=float, default=300.0, help="stop generating after this long (default %(default)s)"
    )
    ap.add_argument("--seed", type=int, default=0, help="Hypothesis seed (default %(default)s)")
    ap.add_argument("--hang", type=float, default=30.0, help="a case running this long is a hang (default %(default)s)")
    ap.add_argument("--keep", metavar="DIR", help="write each failing case's files and stderr here")
    ap.add_argument(
        "--domain-code",
        action="store_true",
        help="instead: the campaign of misbehaving domain code and odd type systems (fuzz_domain_code.py)",
    )
    fuzz_domain_code.add_arguments(ap)
    args = ap.parse_args()
    if args.domain_code:
        return fuzz_domain_code.domain_campaign(REPO / "src", args.jobs, args.only, args.case_hang)
    counts: collections.Counter[tuple[str, int | None]] = collections.Counter()
    failures: list[tuple[Case, str]] = []
    slowest = [0.0]

    def fuzz(kind: str, round_seed: int, examples: int) -> None:
        @seed(round_seed)
        @settings(
            max_examples=examples,
            deadline=None,
            database=None,
            phases=[Phase.generate],
            suppress_health_check=list(HealthCheck),
        )
        @given(case=cases(kind))
        def run(case: Case) -> None:
            outcome = run_case(case, hang_seconds=args.hang)
            slowest[0] = max(slowest[0], outcome.seconds)
            counts[(f"{case.args[0]} ({kind})", outcome.code)] += 1
            if outcome.failure is not None:
                failures.append((case, outcome.failure))

        run()

    start = time.perf_counter()
    deadline = start + args.seconds
    rounds = 0
    # rounds of a few cases of each kind, each round its own Hypothesis seed, until the time or
    # the case count is spent (Hypothesis itself cannot be stopped in the middle of a run)
    while time.perf_counter() < deadline and sum(counts.values()) < args.cases:
        for i, kind in enumerate(KINDS):
            fuzz(kind, args.seed * 1_000_003 + rounds * len(KINDS) + i, ROUND)
        rounds += 1
    wall = time.perf_counter() - start
    total = sum(counts.values())
    hangs = [f for f in failures if f[1].startswith("hang")]
    tracebacks = [f for f in failures if "traceback" in f[1].lower()]
    print(f"cases: {total} in {wall:.0f} s (seed {args.seed}; slowest case {slowest[0]:.1f} s)")
    for (command, code), n in sorted(counts.items(), key=lambda item: (item[0][0], str(item[0][1]))):
        print(f"  {command:27} exit {code}: {n}")
    print(f"tracebacks: {len(tracebacks)}")
    print(f"hangs: {len(hangs)}")
    print(
        "other failures (exit 2 without one error line, other statuses):",
        len(failures) - len(hangs) - len(tracebacks),
    )
    for i, (case, why) in enumerate(failures[:20]):
        shown = [a if len(a) < 60 else a[:57] + "..." for a in case.args]
        print(f"\n--- failure {i + 1}: sinergy {' '.join(shown)}\n{why[-3000:]}")
        if args.keep:
            folder = Path(args.keep) / f"case-{i + 1}"
            folder.mkdir(parents=True, exist_ok=True)
            for name, data in case.files:
                (folder / name).write_bytes(data)
            (folder / "args.txt").write_text("\n".join(case.args) + "\n")
            (folder / "failure.txt").write_text(why)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
