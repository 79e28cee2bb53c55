"""The paper's Section 6 experiments (Tables 4, 5 and 6), regenerated from one command.

``sinergy experiments --table 4|5|6|all`` runs every instance of the table, in every encoding
asked for, with seeds ``0 … N-1`` (runs in parallel processes), and writes into the output
folder:

* ``results.csv``: one row per run;
* ``report.md``: one row per instance and encoding, beside the paper's first-solution
  generation, the optimal plan length and the peers' (Fast Downward, pyperplan) time and
  length from ``shared/benchmarks/paper/RESULTS.md`` (its copy in the package);
* ``convergence.csv`` and ``convergence.png``: best and mean fitness per generation, the
  median over seeds, one panel per instance and encoding.

What runs: by default the paper's own set-up (:data:`sinergy.gp.settings.PAPER_SETUP`, the same as ``solve --paper``):
200 individuals × 1000 generations, fitness-proportionate selection, reproduction and crossover
only (no mutation), the paper's argument binding, no local search and no goal-by-goal growth —
so the first-solution generations stand beside the paper's. The paper gives no depths or size
cap: the initial programs (ramped half-and-half, depths 4–10) and the 1000-node cap are
sinergy's. :func:`setup` with ``sinergy_gp`` (``--sinergy-gp``) runs sinergy's GP operators
instead — tournament selection (size 3; 7 for the robot domains, their recommendation) and
subtree mutation 0.1 — still without local search or growth; its report says that its
generation counts are not the paper's set-up's (:func:`paper_differences`).

Optimal lengths: the robot maps are solved exactly by :mod:`sinergy.check.gridsearch` (A*) when that
takes at most :data:`SEARCH_LIMIT` expansions, else ``meta.json``'s figure (or its lower bound)
is used; the briefcase optima are ``meta.json``'s (BFS, ADL semantics).
"""

from __future__ import annotations

import contextlib
import csv
import json
import math
import multiprocessing
import multiprocessing.connection
import os
import re
import signal
import statistics
import sys
import time
import warnings
from collections import deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, field
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

from ..check.gridsearch import search
from ..errors import InputError, SinergyWarning
from ..gp.binding import PAPER_BINDING
from ..gp.run import Stop
from ..gp.settings import PAPER_SETUP, Settings, layered
from ..io.domains import load_domain
from ..io.instances import instance_path, packaged_file
from ..io.maps import read_map
from ..parallel.runners import die_with, reap
from ..solving.load import load
from ..solving.planner import solve

__all__ = ["TABLES", "Row", "RunRecord", "Peers", "run_experiments", "write_report"]

SEARCH_LIMIT = 50_000  # enough for every paper map but 2RNP-5 (which it gives up on)

SINERGY_GP_SETUP: dict[str, Any] = {"population": 200, "local_search": 0, "growth": 0}
"""``--sinergy-gp``: sinergy's GP operators (the :class:`Settings` defaults and the domains'
recommendations: tournaments of 3, 7 for the robot domains; subtree mutation 0.1) on the paper's
budget, without local search or growth."""


def setup(sinergy_gp: bool = False) -> dict[str, Any]:
    """The settings every run of the tables starts from (the flags given are layered on top)."""
    return dict(SINERGY_GP_SETUP if sinergy_gp else PAPER_SETUP)


def paper_differences(settings: dict[str, Any], domains: Iterable[str], binding: str = PAPER_BINDING) -> list[str]:
    """How the runs' settings (each domain's recommendation under ``settings``) differ from the paper's
    set-up, in words; empty when every run used it, so that its generation counts compare with the paper's."""
    out: list[str] = []
    for name in domains:
        run = layered(load_domain(name).settings, settings)
        for key, want in PAPER_SETUP.items():
            got = getattr(run, key)
            if key == "generations" or (key == "fitness" and {got, want} <= {"auto", "goals"}):
                continue  # a budget (the report states it), and "auto" is "goals" for a Python domain
            if got != want:
                what = f"{key.replace('_', ' ')} {got}"
                if key == "selection" and got == "tournament":
                    what += f" (size {run.tournament_size})"
                what = f"{name}: {what}"
                if what not in out:
                    out.append(what)
    if binding != PAPER_BINDING:
        out.append(f"binding {binding}")
    return out


@dataclass(frozen=True, slots=True)
class Row:
    """One instance of a paper table."""

    instance: str  # built-in instance name
    domain: str
    description: str
    paper: int | None  # the paper's generation of first solution (None: not solved)
    peer_key: tuple[str, str]  # (instance, encoding) in RESULTS.md
    meta_key: str  # key in meta.json


def _rnp_rows() -> list[Row]:
    descriptions = [
        "4x4, 6 blocks",
        "4x4, 6 blocks",
        "8x8, 18 blocks, at least 6 pushes",
        "50x50, no blocks",
        "100x100, no blocks",
        "100x100, RNP-1's blocks",
        "100x100, RNP-2's blocks",
        "100x100, RNP-3's blocks",
    ]
    paper = [1, 1, 10, 150, 317, 354, 333, 353]
    return [
        Row(f"RNP-{i}", "robot", d, g, (f"rnp-{i}", "rnp"), f"rnp/rnp-{i}")
        for i, (d, g) in enumerate(zip(descriptions, paper), start=1)
    ]


def _two_rnp_rows() -> list[Row]:
    blocks = [0, 2, 5, 10]
    rows = [
        Row(f"2RNP-{i}", "two-robots", f"8x8, {b} blocks", g, (f"2rnp-8-o{b}", "2rnp"), f"2rnp/2rnp-{i}")
        for i, (b, g) in enumerate(zip(blocks, [9, 14, 24, 49]), start=1)
    ]
    rows.append(Row("2RNP-5", "two-robots", "100x100, 18 blocks", None, ("2rnp-100-o18", "2rnp"), "2rnp/2rnp-5"))
    return rows


def _bp_rows() -> list[Row]:
    sizes = [(4, 5, 1), (5, 5, 1), (5, 5, 5), (10, 10, 1), (10, 10, 2), (10, 10, 5), (10, 10, 10)]
    paper = [59, 42, 42, 66, 68, 136, None]
    return [
        Row(f"BP-{i}", "briefcase", f"{o} obj, {n} loc, {b} bc", g, (f"bp-{i}", "bp-adl"), f"bp/bp-{i}")
        for i, ((o, n, b), g) in enumerate(zip(sizes, paper), start=1)
    ]


TABLES: dict[str, tuple[str, list[Row]]] = {
    "4": ("Table 4: the single robot navigation problem (RNP)", _rnp_rows()),
    "5": ("Table 5: the two-robot navigation problem (2RNP)", _two_rnp_rows()),
    "6": ("Table 6: the briefcase problem (BP)", _bp_rows()),
}


def table_rows(table: str) -> list[tuple[str, Row]]:
    """``[(table number, row), ...]`` for ``4``, ``5``, ``6`` or ``all``."""
    keys = list(TABLES) if table == "all" else [table]
    for k in keys:
        if k not in TABLES:
            raise InputError(f"unknown table {table!r}: choose 4, 5, 6 or all")
    return [(k, row) for k in keys for row in TABLES[k][1]]


# -- one run ---------------------------------------------------------------------------
@dataclass(slots=True)
class RunRecord:
    """What one run of one instance, encoding and seed gave (a row of ``results.csv``)."""

    instance: str
    encoding: str
    seed: int
    solved: bool
    first_solution_generation: int | None
    first_length: int | None
    best_length: int | None
    evaluations: int
    seconds: float
    first_solution_seconds: float | None
    generations: int
    best_fitness: list[float] = field(default_factory=list, repr=False)  # per generation
    mean_fitness: list[float] = field(default_factory=list, repr=False)
    warnings: list[str] = field(default_factory=list, repr=False)  # the run's warnings (SinergyWarning)
    stopped: str = ""  # why the run ended: generations, time-limit, first-solution (interrupted: not counted)

    CSV_FIELDS = (
        "instance",
        "encoding",
        "seed",
        "solved",
        "first_solution_generation",
        "first_length",
        "best_length",
        "evaluations",
        "seconds",
        "first_solution_seconds",
        "generations",
        "stopped",
    )

    def csv_row(self) -> dict[str, Any]:
        d = asdict(self)
        d["seconds"] = f"{self.seconds:.3f}"
        if self.first_solution_seconds is not None:
            d["first_solution_seconds"] = f"{self.first_solution_seconds:.3f}"
        return {k: ("" if d[k] is None else d[k]) for k in self.CSV_FIELDS}


def run_one(
    instance: str,
    domain_name: str,
    encoding_name: str,
    seed: int,
    settings: dict[str, Any],
    binding: str,
) -> RunRecord:
    """Solve ``instance`` once (in a worker process) with ``binding`` (``sinergy experiments
    --binding``: the paper's by default, the tables reproduce the paper)."""
    with warnings.catch_warnings(record=True) as caught:  # shown once per distinct text by the caller
        warnings.simplefilter("always", SinergyWarning)
        loaded = load(domain_name, instance, encoding=encoding_name, binding=binding)
        encoding = loaded.encoding
        start = time.perf_counter()
        solution = solve(encoding, layered(loaded.domain.settings, settings, seed=seed))
        seconds = time.perf_counter() - start
    result = solution.result
    solved = bool(result.solved and solution.confirmed)
    return RunRecord(
        instance=instance,
        encoding=encoding_name,
        seed=seed,
        solved=solved,
        first_solution_generation=result.first_solution_generation if solved else None,
        first_length=result.first_solution_length if solved else None,
        best_length=len(solution.plan) if solved else None,
        evaluations=result.evaluations,
        seconds=seconds,
        first_solution_seconds=result.first_solution_seconds if solved else None,
        generations=result.generations,
        best_fitness=[h.best_fitness for h in result.history],
        mean_fitness=[h.mean_fitness for h in result.history],
        warnings=[f"warning: {w.message}" for w in caught if issubclass(w.category, SinergyWarning)],
        stopped=result.stopped,
    )


# -- the peers and the optima -----------------------------------------------------------
@dataclass(slots=True)
class Peers:
    """Optimal lengths and the peers' results on the paper's instances (the package's copies of
    ``shared/benchmarks/paper/meta.json`` and ``RESULTS.md``)."""

    optimum: dict[str, str] = field(default_factory=dict)  # instance -> "198" or "≥ 396"
    lama: dict[str, str] = field(default_factory=dict)  # instance -> "16.34 s / 198"
    pyperplan: dict[str, str] = field(default_factory=dict)

    @classmethod
    def load(cls, rows: Iterable[Row]) -> Peers:
        peers = cls()
        rows = list(rows)
        meta: dict[str, Any] = json.loads(packaged_file("paper/meta.json").read_text())
        table: dict[tuple[str, str], list[str]] = {}
        for line in packaged_file("paper/RESULTS.md").read_text().splitlines():
            cells = [c.strip() for c in line.split("|")]
            if len(cells) > 8:
                table[(cells[1], cells[2])] = cells
        for row in rows:
            peers.optimum[row.instance] = _optimum(row, meta.get(row.meta_key, {}))
            found = table.get(row.peer_key)
            if found:
                peers.lama[row.instance] = _peer_cell(found[5])
                peers.pyperplan[row.instance] = _peer_cell(found[7])
        return peers


def _optimum(row: Row, meta: dict[str, Any]) -> str:
    if row.domain == "briefcase":
        opt = meta.get("opt_adl")
        return str(opt) if opt is not None else "?"
    try:
        path = instance_path(row.instance)
        found = search(read_map(path), max_expansions=SEARCH_LIMIT) if path is not None else None
    except InputError:
        found = None
    if found is not None and found.status == "solved":
        return str(found.length)
    if meta.get("opt") is not None:
        return str(meta["opt"])
    if meta.get("manhattan") is not None:
        return f"≥ {meta['manhattan']}"
    return "?"


def _peer_cell(cell: str) -> str:
    """``"16.34s / 198, 278 MB"`` → ``"16.34 s / 198"``; time-outs and the rest as they are."""
    m = re.match(r"([\d.]+)s / (\d+)", cell)
    if m:
        return f"{m.group(1)} s / {m.group(2)}"
    if cell.startswith("timeout"):
        return "timeout (120 s)"
    if cell.startswith("n/a"):
        return "n/a"
    return cell.split(",")[0] or "–"


# -- running ----------------------------------------------------------------------------
Job = tuple[str, Row, str, int]  # (table, row, encoding, seed)


def check_encodings(rows: Iterable[Row], wanted: Sequence[str]) -> None:
    """Every name in ``wanted`` must be an encoding of at least one of the rows' domains."""
    known = {n for d in {row.domain for row in rows} for n in load_domain(d).encoding_names()}
    unknown = [n for n in wanted if n != "all" and n not in known]
    if unknown:
        raise InputError(f"unknown encoding(s) {', '.join(unknown)} (these tables have: {', '.join(sorted(known))})")


def encodings_for(row: Row, wanted: Sequence[str] | None) -> list[str]:
    """The encodings to run for ``row``: those of ``wanted`` its domain has (else its default),
    or by default every encoding for 2RNP and BP, which the report compares, and RNP's default."""
    names = load_domain(row.domain).encoding_names()
    if wanted is None:
        return names if row.domain != "robot" else names[:1]
    if "all" in wanted:
        return names
    chosen = [n for n in wanted if n in names]
    return chosen or names[:1]


def run_experiments(
    jobs: Sequence[Job],
    settings: dict[str, Any],
    *,
    workers: int,
    on_done: Callable[[int, int, RunRecord], None] | None = None,
    binding: str,
) -> tuple[list[RunRecord], bool, BaseException | None]:
    """Run every job: ``(records in job order, whether all finished, the error that stopped
    them)``. An interrupt (Ctrl-C) stops the runs; a run it cut short is not counted. A run
    that fails (bad input, a crashed worker) stops the rest; the runs done are kept."""
    records: dict[int, RunRecord] = {}
    complete = True
    failure: BaseException | None = None

    def keep(i: int, record: RunRecord) -> bool:
        """Record a finished run; False when the interrupt cut it short."""
        if record.stopped == Stop.INTERRUPTED:
            return False
        records[i] = record
        if on_done:
            on_done(len(records), len(jobs), record)
        return True

    if workers <= 1:
        try:
            for i, (_, row, enc, seed) in enumerate(jobs):
                if not keep(i, run_one(row.instance, row.domain, enc, seed, settings, binding)):
                    complete = False
                    break
        except KeyboardInterrupt:
            complete = False
        except Exception as error:  # reported by the caller, after writing what finished
            complete, failure = False, error
        return [records[i] for i in sorted(records)], complete, failure
    try:
        _pooled(jobs, settings, workers, binding, keep)
    except KeyboardInterrupt:
        complete = False
    except Exception as error:  # likewise
        complete, failure = False, error
    return [records[i] for i in sorted(records)], complete, failure


def _lost(job: Job, exitcode: int | None) -> RunRecord:
    """The record of a run whose worker process died before it reported (``stopped``: worker-died)."""
    _, row, enc, seed = job
    how = "died" if exitcode is None else f"exited with status {exitcode}"
    if exitcode is not None and exitcode < 0:
        with contextlib.suppress(ValueError):
            how = f"was killed by {signal.Signals(-exitcode).name}"
    return RunRecord(
        instance=row.instance,
        encoding=enc,
        seed=seed,
        solved=False,
        first_solution_generation=None,
        first_length=None,
        best_length=None,
        evaluations=0,
        seconds=0.0,
        first_solution_seconds=None,
        generations=0,
        warnings=[f"warning: the worker process of {row.instance} {enc} seed {seed} {how}: the run is lost"],
        stopped=Stop.WORKER_DIED,
    )


def _work(connection: Connection, inherited: list[Connection], coordinator: int, job: Job, *run: Any) -> None:
    """A worker process: one run, its record (or what it raised) sent back."""
    for other in inherited:  # the other runs' pipes, forked along: only the coordinator may hold them
        other.close()
    die_with(coordinator)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the coordinator decides what Ctrl-C means
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not the coordinator's handler: a worker just ends
    _, row, enc, seed = job
    try:
        reply: Any = ("done", run_one(row.instance, row.domain, enc, seed, *run))
    except BaseException as error:
        if isinstance(error, InputError):
            reply = ("failed", error)
        else:
            reply = ("failed", RuntimeError(f"{type(error).__name__}: {error}".splitlines()[0]))
    try:
        connection.send(reply)
    except Exception:  # unpicklable: its text
        connection.send(("failed", RuntimeError(str(reply[1]))))
    connection.close()


def _pooled(
    jobs: Sequence[Job],
    settings: dict[str, Any],
    workers: int,
    binding: str,
    keep: Callable[[int, RunRecord], bool],
) -> None:
    """The runs in at most ``workers`` forked processes at a time, one process per run, each
    ending with this one whatever ends it (:func:`~sinergy.parallel.runners.die_with`). A run
    whose process dies (killed, out of memory) is recorded as lost (:func:`_lost`) and the
    others go on; a run that raises stops them all (its error raised here), and so does an
    interrupt (``KeyboardInterrupt``), which :func:`run_experiments` reports."""
    context = multiprocessing.get_context("fork")
    waiting = deque(enumerate(jobs))
    running: dict[Connection, tuple[int, Any]] = {}
    me = os.getpid()
    try:
        while waiting or running:
            while waiting and len(running) < workers:
                i, job = waiting.popleft()
                receive, send = context.Pipe(duplex=False)
                inherited = [*running, receive]
                process = context.Process(target=_work, args=(send, inherited, me, job, settings, binding), daemon=True)
                process.start()
                send.close()
                running[receive] = (i, process)
            for ready in multiprocessing.connection.wait(list(running)):
                assert isinstance(ready, Connection)
                i, process = running.pop(ready)
                try:
                    kind, value = ready.recv()
                except (EOFError, OSError):  # it died before it answered
                    kind, value = "lost", None
                ready.close()
                process.join(timeout=5)
                if kind == "failed":
                    raise value
                if kind == "lost":
                    value = _lost(jobs[i], process.exitcode)
                if not keep(i, value):
                    raise KeyboardInterrupt
    finally:
        for connection, (_, process) in running.items():
            with contextlib.suppress(Exception):
                process.terminate()
            reap(process)
            connection.close()


# -- writing ----------------------------------------------------------------------------
def _values(records: Iterable[RunRecord], attr: str) -> list[float]:
    return [v for v in (getattr(r, attr) for r in records) if v is not None]


def _median(values: Sequence[float], digits: int = 0) -> str:
    if not values:
        return "–"
    m = statistics.median(values)
    return f"{m:.{digits}f}"


def _span(values: Sequence[float]) -> str:
    if not values:
        return "–"
    return f"{statistics.median(values):.0f} ({min(values):.0f}–{max(values):.0f})"


def unsolved_cell(records: Sequence[RunRecord], cap: int) -> str:
    """What the unsolved runs reached, so that a run cut short is never read as one that searched the
    whole budget: ``"–"`` when every run solved, else per way of ending the generations reached, e.g.
    ``"2 cut by the time limit at gen 212, 305; 1 ran all 1000"``."""
    unsolved = [r for r in records if not r.solved]
    if not unsolved:
        return "–"
    parts = []
    by_stop: dict[str, list[int]] = {}
    for r in unsolved:
        by_stop.setdefault(r.stopped, []).append(r.generations)
    for stop, gens in by_stop.items():
        gens.sort()
        at = ", ".join(map(str, gens)) if len(gens) <= 4 else f"{statistics.median(gens):.0f} ({gens[0]}–{gens[-1]})"
        if stop == Stop.GENERATIONS and all(g >= cap for g in gens):
            parts.append(f"{len(gens)} ran all {cap}")
        elif stop == Stop.TIME_LIMIT:
            parts.append(f"{len(gens)} cut by the time limit at gen {at}")
        else:
            parts.append(f"{len(gens)} {stop or 'ended'} at gen {at}")
    return "; ".join(parts)


def cut_short_line(records: Sequence[RunRecord], cap: int) -> str:
    """The report's line on runs the time limit ended before the generation cap (empty when none):
    their 'solved' counts only what the limit left them, the 'unsolved' column gives how far they got."""
    cut = [r for r in records if r.stopped == Stop.TIME_LIMIT and r.generations < cap]
    if not cut:
        return ""
    unsolved = [r for r in cut if not r.solved]
    return (
        f"{len(cut)} run(s) were ended by the time limit before generation {cap}"
        f" ({len(unsolved)} of them unsolved, reaching generations {min(r.generations for r in cut)}–"
        f"{max(r.generations for r in cut)}): an unsolved one is unsolved within the time limit, not within"
        f" {cap} generations; the 'unsolved runs' column gives the generation each reached."
    )


def write_results(records: Sequence[RunRecord], out: Path) -> None:
    with (out / "results.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=RunRecord.CSV_FIELDS)
        writer.writeheader()
        for r in records:
            writer.writerow(r.csv_row())


def _groups(jobs: Sequence[Job], records: Sequence[RunRecord]) -> list[tuple[str, Row, str, list[RunRecord]]]:
    """``(table, row, encoding, its records)`` in job order, one per row and encoding."""
    seen: dict[tuple[str, str], tuple[str, Row, str, list[RunRecord]]] = {}
    for table, row, enc, _ in jobs:
        seen.setdefault((row.instance, enc), (table, row, enc, []))
    for r in records:
        seen[(r.instance, r.encoding)][3].append(r)
    return list(seen.values())


def write_report(
    jobs: Sequence[Job],
    records: Sequence[RunRecord],
    settings: dict[str, Any],
    peers: Peers,
    out: Path,
    *,
    wall: float,
    complete: bool,
    binding: str,
) -> str:
    """Write ``report.md`` and return its text (runs lost with their worker are named, not counted).
    It says whether the runs used the paper's set-up (:func:`paper_differences`); when they did not,
    the paper's column is headed as another set-up's, not as a comparison."""
    lost = [r for r in records if r.stopped == Stop.WORKER_DIED]
    records = [r for r in records if r.stopped != Stop.WORKER_DIED]
    domains = dict.fromkeys(row.domain for _, row, _, _ in jobs)  # each once, in job order
    recommended = {name: load_domain(name).settings for name in domains}
    extra = ""
    for name, rec in recommended.items():
        unused = {"tournament_size"} if settings.get("selection") == "proportionate" else set()
        own = ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in rec.items() if k not in settings and k not in unused)
        if own:
            extra += f"; {name}: {own} (the domain's recommendation)"
    differences = paper_differences(settings, domains, binding)
    cap = int(settings.get("generations") or PAPER_SETUP["generations"])
    lines = [
        "# SINERGY's Section 6 experiments, regenerated",
        "",
        describe(settings)
        + extra
        + f"; {len(records)} runs in {wall:.0f} s wall"
        + ("" if complete else " — INTERRUPTED: only the runs that finished are counted")
        + (
            f"; LOST: {len(lost)} run(s) whose worker process died, not counted"
            f" ({', '.join(f'{r.instance} {r.encoding} seed {r.seed}' for r in lost)})"
            if lost
            else ""
        )
        + ".",
        setup_line(differences),
        *([cut] if (cut := cut_short_line(records, cap)) else []),
        "Generations count from 1 (the initial population). Lengths and times are medians over the"
        " solved runs; 'median s' is the whole run. Peers: `shared/benchmarks/paper/RESULTS.md`"
        " (Fast Downward lama-first, pyperplan gbf+hFF; time / length, 120 s limit).",
        "",
    ]
    current = None
    header = (
        "| instance | encoding | solved | unsolved runs: generations reached | first-solution gen, median (min–max) |"
        + (" paper |" if not differences else " paper (its set-up, not this one) |")
        + " first len | best len |"
        " optimal | median s to first | median s | FD lama-first | pyperplan |"
    )
    for table, row, enc, rs in _groups(jobs, records):
        if table != current:
            current = table
            lines += ["", f"## {TABLES[table][0]}", "", header, "|" + "---|" * 13]
        solved = [r for r in rs if r.solved]
        lines.append(
            f"| {row.instance} ({row.description}) | {enc} | {len(solved)}/{len(rs)} | {unsolved_cell(rs, cap)} |"
            f" {_span(_values(solved, 'first_solution_generation'))} | {row.paper if row.paper else '– (unsolved)'} |"
            f" {_median(_values(solved, 'first_length'))} | {_median(_values(solved, 'best_length'))} |"
            f" {peers.optimum.get(row.instance, '?')} | {_median(_values(solved, 'first_solution_seconds'), 2)} |"
            f" {_median(_values(rs, 'seconds'), 1)} | {peers.lama.get(row.instance, '–')} |"
            f" {peers.pyperplan.get(row.instance, '–')} |"
        )
    text = "\n".join(lines) + "\n"
    (out / "report.md").write_text(text)
    return text


def setup_line(differences: Sequence[str]) -> str:
    """The report's line on the set-up: the paper's, or how these runs differ from it."""
    if not differences:
        return (
            "Set-up: the paper's (fitness-proportionate selection, reproduction and crossover, no mutation, the"
            " paper's binding, no local search or growth, 200 individuals; initial depths 4–10 and the 1000-node cap"
            " are sinergy's, the paper gives none): the first-solution generations compare with the paper's column"
            " (up to the generation cap above; the paper's was 1000)."
        )
    return (
        "Set-up: NOT the paper's — " + "; ".join(differences) + ". The paper's column is its own set-up's"
        " (proportionate selection, no mutation): shown for reference, these generation counts do not compare with it."
    )


def describe(settings: dict[str, Any]) -> str:
    """The run settings in words: population × generations and what else was given."""
    d = Settings()
    text = f"{settings.get('population', d.population)} individuals × {settings.get('generations', d.generations)}"
    text += " generations"
    for key, value in settings.items():
        if key in ("population", "generations", "time_limit", "stop_at_first") or value is None:
            continue
        text += f", {key.replace('_', ' ')} {value}"
    if settings.get("time_limit"):
        text += f", at most {settings['time_limit']:g} s per run"
    if settings.get("stop_at_first"):
        text += ", each run stopped at its first solution"
    return text


def convergence(records: Sequence[RunRecord], attr: str) -> list[float]:
    """The per-generation median over ``records`` of ``attr`` (runs that ended count no more;
    infinite fitness, a raising program's, is left out)."""
    series = [getattr(r, attr) for r in records]
    length = max((len(s) for s in series), default=0)
    out = []
    for g in range(length):
        values = [s[g] for s in series if g < len(s) and math.isfinite(s[g])]
        out.append(statistics.median(values) if values else math.nan)
    return out


def write_convergence(jobs: Sequence[Job], records: Sequence[RunRecord], out: Path) -> None:
    """``convergence.csv`` and ``convergence.png`` (one panel per instance and encoding)."""
    groups = [(row, enc, rs) for _, row, enc, rs in _groups(jobs, records) if rs]
    with (out / "convergence.csv").open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["instance", "encoding", "generation", "median_best_fitness", "median_mean_fitness"])
        for row, enc, rs in groups:
            for g, (b, m) in enumerate(zip(convergence(rs, "best_fitness"), convergence(rs, "mean_fitness")), 1):
                writer.writerow([row.instance, enc, g, f"{b:.6g}", f"{m:.6g}"])
    panels = [
        (f"{row.instance} ({enc}), {len(rs)} seeds", convergence(rs, "best_fitness"), convergence(rs, "mean_fitness"))
        for row, enc, rs in groups
    ]
    draw_panels(panels, out / "convergence.png")


def draw_panels(panels: Sequence[tuple[str, Sequence[float], Sequence[float]]], path: Path) -> None:
    """``convergence.png``: a panel per (title, median best fitness, median mean fitness), by
    generation from 1, four panels to a row."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = max(1, len(panels))
    cols = min(4, n)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 3 * rows), squeeze=False)
    for ax, (title, best, mean) in zip(axes.flat, panels):
        gens = range(1, len(best) + 1)
        ax.plot(gens, mean, color="tab:gray", linewidth=1, label="mean")
        ax.plot(gens, best, color="tab:blue", linewidth=1.5, label="best")
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("generation", fontsize=8)
        ax.set_ylabel("fitness (median)", fontsize=8)
        ax.set_yscale("symlog", linthresh=1.0)
        ax.tick_params(labelsize=7)
        ax.legend(fontsize=7)
    for ax in list(axes.flat)[len(panels) :]:
        ax.set_visible(False)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def progress_printer(enabled_bar: bool) -> tuple[Callable[[int, int, RunRecord], None], Callable[[], None]]:
    """A progress display (runs done / total, the instance just finished): a tqdm bar on a
    terminal, else one line per run on stderr."""
    bar: Any = None
    shown: set[str] = set()

    def done(n: int, total: int, r: RunRecord) -> None:
        nonlocal bar
        for line in r.warnings:
            if line not in shown:
                shown.add(line)
                print(line, file=sys.stderr)
        what = (
            f"{r.instance} ({r.encoding}) seed {r.seed}: "
            + (f"solved at gen {r.first_solution_generation}, best {r.best_length}" if r.solved else "not solved")
            + f", {r.seconds:.1f} s"
        )
        if r.stopped == Stop.WORKER_DIED:
            what = f"{r.instance} ({r.encoding}) seed {r.seed}: lost (its worker process died)"
        if enabled_bar:
            if bar is None:
                from tqdm import tqdm

                bar = tqdm(total=total, file=sys.stderr, unit="run", dynamic_ncols=True, leave=False)
            bar.update(1)
            bar.set_postfix_str(what, refresh=True)
        else:
            print(f"[{n}/{total}] {what}", file=sys.stderr, flush=True)

    def close() -> None:
        if bar is not None:
            bar.close()

    return done, close
