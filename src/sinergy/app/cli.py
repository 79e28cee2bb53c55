"""The ``sinergy`` command line: solve, program, validate, experiments, demo.

Exit status: 0 when the printed plan reaches every goal (or, for ``validate``, the plan is
valid), 1 when no solution was found within the budget (or the plan is invalid), 2 on bad
input — one line naming the file, the line and what is wrong, never a traceback — 3 on an
internal error (a bug: one line, the traceback in a file it names, or on stderr with
``--debug``), 4 when it solved (``validate``: the plan is valid) but not all of its output could
be written (a file or stdout failed: one line names each), 130 / 143 / 129 when SIGINT /
SIGTERM / SIGHUP stopped it before its run (during a run they end it with the best plan:
:mod:`sinergy.app.signals`). The library's warnings
(:class:`~sinergy.errors.SinergyWarning`) are printed on stderr as ``sinergy: warning:``.
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import dataclasses
import json
import math
import os
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

from .. import __version__, _startup
from ..api import Tracker
from ..check.validate import validate_plan
from ..compile.task import Task
from ..deadline import Deadline, setting_up
from ..errors import InputError, SinergyWarning
from ..gp.binding import BINDINGS, DEFAULT_BINDING, PAPER_BINDING
from ..gp.encoding import Encoding
from ..gp.fitness import WORST
from ..gp.run import Result
from ..gp.selection import SELECTION
from ..gp.settings import DEFAULTS, PAPER_SETUP, Settings, layered
from ..gp.simulator import Simulator
from ..heuristics.registry import names as fitness_names
from ..io.domains import BUILTIN as BUILTIN_DOMAINS
from ..io.domains import end_with_stray_threads, load_domain
from ..io.files import check_input, check_output
from ..io.instances import BUILTIN as BUILTIN_INSTANCES
from ..model.language import Domain
from ..model.plan import format_plan, read_plan
from ..parallel.context import Context
from ..parallel.islands import BACKENDS, default_workers
from ..parallel.runners import WorkerFailed
from ..search.registry import PORTFOLIO, SEARCHES, per_island
from ..solving.checkpoint import DEFAULT_EVERY, Checkpoints, check_path
from ..solving.checkpoint import read as read_checkpoint
from ..solving.load import Source, load
from ..solving.planner import Solution, solve
from .memory import default_limit, limited, parse_size
from .output import (
    AnytimePlans,
    Outputs,
    Progress,
    emit,
    fmt,
    levels_text,
    plan_text,
    prepare_outputs,
    print_failure,
    report_failures,
    standard_streams,
    stdout_for_the_plan,
    summary,
    write_outputs,
)
from .signals import Signals, TimeUp

if TYPE_CHECKING:  # imported where used: a PDDL or plain Python run needs neither (5 ms of the start)
    from ..io.maps import GridMap
    from ..solving.hierarchy import HierarchySolution

__all__ = ["main"]

_GP_FLAGS = (
    "population",
    "generations",
    "max_size",
    "max_depth",
    "selection",
    "tournament_size",
    "crossover_rate",
    "mutation_rate",
    "elitism",
    "fitness",
    "local_search",
    "search",
    "growth",
    "backtrack",
)
"""GP settings a domain may recommend (``Domain.settings``); a flag given on the command line wins."""


def _given(args: argparse.Namespace) -> dict[str, Any]:
    """The GP settings given on the command line (the flags default to None: not given)."""
    return {k: getattr(args, k, None) for k in _GP_FLAGS}


def _run_flags(args: argparse.Namespace) -> dict[str, Any]:
    """The layer of settings a run's flags make, flat or level by level (None: not given): the
    GP flags, the budget after the first plan, the islands and their migration."""
    return {
        **_given(args),
        "after_first": args.after_first,
        "islands": args.islands,
        "stop_at_first": args.stop_at_first or None,
        "migration_interval": args.migration_interval,
        "migrants": args.migrants,
    }


def _paper_encoding(args: argparse.Namespace, domain: Domain) -> tuple[str | None, str | None]:
    """The encoding and binding the flags ask for: ``--encoding`` and ``--binding`` as given,
    else with ``--paper`` the domain's ``paper`` encoding (if it has one) and paper binding."""
    encoding, binding = args.encoding, args.binding
    if getattr(args, "paper", False):
        if encoding is None and "paper" in domain.encoding_names():
            encoding = "paper"
        binding = binding or PAPER_BINDING
    return encoding, binding


def _settings(args: argparse.Namespace, domain: Domain) -> Settings:
    """Settings: the defaults, then the domain's recommendations (then ``--paper``'s), then the
    flags given; a time limit without a generation cap lets the run use its time (``time_decides``)."""
    return layered(
        domain.settings,
        PAPER_SETUP if args.paper else {},
        _run_flags(args),
        time_decides=True,
        seed=args.seed,
        time_limit=args.time_limit,
        stop_at_first=args.stop_at_first,
        evaluations=args.evaluations,
        islands=args.islands if args.islands is not None else (1 if args.paper else args.workers),
    )


def _outputs(args: argparse.Namespace) -> Outputs:
    progress = not args.no_progress and sys.stderr.isatty()
    return Outputs(args.plan_file, args.json, progress, args.draw, getattr(args, "anytime", False))


def _deadline(args: argparse.Namespace) -> Deadline:
    """The command's one deadline: ``--time-limit`` from the command's start (its process's, for
    the command's own process), which reading, compiling, the run and its re-check all read."""
    return Deadline.after(args.time_limit, args.started)


def _check_counts(args: argparse.Namespace) -> None:
    """``--workers`` and ``--islands`` named in their own words (``--islands`` defaults to
    ``--workers``, so a bad count of either would otherwise read as an islands setting)."""
    if args.workers < 1:
        raise InputError(f"--workers must be at least 1, not {args.workers}")
    if args.islands is not None and args.islands < 1:
        raise InputError(f"--islands must be at least 1, not {args.islands}")
    if args.max_replans < 0:
        raise InputError(f"--max-replans must not be negative, not {args.max_replans}")
    if args.address is not None and args.backend != "ray":
        raise InputError(f"--address {args.address}: a Ray cluster's address, only with --backend ray")


def _checkpoints(args: argparse.Namespace, outputs: Outputs) -> Checkpoints | None:
    """``--checkpoint``, ``--checkpoint-every`` and ``--resume``, checked before anything is read
    (the file to resume read, its format checked; what it is of is checked against the run later)."""
    if args.checkpoint is None and args.resume is None:
        if args.checkpoint_every is not None:
            raise InputError("--checkpoint-every: without --checkpoint FILE there is nothing to write")
        return None
    if args.checkpoint is not None:
        check_path(args.checkpoint, (args.domain, args.problem))
        for option, name in outputs.files():
            if os.path.realpath(name) == os.path.realpath(args.checkpoint):
                raise InputError(f"--checkpoint: {args.checkpoint} is also the file of {option}")
    every = DEFAULT_EVERY if args.checkpoint_every is None else args.checkpoint_every
    return Checkpoints(args.checkpoint, every, None if args.resume is None else read_checkpoint(args.resume))


def cmd_solve(args: argparse.Namespace) -> int:
    """``solve``, within the memory budget (:mod:`sinergy.app.memory`)."""
    _check_counts(args)
    given = getattr(args, "memory_limit", None)
    limit = parse_size(given) if given is not None else default_limit(args.workers)
    with limited(limit if args.backend == "process" else None) as args.memory_budget:
        return _solve(args)


def _solve(args: argparse.Namespace) -> int:
    if args.anytime and not args.plan_file:
        raise InputError("--anytime needs --plan-file PLAN: it writes each better plan to PLAN.1, PLAN.2, ...")
    outputs = _outputs(args)
    checkpoints = _checkpoints(args, outputs)
    prepare_outputs(outputs, (args.domain, args.problem))
    deadline = _deadline(args)
    signals: Signals = args.signals
    with setting_up(deadline):
        domain = load_domain(args.domain)
        levels = _levels_task(domain, args) if domain.hierarchy is not None and not args.flat else None
    if levels is not None:
        if checkpoints is not None:
            raise InputError("--checkpoint, --resume: hierarchical solving has no checkpoints (use --flat)")
        return _solve_levels(levels, args, deadline)
    with setting_up(deadline):
        if args.show_levels:
            why = "--flat plans at the lowest level only" if args.flat else f"domain {domain.name} has no levels"
            raise InputError(f"--show-levels: {why}")
        encoding, binding = _paper_encoding(args, domain)
        loaded = load(domain, args.problem, encoding=encoding, binding=binding)
        settings = _settings(args, loaded.task.domain)
        grid = _grid_map(loaded.task, args.problem) if args.draw else None
        if args.backend != "ray":  # built here, within the bound (Ray actors build their own)
            loaded.encoding  # noqa: B018
    # the command's context: its workers, its deadline, its checkpoints (the hooks: _solve_and_print's)
    context = Context(
        workers=args.workers,
        backend=args.backend,
        address=args.address,
        source=Source.of(args.domain, args.problem, encoding, binding) if args.backend == "ray" else None,
        deadline=deadline,
        checkpoints=checkpoints,
    )
    label = (args.domain, args.problem)
    return _solve_and_print(loaded.encoding, settings, outputs, context, signals, label=label, grid=grid)


def _grid_map(task: Task, problem_arg: str) -> GridMap:
    """The text map a grid problem was read from (for ``--draw``)."""
    from ..io.maps import read_map

    source = task.problem.source
    if ".map" not in task.domain.readers or not source or not source.endswith(".map"):
        raise InputError(f"--draw needs a grid map problem (a .map file or a built-in RNP/2RNP), not {problem_arg}")
    return read_map(Path(source))


def _solve_and_print(
    encoding: Encoding,
    settings: Settings,
    outputs: Outputs,
    context: Context,
    signals: Signals,
    *,
    label: tuple[str, str],
    grid: GridMap | None = None,
) -> int:
    """Solve, write the files asked for, print the plan and the summary; the exit status. The
    run is executed as the command's ``context`` says (its workers, its deadline, its
    checkpoints: :class:`~sinergy.parallel.context.Context`), told of interrupts by ``signals``,
    which end it early (:mod:`sinergy.app.signals`), its progress by the bar and ``--anytime``'s
    plan files."""
    bar = Progress(settings.generations, outputs.progress)  # None: no cap, a bar without a total
    # Ray's threads and processes write on stdout: there, only the plan goes to it
    stdout = stdout_for_the_plan() if context.backend == "ray" else contextlib.nullcontext(sys.stdout)
    anytime = tracker = None
    if outputs.anytime and outputs.plan_file:
        anytime = AnytimePlans(outputs.plan_file, encoding.task.has_costs, signals.deferred)
        tracker = Tracker(encoding, anytime)
    hooked = context.derive(
        interrupts=signals,
        on_generation=bar if tracker is None else _both(bar, tracker.generation),
        on_best=None if tracker is None else tracker.best,
    )
    with signals.running(), stdout as plan_stream:
        try:
            solution = solve(encoding, settings, hooked)
        finally:
            bar.close()
        if tracker is not None and anytime is not None:
            solution = _best_found(tracker, anytime, solution)
            return _print_solution(encoding, settings, outputs, solution, label, grid, plan_stream, anytime)
        return _print_solution(encoding, settings, outputs, solution, label, grid, plan_stream)


def _both(*hooks: Callable[[Any], None]) -> Callable[[Any], None]:
    def call(value: Any) -> None:
        for hook in hooks:
            hook(value)

    return call


def _best_found(tracker: Tracker, anytime: AnytimePlans, solution: Solution) -> Solution:
    """``--anytime``: the run's plan offered as one more improvement (the run may have ended
    before its last best was told), any improvement an interrupt kept from its file written
    now, then the last improvement is the plan: the plan file holds the last ``PLAN.N``'s plan
    (a plan as good found later is not a better one)."""
    if solution.confirmed:
        tracker.offer(solution.plan, solution.result.generations)
    for found in tracker.found[anytime.offered :]:
        anytime(found)
    if not tracker.found:
        return solution
    best = tracker.found[-1]
    return dataclasses.replace(solution, plan=list(best.plan), confirmed=True, reason=None, cost=best.cost)


def _print_solution(
    encoding: Encoding,
    settings: Settings,
    outputs: Outputs,
    solution: Solution,
    label: tuple[str, str],
    grid: GridMap | None,
    stdout: Any,
    anytime: AnytimePlans | None = None,
) -> int:
    result, plan, confirmed, why = solution.result, solution.plan, solution.confirmed, solution.reason
    cost = solution.cost if encoding.task.has_costs else None
    text = plan_text(plan, confirmed, result, cost)
    line = summary(result, plan, confirmed, why, cost)
    searches = (
        list(per_island(settings.search, encoding.task, settings.fitness, settings.islands))
        if settings.local_search
        else None
    )
    json_fields = {
        "settings": dataclasses.asdict(settings),
        "encoding": encoding.name,
        "binding": encoding.binding,
        "search": searches[0] if searches else None,
        "searches": searches,  # island i's search (a portfolio), None without local search
        **result.to_json(),
    }
    if anytime is not None:  # --anytime: each PLAN.N, as written
        json_fields["improvements"] = anytime.written
    failures = write_outputs(outputs, label, text, line, plan, confirmed, solution.cost, json_fields, stdout)
    if grid is not None and outputs.draw:
        failures += report_failures([_draw(grid, plan, outputs.draw)])
    if anytime is not None:
        failures += report_failures(anytime.failures)
    return _status(confirmed, failures)


def _draw(grid: GridMap, plan: list[Any], path: str) -> str | None:
    """``--draw``: the drawing written (and said so on stderr), or why it could not be."""
    from .draw import draw_actions  # matplotlib: only when drawing
    from .output import write_atomically

    try:
        write_atomically(path, lambda file: draw_actions(grid, plan, file))
    except OSError as error:
        return f"--draw {path}: cannot write it ({error.strerror or error})"
    emit(sys.stderr, f"drawn: {path}\n")
    return None


def _status(confirmed: bool, failures: Sequence[str]) -> int:
    """The exit status of a printed plan: solved (0), not solved (1), or solved but not all of
    it written (4: a file or stdout failed, ``failures`` says which)."""
    if not confirmed:
        return EXIT_NOT_SOLVED
    return EXIT_NOT_WRITTEN if failures else EXIT_SOLVED


def _levels_task(domain: Domain, args: argparse.Namespace) -> Task:
    """The task of ``solve`` on a hierarchical domain, its options checked."""
    if args.backend != "process":
        raise InputError("hierarchical solving runs its GP runs on this machine: use --backend process (or --flat)")
    if args.draw:
        raise InputError(f"--draw is for the robot-navigation maps, not for domain {domain.name}")
    if args.anytime:
        raise InputError("--anytime: a hierarchical domain is solved level by level, one plan at the end (or --flat)")
    if args.encoding is not None or args.binding is not None or args.paper:
        raise InputError(
            "--encoding, --binding, --paper: the levels of a hierarchical domain have their own encodings"
            " (or use --flat)"
        )
    return load(domain, args.problem).task


def _solve_levels(task: Task, args: argparse.Namespace, deadline: Deadline) -> int:
    """``solve`` on a hierarchical domain: level by level (:mod:`sinergy.solving.hierarchy`)."""
    overrides = {k: v for k, v in _run_flags(args).items() if v is not None}  # over each level's own
    runs = [0]
    outputs = _outputs(args)

    def on_run(level: str, result: Result) -> None:
        runs[0] += 1
        if outputs.progress:
            state = "reached" if result.solved else "not reached"
            print(
                f"\r\x1b[K  GP run {runs[0]} at level {level}: goal {state} in {result.generations} generations,"
                f" {result.evaluations:,} evaluations",
                end="",
                file=sys.stderr,
                flush=True,
            )

    from ..solving.hierarchy import solve_hierarchy

    signals: Signals = args.signals
    with signals.running():
        context = Context(workers=args.workers, deadline=deadline)  # the command's deadline ends every level's runs
        solution = solve_hierarchy(
            task,
            settings=overrides,
            seed=args.seed,
            evaluations=args.evaluations,
            max_replans=args.max_replans,
            on_run=on_run,
            context=context,
        )
        signals.protect()
        return _print_levels(args, task, outputs, solution, overrides)


def _print_levels(
    args: argparse.Namespace, task: Task, outputs: Outputs, solution: HierarchySolution, overrides: dict[str, Any]
) -> int:
    if outputs.progress:
        print("\r\x1b[K", end="", file=sys.stderr)
    plan, confirmed = solution.plan, solution.confirmed
    cost = solution.cost if task.has_costs else None
    text = format_plan(plan, cost)
    if not confirmed:
        text = f"; not a solution: {solution.reason} (stopped: {solution.stopped})\n" + text
    if args.show_levels:
        text = levels_text(solution) + text
    names = " > ".join(solution.levels)
    tail = (
        f"{solution.runs} GP runs, {solution.replans} re-plan{'s' * (solution.replans != 1)},"
        f" {solution.failures} failed refinement{'s' * (solution.failures != 1)};"
        f" {solution.evaluations:,} evaluations, {solution.seconds:.2f} s (stopped: {solution.stopped})"
    )
    if confirmed:
        line = f"solved level by level ({names}): plan length {len(plan)}; {tail}"
    else:
        line = f"not solved level by level ({names}): plan so far {len(plan)} steps; {tail}"
    settings = overrides | {"seed": args.seed, "evaluations": args.evaluations, "time_limit": args.time_limit}
    json_fields = {"settings": settings, "hierarchy": solution.to_json()}
    label = (args.domain, args.problem)
    failures = write_outputs(outputs, label, text, line, plan, confirmed, solution.cost, json_fields)
    return _status(confirmed, failures)


def cmd_demo(args: argparse.Namespace) -> int:
    cores = default_workers()
    settings = layered(generations=args.generations, seed=args.seed, time_limit=args.time_limit, islands=cores)
    print(
        "sinergy demo: the briefcase domain (Fig. 2) on a 6-object, 6-location, 2-briefcase instance", file=sys.stderr
    )
    deadline = _deadline(args)
    with setting_up(deadline):
        loaded = load("briefcase", "demo")
        loaded.encoding  # noqa: B018
    outputs = Outputs(progress=sys.stderr.isatty())
    context = Context(workers=cores, deadline=deadline)
    return _solve_and_print(loaded.encoding, settings, outputs, context, args.signals, label=("briefcase", "demo"))


def cmd_program(args: argparse.Namespace) -> int:
    loaded = load(args.domain, args.problem, encoding=args.encoding, binding=args.binding)
    task, encoding = loaded.task, loaded.encoding
    program = encoding.parse_program(args.program)
    simulator = Simulator(encoding)
    trace = simulator.trace(program)

    def value_text(v: Any) -> str:  # a terminal, or a typed record of one object per type
        return f"t{v + 1}" if isinstance(v, int) else "{" + " ".join(task.names[o] for o in v) + "}"

    def call_text(code: int, values: tuple[Any, ...]) -> str:
        return "(" + " ".join((encoding.operators[code].name, *map(value_text, values))) + ")"

    calls = [call_text(c, v) for c, v in trace.calls]
    steps = [{"action": encoding.action_text(s.code, s.objects), "applied": s.applied} for s in trace.steps]
    plan = [s["action"] for s in steps if s["applied"]]
    fitness = trace.evaluation.fitness
    if args.json:
        out: dict[str, Any] = {
            "calls": calls,
            "steps": steps,
            "plan": plan,
            "fitness": None if fitness == WORST else (int(fitness) if float(fitness).is_integer() else fitness),
            "solved": trace.evaluation.solved,
        }
        if trace.error:
            out["error"] = trace.error
        print(json.dumps(out))
    else:
        print(f"program: {encoding.program_text(program)}")
        print("functions executed during plan simulation:")
        for i, c in enumerate(calls, 1):
            print(f"  {i}: {c}")
        print("linear plan:")
        for i, s in enumerate(steps, 1):
            print(f"  {i}: {s['action']}  {'applied' if s['applied'] else 'skipped (preconditions fail)'}")
        if trace.error:
            print(f"error: {trace.error}")
        print(f"fitness: {fmt(fitness)}{' (every goal holds)' if trace.evaluation.solved else ''}")
    return 0


def cmd_validate(args: argparse.Namespace) -> int:
    task = load(args.domain, args.problem).task
    path = Path(args.plan)
    check_input(path, "plan")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except OSError as error:
        raise InputError(f"cannot read plan: {error.strerror}", file=str(path)) from None
    except UnicodeDecodeError:
        raise InputError("cannot read plan: not a text file (not UTF-8)", file=str(path)) from None
    plan = read_plan(text, file=str(path))
    check = validate_plan(task, plan)
    if check.valid:
        cost = f", cost {fmt(check.cost)}" if task.has_costs else ""
        print(f"valid: {len(plan)} step(s){cost}, every goal holds")
        return 0
    print(f"invalid: {check.reason}")
    return 1


def cmd_experiments(args: argparse.Namespace) -> int:
    from . import experiments as ex  # the tables, the peers, matplotlib: only for experiments

    rows = ex.table_rows(args.table)
    if args.instances:
        wanted = {name.lower() for name in args.instances}
        rows = [(t, r) for t, r in rows if r.instance.lower() in wanted]
        if not rows:
            raise InputError(f"none of the instances {', '.join(args.instances)} is in table {args.table}")
    if args.seeds < 1 or args.workers < 1:
        raise InputError("--seeds and --workers must be at least 1")
    # the paper's set-up by default (proportionate selection, no mutation, 200 x 1000, no local search or
    # growth: gp.settings.PAPER_SETUP), one island per run; --sinergy-gp: sinergy's GP operators instead
    paper = ex.setup(args.sinergy_gp)
    given = {k: v for k, v in _given(args).items() if v is not None}
    settings = {**paper, **given, "time_limit": args.time_limit, "stop_at_first": args.stop_at_first}
    layered(settings)  # bad values fail here, before any run
    encodings = [e.strip() for e in args.encodings.split(",") if e.strip()] if args.encodings else None
    if encodings is not None:
        ex.check_encodings((r for _, r in rows), encodings)
    jobs = [(t, r, e, seed) for t, r in rows for e in ex.encodings_for(r, encodings) for seed in range(args.seeds)]
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise InputError(f"cannot create the output folder: {error.strerror}", file=str(out)) from None
    # before any run: a folder that refuses them, a folder or a FIFO of their names
    for name in ("results.csv", "report.md", "convergence.csv", "convergence.png"):
        check_output("--out", str(out / name), null_ok=False)
    print(
        f"sinergy experiments: {len(jobs)} runs ({len(rows)} instance(s), {args.seeds} seed(s)),"
        f" {ex.describe(settings)}, {args.binding} binding, {args.workers} worker(s) -> {out}",
        file=sys.stderr,
    )
    done, close = ex.progress_printer(sys.stderr.isatty() and not args.no_progress)
    start = time.perf_counter()
    try:
        records, complete, failure = ex.run_experiments(
            jobs, settings, workers=args.workers, on_done=done, binding=args.binding
        )
    finally:
        close()
    wall = time.perf_counter() - start
    ex.write_results(records, out)
    peers = ex.Peers.load(r for _, r in rows)
    text = ex.write_report(jobs, records, settings, peers, out, wall=wall, complete=complete, binding=args.binding)
    written = [out / "results.csv", out / "report.md"]
    for old in (out / "convergence.csv", out / "convergence.png"):
        old.unlink(missing_ok=True)  # never leave an earlier invocation's curves beside these results
    if records:
        ex.write_convergence(jobs, records, out)
        written += [out / "convergence.csv", out / "convergence.png"]
    sys.stdout.write(text)
    print(f"wrote {', '.join(map(str, written))}", file=sys.stderr)
    if failure is not None:
        if isinstance(failure, InputError):
            raise failure
        raise InputError(f"a run failed ({type(failure).__name__}: {failure}); the runs done are written")
    if not complete:
        print("sinergy: interrupted", file=sys.stderr)
        signals: Signals = args.signals
        return signals.status if signals.received else 130
    lost = sum(1 for r in records if r.stopped == "worker-died")
    if lost:
        print(f"sinergy: {lost} run(s) lost: a worker process died (results.csv: stopped worker-died)", file=sys.stderr)
        return 1
    return 0


def _add_run_options(p: argparse.ArgumentParser) -> None:
    d = DEFAULTS
    p.add_argument("--seed", type=int, default=d.seed, help="random seed (default %(default)s)")
    p.add_argument("--time-limit", type=seconds, default=None, metavar="S", help="stop after S seconds")
    p.add_argument(
        "--memory-limit",
        default=None,
        metavar="SIZE",
        help="each process's memory, in MB or with a suffix (512M, 2G; 0: none; default: 3/4 of the memory"
        " available at start, shared among the workers)",
    )
    p.add_argument("--stop-at-first", action="store_true", help="stop at the first solution")
    p.add_argument(
        "--after-first", type=int, default=None, metavar="G", help="stop G generations after the first solution"
    )
    p.add_argument(
        "--evaluations", type=int, default=None, metavar="N", help="stop after N program evaluations (in all)"
    )
    _add_gp_options(p, "population", "generations")
    _add_gp_options(p, *_GP_FLAGS[2:])
    p.add_argument(
        "--flat", action="store_true", help="hierarchical domains: plain GP at the lowest level, without the levels"
    )
    p.add_argument(
        "--show-levels",
        action="store_true",
        help="hierarchical domains: also print each level's plans and which steps refine which (as ; comments)",
    )
    p.add_argument(
        "--max-replans",
        type=int,
        default=5,
        metavar="K",
        help="hierarchical domains: re-plans per level and goal after failed refinements (default %(default)s)",
    )
    p.add_argument("--plan-file", metavar="PATH", help="also write the plan to PATH")
    p.add_argument(
        "--anytime",
        action="store_true",
        help="with --plan-file PLAN: write each strictly better plan as it is found to PLAN.1, PLAN.2, ...",
    )
    p.add_argument("--json", metavar="PATH", help="write the result and per-generation statistics as JSON")
    p.add_argument("--no-progress", action="store_true", help="no live progress display")
    p.add_argument(
        "--draw",
        metavar="PNG|GIF",
        help="grid domains: draw the grid, the blocks and the robots' paths; OUT.gif: an animation of the plan"
        " (mobile blocks moving); a map with mobile blocks and OUT.png: a strip of frames",
    )
    _add_island_options(p)


def _add_checkpoint_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--checkpoint",
        metavar="FILE",
        help="write the run's state to FILE (atomically) every --checkpoint-every generations and when it ends",
    )
    p.add_argument(
        "--checkpoint-every",
        type=int,
        default=None,
        metavar="N",
        help=f"generations between checkpoints (default {DEFAULT_EVERY}; islands: the next migration)",
    )
    p.add_argument(
        "--resume",
        metavar="FILE",
        help="go on from the checkpoint FILE (the same problem and settings; budgets may differ)",
    )


def _add_island_options(p: argparse.ArgumentParser) -> None:
    d = DEFAULTS
    cores = default_workers()
    p.add_argument(
        "--workers",
        type=int,
        default=cores,
        help=f"processes (or Ray actors) running the islands (default: all cores, {cores})",
    )
    p.add_argument(
        "--islands",
        type=int,
        default=None,
        help="sub-populations of --population each, evolving in parallel with migration (default: --workers);"
        " the run depends on the islands, not on the workers",
    )
    p.add_argument(
        "--migration-interval",
        type=int,
        default=d.migration_interval,
        metavar="G",
        help="generations between migrations (default %(default)s)",
    )
    p.add_argument(
        "--migrants",
        type=int,
        default=d.migrants,
        help="best programs each island sends to the next, replacing its worst (default %(default)s)",
    )
    p.add_argument(
        "--backend",
        choices=list(BACKENDS),
        default="process",
        help="process: forked processes on this machine; ray: Ray actors, here or on a cluster (default %(default)s)",
    )
    p.add_argument(
        "--address", metavar="ADDR", help="with --backend ray: the Ray cluster to join (e.g. 10.0.0.1:6379, or auto)"
    )


def _add_gp_options(p: argparse.ArgumentParser, *names: str, paper: bool = False) -> None:
    """GP flags; each defaults to the domain's recommendation, else to :class:`Settings`'.
    ``paper``: ``experiments``' flags, whose runs start from the paper's set-up (``PAPER_SETUP``),
    and from :class:`Settings`' with ``--sinergy-gp``: the help says both."""
    d = DEFAULTS
    helps = {
        "population": ("individuals", int),
        "generations": ("generations", int),
        "max_size": ("max program size in nodes", int),
        "max_depth": ("max program depth", int),
        "selection": ("selection", str),
        "tournament_size": ("tournament size", int),
        "crossover_rate": ("crossover probability", float),
        "mutation_rate": ("mutation probability", float),
        "elitism": ("best individuals kept", int),
        "fitness": ("PDDL fitness: unsatisfied goal atoms, or the h_add / h_FF / h_max relaxed-plan estimate", str),
        "local_search": ("states each generation's hill-climb from the best program may evaluate, 0: none", int),
        "search": (
            "the search local search runs ("
            + "; ".join(f"{k}: {v.summary}" for k, v in SEARCHES.items())
            + f"), or one per island: portfolio ({','.join(PORTFOLIO)}) or a comma list, island i running"
            " the (i mod n)-th (one island: the first)",
            str,
        ),
        "growth": ("goals a plan prefix must reach to be committed (programs start after it), 0: none", int),
        "backtrack": ("generations without improvement that re-open the last committed prefix", int),
    }
    choices = {"selection": list(SELECTION), "fitness": list(fitness_names())}  # --search: Settings checks it
    for name in names:
        what, kind = helps[name]
        extra: dict[str, Any] = {"choices": choices[name]} if name in choices else {"type": kind}
        default = f"default {getattr(d, name)}, or the domain's recommendation"
        if paper and name in PAPER_SETUP:  # --sinergy-gp keeps the paper's budget, and runs no local search or growth
            default = f"default {PAPER_SETUP[name]}: the paper's set-up"
            if name in ("population", "generations", "local_search", "growth"):
                default += ", --sinergy-gp too"
            else:
                default += f"; with --sinergy-gp {getattr(d, name)}, or the domain's recommendation"
        p.add_argument("--" + name.replace("_", "-"), default=None, help=f"{what} ({default})", **extra)


def _add_encoding_option(p: argparse.ArgumentParser, binding: str | None = None) -> None:
    """``--encoding`` and ``--binding``; ``binding``: the command's own default binding (None: the
    run's, which :func:`sinergy.gp.encoding.make_encoding` decides: the domain's, else
    :data:`~sinergy.gp.binding.DEFAULT_BINDING`)."""
    p.add_argument(
        "--encoding",
        metavar="NAME",
        help="how plans are encoded as programs; the domain's first is the default"
        " (briefcase: paper|typed; robot: prog2|chain|binary; two-robots: paper|argument)",
    )
    default = f"the domain's recommendation, else {DEFAULT_BINDING}" if binding is None else "%(default)s"
    p.add_argument(
        "--binding",
        choices=list(BINDINGS),
        default=binding,
        help="paper: a call acts on the objects convert_to gives, or is refused; applicable: a refused call"
        f" acts on an applicable instantiation chosen from the same values (default {default})",
    )


class _Parser(argparse.ArgumentParser):
    """argparse, with a malformed command line told in one line (``sinergy: error: …``, and
    where the usage is), exit status 2, not the usage's many lines."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_BAD_INPUT, f"sinergy: error: {message} (usage: {self.prog} --help)\n")


EXIT_HELP = (
    "exit status: 0 solved (validate: valid), 1 not solved (invalid), 2 bad input, 3 internal error,"
    " 4 solved but a file or stdout could not be written (one line names each),"
    " 130/143/129 SIGINT/SIGTERM/SIGHUP before the run"
)

MAX_SECONDS = 1e9
"""The longest time limit (about 31 years): a larger finite one is surely a typing error."""


def seconds(text: str) -> float | None:
    """A ``--time-limit``: a positive number of seconds, at most :data:`MAX_SECONDS`; ``inf``:
    no limit (None)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number of seconds: {text!r}") from None
    if math.isinf(value) and value > 0:
        return None
    if not 0 < value <= MAX_SECONDS:  # nan too
        raise argparse.ArgumentTypeError(f"must be a positive number of seconds (at most 1e9, or inf), not {text}")
    return value


def build_parser() -> argparse.ArgumentParser:
    domains = ", ".join(sorted(BUILTIN_DOMAINS))
    instances = ", ".join(BUILTIN_INSTANCES)
    parser = _Parser(
        prog="sinergy",
        description="A linear planner based on genetic programming (Muslea, SINERGY).",
        epilog=EXIT_HELP,
    )
    parser.add_argument("--version", action="version", version=f"sinergy {__version__}")
    debug_help = "on an internal error, show the traceback on stderr (else it goes to a file the error names)"
    parser.add_argument("--debug", action="store_true", help=debug_help)
    common = _Parser(add_help=False)  # --debug after the command too
    common.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=debug_help)
    sub = parser.add_subparsers(dest="command", required=True)
    domain_help = f"built-in domain ({domains}), a Python domain file or a PDDL domain file"
    problem_help = f"PDDL problem file or built-in instance ({instances})"

    def problem_parser(name: str, what: str) -> argparse.ArgumentParser:
        p = sub.add_parser(name, help=what, parents=[common])
        p.add_argument("domain", help=domain_help)
        p.add_argument("problem", help=problem_help)
        return p

    p = problem_parser("solve", "solve a problem with GP and print the plan")
    p.epilog = EXIT_HELP
    _add_run_options(p)
    _add_encoding_option(p)
    p.add_argument(
        "--paper",
        action="store_true",
        help="the paper's set-up: its encoding and binding, 200 individuals x 1000 generations, proportionate"
        " selection, no mutation, one population (flags given win)",
    )
    _add_checkpoint_options(p)
    p.set_defaults(func=cmd_solve)

    p = problem_parser("program", "run one GP program and show its calls, steps and fitness")
    p.add_argument("program", help="e.g. '(move-briefcase (put-in t1 t2) t2)'")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    _add_encoding_option(p, PAPER_BINDING)  # a program is read with the paper's meaning
    p.set_defaults(func=cmd_program)

    p = problem_parser("validate", "check a plan: which step fails and why")
    p.add_argument("plan", help="plan file in IPC format")
    p.set_defaults(func=cmd_validate)

    p = sub.add_parser("experiments", help="regenerate the paper's Tables 4-6 (report.md, ...)", parents=[common])
    p.add_argument("--table", default="all", choices=["4", "5", "6", "all"], help="4 RNP, 5 2RNP, 6 BP (default all)")
    p.add_argument("--seeds", type=int, default=10, help="runs per instance, seeds 0..N-1 (default %(default)s)")
    _add_gp_options(p, "population", "generations", paper=True)
    p.add_argument("--workers", type=int, default=default_workers(), help="parallel runs (default: all cores)")
    p.add_argument("--out", default="experiments", metavar="DIR", help="output folder (default %(default)s)")
    p.add_argument("--instances", nargs="+", metavar="NAME", help="only these instances of the table(s)")
    p.add_argument(
        "--encodings",
        metavar="LIST",
        help="comma-separated encodings, or 'all' (default: every encoding for 2RNP and BP, the default for RNP)",
    )
    p.add_argument("--time-limit", type=seconds, default=None, metavar="S", help="stop each run after S seconds")
    p.add_argument("--stop-at-first", action="store_true", help="stop each run at its first solution")
    _add_gp_options(p, *_GP_FLAGS[2:], paper=True)
    p.add_argument(
        "--binding",
        choices=list(BINDINGS),
        default=PAPER_BINDING,
        help="argument binding of every run (default %(default)s: the paper's tables)",
    )
    p.add_argument(
        "--sinergy-gp",
        action="store_true",
        help="sinergy's GP operators instead of the paper's set-up: tournament selection (size 3; 7 for the robot"
        " domains), subtree mutation 0.1, 200 individuals x 1000 generations, no local search or growth (the report"
        " then says its generations do not compare with the paper's)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar (one line per run instead)")
    p.set_defaults(func=cmd_experiments)

    p = sub.add_parser("demo", help="solve a built-in briefcase instance", parents=[common])
    p.add_argument("--seed", type=int, default=1, help="random seed (default %(default)s)")
    p.add_argument("--generations", type=int, default=300, help="generations (default %(default)s)")
    p.add_argument(
        "--time-limit", type=seconds, default=10.0, metavar="S", help="stop after S seconds (default %(default)s)"
    )
    p.set_defaults(func=cmd_demo)
    return parser


_SHOW_WARNING = warnings.showwarning


def _show_warning(
    message: Warning | str, category: type[Warning], filename: str, lineno: int, file: Any = None, line: Any = None
) -> None:
    """sinergy's own warnings as one line; any other as Python shows it."""
    if issubclass(category, SinergyWarning):
        print(f"sinergy: warning: {message}", file=sys.stderr)
    else:
        _SHOW_WARNING(message, category, filename, lineno, file, line)


EXIT_SOLVED, EXIT_NOT_SOLVED, EXIT_BAD_INPUT, EXIT_INTERNAL_ERROR, EXIT_NOT_WRITTEN = 0, 1, 2, 3, 4
"""The exit statuses (and 128 + the signal's number when SIGINT, SIGTERM or SIGHUP stops a
command before its run). 4: solved (``validate``: valid), but not all of the output could be
written — a file (``--plan-file``, ``--json``, ``--draw``, an ``--anytime`` ``PLAN.N``) or
stdout failed (a full disk, a file-size limit, a folder removed, stdout closed or full); one
line on stderr names each, and what could be written was."""


def _internal_error(error: BaseException, debug: bool) -> int:
    """A bug: one line on stderr, the traceback in a file (or, with ``--debug``, on stderr)."""
    import datetime
    import tempfile
    import traceback

    details = "".join(traceback.format_exception(error))
    if isinstance(error, WorkerFailed):
        details += "\nin the worker:\n" + error.details
    what = f"{type(error).__name__}: {error}".splitlines()[0]
    if debug:
        emit(sys.stderr, details)
        emit(sys.stderr, f"sinergy: internal error: {what}\n")
        return EXIT_INTERNAL_ERROR
    stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    path = Path(tempfile.gettempdir()) / f"sinergy-crash-{stamp}-{os.getpid()}.txt"
    try:
        path.write_text(f"sinergy {__version__}: {' '.join(sys.argv)}\n\n{details}")
        where = f"the traceback is in {path}"
    except OSError:
        emit(sys.stderr, details)
        where = "the traceback is above"
    emit(sys.stderr, f"sinergy: internal error: {what} ({where}; please report it)\n")
    return EXIT_INTERNAL_ERROR


def main(argv: Sequence[str] | None = None) -> int:
    """The command ``argv`` (None: this process's own, ``sys.argv``); its exit status. This
    process's own command ends it when it is over, even if a domain file left a thread running
    (:func:`~sinergy.io.domains.end_with_stray_threads`)."""
    status, limited = _main(argv)
    if argv is None:
        end_with_stray_threads(status)
        if limited:
            _end_now(status)
    return status


def _end_now(status: int) -> NoReturn:
    """End this process's own command with a time limit now, its exit status decided, its
    output flushed and the exit handlers run (Ray's shutdown, multiprocessing's), without the
    interpreter's teardown: freeing a large task object by object took a second past the time
    limit (blocksworld with 500 blocks), and nothing of sinergy's is left to do (files are
    written and renamed, workers end with their coordinator)."""
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError, AttributeError):  # closed or gone: nothing can reach it
            stream.flush()
    os._exit(status)


def _main(argv: Sequence[str] | None) -> tuple[int, bool]:
    """The command's exit status, and whether it had a time limit."""
    own = argv is None
    started = time.monotonic() - (_startup.process_age() if own else 0.0)  # the time limit counts from the start
    saved = sys.stdout, sys.stderr
    signals = Signals()
    signals.install(own)
    _startup.restore()  # a Ctrl-C from here on is the handler's
    status = EXIT_INTERNAL_ERROR
    args: argparse.Namespace | None = None
    try:
        if own:
            standard_streams()  # closed ones on the null device, a failing stderr never fatal
        args = build_parser().parse_args(argv)
        args.signals, args.started = signals, started
        status = _run(args)
    except KeyboardInterrupt:  # while the command line was read
        emit(sys.stderr, f"sinergy: {signals.what}\n")
        status = signals.status
    finally:
        status = _flush_stdout(status)
        if own:  # this process's own command: a signal now would only blur its exit status
            signals.done()
        else:  # called in a process that goes on
            signals.restore()
            sys.stdout, sys.stderr = saved
    return status, getattr(args, "time_limit", None) is not None


def _run(args: argparse.Namespace) -> int:
    """The command of ``args``, its errors turned into their exit statuses (see the module's docstring)."""
    func: Callable[[argparse.Namespace], int] = args.func
    signals: Signals = args.signals
    try:
        with warnings.catch_warnings():  # restores the filters and showwarning after the command
            warnings.simplefilter("default", SinergyWarning)  # each distinct warning once
            warnings.showwarning = _show_warning
            return func(args)
    except InputError as error:
        emit(sys.stderr, f"sinergy: error: {error}\n")
        return EXIT_BAD_INPUT
    except TimeUp:
        limit = fmt(args.time_limit)
        emit(sys.stderr, f"sinergy: not solved: the time limit ({limit} s) passed before the run began\n")
        return EXIT_NOT_SOLVED
    except KeyboardInterrupt:
        emit(sys.stderr, f"sinergy: {signals.what}\n")
        return signals.status
    except MemoryError:  # outside a run (which ends with its best plan so far): the input is too large
        budget = getattr(args, "memory_budget", None)
        limit = f"the memory limit of {budget >> 20} MB (--memory-limit)" if budget else "the memory available"
        emit(sys.stderr, f"sinergy: error: out of memory: this problem needs more than {limit}\n")
        return EXIT_BAD_INPUT
    except BrokenPipeError:  # stdout's reader is gone (`sinergy validate … | head -1`): as a shell's SIGPIPE
        emit(sys.stdout, "")  # points it at the null device: nothing fails on it at exit
        return 128 + 13
    except Exception as error:  # a bug, not the user's input
        return _internal_error(error, args.debug)


def _flush_stdout(status: int) -> int:
    """``status`` once stdout is flushed: 4 instead of 0 when what was printed could not be
    written (a full device; a closed pipe's reader left on purpose, its status unchanged)."""
    failure = print_failure(sys.stdout, "")
    if failure is not None and status == EXIT_SOLVED:
        emit(sys.stderr, f"sinergy: error: stdout: cannot print the output ({failure})\n")
        return EXIT_NOT_WRITTEN
    return status


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
