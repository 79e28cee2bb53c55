"""Read every folder of a downward-benchmarks checkout: each folder's every domain file, and a
sample of its problems checked against their domains and compiled.

    python benchmarks/ipc_sweep.py CHECKOUT [--problems 3] [--folders F ...] [--fd]
        [--limit 60] [--out benchmarks/results/pddl_sweep]

``CHECKOUT`` is a clone of aibasel/downward-benchmarks, or a bare git directory of one (such as
``fetch``'s mirror): then each folder is read from ``git --git-dir=CHECKOUT archive HEAD FOLDER``
into a temporary directory outside the repository (a file the mirror does not hold is
reported, not read). Problems are paired with their domain file by Fast Downward's own rule
(``driver/util.py``: ``domain.pddl``, ``PROBLEM-domain.pddl``, ``pNN-domain.pddl``,
``domain_PROBLEM``, ``domain-PROBLEM``). The sample: the first, middle and last problem of each
folder (``--problems``), and for each domain file read no problem yet, the first problem using it.

Per problem: read, checked against its domain and compiled (``compile_task``, the derived
predicates' rules ground), each within ``--limit`` seconds. A refusal is recorded with its
one-line message; with ``--fd``, Fast Downward's translator (``--translate`` of the
``up-fast-downward`` driver) runs on each refused pair, so the table says whether FD refuses it
too. Writes ``OUT/sweep.csv`` (one row per file) and ``OUT/sweep.md`` (per folder: files read,
refused and why, FD's verdict), the command and the machine's load at the top.
"""

from __future__ import annotations

import argparse
import csv
import os
import signal
import subprocess
import sys
import tempfile
import time
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).parent))

from _peers import fd_driver, load_average, report_head  # noqa: E402

from sinergy.compile import compile_task  # noqa: E402
from sinergy.errors import InputError, SinergyWarning  # noqa: E402
from sinergy.io.pddl import domain_for, read_domain, read_problem  # noqa: E402
from sinergy.model.problem import check_problem  # noqa: E402


class _Slow(Exception):
    pass


def _alarm(signum: int, frame: Any) -> None:
    raise _Slow


def is_domain(path: Path) -> bool:
    return "domain" in path.name


def folders(checkout: Path, wanted: list[str]) -> Iterator[tuple[str, Path, list[str]]]:
    """(folder name, local directory, files the mirror lacks) for each folder with PDDL files."""
    bare = not (checkout / ".git").exists() and (checkout / "HEAD").exists()
    if not bare:
        for d in sorted(p for p in checkout.rglob("*") if p.is_dir() and any(p.glob("*.pddl"))):
            name = str(d.relative_to(checkout))
            if not wanted or name in wanted:
                yield name, d, []
        return
    listing = subprocess.run(
        ["git", "--git-dir", str(checkout), "ls-tree", "-r", "--name-only", "HEAD"],
        capture_output=True, text=True, check=True,
    ).stdout.split()  # fmt: skip
    by_folder: dict[str, list[str]] = {}
    for path in listing:
        if path.endswith(".pddl") and "/" in path:
            by_folder.setdefault(path.rsplit("/", 1)[0], []).append(path)
    for name in sorted(by_folder):
        if wanted and name not in wanted:
            continue
        with tempfile.TemporaryDirectory(prefix="ipc-sweep-") as tmp:
            missing = []
            for path in by_folder[name]:
                shown = subprocess.run(
                    ["git", "--git-dir", str(checkout), "show", f"HEAD:{path}"], capture_output=True, check=False
                )
                if shown.returncode != 0:
                    missing.append(path.rsplit("/", 1)[1])
                    continue
                target = Path(tmp) / path
                target.parent.mkdir(parents=True, exist_ok=True)
                target.write_bytes(shown.stdout)
            yield name, Path(tmp) / name, missing


def timed(limit: float, work: Any) -> tuple[str, str, float]:
    """(status, message, seconds) of ``work()``: read, refused (its message), slow or crashed."""
    start = time.perf_counter()
    signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, limit)
    try:
        with warnings.catch_warnings(record=True) as said:
            warnings.simplefilter("always", SinergyWarning)
            work()
        notes = "; ".join(str(w.message).split(": ", 1)[-1] for w in said if issubclass(w.category, SinergyWarning))
        return "read", notes[:300], time.perf_counter() - start
    except InputError as error:
        return "refused", str(error).split(": ", 1)[-1][:300], time.perf_counter() - start
    except _Slow:
        return "slow", f"not done in {limit:g} s", time.perf_counter() - start
    except Exception as error:  # a crash is a bug of sinergy's: reported, not hidden
        return "crashed", f"{type(error).__name__}: {error}"[:300], time.perf_counter() - start
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)


def fd_translate(domain: Path, problem: Path, limit: float) -> str:
    """Fast Downward's translator on one pair: 'reads' or 'refuses: last line'."""
    driver = fd_driver()
    if driver is None:
        return "not run: up-fast-downward not installed"
    with tempfile.TemporaryDirectory(prefix="fd-translate-") as tmp:
        try:
            done = subprocess.run(
                [sys.executable, str(driver), "--translate", str(domain), str(problem)],
                capture_output=True, text=True, timeout=limit, cwd=tmp, check=False,
                preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
            )  # fmt: skip
        except subprocess.TimeoutExpired:
            return f"not done in {limit:g} s"
    if done.returncode == 0:
        return "reads"
    lines = [line for line in (done.stdout + done.stderr).splitlines() if line.strip()]
    return "refuses: " + (lines[-1][:200] if lines else f"exit {done.returncode}")


def sample(problems: list[Path], domains: list[Path], n: int) -> list[Path]:
    """The first, middle and last problems (n of them, spread), and a problem for each domain
    file none of those uses."""
    if not problems:
        return []
    picks = sorted({round(i * (len(problems) - 1) / max(1, n - 1)) for i in range(n)})
    chosen = [problems[i] for i in picks]
    used = {domain_for(p) for p in chosen}
    for d in domains:
        if d not in used:
            first = next((p for p in problems if domain_for(p) == d), None)
            if first is not None:
                chosen.append(first)
                used.add(d)
    return chosen


def sweep_folder(name: str, root: Path, missing: list[str], args: argparse.Namespace) -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = [
        {"folder": name, "file": f, "kind": "?", "status": "absent", "message": "not in the mirror"} for f in missing
    ]
    files = sorted(root.glob("*.pddl"))
    domains = [p for p in files if is_domain(p)]
    problems = [p for p in files if not is_domain(p)]
    read: dict[Path, Any] = {}
    for d in domains:
        status, message, took = timed(args.limit, lambda d=d: read.__setitem__(d, read_domain(d)))
        rows.append({"folder": name, "file": d.name, "kind": "domain", "status": status, "message": message,
                     "seconds": round(took, 3)})  # fmt: skip
    for p in sample(problems, domains, args.problems):
        d = domain_for(p)
        row = {"folder": name, "file": p.name, "kind": "problem", "domain": d.name if d else ""}
        if d is None:
            lacking = [m for m in missing if is_domain(Path(m)) and p.stem in m]
            if lacking:
                rows.append({**row, "status": "absent", "message": f"its domain {lacking[0]} is not in the mirror"})
            else:
                rows.append({**row, "status": "refused", "message": "no domain file by FD's naming rule"})
            continue
        if d not in read:
            rows.append({**row, "status": "skipped", "message": f"its domain {d.name} is not read"})
            continue

        def work(d: Path = d, p: Path = p) -> None:
            problem = read_problem(p)
            check_problem(read[d], problem)
            compile_task(read[d], problem, check=False)

        status, message, took = timed(args.limit, work)
        rows.append({**row, "status": status, "message": message, "seconds": round(took, 3)})
    if args.fd:
        for row in rows:
            if row["status"] in ("refused", "crashed", "slow"):
                problem = next((root / r["file"] for r in rows if r["kind"] == "problem" and r.get("domain")), None)
                if row["kind"] == "problem" and row.get("domain"):
                    row["fd"] = fd_translate(root / row["domain"], root / row["file"], args.limit)
                elif row["kind"] == "domain" and problem is not None:
                    pair = next((p for p in problems if domain_for(p) == root / row["file"]), problem)
                    row["fd"] = fd_translate(root / row["file"], pair, args.limit)
    return rows


FIELDS = ["folder", "file", "kind", "domain", "status", "message", "seconds", "fd"]


def report(rows: list[dict[str, Any]], out: Path, took: float, load: tuple[float, float]) -> None:
    head, machine = report_head("ipc_sweep.py", took)
    by_folder: dict[str, list[dict[str, Any]]] = {}
    for row in rows:
        by_folder.setdefault(row["folder"], []).append(row)
    lines = [head, "", machine, f"Load average (1 min) at the start {load[0]}, at the end {load[1]}.", ""]
    counts = {s: sum(1 for r in rows if r["status"] == s) for s in ("read", "refused", "slow", "crashed", "absent")}
    domains_read = sum(1 for r in rows if r["kind"] == "domain" and r["status"] == "read")
    domains = sum(1 for r in rows if r["kind"] == "domain")
    lines += [
        f"{len(by_folder)} folders; domain files read {domains_read} of {domains}; files in all: "
        + ", ".join(f"{k} {v}" for k, v in counts.items()),
        "",
        "| folder | domain files read | problems read | refused, slow or crashed (and FD's translator on them)"
        " | warnings |",
        "|---|---|---|---|---|",
    ]
    for folder, group in by_folder.items():
        doms = [r for r in group if r["kind"] == "domain"]
        probs = [r for r in group if r["kind"] == "problem"]
        bad = [r for r in group if r["status"] not in ("read", "skipped")]
        said = "; ".join(
            f"{r['file']}: {r['status']} {r['message']}" + (f" (FD {r['fd']})" if r.get("fd") else "") for r in bad
        )
        notes = sorted({r["message"] for r in group if r["status"] == "read" and r["message"]})
        lines.append(
            f"| {folder} | {sum(r['status'] == 'read' for r in doms)}/{len(doms)}"
            f" | {sum(r['status'] == 'read' for r in probs)}/{len(probs)} | {said or '-'}"
            f" | {'; '.join(notes)[:300] or '-'} |"
        )
    (out / "sweep.md").write_text("\n".join(lines) + "\n")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("checkout", type=Path)
    ap.add_argument("--problems", type=int, default=3, help="problems sampled per folder (default 3)")
    ap.add_argument("--folders", nargs="*", default=[], help="only these folders")
    ap.add_argument("--fd", action="store_true", help="run FD's translator on each refused pair")
    ap.add_argument("--limit", type=float, default=60.0, help="seconds per file (default 60)")
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results/pddl_sweep"))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    start, load0 = time.time(), load_average()
    rows: list[dict[str, Any]] = []
    with (args.out / "sweep.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=FIELDS, extrasaction="ignore")
        writer.writeheader()
        for name, root, missing in folders(args.checkout, args.folders):
            got = sweep_folder(name, root, missing, args)
            for row in got:
                writer.writerow(row)
            f.flush()
            rows += got
            bad = [r for r in got if r["status"] not in ("read", "skipped")]
            first = f", {len(bad)} not: {bad[0]['message'][:80]}" if bad else ""
            print(f"{name}: {len(got) - len(bad)} read{first}")
            sys.stdout.flush()
    report(rows, args.out, time.time() - start, (load0, load_average()))
    crashed = [r for r in rows if r["status"] == "crashed"]
    for r in crashed:
        print(f"CRASH {r['folder']}/{r['file']}: {r['message']}", file=sys.stderr)
    return 1 if crashed else 0


if __name__ == "__main__":
    os.environ.setdefault("PYTHONHASHSEED", "0")
    sys.exit(main())
