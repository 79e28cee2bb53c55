"""Whole-process wall time of ``sinergy solve`` before and up to its first plan, for source trees
side by side (this one and, say, main's), with Fast Downward lama-first's on the same problems.

    python benchmarks/startup.py [--runs 3] [--workers 1] [--tree src] [--tree /path/to/main/src] [--no-rnp]
                                 [--out benchmarks/results/speed/startup.md]

Three sets, every run a fresh process (``sinergy solve D P --stop-at-first --no-progress --workers 1 --json``
with the tree on ``PYTHONPATH``), runs alternating tree by tree, medians printed:

* trivial shared IPC problems (FD lama-first solves each in well under a second whole-process):
  sinergy's wall against FD's (``fast-downward.py --alias lama-first``, the up-fast-downward wheel);
* rnp-5 … rnp-8 as PDDL (1.2 MB problems) against the same instances of the Python robot domain
  (``robot RNP-5``): the issue's "first plans within 2× of the Python domain's";
* for each task, where the time before the search goes, measured in one more fresh process per
  tree: interpreter and imports, reading the domain, reading the problem, compiling the task, and
  (PDDL) building the ground relaxation h_FF needs, growing the first generation's 200 random
  programs (default settings, seed 0); the search's own seconds are the JSON's.

Bytecode: the environment may set ``PYTHONDONTWRITEBYTECODE`` (then every run compiles every module
again, 0.2-0.3 s); an installed package has its bytecode, so each tree gets a private
``PYTHONPYCACHEPREFIX`` and one warm-up run (``--no-bytecode`` measures without). The machine's load
is printed with the figures: compare ratios measured in the same run.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _peers import fd_driver, load_average  # noqa: E402

from sinergy.io.instances import find_shared  # noqa: E402

TRIVIAL = [
    ("ipc/blocks/domain.pddl", "ipc/blocks/probBLOCKS-4-0.pddl"),
    ("ipc/gripper/domain.pddl", "ipc/gripper/prob01.pddl"),
    ("ipc/depot/domain.pddl", "ipc/depot/p01.pddl"),
    ("ipc/elevators-sat08-strips/domain.pddl", "ipc/elevators-sat08-strips/p01.pddl"),
    ("ipc/miconic/domain.pddl", "ipc/miconic/s1-0.pddl"),
    ("ipc/logistics00/domain.pddl", "ipc/logistics00/probLOGISTICS-4-0.pddl"),
    ("ipc/assembly/domain.pddl", "ipc/assembly/prob01.pddl"),
]
RNP = [(f"paper/rnp/rnp-{k}.pddl", f"RNP-{k}") for k in (5, 6, 7, 8)]

PHASES = r"""
import sys, time, json
t0 = time.perf_counter()
from sinergy.io.domains import load_domain
from sinergy.io.instances import load_instance
from sinergy.compile.task import compile_task
from sinergy.app import cli  # noqa: F401  (what the command imports)
t1 = time.perf_counter()
d = load_domain(sys.argv[1]); t2 = time.perf_counter()
p = load_instance(sys.argv[2], d); t3 = time.perf_counter()
task = compile_task(d, p); t4 = time.perf_counter()
relax = None
if sys.argv[1].endswith(".pddl"):
    from sinergy.heuristics.ground import RelaxedTask
    try:
        RelaxedTask.shared(task)
    except Exception:
        pass
    relax = time.perf_counter() - t4
from sinergy.gp.encoding import make_encoding
from sinergy.gp.run import Run
from sinergy.gp.settings import Settings
run = Run(make_encoding(task), Settings(seed=0))
t5 = time.perf_counter()
run._initial()
first = time.perf_counter() - t5
print(json.dumps({"imports": t1 - t0, "domain": t2 - t1, "problem": t3 - t2, "compile": t4 - t3, "relax": relax,
                  "first generation": first}))
"""


def _env(tree: str, bytecode: bool, cache: Path) -> dict[str, str]:
    env = {**os.environ, "PYTHONPATH": tree}
    if bytecode:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = str(cache)
    return env


def solve(tree_env: dict[str, str], domain: str, problem: str, limit: float, workers: int = 1) -> dict[str, object]:
    """One ``sinergy solve`` to its first plan: wall, exit status, and the JSON's figures."""
    with tempfile.TemporaryDirectory(prefix="startup-") as tmp:
        out = Path(tmp) / "run.json"
        args = [sys.executable, "-m", "sinergy", "solve", domain, problem, "--stop-at-first", "--no-progress"]
        args += ["--workers", str(workers)]
        args += ["--time-limit", str(limit), "--json", str(out)]
        start = time.perf_counter()
        done = subprocess.run(args, env=tree_env, capture_output=True, timeout=limit + 120, cwd=tmp)
        wall = time.perf_counter() - start
        data = json.loads(out.read_text()) if out.is_file() else {}
    return {
        "wall": wall,
        "rc": done.returncode,
        "seconds": data.get("seconds"),
        "first": data.get("first_solution_seconds"),
        "length": data.get("first_solution_length"),
    }


def phases(tree_env: dict[str, str], domain: str, problem: str) -> dict[str, float | None]:
    done = subprocess.run(
        [sys.executable, "-c", PHASES, domain, problem], env=tree_env, capture_output=True, text=True, timeout=600
    )
    if done.returncode != 0:
        return {}
    result: dict[str, float | None] = json.loads(done.stdout.strip().splitlines()[-1])
    return result


def fd(domain: str, problem: str) -> float | None:
    driver = fd_driver()
    if driver is None:
        return None
    with tempfile.TemporaryDirectory(prefix="startup-fd-") as tmp:
        args = [sys.executable, str(driver), "--plan-file", str(Path(tmp) / "plan"), "--alias", "lama-first"]
        start = time.perf_counter()
        done = subprocess.run([*args, domain, problem], capture_output=True, timeout=300, cwd=tmp)
        wall = time.perf_counter() - start
    return wall if done.returncode == 0 else None


def _median(values: list[float | None]) -> float | None:
    found = [v for v in values if v is not None]
    return statistics.median(found) if found else None


def _f(x: float | None, digits: int = 2) -> str:
    return "-" if x is None else f"{x:.{digits}f}"


def _ratio(a: float | None, b: float | None) -> str:
    return "-" if a is None or b is None or b == 0 else f"{a / b:.2f}"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--tree", action="append", help="a source tree (default: this one's src)")
    ap.add_argument("--limit", type=float, default=120.0, help="each solve's --time-limit")
    ap.add_argument("--no-rnp", action="store_true", help="the trivial problems only")
    ap.add_argument("--workers", type=int, default=1, help="sinergy's --workers (1: the harness's one-core row)")
    ap.add_argument("--no-bytecode", action="store_true", help="every module compiled at every start")
    ap.add_argument("--out", type=Path, help="write the tables there (markdown) too")
    args = ap.parse_args()
    shared = find_shared()
    if shared is None:
        print("shared benchmarks not found (set SINERGY_SHARED)", file=sys.stderr)
        return 2
    trees = args.tree or [str(ROOT / "src")]
    caches = tempfile.TemporaryDirectory(prefix="startup-pyc-")
    envs = {t: _env(t, not args.no_bytecode, Path(caches.name) / str(i)) for i, t in enumerate(trees)}
    tasks = [(str(shared / d), str(shared / p), "trivial") for d, p in TRIVIAL]
    if not args.no_rnp:
        domain = str(shared / "paper/domains/rnp.pddl")
        for pddl, name in RNP:
            tasks.append((domain, str(shared / pddl), name))
            tasks.append(("robot", name, "python"))
    loads = [load_average()]
    for t in trees:  # warm-up: bytecode written, files in the page cache
        solve(envs[t], tasks[0][0], tasks[0][1], args.limit, args.workers)
    runs: dict[tuple[int, str], list[dict[str, object]]] = {}
    fds: dict[int, list[float | None]] = {}
    began = time.perf_counter()
    for r in range(args.runs):
        for k, (domain, problem, kind) in enumerate(tasks):
            order = trees if r % 2 == 0 else trees[::-1]  # alternate which tree goes first
            for t in order:
                runs.setdefault((k, t), []).append(solve(envs[t], domain, problem, args.limit, args.workers))
            if kind == "trivial":
                fds.setdefault(k, []).append(fd(domain, problem))
        loads.append(load_average())
    split = {(k, t): phases(envs[t], d, p) for k, (d, p, _) in enumerate(tasks) for t in trees}
    loads.append(load_average())
    took = time.perf_counter() - began
    text = _report(args, trees, tasks, runs, fds, split, loads, took)
    print(text)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text)
    caches.cleanup()
    return 0


def _label(domain: str, problem: str) -> str:
    if domain == "robot":
        return f"robot {problem} (Python)"
    return f"{Path(domain).parent.name}/{Path(problem).name}"


def _report(args, trees, tasks, runs, fds, split, loads, took) -> str:  # type: ignore[no-untyped-def]
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    names = [f"T{i + 1}" for i in range(len(trees))]
    out = [
        "# Whole-process wall of `sinergy solve` to its first plan",
        "",
        f"`python benchmarks/startup.py --runs {args.runs} --workers {args.workers}"
        + (" --no-rnp " if args.no_rnp else " ")
        + " ".join(f"--tree {t}" for t in trees)
        + "`"
        f" at {commit.stdout.strip()}; {args.runs} runs each, alternating trees, medians; load (1 min)"
        f" {', '.join(f'{x:.1f}' for x in loads)}; {took:.0f} s;"
        f" bytecode {'off' if args.no_bytecode else 'on (a private cache per tree, warmed once)'}.",
        "",
        "Trees: " + "; ".join(f"{n} = `{t}`" for n, t in zip(names, trees)) + ".",
        "",
    ]
    head = "| task | " + " | ".join(f"{n} wall s" for n in names)
    head += " | " + " | ".join(f"{n} search s" for n in names[:2]) + " | length |"
    if len(trees) > 1:
        head += " T2/T1 wall |"
    head += " FD lama-first wall s | " + " | ".join(f"{n}/FD" for n in names[:2]) + " |"
    out += [head, "|" + "---|" * (head.count("|") - 1)]
    walls: dict[tuple[int, str], float | None] = {}
    over_fd: dict[str, list[float]] = {}
    for k, (domain, problem, kind) in enumerate(tasks):
        cells = [_label(domain, problem)]
        for t in trees:
            walls[k, t] = _median([float(x["wall"]) for x in runs[k, t] if x["rc"] == 0])  # type: ignore[arg-type]
            cells.append(_f(walls[k, t]))
        for t in trees[:2]:
            cells.append(_f(_median([x["seconds"] for x in runs[k, t] if x["rc"] == 0])))  # type: ignore[misc]
        lengths = sorted({str(x["length"]) for t in trees for x in runs[k, t]})
        cells.append("/".join(lengths))
        if len(trees) > 1:
            cells.append(_ratio(walls[k, trees[1]], walls[k, trees[0]]))
        f = _median(fds.get(k, [])) if kind == "trivial" else None
        cells += [_f(f)] + [_ratio(walls[k, t], f) for t in trees[:2]]
        out.append("| " + " | ".join(cells) + " |")
        for t in trees[:2]:
            if f and walls[k, t]:
                over_fd.setdefault(t, []).append(walls[k, t] / f)  # type: ignore[operator]
    if over_fd:
        out += [
            "",
            "Median wall over FD's on the trivial problems: "
            + "; ".join(f"{n} {statistics.median(over_fd[t]):.2f}" for n, t in zip(names, trees) if t in over_fd)
            + ".",
        ]
    if not args.no_rnp:
        out += ["", "rnp-K.pddl against the Python robot domain's RNP-K (whole wall, same tree):", ""]
        out += ["| instance | " + " | ".join(f"{n} pddl/python" for n in names) + " |", "|---|" + "---|" * len(trees)]
        for k, (_, _, kind) in enumerate(tasks):
            if kind.startswith("RNP-"):
                cells = [kind] + [_ratio(walls[k, t], walls[k + 1, t]) for t in trees]
                out.append("| " + " | ".join(cells) + " |")
    out += ["", "Before the search (one more fresh process per task and tree, seconds):", ""]
    out += [
        "| task | tree | imports | domain | problem | compile | ground relaxation | first generation |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for k, (domain, problem, _) in enumerate(tasks):
        for n, t in zip(names, trees):
            s = split[k, t]
            cells = [_label(domain, problem), n] + [
                _f(s.get(x), 3) for x in ("imports", "domain", "problem", "compile")
            ]
            cells += [_f(s.get("relax"), 3), _f(s.get("first generation"), 3)]
            out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    sys.exit(main())
