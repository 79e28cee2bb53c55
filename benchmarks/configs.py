"""The same problems under several sets of flags, side by side in one run: `sinergy solve` as a
user runs it, one process at a time, each configuration run right after the other for every
seed (so that a loaded spell of the machine falls on both).

    python benchmarks/configs.py --config 'one island=--workers 1 --islands 1' --config 'default='
        --case 'bp-m100 (Python)=briefcase /tmp/bp/bp-m100.pddl' --case 'BP-7=briefcase BP-7'
        [--seeds 3] [--time-limit 120] [--anytime] [--out DIR] [-- EXTRA FLAGS]

``--config NAME=FLAGS`` and ``--case NAME=DOMAIN PROBLEM`` may be given many times (an empty
FLAGS is the defaults). Each run is :func:`_peers.run_sinergy` (its own process group, killed
30 s past the time limit or when this script is interrupted or terminated; peak RSS), with
``--generations 1000000``, ``--stop-at-first`` unless ``--anytime``, and the flags after ``--``; a
PDDL case's plans are checked by VAL (a rejected plan counts as none). Paths in a case may name
``$SINERGY_SHARED`` (the shared benchmarks folder).
Prints, and writes to ``DIR/configs.md`` with the runs in ``DIR/runs.csv``: per case and
configuration, the solved seeds, the median seconds to the first plan (JSON
``first_solution_seconds``), the median first length, with ``--anytime`` the median best length at
the time limit, the median evaluations to the first plan, the median wall time and peak RSS of
the process, and VAL's verdicts; then per case each configuration's median time to the first
plan divided by the first configuration's.
"""

from __future__ import annotations

import argparse
import os
import shlex
import statistics
import sys
import time
from pathlib import Path

import _peers as P  # benchmarks/_peers.py: the script's folder is on sys.path

FIELDS = [
    "case",
    "config",
    "seed",
    "status",
    "seconds",
    "length",
    "plan_length",
    "first_evaluations",
    "wall",
    "peak_mb",
    "valid",
    "note",
]
GRACE = 30.0  # a run is killed this long after its time limit


def _pair(text: str) -> tuple[str, str]:
    name, sep, value = text.partition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    return name, os.path.expandvars(value)


def _median(xs: list[float], digits: int = 1) -> str:
    return f"{statistics.median(xs):,.{digits}f}" if xs else "–"


def _values(rows: list[dict[str, str]], key: str) -> list[float]:
    return [v for r in rows if (v := P.num(r[key])) is not None]


def main() -> int:
    argv = sys.argv[1:]
    extra: list[str] = []
    if "--" in argv:
        i = argv.index("--")
        argv, extra = argv[:i], argv[i + 1 :]
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", type=_pair, action="append", required=True, metavar="NAME=FLAGS")
    ap.add_argument("--case", type=_pair, action="append", required=True, metavar="NAME=DOMAIN PROBLEM")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--time-limit", type=float, default=120.0)
    ap.add_argument("--anytime", action="store_true", help="run to the time limit; report the best length too")
    ap.add_argument("--out", default="benchmarks/results/configs", metavar="DIR")
    args = ap.parse_args(argv)
    out = Path(args.out)
    log = P.RunLog(out / "runs.csv", FIELDS, resume=False)
    start = time.perf_counter()
    try:
        for case, where in args.case:
            domain, problem = shlex.split(where)
            check = None
            if domain.endswith(".pddl"):

                def check(text: str, domain: str = domain, problem: str = problem) -> dict:
                    return P.val_check(Path(domain), Path(problem), text, 120.0)

            for seed in range(args.seeds):
                for config, flags in args.config:
                    row = P.run_sinergy(
                        domain,
                        Path(problem),
                        seed,
                        args.time_limit,
                        [*shlex.split(flags), "--generations", "1000000", *extra],
                        GRACE,
                        0,
                        check,
                        stop_at_first=not args.anytime,
                    )
                    log.add({**row, "case": case, "config": config, "seed": seed})
                    print(f"{case} [{config}] seed {seed}: {P.said(row)}", file=sys.stderr, flush=True)
    finally:
        log.close()
    head, machine = P.report_head("configs.py", time.perf_counter() - start)
    lines = [
        f"{head}; {len(log.rows)} runs, one at a time.",
        "",
        machine,
        "",
        "| case | configuration | solved | median s to first plan | median first length"
        + (" | median best length" if args.anytime else "")
        + " | median evaluations to the first plan | median process wall s | median peak MB | VAL |",
        "|---|---|---|---|---|---|---|---|---|" + ("---|" if args.anytime else ""),
    ]
    firsts: dict[tuple[str, str], float] = {}
    for case, _ in args.case:
        for config, _ in args.config:
            rs = [r for r in log.rows if r["case"] == case and r["config"] == config]
            solved = [r for r in rs if r["status"] == "solved"]
            checked = [r for r in solved if r["valid"] in ("True", "False")]
            ok = [r for r in solved if r["valid"] != "False"]  # a plan VAL rejects counts as none
            times = _values(ok, "seconds")
            if times:
                firsts[case, config] = statistics.median(times)
            valid = sum(r["valid"] == "True" for r in checked)
            lines.append(
                f"| {case} | {config} | {len(ok)}/{len(rs)} | {_median(times, 2)}"
                f" | {_median(_values(ok, 'length'), 0)}"
                + (f" | {_median(_values(ok, 'plan_length'), 0)}" if args.anytime else "")
                + f" | {_median(_values(ok, 'first_evaluations'), 0)} | {_median(_values(rs, 'wall'))}"
                f" | {_median(_values(rs, 'peak_mb'), 0)}"
                f" | {f'{valid}/{len(checked)}' if checked else '–'} |"
            )
    rejected = [r for r in log.rows if r["valid"] == "False"]
    if rejected:
        lines += ["", "Rejected by VAL (not counted as solved):"]
        lines += [f"- {r['case']} [{r['config']}] seed {r['seed']}: {r['note']}" for r in rejected]
    base = args.config[0][0]
    lines += ["", f"Median time to the first plan against `{base}`'s:", ""]
    for case, _ in args.case:
        ratios = [
            f"{config} {firsts[case, config] / firsts[case, base]:.2f}×"
            for config, _ in args.config[1:]
            if (case, config) in firsts and (case, base) in firsts and firsts[case, base] > 0
        ]
        lines.append(f"- {case}: {', '.join(ratios) or '–'}")
    text = "\n".join(lines) + "\n"
    (out / "configs.md").write_text(text)
    print(text)
    return 1 if rejected else 0


if __name__ == "__main__":
    sys.exit(main())
