"""sinergy beside Fast Downward lama-first and pyperplan on the paper's instances and the shared scaling series.

The older runner: for RNP, BP and the scaling series the harness (``python -m benchmarks.harness --suite
paper-rnp paper-bp scale-bp scale-grid``: every peer, one core each, VAL on every plan) supersedes it; it is
kept for 2RNP, which the harness has no suite for. ``benchmarks/results/peers/`` is history.

    python benchmarks/peers.py [--time-limit 120] [--seeds 5] [--instances BP-? RNP-* ...]
        [--peers fd pyperplan] [--sinergy-args "--workers 2"] [--out benchmarks/results/peers] [--resume]

Instances (``shared/benchmarks/paper``; ``--list`` prints them): BP-1..7 (sinergy's ``briefcase`` domain on
``bp-adl/bp-N.pddl``), RNP-1..8 (``robot`` on ``maps/rnp-N.map``), 2RNP-1..5 (``two-robots`` on
``maps/2rnp-N.map``), and the scaling series bp-s5..s50, bp-m5..m30 (``briefcase``), rnp-p10..p200 and
rnp-e10..e200 (``robot`` on the maps). ``--instances`` takes names or globs, case-insensitive.

* sinergy: ``python -m sinergy solve DOMAIN PROBLEM --seed S --time-limit T --stop-at-first --no-progress
  --json ...`` (and ``--workers 1`` when this sinergy has that flag and ``--sinergy-args`` does not set it),
  seeds 0..N-1, each in a fresh process. Its time is the JSON's ``first_solution_seconds`` (from the start of
  the evolution: start-up, parsing and compiling are not in it, they are in the wall column), its length the
  ``first_solution_length``; medians are over the solved seeds. It is killed ``--grace`` seconds after T.
* Peers, once per instance, on the same PDDL: Fast Downward ``--alias lama-first`` on ``domains/bp-adl.pddl``
  (the paper's semantics, as sinergy's briefcase) and on ``rnp`` / ``2rnp``; pyperplan ``-s gbf -H hff``
  (STRIPS only) on ``bp-strips``, ``rnp`` and ``2rnp``. Their time is the wall time of the whole process under
  the same limit T (the process group is killed at T); their plans are counted by action lines and checked
  with ``sinergy validate``. The shared folder has no ``rnp`` PDDL for rnp-e150/e200 and rnp-p150/p200: those
  are generated from the maps into ``OUT/pddl`` (the generator gives back the shared files byte for byte).
  A peer is skipped on a series once it failed or timed out on a smaller instance of it (as RESULTS.md).
* Peak memory: the peak RSS of the largest process of the run (``/usr/bin/time -v``, psutil polling, and for
  FD its own "peak memory" lines), see ``benchmarks/_peers.py``.

Writes ``OUT/runs.csv`` (a row per run, appended as each ends; ``--resume`` keeps its rows and runs the
others) and ``OUT/peers.md``.
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import re
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import _peers as P  # benchmarks/_peers.py: the script's folder is on sys.path

from sinergy.io.instances import find_shared

FIELDS = [
    "instance",
    "series",
    "planner",
    "seed",
    "status",
    "seconds",
    "wall",
    "length",
    "plan_length",
    "peak_mb",
    "tree_mb",
    "evaluations",
    "generations",
    "operators",
    "valid",
    "time_limit",
    "args",
    "load",
    "note",
]


@dataclass
class Instance:
    name: str
    series: str
    meta_key: str
    domain: str  # sinergy's domain argument
    problem: Path  # sinergy's problem file
    pddl: dict[str, tuple[Path, Path]] = field(default_factory=dict)  # peer -> (domain, problem)
    make_pddl: Path | None = None  # the map to generate the rnp problem from, when the shared folder has none


def _numbered(folder: Path, pattern: str) -> list[tuple[int, Path]]:
    found = []
    for p in folder.glob("*"):
        m = re.fullmatch(pattern, p.stem)
        if m:
            found.append((int(m.group(1)), p))
    return sorted(found)


def instances(paper: Path, out: Path) -> list[Instance]:
    dom = paper / "domains"
    bp = {"fd": dom / "bp-adl.pddl", "pyperplan": dom / "bp-strips.pddl"}
    found: list[Instance] = []

    def briefcase(name: str, stem: str, series: str) -> Instance:
        pddl = {
            "fd": (bp["fd"], paper / "bp-adl" / f"{stem}.pddl"),
            "pyperplan": (bp["pyperplan"], paper / "bp-strips" / f"{stem}.pddl"),
        }
        return Instance(name, series, f"bp/{stem}", "briefcase", paper / "bp-adl" / f"{stem}.pddl", pddl)

    def grid(name: str, stem: str, series: str, two: bool = False) -> Instance:
        kind = "2rnp" if two else "rnp"
        problem = paper / kind / f"{stem}.pddl"
        inst = Instance(
            name, series, f"{kind}/{stem}", "two-robots" if two else "robot", paper / "maps" / f"{stem}.map"
        )
        if not problem.exists() and not two:
            inst.make_pddl, problem = inst.problem, out / "pddl" / f"{stem}.pddl"
        inst.pddl = {"fd": (dom / f"{kind}.pddl", problem), "pyperplan": (dom / f"{kind}.pddl", problem)}
        return inst

    for k, _ in _numbered(paper / "bp-adl", r"bp-(\d+)"):
        found.append(briefcase(f"BP-{k}", f"bp-{k}", "BP paper"))
    for k, _ in _numbered(paper / "maps", r"rnp-(\d+)"):
        found.append(grid(f"RNP-{k}", f"rnp-{k}", "RNP paper"))
    for k, _ in _numbered(paper / "maps", r"2rnp-(\d+)"):
        found.append(grid(f"2RNP-{k}", f"2rnp-{k}", "2RNP paper", two=True))
    for tag in ("s", "m"):
        for k, _ in _numbered(paper / "bp-adl", rf"bp-{tag}(\d+)"):
            found.append(briefcase(f"bp-{tag}{k}", f"bp-{tag}{k}", f"bp-{tag}"))
    for tag in ("p", "e"):
        for k, _ in _numbered(paper / "maps", rf"rnp-{tag}(\d+)"):
            found.append(grid(f"rnp-{tag}{k}", f"rnp-{tag}{k}", f"rnp-{tag}"))
    return found


def select(all_instances: list[Instance], patterns: list[str] | None) -> list[Instance]:
    if not patterns:
        return all_instances
    chosen = [i for i in all_instances if any(fnmatch.fnmatch(i.name.lower(), p.lower()) for p in patterns)]
    unknown = [p for p in patterns if not any(fnmatch.fnmatch(i.name.lower(), p.lower()) for i in all_instances)]
    if unknown:
        raise SystemExit(f"no instance matches {' '.join(unknown)} (see --list)")
    return chosen


def optimal(meta: dict, inst: Instance) -> str:
    m = meta.get(inst.meta_key)
    if m is None:
        return "?"
    if inst.domain == "briefcase":
        adl, strips = m.get("opt_adl"), m.get("opt_strips")
        return "?" if adl is None else f"{adl}" + (f" (STRIPS {strips})" if strips is not None else "")
    if m.get("opt") is not None:
        return str(m["opt"])
    return f">= {m['manhattan']} (Manhattan)" if m.get("manhattan") else "?"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    P.add_run_options(ap, seeds=5, out="benchmarks/results/peers")
    ap.add_argument("--instances", nargs="+", metavar="NAME", help="names or globs (default: all)")
    ap.add_argument("--list", action="store_true", help="list the instances and exit")
    args = ap.parse_args()
    shared = find_shared()
    if shared is None:
        print("shared/benchmarks not found (set SINERGY_SHARED)", file=sys.stderr)
        return 2
    paper = shared / "paper"
    out = Path(args.out).resolve()  # the peers run in temp folders: generated problems need absolute paths
    every = instances(paper, out)
    if args.list:
        for inst in every:
            print(f"{inst.name:10} {inst.series:11} {inst.domain} {inst.problem.relative_to(paper)}")
        return 0
    todo = select(every, args.instances)
    meta = json.loads((paper / "meta.json").read_text())
    peers = P.available_peers(args.peers)
    extra = P.sinergy_extra_args(args.sinergy_args)
    log = P.RunLog(out / "runs.csv", FIELDS, args.resume)
    done = {(r["instance"], r["planner"], r["seed"]) for r in log.rows}
    order = {inst.name: i for i, inst in enumerate(every)}
    n_runs = len(todo) * (args.seeds + len(peers))
    print(
        f"# {len(todo)} instances, sinergy x {args.seeds} seeds + {' '.join(peers) or 'no peers'},"
        f" {args.time_limit:g} s each at most; sinergy args: {' '.join(extra) or '-'}",
        file=sys.stderr,
    )
    start, i = time.time(), 0
    for inst in todo:
        for seed in range(args.seeds):
            i += 1
            if (inst.name, "sinergy", str(seed)) in done:
                continue
            load = P.load_average()
            mine = extra
            if inst.domain in ("robot", "two-robots"):
                mine = extra + P.grid_size_cap(P.parse_map(inst.problem.read_text())[0], extra)
            row = P.run_sinergy(inst.domain, inst.problem, seed, args.time_limit, mine, args.grace, args.memory_limit)
            row.update(instance=inst.name, series=inst.series, planner="sinergy", seed=seed, load=load)
            row.update(time_limit=args.time_limit, args=" ".join(mine))
            log.add(row)
            print(f"[{i}/{n_runs}] {inst.name} sinergy seed {seed}: {P.said(row)}", file=sys.stderr, flush=True)
        earlier = {x.name for x in every if x.series == inst.series and order[x.name] < order[inst.name]}
        for peer in peers:
            i += 1
            if (inst.name, peer, "0") in done:
                continue
            domain_file, problem_file = inst.pddl[peer]
            row = {"instance": inst.name, "series": inst.series, "planner": peer, "seed": 0}
            row.update(time_limit=args.time_limit, load=P.load_average())
            if P.failed_before(log.rows, peer, earlier):
                row.update(status="skipped", note="a smaller instance of the series failed")
            else:
                if inst.make_pddl is not None and not problem_file.exists():
                    n, blocks, s, g = P.parse_map(inst.make_pddl.read_text())
                    problem_file.parent.mkdir(parents=True, exist_ok=True)
                    problem_file.write_text(P.rnp_problem(problem_file.stem, n, blocks, s, g))
                row.update(
                    P.PEERS[peer](domain_file, problem_file, args.time_limit, args.memory_limit, not args.no_validate)
                )
            log.add(row)
            print(f"[{i}/{n_runs}] {inst.name} {peer}: {P.said(row)}", file=sys.stderr, flush=True)
    log.close()
    text = table(args, todo, log.rows, meta, peers, time.time() - start)
    (out / "peers.md").write_text(text)
    print(text)
    return 0


def table(
    args: argparse.Namespace,
    todo: list[Instance],
    rows: list[dict[str, str]],
    meta: dict,
    peers: list[str],
    took: float,
) -> str:
    limit = args.time_limit
    command, machine = P.report_head("peers.py", took)
    lines = [
        command,
        "",
        machine,
        f"Limit {limit:g} s per run; sinergy: seeds 0..{args.seeds - 1}, `--stop-at-first`"
        + (f", `{args.sinergy_args}`" if args.sinergy_args else "")
        + ". Runs were sequential, one process at a time.",
        "",
        "* sinergy: solved seeds / seeds; median over the solved seeds of the seconds to the first plan (the JSON's"
        " `first_solution_seconds`, from the start of the evolution) and of its length (`first_solution_length`);"
        " median wall time of the whole process (start-up, parsing, compiling, search) and peak RSS.",
        "* Peers: `wall time / plan length, peak RSS` of one run; the time is the whole process, translation included."
        " FD runs on `bp-adl` for BP (the semantics of sinergy's briefcase), pyperplan on `bp-strips` (STRIPS only):"
        " the BP optimum is +1 in STRIPS on BP-1/BP-2. `skipped`: a smaller instance of the series failed.",
        "* FD / sinergy: FD lama-first's time over sinergy's median time to the first plan (> 1: sinergy faster);"
        " `(wall)` uses sinergy's median wall time instead. `>`/`<` where one side did not finish within the limit.",
        "",
    ]
    heads = ["instance", "size", "optimal", "sinergy solved", "median s to first", "median first length"]
    heads += ["median wall", "sinergy peak", *(P.PEER_LABELS[p] for p in peers)]
    heads += ["FD / sinergy", "FD / sinergy (wall)"] if "fd" in peers else []
    lines += ["| " + " | ".join([*heads, "notes"]) + " |", "|" + "---|" * (len(heads) + 1)]
    for inst in todo:
        mine = [r for r in rows if r["instance"] == inst.name and r["planner"] == "sinergy"]
        ok = [r for r in mine if r["status"] == "solved"]
        first = P.median([float(r["seconds"]) for r in ok])
        length = P.median([float(r["length"]) for r in ok if r["length"]])
        wall = P.median([float(r["wall"]) for r in ok])
        peak = P.median([float(r["peak_mb"]) for r in mine if r["peak_mb"]])
        peer_rows = {
            p: next((r for r in reversed(rows) if r["instance"] == inst.name and r["planner"] == p), None)
            for p in peers
        }
        fd = peer_rows.get("fd")
        notes = [f"peer PDDL generated from {inst.problem.name}"] if inst.make_pddl is not None and peers else []
        if fd is not None and fd.get("operators"):
            notes.append(f"{int(float(fd['operators']))} FD operators")
        notes += [f"{p}: {r['note']}" for p, r in peer_rows.items() if r and r.get("note") and r["status"] == "solved"]
        failed = [r["status"] for r in mine if r["status"] in ("timeout", "failed")]
        if failed:
            notes.append(f"sinergy: {len(failed)} {'/'.join(sorted(set(failed)))}")
        m = meta.get(inst.meta_key, {})
        lines.append(
            f"| {inst.name} | {m.get('size', '?')} | {optimal(meta, inst)} | {len(ok)}/{len(mine)}"
            f" | {P.fmt_s(first)} | {'-' if length is None else f'{length:g}'} | {P.fmt_s(wall)} | {P.fmt_mb(peak)}"
            + "".join(f" | {P.peer_cell(peer_rows[p])}" for p in peers)
            + (f" | {ratio(fd, first, limit)} | {ratio(fd, wall, limit)}" if "fd" in peers else "")
            + f" | {'; '.join(notes)} |"
        )
    return "\n".join(lines) + "\n"


def ratio(fd: dict[str, str] | None, mine: float | None, limit: float) -> str:
    if fd is None or fd["status"] in ("skipped", "failed"):
        return "-"
    theirs = float(fd["seconds"]) if fd["status"] == "solved" else None
    if theirs is not None and mine is not None:
        return f"{theirs / max(mine, 1e-6):.3g}"
    if theirs is None and mine is not None:
        return f"> {limit / max(mine, 1e-6):.3g}"
    if theirs is not None:
        return f"< {theirs / limit:.3g}"
    return "-"


if __name__ == "__main__":
    sys.exit(main())
