"""Derived predicates on the IPC's axiom domains: sinergy against Fast Downward lama-first.

    python benchmarks/axioms.py CHECKOUT [--first 5] [--time-limit 60] [--seeds 1]
        [--domains optical-telegraphs philosophers psr-small psr-middle psr-large]
        [--no-fd] [--sinergy-args "--search lama"] [--out benchmarks/results/axioms]

``CHECKOUT``: a clone of aibasel/downward-benchmarks or a bare git directory of one (files are
read into a temporary directory outside the repository, as in ``ipc_sweep.py``). The first
``--first`` problems of each domain (by file name), each paired with its domain file by FD's
rule. sinergy runs ``solve DOMAIN PROBLEM --workers 1 --time-limit T --stop-at-first`` (the
defaults otherwise); FD runs ``--alias lama-first``; both in a process of their own, timed
from start to exit (whole-process wall: reading, translating or compiling, searching,
validating), one after the other, never side by side. Every sinergy plan is checked by VAL
after its run (outside the time). Writes ``OUT/runs.csv`` and ``OUT/axioms.md`` with the
command and the load average at the top.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).parent))

from _peers import RunLog, fmt_s, load_average, report_head, run_fd, run_sinergy, val_check  # noqa: E402
from ipc_sweep import domain_for, folders, is_domain  # noqa: E402

DOMAINS = ["optical-telegraphs", "philosophers", "psr-small", "psr-middle", "psr-large"]
FIELDS = [
    "planner", "domain", "problem", "seed", "status", "seconds", "wall", "length", "valid", "peak_mb", "load", "note",
]  # fmt: skip


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("checkout", type=Path)
    ap.add_argument("--first", type=int, default=5)
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--domains", nargs="*", default=DOMAINS)
    ap.add_argument("--no-fd", action="store_true")
    ap.add_argument("--sinergy-args", default="", help="more flags for every sinergy run, e.g. '--search lama'")
    ap.add_argument("--memory-limit", type=int, default=8000, metavar="MB")
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results/axioms"))
    args = ap.parse_args()
    start, load0 = time.time(), load_average()
    log = RunLog(args.out / "runs.csv", FIELDS, resume=False)
    for name, root, _ in folders(args.checkout, args.domains):
        problems = sorted(p for p in root.glob("*.pddl") if not is_domain(p))[: args.first]
        with tempfile.TemporaryDirectory(prefix="axioms-") as keep:
            for problem in problems:
                domain = domain_for(problem)
                assert domain is not None, problem
                # the files stay where the runs read them until the domain is done
                local_domain = Path(keep) / domain.name
                local_domain.write_bytes(domain.read_bytes())
                local_problem = Path(keep) / problem.name
                local_problem.write_bytes(problem.read_bytes())
                run_all(args, log, name, local_domain, local_problem)
    log.close()
    report(log.rows, args.out, time.time() - start, (load0, load_average()))
    return 0


def run_all(args: argparse.Namespace, log: RunLog, name: str, domain: Path, problem: Path) -> None:
    for seed in range(args.seeds):

        def check(plan: str) -> dict[str, Any]:
            return val_check(domain, problem, plan, 120.0)

        row = run_sinergy(
            str(domain),
            problem,
            seed,
            args.time_limit,
            ["--workers", "1", *args.sinergy_args.split()],
            30.0,
            args.memory_limit,
            check=check,
        )
        said = log.add({**row, "planner": "sinergy", "domain": name, "problem": problem.name, "seed": seed,
                        "load": load_average()})  # fmt: skip
        print(f"sinergy {name}/{problem.name} seed {seed}: {said['status']} {said['seconds']} s"
              f" (wall {said['wall']} s) length {said['length']} VAL {said['valid']}", flush=True)  # fmt: skip
    if not args.no_fd:
        row = run_fd(domain, problem, args.time_limit, args.memory_limit, check=False)
        plan_ok = row.get("status") == "solved"
        said = log.add({**row, "planner": "fd-lama-first", "domain": name, "problem": problem.name, "seed": "",
                        "valid": "" if not plan_ok else row.get("valid", ""), "load": load_average()})  # fmt: skip
        print(f"fd {name}/{problem.name}: {said['status']} wall {said['wall']} s length {said['length']}", flush=True)


def _num(x: str) -> float | None:
    return float(x) if x not in ("", "None") else None


def report(rows: list[dict[str, str]], out: Path, took: float, load: tuple[float, float]) -> None:
    head, machine = report_head("axioms.py", took)
    lines = [
        head,
        "",
        machine,
        f"Load average (1 min) at the start {load[0]}, at the end {load[1]}; per run in runs.csv (`load`).",
        "",
        "sinergy: first plan (the search's clock) and whole-process wall (read, compile, search, validate);"
        " FD lama-first: whole-process wall. VAL checks every sinergy plan.",
        "",
        "| domain | problem | sinergy | first plan | wall | length | VAL | FD | FD wall | FD length |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    sin = [r for r in rows if r["planner"] == "sinergy"]
    fd = {(r["domain"], r["problem"]): r for r in rows if r["planner"] != "sinergy"}
    for r in sin:
        f = fd.get((r["domain"], r["problem"]), {})
        lines.append(
            f"| {r['domain']} | {r['problem']} | {r['status']} | {fmt_s(_num(r['seconds']))} | {fmt_s(_num(r['wall']))}"
            f" | {r['length'] or '-'} | {r['valid'] or '-'} | {f.get('status', '-')} | {fmt_s(_num(f.get('wall', '')))}"
            f" | {f.get('length') or '-'} |"
        )
    lines += ["", "| domain | sinergy solved | VAL-valid | FD solved | median wall sinergy / FD |"]
    lines += ["|---|---|---|---|---|"]
    for name in dict.fromkeys(r["domain"] for r in sin):
        mine = [r for r in sin if r["domain"] == name]
        theirs = [f for (d, _), f in fd.items() if d == name]
        walls = [
            _num(r["wall"]) / w  # type: ignore[operator]
            for r in mine
            if r["status"] == "solved"
            for f in [fd.get((name, r["problem"]), {})]
            if f.get("status") == "solved" and (w := _num(f["wall"]))
        ]
        ratio = f"{statistics.median(walls):.2f}" if walls else "-"
        lines.append(
            f"| {name} | {sum(r['status'] == 'solved' for r in mine)}/{len(mine)}"
            f" | {sum(r['valid'] == 'True' for r in mine)}"
            f" | {sum(f['status'] == 'solved' for f in theirs)}/{len(theirs)}"
            f" | {ratio} |"
        )
    (out / "axioms.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    sys.exit(main())
