"""First plans at one worker, default flags, source trees side by side: rnp-5…8.pddl against the
Python robot domain's RNP-5…8, and the many-goal briefcases.

    python benchmarks/first_plans.py [--seeds 3] [--tree src] [--tree /work/main/src]
        [--bp-dir /tmp/pf2] [--limit 60] [--out benchmarks/results/speed/first-plans.md]

Every run is ``sinergy solve D P --workers 1 --stop-at-first --time-limit L --seed S`` in a fresh
process (:func:`_peers.run_sinergy`: its own process group, killed past the limit), the tree put
first on ``PYTHONPATH``; the trees alternate run by run, seed by seed, so that a loaded spell of
the machine falls on all of them. Reported per case and tree: solved seeds, the median wall of
the whole process, the median seconds to the first plan inside it (the JSON's), and per tree the
PDDL / Python ratio of the walls (the issue's "rnp-5…8.pddl first plans within 2× of the Python
robot domain's"). ``--bp-dir``: a folder with bp-adl problems (``bp-adl-30-30-5.pddl``, …) for the
many-goal rows (skipped when absent).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
from pathlib import Path

import _peers as P  # benchmarks/_peers.py: the script's folder is on sys.path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "src"))
from sinergy.io.instances import find_shared  # noqa: E402

SHARED = Path(find_shared() or "/work/shared/benchmarks")
PAPER = SHARED / "paper"


def cases(bp_dir: Path | None) -> list[tuple[str, str, str]]:
    """(name, domain, problem) of every case."""
    out = []
    for n in range(5, 9):
        out.append((f"robot RNP-{n} (Python)", "robot", f"RNP-{n}"))
        out.append((f"rnp-{n}.pddl", str(PAPER / "domains" / "rnp.pddl"), str(PAPER / "rnp" / f"rnp-{n}.pddl")))
    if bp_dir is not None and bp_dir.is_dir():
        for p in sorted(bp_dir.glob("bp-adl-*.pddl")):
            out.append((p.stem, str(PAPER / "domains" / "bp-adl.pddl"), str(p)))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--tree", action="append", help="a source tree (default: this one's src)")
    ap.add_argument("--bp-dir", type=Path)
    ap.add_argument("--limit", type=float, default=60.0)
    ap.add_argument("--out", default="benchmarks/results/speed/first-plans.md")
    args = ap.parse_args()
    trees = [str(Path(t).resolve()) for t in (args.tree or [str(ROOT / "src")])]
    load_before = os.getloadavg()
    runs: dict[tuple[str, str], list[dict]] = {}
    loads = []
    for name, domain, problem in cases(args.bp_dir):
        for seed in range(args.seeds):
            for tree in trees:
                os.environ["PYTHONPATH"] = tree
                loads.append(P.load_average())
                row = P.run_sinergy(domain, Path(problem), seed, args.limit, ["--workers", "1"], 15.0, 0)
                runs.setdefault((name, tree), []).append(row)
                print(name, tree, seed, row["status"], row["wall"], row.get("seconds"), flush=True)
    lines = [
        "# First plans at one worker, default flags: source trees side by side",
        "",
        f"Command: `python benchmarks/first_plans.py {' '.join(sys.argv[1:])}`".rstrip(),
        "",
        f"Load average (1, 5, 15 min) at the start: {load_before[0]:.2f}, {load_before[1]:.2f},"
        f" {load_before[2]:.2f} on {os.cpu_count()} cores; at the runs (1 min): median"
        f" {statistics.median(loads):.2f}, {min(loads):.2f}-{max(loads):.2f}.",
        "",
        "Trees: " + "; ".join(f"T{i + 1} = `{t}`" for i, t in enumerate(trees)) + ".",
        "",
        f"`sinergy solve D P --workers 1 --stop-at-first --time-limit {args.limit:g}`, seeds 0-{args.seeds - 1},"
        " trees alternating run by run; medians of the whole-process wall (s) and of the seconds to the"
        " first plan inside it (the JSON's; the limit where unsolved).",
        "",
        "| case | "
        + " | ".join(f"T{i + 1} solved | T{i + 1} wall | T{i + 1} first plan" for i in range(len(trees)))
        + " |",
        "|---|" + "---|---|---|" * len(trees),
    ]
    walls: dict[tuple[str, str], float] = {}
    for name, _, _ in cases(args.bp_dir):
        cells = []
        for tree in trees:
            rows = runs[name, tree]
            solved = sum(r["status"] == "solved" for r in rows)
            wall = statistics.median(r["wall"] for r in rows)
            first = statistics.median(r["seconds"] if r["status"] == "solved" else args.limit for r in rows)
            walls[name, tree] = wall
            cells.append(f"{solved}/{len(rows)} | {wall:.2f} | {first:.2f}")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "rnp-N.pddl against the Python robot domain's RNP-N, whole-process walls:",
        "",
        "| N | " + " | ".join(f"T{i + 1} PDDL / Python" for i in range(len(trees))) + " |",
        "|---|" + "---|" * len(trees),
    ]
    for n in range(5, 9):
        ratios = [walls[f"rnp-{n}.pddl", t] / walls[f"robot RNP-{n} (Python)", t] for t in trees]
        lines.append(f"| {n} | " + " | ".join(f"{r:.2f}" for r in ratios) + " |")
    after = os.getloadavg()
    lines += ["", f"Load average at the end: {after[0]:.2f}, {after[1]:.2f}, {after[2]:.2f}."]
    print("\n".join(lines))
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
