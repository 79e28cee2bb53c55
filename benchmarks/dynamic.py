"""Plans made for a static world, executed in the dynamic one, against the dynamic planner.

    python benchmarks/dynamic.py [--instances DRNP-3 DRNP-8 DRNP-corridor] [--seeds 10]
        [--generations 300] [--time-limit 20] [--out benchmarks/results/dynamic.md]

For each built-in dynamic instance (maps with mobile blocks, ``src/sinergy/instances/drnp-*.map``) and
each seed 0 … seeds-1, with the same GP settings for both (the robot domain's defaults, one island,
``--workers 1``, at most ``--generations`` generations and ``--time-limit`` seconds per run, not stopping
at the first solution):

* **static**: GP plans on the *frozen* map (every mobile block stays at its start forever, an obstacle
  that cannot be pushed: what a planner that ignores the trajectories assumes), then the plan — when
  it solves the frozen map — is executed in the dynamic world with ``validate_plan``: does it still
  reach the goal, and if not, at which step and why it fails (typically a collision with a mobile
  block);
* **dynamic**: GP plans in the dynamic world (processes, ``wait``); its plan is validated as every
  printed plan is, and replayed by :mod:`sinergy.check.gridsearch`'s independent simulation of the mobile
  blocks (``solves``).

Reported per instance: the A* optimum of the frozen and of the dynamic map (``gridsearch.search``,
where it ends within its expansion limit), the static planner's success rate in its own world and in
the dynamic one, the median step at which its plans fail, the dynamic planner's solved rate, and both
planners' median plan length and median seconds to their first solution. Prints a markdown report and
writes it to ``--out``.
"""

from __future__ import annotations

import argparse
import collections
import os
import platform
import shlex
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import _peers as P  # benchmarks/_peers.py: the script's folder is on sys.path

from sinergy.app.draw import grid_steps
from sinergy.check.gridsearch import search, solves
from sinergy.check.validate import validate_plan
from sinergy.compile import compile_task
from sinergy.domains.grid import grid_problem
from sinergy.gp.encoding import make_encoding
from sinergy.gp.settings import Settings
from sinergy.io.domains import load_domain
from sinergy.io.instances import instance_path
from sinergy.io.maps import GridMap, read_map
from sinergy.solving.planner import solve

ROOT = Path(__file__).resolve().parent.parent


@dataclass
class Row:
    instance: str
    seed: int
    planner: str  # "static" or "dynamic"
    solved_own: bool  # solved the world it planned for
    length: int | None
    seconds: float | None  # to the first solution
    valid_dynamic: bool  # the plan reaches the goal in the dynamic world
    failed_step: int | None = None
    reason: str | None = None
    confirmed_by_search: bool | None = None


def _plan(m: GridMap, seed: int, args: argparse.Namespace) -> tuple[bool, list, float | None]:
    domain = load_domain("robot")
    task = compile_task(domain, grid_problem(m, "robot"))
    settings = Settings(
        **{**domain.settings, "generations": args.generations}, seed=seed, time_limit=args.time_limit, islands=1
    )
    solution = solve(make_encoding(task), settings, workers=1)
    seconds = solution.result.first_solution_seconds if solution.confirmed else None
    return solution.confirmed, solution.plan, seconds


def run_instance(name: str, args: argparse.Namespace, log: list[Row]) -> None:
    path = instance_path(name)
    assert path is not None
    m = read_map(path)
    domain = load_domain("robot")
    dynamic_task = compile_task(domain, grid_problem(m, "robot"))
    for seed in range(args.seeds):
        ok, plan, seconds = _plan(m.frozen(), seed, args)
        row = Row(name, seed, "static", ok, len(plan) if ok else None, seconds, False)
        if ok:
            check = validate_plan(dynamic_task, plan)
            row.valid_dynamic = check.valid
            row.failed_step, row.reason = check.failed_step, check.reason
            row.confirmed_by_search = solves(m, grid_steps(plan))
        log.append(row)
        print(f"  {name} seed {seed} static: {_said(row)}", file=sys.stderr, flush=True)
        ok, plan, seconds = _plan(m, seed, args)
        row = Row(name, seed, "dynamic", ok, len(plan) if ok else None, seconds, ok)
        if ok:
            row.confirmed_by_search = solves(m, grid_steps(plan))
        log.append(row)
        print(f"  {name} seed {seed} dynamic: {_said(row)}", file=sys.stderr, flush=True)


def _said(row: Row) -> str:
    if not row.solved_own:
        return "not solved"
    where = "valid in the dynamic world" if row.valid_dynamic else f"fails: {row.reason}"
    return f"length {row.length}, {row.seconds:.2f} s, {where}"


def _median(xs: list[float]) -> str:
    return "–" if not xs else f"{statistics.median(xs):g}"


def _kind(reason: str | None) -> str:
    if reason is None:
        return "goal not reached"
    if "mobile block" in reason:
        return "collision with a mobile block"
    if "goal not achieved" in reason:
        return "ends off the goal"
    return "other refusal"


def report(log: list[Row], instances: list[str], args: argparse.Namespace, took: float) -> str:
    cmd = "python benchmarks/dynamic.py " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    found = P.versions()
    lines = [
        "# Static plans in a dynamic world vs the dynamic planner",
        "",
        f"`{cmd.strip()}` — {took:.0f} s",
        "",
        f"Machine: {os.cpu_count()} cores, {platform.system()} {platform.machine()}, Python"
        f" {platform.python_version()}, load average {P.load_average():.2f}. sinergy {found['sinergy']}.",
        "",
        f"GP: the robot domain's defaults (population 25, tournaments of 7), one island, `--workers 1`, seeds"
        f" 0–{args.seeds - 1}, at most {args.generations} generations and {args.time_limit:g} s per run, not"
        " stopping at the first solution; the same settings for both planners. *static*: planned on the frozen map"
        " (mobile blocks fixed at their starts), then executed in the dynamic world (`validate_plan`). *dynamic*:"
        " planned in the dynamic world; its plans are validated and also replayed by `sinergy.check.gridsearch`"
        " (an independent implementation of the mobile blocks). Seconds: to the first solution.",
        "",
        "| instance | A* frozen / dynamic | static: solved frozen | static plan valid in dynamic world"
        " | failing step (median) | static: median length, s | dynamic: solved | dynamic: median length, s"
        " | dynamic plans confirmed by gridsearch |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    notes = []
    for name in instances:
        path = instance_path(name)
        assert path is not None
        m = read_map(path)
        optimum = []
        for grid in (m.frozen(), m):
            r = search(grid, max_expansions=args.max_expansions)
            optimum.append(str(r.length) if r.status == "solved" else ("none" if r.status == "unreachable" else "?"))
        static = [r for r in log if r.instance == name and r.planner == "static"]
        dynamic = [r for r in log if r.instance == name and r.planner == "dynamic"]
        s_ok = [r for r in static if r.solved_own]
        s_valid = [r for r in s_ok if r.valid_dynamic]
        failing = [r.failed_step for r in s_ok if not r.valid_dynamic and r.failed_step is not None]
        d_ok = [r for r in dynamic if r.solved_own]
        confirmed = [r for r in d_ok if r.confirmed_by_search]
        lines.append(
            f"| {name} | {optimum[0]} / {optimum[1]} | {len(s_ok)}/{len(static)} | {len(s_valid)}/{len(s_ok)}"
            f" | {_median([float(x) for x in failing])}"
            f" | {_median([float(r.length or 0) for r in s_ok])}, {_median([round(r.seconds or 0, 2) for r in s_ok])}"
            f" | {len(d_ok)}/{len(dynamic)}"
            f" | {_median([float(r.length or 0) for r in d_ok])}, {_median([round(r.seconds or 0, 2) for r in d_ok])}"
            f" | {len(confirmed)}/{len(d_ok)} |"
        )
        kinds = collections.Counter(_kind(r.reason) for r in s_ok if not r.valid_dynamic)
        example = next((r.reason for r in s_ok if not r.valid_dynamic and r.reason), None)
        if kinds:
            notes.append(
                f"* {name}: the static plans fail by "
                + ", ".join(f"{k} ({n})" for k, n in kinds.most_common())
                + (f"; e.g. `{example}`" if example else "")
            )
        mismatch = [r for r in s_ok if r.confirmed_by_search is not None and r.confirmed_by_search != r.valid_dynamic]
        if mismatch:
            notes.append(f"* {name}: validate_plan and gridsearch disagree on {len(mismatch)} static plan(s)!")
    if notes:
        lines += ["", *notes]
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--instances", nargs="+", default=["DRNP-3", "DRNP-8", "DRNP-corridor"])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--generations", type=int, default=300)
    ap.add_argument("--time-limit", type=float, default=20.0)
    ap.add_argument("--max-expansions", type=int, default=500_000, help="A* limit for the optimum")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "dynamic.md"))
    args = ap.parse_args()
    started = time.perf_counter()
    log: list[Row] = []
    for name in args.instances:
        run_instance(name, args, log)
    text = report(log, args.instances, args, time.perf_counter() - started)
    print(text)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(text)
    print(f"wrote {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
