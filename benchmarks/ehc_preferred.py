"""Preferred-first enforced hill-climbing (this tree) against another source tree (before it),
side by side: whole-process wall clock of ``sinergy solve D P --workers 1 --stop-at-first``, the
two trees alternating per run.

    python benchmarks/ehc_preferred.py --base /path/to/other/src [--set ipc|bp|htg|trucks]
        [--runs 1] [--time-limit 30] [--this-search ehc-preferred]

``ipc``: the first and last problem of each domain of the shared IPC selection; ``bp``: the
many-goal briefcase bp-m30 (30 objects, 5 briefcases, 30 locations; bp-adl.pddl, h_FF);
``htg``: blocksworld-large-simple p-500-5 of the hard-to-ground collection (``--htg DIR``);
``trucks``: tests/data's trucks with a ``candidates=`` hook (``auto`` picks the search).
Prints one row per problem and tree (solved runs, median wall, plan length) and the ratio of
median walls where both solve.
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent
SHARED = Path("/work/shared/benchmarks")


def problems(which: str, htg: Path) -> list[tuple[str, str, str]]:
    if which == "ipc":
        out = []
        for d in sorted(p for p in (SHARED / "ipc").iterdir() if p.is_dir()):
            names = sorted((p.name for p in d.glob("*.pddl") if "domain" not in p.name), key=natural)
            for name in dict.fromkeys((names[0], names[-1])):
                out.append((f"{d.name}/{name}", str(d / "domain.pddl"), str(d / name)))
        return out
    if which == "bp":
        return [("bp-m30", str(SHARED / "paper/domains/bp-adl.pddl"), str(SHARED / "paper/bp-adl/bp-m30.pddl"))]
    if which == "htg":
        return [("bw-large-simple p-500-5", str(htg / "goal-5/domain.pddl"), str(htg / "goal-5/p-500-5.pddl"))]
    data = HERE / "tests/data"
    return [("trucks_hooked 20", str(data / "trucks_hooked.py"), str(data / "trucks-user-20.pddl"))]


def natural(name: str) -> list[object]:
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", name)]


def run(src: str, domain: str, problem: str, limit: float, extra: list[str]) -> tuple[bool, float, int | None]:
    env = dict(os.environ, PYTHONPATH=src)
    cmd = [sys.executable, "-m", "sinergy", "solve", domain, problem, "--workers", "1", "--stop-at-first"]
    cmd += ["--time-limit", str(limit), "--no-progress", *extra]
    start = time.perf_counter()
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=limit + 120)
    wall = time.perf_counter() - start
    steps = [line for line in done.stdout.splitlines() if line.startswith("(")]
    return done.returncode == 0, wall, (len(steps) if done.returncode == 0 else None)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--base", required=True, help="the other tree's src/")
    ap.add_argument("--set", default="ipc", choices=["ipc", "bp", "htg", "trucks"])
    ap.add_argument("--runs", type=int, default=1)
    ap.add_argument("--time-limit", type=float, default=30.0)
    ap.add_argument("--htg", type=Path, default=Path("/tmp/htg-full/blocksworld-large-simple"))
    ap.add_argument("--this-search", default=None, help="--search for this tree only (e.g. ehc-preferred)")
    ap.add_argument("extra", nargs="*", help="more solve flags for both trees (after --)")
    args = ap.parse_args()
    trees = {"this": str(HERE / "src"), "base": args.base}
    print(f"load {os.getloadavg()[0]:.2f}; {args.runs} run(s) each, {args.time_limit:g} s", end="")
    print(f"; this: {trees['this']}", end="")
    print(f" --search {args.this_search}" if args.this_search else "", f"; base: {args.base}")
    print("| problem | tree | solved | median wall s | plan length |")
    print("|---|---|---|---|---|")
    ratios = []
    for label, domain, problem in problems(args.set, args.htg):
        got: dict[str, list[tuple[bool, float, int | None]]] = {"this": [], "base": []}
        for i in range(args.runs):
            for tree in ("this", "base") if i % 2 == 0 else ("base", "this"):
                own = ["--search", args.this_search] if tree == "this" and args.this_search else []
                got[tree].append(run(trees[tree], domain, problem, args.time_limit, [*args.extra, *own]))
        med = {}
        for tree in ("this", "base"):
            rs = got[tree]
            ok = [r for r in rs if r[0]]
            med[tree] = statistics.median(r[1] for r in ok) if len(ok) == len(rs) else None
            lengths = sorted({r[2] for r in ok if r[2] is not None})
            wall = statistics.median(r[1] for r in rs)
            print(f"| {label} | {tree} | {len(ok)}/{len(rs)} | {wall:.2f} | {','.join(map(str, lengths)) or '-'} |")
        if med["this"] is not None and med["base"] is not None:
            ratios.append(med["this"] / med["base"])
        sys.stdout.flush()
    if ratios:
        print(
            f"\nwall this/base where both solve every run: median {statistics.median(ratios):.2f} "
            f"(min {min(ratios):.2f}, max {max(ratios):.2f}, {len(ratios)} problems); load {os.getloadavg()[0]:.2f}"
        )


if __name__ == "__main__":
    main()
