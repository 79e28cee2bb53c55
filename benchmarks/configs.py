"""The same problems under several sets of flags, side by side in one run: `sinergy solve` as a
user runs it, one process at a time, each configuration run right after the other for every
seed (so that a loaded spell of the machine falls on both).

    python benchmarks/configs.py --config 'one island=--workers 1 --islands 1' --config 'default='
        --case 'bp-m100 (Python)=briefcase /tmp/bp/bp-m100.pddl' --case 'BP-7=briefcase BP-7'
        [--seeds 3] [--time-limit 120] [--anytime] [--out DIR] [-- EXTRA FLAGS]

``--config NAME=FLAGS`` and ``--case NAME=DOMAIN PROBLEM`` may be given many times (an empty
FLAGS is the defaults). Every run gets ``--seed S --time-limit T --no-progress --generations
1000000 --json FILE`` and, unless ``--anytime``, ``--stop-at-first``; flags after ``--`` go to
every run. Paths in a case may name ``$SINERGY_SHARED`` (the shared benchmarks folder).
Prints, and writes to ``DIR/configs.md`` with the runs in ``DIR/runs.csv``: per case and
configuration, the solved seeds, the median seconds to the first plan (JSON
``first_solution_seconds``), the median first length, with ``--anytime`` the median best length at
the time limit, the median evaluations to the first plan (JSON ``history``) and the median wall
time of the process; then per case each configuration's median time to the first plan divided
by the first configuration's.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import ctypes
import json
import os
import shlex
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, fields
from pathlib import Path


@dataclass
class Row:
    case: str
    config: str
    seed: int
    solved: bool
    first_seconds: float | None
    first_length: int | None
    best_length: int | None
    first_evaluations: int | None  # evaluations (all islands) at the end of the generation of the first plan
    wall: float
    error: str = ""


def _pair(text: str) -> tuple[str, str]:
    name, sep, value = text.partition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    return name, os.path.expandvars(value)


def _child() -> None:
    """In the child, before it runs: SIGINT at its default (a background job's is ignored), and
    on Linux SIGKILL when this script dies, however it dies (``PR_SET_PDEATHSIG``)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        with contextlib.suppress(Exception):
            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG


def _run(domain: str, problem: str, flags: list[str], seed: int, limit: float, anytime: bool) -> Row:
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "run.json"
        cmd = [sys.executable, "-m", "sinergy", "solve", domain, problem, *flags]
        cmd += ["--seed", str(seed), "--time-limit", str(limit), "--no-progress", "--generations", "1000000"]
        cmd += ["--json", str(log), *([] if anytime else ["--stop-at-first"])]
        start = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, preexec_fn=_child)
        try:
            _, err = proc.communicate(timeout=limit + 300)
        except subprocess.TimeoutExpired:
            proc.kill()
            _, err = proc.communicate()
        except BaseException:  # Ctrl-C, SIGTERM's exit: the run goes with this script
            proc.kill()
            proc.wait()
            raise
        wall = time.perf_counter() - start
        if not log.exists():
            return Row("", "", seed, False, None, None, None, None, wall, (err or "no JSON log").strip()[-300:])
        data = json.loads(log.read_text())
    solved = bool(data["solved"])
    gen = data.get("first_solution_generation")
    evals = next((h["evaluations"] for h in data.get("history", []) if h["generation"] == gen), None)
    return Row(
        "",
        "",
        seed,
        solved,
        data.get("first_solution_seconds") if solved else None,
        data.get("first_solution_length") if solved else None,
        data.get("plan_length") if solved else None,
        evals if solved else None,
        wall,
    )


def _median(xs: list[float], digits: int = 1) -> str:
    return f"{statistics.median(xs):,.{digits}f}" if xs else "–"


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
    out.mkdir(parents=True, exist_ok=True)
    rows: list[Row] = []
    start = time.perf_counter()
    with (out / "runs.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=[x.name for x in fields(Row)])
        writer.writeheader()
        for case, where in args.case:
            domain, problem = shlex.split(where)
            for seed in range(args.seeds):
                for config, flags in args.config:
                    row = _run(domain, problem, [*shlex.split(flags), *extra], seed, args.time_limit, args.anytime)
                    row.case, row.config = case, config
                    rows.append(row)
                    writer.writerow(asdict(row))
                    f.flush()
                    state = (
                        f"solved {row.first_seconds:.2f} s"
                        if row.solved
                        else ("ERROR " + row.error if row.error else "unsolved")
                    )
                    print(f"{case} [{config}] seed {seed}: {state}", file=sys.stderr, flush=True)
    given = shlex.join(sys.argv[1:])
    took = time.perf_counter() - start
    lines = [
        f"`python benchmarks/configs.py {given}` — {len(rows)} runs in {took:.0f} s, one at a time.",
        "",
        "| case | configuration | solved | median s to first plan | median first length"
        + (" | median best length" if args.anytime else "")
        + " | median evaluations to the first plan | median process wall s |",
        "|---|---|---|---|---|---|---|" + ("---|" if args.anytime else ""),
    ]
    firsts: dict[tuple[str, str], float] = {}
    for case, _ in args.case:
        for config, _ in args.config:
            rs = [r for r in rows if r.case == case and r.config == config]
            ok = [r for r in rs if r.solved]
            times = [r.first_seconds for r in ok if r.first_seconds is not None]
            if times:
                firsts[case, config] = statistics.median(times)
            lines.append(
                f"| {case} | {config} | {len(ok)}/{len(rs)} | {_median(times, 2)}"
                f" | {_median([float(r.first_length) for r in ok if r.first_length is not None], 0)}"
                + (
                    f" | {_median([float(r.best_length) for r in ok if r.best_length is not None], 0)}"
                    if args.anytime
                    else ""
                )
                + f" | {_median([float(r.first_evaluations) for r in ok if r.first_evaluations is not None], 0)}"
                f" | {_median([r.wall for r in rs])} |"
            )
    base = args.config[0][0]
    lines += ["", f"Median time to the first plan against `{base}`'s:", ""]
    for case, _ in args.case:
        ratios = [
            f"{config} {firsts[case, config] / firsts[case, base]:.2f}×"
            for config, _ in args.config[1:]
            if (case, config) in firsts and (case, base) in firsts and firsts[case, base] > 0
        ]
        lines.append(f"- {case}: {', '.join(ratios) or '–'}")
    errors = [r for r in rows if r.error]
    if errors:
        lines += ["", "Errors:", *(f"- {r.case} [{r.config}] seed {r.seed}: {r.error}" for r in errors)]
    text = "\n".join(lines) + "\n"
    (out / "configs.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
