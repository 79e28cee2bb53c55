"""Domain code and type systems that misbehave (issue 29): a campaign of its own, run by
``benchmarks/fuzz.py --domain-code`` (or alone: ``python benchmarks/fuzz_domain_code.py``).

    python benchmarks/fuzz.py --domain-code [--jobs 2] [--limit 3] [--only CLASS ...]

Each case is one ``sinergy solve`` in a fresh process (misbehaving code may exit, stop, start
threads or take the memory): a Python domain whose operator, ``candidates`` hook, fitness
function or import does one bad thing — ``sys.exit`` (0, 3, a text), ``KeyboardInterrupt``,
unbounded recursion, ``MemoryError`` raised or met (a huge allocation), ``ValueError``,
``TypeError``, a wrong return value, an endless loop or sleep, a thread left running, a worker
that stops itself (SIGSTOP) or blocks its timer in a sleep (as C code that never returns) —
under one and two workers, paper and applicable binding, local search on and off; and PDDL type
systems that are deep (chains of up to 5,000 types), wide (1,000 sibling types) or whose
instance counts are primes (their lcm past 2^32 and 2^64).

Every case has an expected outcome: exit 2 with one line naming the code (``operator (...)``,
``the candidates hook of operator ...``, ``fitness function ...``, the domain file's line), or a
plan (exit 0 or 1, the plan on stdout ending ``; cost = ...``); never exit 3, a traceback, a hang
(past the time limit plus a second and the start-up), a lost plan. Prints the counts by class
and outcome, every case's wall time and peak memory (its process's maximum resident set, the
workers included as the kernel counts them), and the failures.
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import itertools
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

DOMAIN = '''
import os, signal, sys, threading, time, multiprocessing
from sinergy import Domain, Object, World

WHAT, WHERE = os.environ["BAD"], os.environ["BAD_IN"]
START = time.time()
STARTED = []


def deep(n):
    return deep(n + 1) + 1


def misbehave():
    """The bad thing, once its hidden clock says so (at import: at once)."""
    worker = multiprocessing.parent_process() is not None
    if WHAT == "exit0": sys.exit(0)
    if WHAT == "exit3": sys.exit(3)
    if WHAT == "exittext": sys.exit("bye")
    if WHAT == "interrupt": raise KeyboardInterrupt
    if WHAT == "recursion": deep(0)
    if WHAT == "memraise": raise MemoryError
    if WHAT == "memreal": return [0] * (1 << 40)
    if WHAT == "value": raise ValueError("no")
    if WHAT == "type": raise TypeError("nope")
    if WHAT == "loop":
        while True:
            pass
    if WHAT == "sleep": time.sleep(3600)
    if WHAT == "thread" and not STARTED:  # one thread left running (a thousand: no more threads)
        STARTED.append(threading.Thread(target=time.sleep, args=(3600,)))
        STARTED[0].start()
    if WHAT == "stop" and worker: os.kill(os.getpid(), signal.SIGSTOP)
    if WHAT == "c" and worker:
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGALRM})
        time.sleep(3600)
    return None


def late():
    return time.time() > START + 1.0


if WHERE == "import":
    misbehave()

domain = Domain("bad")


@domain.concept
class Ball(Object): ...


@domain.concept
class Room(Object): ...


def far(w, goals):
    if WHERE == "fitness" and late():
        if WHAT == "none":
            return None
        misbehave()
    return sum(not w.is_fact(at, b, r) for b, r in goals)


def hook(w):
    if WHERE == "hook" and late():
        if WHAT == "none":
            return None
        misbehave()
    return [(b, r) for b in w.objects(Ball) for r in w.objects(Room)]


at = domain.predicate("at", Ball, Room, fitness=far)


@domain.operator(candidates=hook)
def move(w: World, b: Ball, r: Room) -> bool:
    if w.is_fact(at, b, r):
        return False
    if WHERE == "operator" and late() and w.name(b) == "b2":
        if WHAT == "none":
            return None
        misbehave()
    for s in list(w.values(at, b)):
        w.delete_fact(at, b, s)
    w.add_fact(at, b, r)
    return True
'''

PROBLEM = """(define (problem p) (:domain bad) (:objects b1 b2 b3 b4 - ball r1 r2 r3 - room)
 (:init (at b1 r1) (at b2 r1) (at b3 r1) (at b4 r2))
 (:goal (and (at b1 r2) (at b3 r3) (at b2 r3) (at b4 r1))))"""

FATAL = {"exit0", "exit3", "exittext", "interrupt", "recursion", "memraise", "memreal"}
FAILS_THE_CALL = {"value", "type"}  # an operator's ordinary exception: the call fails, the run goes on
BOUNDED = {"loop", "sleep", "stop", "c"}  # the time limit ends them
MODES = [*sorted(FATAL), *sorted(FAILS_THE_CALL), "none", *sorted(BOUNDED), "thread"]


@dataclass
class Case:
    kind: str  # the class: operator, hook, fitness, import, types
    name: str
    args: list[str]
    env: dict[str, str]
    files: dict[str, str]
    # "error" (exit 2, one line naming ``named``), "plan" (exit 0/1), "either" (one of those two: code that
    # may not run), "late" (exit 1, set-up cut)
    expect: str
    named: str = ""
    limit: float = 3.0


@dataclass
class Outcome:
    case: Case
    code: int | None
    seconds: float
    peak_mb: float
    stderr: str
    stdout: str
    failure: str | None = None
    extra: dict[str, str] = field(default_factory=dict)


def _expected(what: str, where: str) -> tuple[str, str]:
    """(expect, the words the error line names) of a misbehaviour ``what`` in ``where``."""
    if where == "import":
        if what in ("loop", "sleep"):
            return "late", "passed before the run began"
        if what == "thread" or what in ("stop", "c"):
            return "plan", ""
        return "error", "domain file"
    if what == "thread" or what in BOUNDED:
        return "plan", ""
    if where == "operator":
        if what in FAILS_THE_CALL:
            return "plan", ""
        if what == "none":
            return "error", "operator move ("  # the contract's message: returned None
        return "error", "operator (move b2 "
    if where == "hook":  # under paper binding only local search asks it, and maybe never after 1 s
        return "error", "the candidates hook of operator move"
    return "error", "fitness function far"


def domain_cases(seeds: int = 2) -> Iterator[Case]:
    """The misbehaving-code classes: operator, hook, fitness, import."""
    for where in ("operator", "hook", "fitness", "import"):
        for what in MODES:
            if where == "import" and what == "none":
                continue
            expected, named = _expected(what, where)
            grid = itertools.product(("1", "2"), ("paper", "applicable"), ("500", "0"), range(seeds))
            for workers, binding, local, seed in grid:
                if what in ("stop", "c") and workers == "1":
                    continue  # one process stopping itself, or blocking its own timer: nothing can answer
                if where == "import" and (binding, local) != ("paper", "500"):
                    continue  # nothing runs after an import that fails
                if where in ("hook", "fitness", "import") and seed:
                    continue
                args = ["solve", "{dir}/bad.py", "{dir}/bad.pddl", "--workers", workers, "--islands", workers]
                args += ["--binding", binding, "--local-search", local, "--seed", str(seed)]
                args += ["--time-limit", "3", "--no-progress"]
                name = f"{where}/{what} w{workers} {binding} ls{local} s{seed}"
                env = {"BAD": what, "BAD_IN": where}
                expect = "either" if where == "hook" and binding == "paper" and expected == "error" else expected
                yield Case(where, name, args, env, {"bad.py": DOMAIN, "bad.pddl": PROBLEM}, expect, named)


def _typed_task(types: list[tuple[str, str]], counts: dict[str, int], param_types: list[str]) -> tuple[str, str]:
    decl = "\n".join(f"{t} - {parent}" for t, parent in types)
    params = " ".join(f"?x{i} - {t}" for i, t in enumerate(param_types))
    domain = f"""(define (domain types) (:requirements :strips :typing) (:types {decl})
      (:predicates (done) (ready ?x - {param_types[0]}))
      (:action go :parameters ({params}) :precondition (and) :effect (done)))"""
    objects = " ".join(" ".join(f"{t}_{j}" for j in range(n)) + f" - {t}" for t, n in counts.items())
    problem = f"(define (problem t) (:domain types) (:objects {objects}) (:init) (:goal (done)))"
    return domain, problem


PRIMES = [97, 89, 83, 79, 73, 71, 67, 61, 59, 53, 47, 43, 41, 37, 31]


def type_cases() -> Iterator[Case]:
    """Big and odd type systems: deep chains, wide trees, prime instance counts."""
    shapes: list[tuple[str, list[tuple[str, str]], dict[str, int], list[str]]] = []
    for n in (10, 100, 500, 990, 2000, 5000):
        chain = [(f"t{i}", f"t{i - 1}" if i else "object") for i in range(n)]
        shapes.append((f"chain of {n}", chain, {f"t{n - 1}": 2, "t0": 1}, [f"t{n - 1}"]))
    for n in (100, 1000):
        wide = [(f"t{i}", "object") for i in range(n)]
        shapes.append((f"{n} siblings", wide, {f"t{i}": 1 + i % 3 for i in range(n)}, [f"t{n - 1}", "t0"]))
    for k in (6, 7, 9, 12, 15):
        primes = [(f"p{i}", "object") for i in range(k)]
        shapes.append(
            (f"{k} prime counts", primes, {f"p{i}": PRIMES[i] for i in range(k)}, [f"p{i}" for i in range(k)])
        )
    deep_primes = [(f"d{i}", f"d{i - 1}" if i else "object") for i in range(600)] + [
        (f"p{i}", "d599") for i in range(7)
    ]
    shapes.append(
        ("600 deep, 7 prime counts", deep_primes, {f"p{i}": PRIMES[i] for i in range(7)}, [f"p{i}" for i in range(7)])
    )
    for (label, types, counts, params), workers in itertools.product(shapes, ("1", "2")):
        domain, problem = _typed_task(types, counts, params)
        args = ["solve", "{dir}/d.pddl", "{dir}/p.pddl", "--workers", workers, "--islands", workers]
        args += ["--generations", "10", "--time-limit", "20", "--no-progress"]
        yield Case("types", f"{label} w{workers}", args, {}, {"d.pddl": domain, "p.pddl": problem}, "plan", limit=20)


def _startup() -> float:
    """Seconds a command that fails at once takes here (Python's start-up and sinergy's imports)."""
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "sinergy", "solve", "briefcase", "no-such"], capture_output=True, check=False)
    return time.perf_counter() - start


def run_domain_case(case: Case, src: Path, hang: float) -> Outcome:
    """One case in a process of its own (its session: what it starts is killed with it)."""
    with tempfile.TemporaryDirectory(prefix="sinergy-fuzz-code-") as folder:
        for name, text in case.files.items():
            Path(folder, name).write_text(text)
        args = [a.replace("{dir}", folder) for a in case.args]
        env = {**os.environ, "PYTHONPATH": str(src), **case.env}
        out, err = Path(folder, "out.txt"), Path(folder, "err.txt")
        start = time.perf_counter()
        with out.open("w") as o, err.open("w") as e:
            proc = subprocess.Popen(
                [sys.executable, "-m", "sinergy", *args], stdout=o, stderr=e, env=env, start_new_session=True
            )
            code: int | None = None
            peak = 0.0
            while True:
                pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
                if pid:
                    code = os.waitstatus_to_exitcode(status)
                    peak = usage.ru_maxrss / 1024
                    proc.returncode = code
                    break
                if time.perf_counter() - start > hang:
                    break
                time.sleep(0.02)
            seconds = time.perf_counter() - start
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(proc.pid, signal.SIGKILL)  # a hang, and anything it left behind
            if code is None:
                proc.wait()
        outcome = Outcome(case, code, seconds, peak, err.read_text(), out.read_text())
    outcome.failure = _judge(outcome)
    return outcome


def _judge(o: Outcome) -> str | None:
    """Why an outcome is not the one expected (None: it is)."""
    case, err = o.case, o.stderr
    if o.code is None:
        return "hang"
    if o.code == 3 or "Traceback" in err or "internal error" in err:
        return "internal error"
    if case.expect == "either" and o.code == 2:  # the error, if the code ran at all
        return None if err.count("\n") == 1 and case.named in err else "wrong status: a bad error line"
    if case.expect == "error":
        if o.code != 2 or err.count("\n") != 1 or case.named not in err:
            return f"wrong status: expected exit 2 naming {case.named!r}"
        return None
    if case.expect == "late":
        return None if o.code == 1 and case.named in err else "wrong status: expected the set-up cut at the limit"
    if o.code not in (0, 1):
        return f"wrong status: expected a plan (exit 0 or 1), got {o.code}"
    if not o.stdout.strip().splitlines() or not o.stdout.strip().splitlines()[-1].startswith("; cost = "):
        return "lost plan"
    return None


def domain_campaign(src: Path, jobs: int, only: list[str] | None, hang: float) -> int:
    """Run the campaign; print counts, per-case wall time and peak memory, failures. Exit status
    1 when any case failed."""
    cases = [c for c in (*domain_cases(), *type_cases()) if only is None or c.kind in only]
    startup = _startup()
    print(
        f"domain-code campaign: {len(cases)} cases, {jobs} at a time; start-up {startup:.2f} s; load {os.getloadavg()}"
    )
    with ThreadPoolExecutor(jobs) as pool:
        outcomes = list(pool.map(lambda c: run_domain_case(c, src, hang), cases))
    counts: collections.Counter[tuple[str, str]] = collections.Counter()
    late = []
    for o in outcomes:
        # bounded cases: the command within its limit, a second and the start-up (0.5 s of slack)
        if o.failure is None and o.case.expect != "error" and o.seconds > o.case.limit + 1 + startup + 0.5:
            late.append(o)
        counts[(o.case.kind, "ok" if o.failure is None else o.failure.split(":")[0])] += 1
    print("\n| case | exit | seconds | peak MB | outcome |\n|---|---|---|---|---|")
    for o in outcomes:
        print(f"| {o.case.name} | {o.code} | {o.seconds:.2f} | {o.peak_mb:.0f} | {o.failure or 'ok'} |")
    print("\ncounts by class and outcome:")
    for (kind, what), n in sorted(counts.items()):
        print(f"  {kind:9} {what:16} {n}")
    failures = [o for o in outcomes if o.failure is not None]
    kinds = collections.Counter(o.failure.split(":")[0] for o in failures if o.failure)
    print(
        f"\ninternal errors: {kinds['internal error']}, hangs: {kinds['hang']}, lost plans: {kinds['lost plan']},"
        f" wrong statuses: {kinds['wrong status']}; past the limit + 1 s + start-up: {len(late)}"
    )
    peaks = sorted(o.peak_mb for o in outcomes)
    print(f"peak memory: max {peaks[-1]:.0f} MB, median {peaks[len(peaks) // 2]:.0f} MB")
    for o in [*failures, *late][:30]:
        why = o.failure or "past its limit"
        print(f"\n--- {o.case.name}: {why} (exit {o.code}, {o.seconds:.1f} s)\n{o.stderr[-1500:]}")
    return 1 if failures or late else 0


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--jobs", type=int, default=2, help="cases run at a time (default %(default)s)")
    ap.add_argument("--only", nargs="+", choices=["operator", "hook", "fitness", "import", "types"])
    ap.add_argument("--case-hang", type=float, default=60.0, help="a case running this long is a hang")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(ap)
    args = ap.parse_args()
    src = Path(__file__).resolve().parent.parent / "src"
    return domain_campaign(src, args.jobs, args.only, args.case_hang)


if __name__ == "__main__":
    sys.exit(main())
