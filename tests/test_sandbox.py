"""Domain code and inputs that must not crash, hang or exhaust the planner (issue 29): a
misbehaving operator, hook or domain file, a time limit that holds in every phase, a memory
budget, and type systems that are large or deep."""

from __future__ import annotations

import math
import os
import subprocess
from pathlib import Path

import pytest

from sinergy.compile import compile_task
from sinergy.gp.encoding import Encoding
from sinergy.gp.run import Run, program_packer
from sinergy.gp.settings import Settings
from sinergy.io.pddl import read_domain, read_problem
from sinergy.parallel.runners import OVERTIME, STUCK

from .conftest import SINERGY, run_process, shared_path


def _write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def prime_types_task(tmp_path: Path, counts: list[int], *, extra: bool = False) -> tuple[Path, Path]:
    """A PDDL domain one action of which takes one object of each of ``len(counts)`` types with
    ``counts`` objects (the terminals: their lcm); ``extra``: a second action over a type of 2."""
    types = [f"t{i}" for i in range(len(counts))]
    params = " ".join(f"?x{i} - {t}" for i, t in enumerate(types))
    mark = "(:action mark :parameters (?u - u) :precondition (done) :effect (q ?u))" if extra else ""
    domain = f"""(define (domain primes) (:requirements :strips :typing)
      (:types {" ".join(types)} u)
      (:predicates (done) (p ?a - t0) (q ?u - u))
      (:action go :parameters ({params}) :precondition (p ?x0) :effect (done))
      {mark})"""
    objects = " ".join(" ".join(f"o{i}_{j}" for j in range(n)) + f" - t{i}" for i, n in enumerate(counts))
    goal = "(and (done) (q u2))" if extra else "(done)"
    problem = f"""(define (problem primes1) (:domain primes) (:objects {objects} u1 u2 - u)
      (:init (p o0_5)) (:goal {goal}))"""
    return _write(tmp_path, "primes-domain.pddl", domain), _write(tmp_path, "primes.pddl", problem)


# -- big and odd type systems -------------------------------------------------------------------


def test_program_keys_hold_codes_past_two_to_the_32_and_64():
    for codes in (10, 1 << 16, (1 << 16) + 1, 1 << 32, (1 << 32) + 1, 1 << 64, (1 << 64) + 5, 10**40):
        pack = program_packer(codes)
        programs = [[0], [codes - 1], [codes - 1, 0], [0, codes - 1], [1, 2, 3], [codes - 2]]
        keys = [pack(p) for p in programs if min(p) >= 0]
        assert len(set(keys)) == len(keys), codes


def test_six_prime_sized_types_taken_by_one_action_plan(tmp_path):
    """89·83·79·73·71·67 terminals and a second action over 2 objects: the lcm is past 2^32 (the
    cache's keys were unsigned ints: OverflowError); twelve prime counts put it past 2^64."""
    for counts, extra in (
        ([97, 89, 83, 79, 73, 71, 67], True),
        ([97, 89, 83, 79, 73, 71, 67, 61, 59, 53, 47, 43, 41], False),
    ):
        domain_file, problem_file = prime_types_task(tmp_path, counts, extra=extra)
        domain = read_domain(domain_file)
        encoding = Encoding(compile_task(domain, read_problem(problem_file, domain)))
        # (p ?x0) is static with one fact: ?x0's type is refined to that object alone
        assert encoding.n_terminals == math.lcm(*counts[1:], *([2] if extra else [])) > 1 << 32
        run = Run(encoding, Settings(seed=1, population=20, generations=5, local_search=0, growth=0))
        result = run.run()
        assert result.evaluations > 0
        assert result.solved


def test_six_prime_sized_types_from_the_command_line_with_two_workers(tmp_path):
    domain_file, problem_file = prime_types_task(tmp_path, [97, 89, 83, 79, 73, 71], extra=True)
    proc = run_process(
        [
            *SINERGY,
            "solve",
            str(domain_file),
            str(problem_file),
            "--generations",
            "5",
            "--workers",
            "2",
            "--no-progress",
        ],
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert "(mark u2)" in proc.stdout


def _type_chain(tmp_path: Path, n: int) -> tuple[Path, Path]:
    types = "\n".join(f"t{i} - t{i - 1}" if i else "t0 - object" for i in range(n))
    domain = f"""(define (domain chain) (:requirements :strips :typing) (:types {types})
      (:predicates (p ?a - t0) (q ?a - t0))
      (:action go :parameters (?x - t{n - 1}) :precondition (p ?x) :effect (q ?x)))"""
    problem = f"(define (problem c) (:domain chain) (:objects a b - t{n - 1} c - t3) (:init (p a)) (:goal (q a)))"
    return _write(tmp_path, "chain-domain.pddl", domain), _write(tmp_path, "chain.pddl", problem)


def test_a_chain_of_thousands_of_types_compiles(tmp_path):
    """990 nested types passed Python's recursion limit (types were numbered recursively)."""
    domain_file, problem_file = _type_chain(tmp_path, 5000)
    domain = read_domain(domain_file)
    task = compile_task(domain, read_problem(problem_file, domain))
    assert task.names[task.type_range["t3"][0] :] == ["c", "b", "a"]  # a type's own objects first
    assert task.count("t4999") == 2 and task.count("t0") == 3 and task.count("t4") == 2


def test_objects_are_numbered_depth_first_each_type_contiguous():
    from sinergy.model.language import Domain
    from sinergy.model.problem import Problem

    d = Domain("tree")
    for name, parent in (("a", "object"), ("b", "object"), ("a1", "a"), ("a2", "a"), ("a11", "a1")):
        d.add_type(name, parent)
    d.add_operator("noop", ("a",), lambda w, x: False)
    objects = (("x", "a2"), ("y", "a11"), ("z", "a"), ("w", "b"), ("v", "a1"), ("r", "object"))
    from sinergy.model.formulas import And

    task = compile_task(d, Problem("p", "tree", objects, (), And(())), check=False)
    assert task.names == ["r", "z", "v", "y", "x", "w"]
    assert task.type_range == {
        "object": (0, 6), "a": (1, 5), "a1": (2, 4), "a11": (3, 4), "a2": (4, 5), "b": (5, 6),
    }  # fmt: skip


# -- domain code that misbehaves -----------------------------------------------------------------

BAD_DOMAIN = """
import os, sys
from sinergy import Domain, Object, World

domain = Domain("bad")

@domain.concept
class Ball(Object): ...

@domain.concept
class Room(Object): ...

WHAT = os.environ.get("BAD", "exit")
WHERE = os.environ.get("BAD_IN", "operator")


def misbehave():
    if WHAT == "exit":
        sys.exit(3)
    if WHAT == "interrupt":
        raise KeyboardInterrupt
    if WHAT == "recursion":
        misbehave()
    if WHAT == "memory":
        raise MemoryError
    raise ValueError("no")


def far(w, goals):
    if WHERE == "fitness" and any(w.is_fact(at, b, r) for b, r in goals if w.name(b) == "b2" and w.name(r) == "r3"):
        misbehave()
    return sum(not w.is_fact(at, b, r) for b, r in goals)


def hook(w):
    if WHERE == "hook":
        misbehave()
    return [(b, r) for b in w.objects(Ball) for r in w.objects(Room)]


at = domain.predicate("at", Ball, Room, fitness=far)


@domain.operator(candidates=hook)
def move(w: World, b: Ball, r: Room) -> bool:
    if w.is_fact(at, b, r):
        return False
    if WHERE == "operator" and w.name(b) == "b2" and w.name(r) == "r2":
        misbehave()
    for s in list(w.values(at, b)):
        w.delete_fact(at, b, s)
    w.add_fact(at, b, r)
    return True
"""

BAD_PROBLEM = """(define (problem p) (:domain bad) (:objects b1 b2 b3 - ball r1 r2 r3 - room)
 (:init (at b1 r1) (at b2 r1) (at b3 r1)) (:goal (and (at b1 r2) (at b3 r3) (at b2 r3))))"""


def _bad(tmp_path: Path) -> tuple[str, str]:
    return str(_write(tmp_path, "bad.py", BAD_DOMAIN)), str(_write(tmp_path, "bad.pddl", BAD_PROBLEM))


def _solve_bad(tmp_path: Path, what: str, where: str, *flags: str) -> subprocess.CompletedProcess[str]:
    domain, problem = _bad(tmp_path)
    env = {**os.environ, "BAD": what, "BAD_IN": where}
    args = [*SINERGY, "solve", domain, problem, "--generations", "30", "--no-progress", *flags]
    return run_process(args, env=env, timeout=120)


FATAL_CASES = {
    "exit": "called sys.exit(3): domain code must return",
    "interrupt": "raised KeyboardInterrupt: domain code must return",
    "recursion": "raised RecursionError",
    "memory": "ran out of memory (MemoryError)",
}


@pytest.mark.parametrize("workers", ["1", "2"])
@pytest.mark.parametrize("what", sorted(FATAL_CASES))
def test_an_operator_that_exits_interrupts_recurses_or_runs_out_of_memory_is_one_clear_error(tmp_path, what, workers):
    """Under the defaults (local search on: it called operators unguarded), with one worker as
    with two (there: an internal error, 'an island's worker failed'); sys.exit(3) was sinergy's
    exit status."""
    proc = _solve_bad(tmp_path, what, "operator", "--workers", workers)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert proc.stderr.startswith("sinergy: error: operator (move b2 r2) (")
    assert FATAL_CASES[what] in proc.stderr
    assert proc.stdout == ""


@pytest.mark.parametrize("flags", [(), ("--local-search", "0"), ("--workers", "2"), ("--binding", "applicable")])
def test_an_operator_that_raises_fails_its_call_in_every_phase(tmp_path, flags):
    """Any other exception is the call's failure (the program gets the worst fitness, local
    search skips the action), said once; the run goes on and plans around it."""
    proc = _solve_bad(tmp_path, "value", "operator", *flags)
    assert proc.returncode == 0, proc.stderr
    warnings = {line for line in proc.stderr.splitlines() if "warning" in line}  # once a process
    assert len(warnings) == 1, warnings
    (warning,) = warnings
    assert "operator (move b2 r2)" in warning and "ValueError: no" in warning
    assert "(move b2 r2)" not in proc.stdout


@pytest.mark.parametrize("where", ["hook", "fitness"])
@pytest.mark.parametrize("what", ["exit", "interrupt", "value"])
def test_hooks_and_fitness_functions_that_fail_are_one_clear_error(tmp_path, what, where):
    flags = ("--binding", "applicable", "--workers", "2") if where == "hook" else ("--workers", "2")
    proc = _solve_bad(tmp_path, what, where, *flags)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr, proc.stderr
    named = "the candidates hook of operator move" if where == "hook" else "fitness function far raised"
    assert named in proc.stderr


@pytest.mark.parametrize("what", ["exit", "interrupt", "value"])
def test_validation_guards_the_operators_too(tmp_path, what):
    domain, problem = _bad(tmp_path)
    plan = _write(tmp_path, "plan.txt", "(move b1 r2)\n(move b2 r2)\n")
    env = {**os.environ, "BAD": what, "BAD_IN": "operator"}
    proc = run_process([*SINERGY, "validate", domain, problem, str(plan)], env=env, timeout=60)
    if what == "value":
        assert (
            proc.returncode == 1 and "step 2 (move b2 r2): operator raised ValueError: no" in proc.stdout + proc.stderr
        )
    else:
        assert proc.returncode == 2, proc.stderr
        assert proc.stderr.startswith("sinergy: error: operator (move b2 r2)") and proc.stderr.count("\n") == 1


def test_the_re_trace_and_a_library_caller_get_the_same_error(tmp_path, monkeypatch):
    from sinergy.gp.simulator import OperatorError, Simulator
    from sinergy.io.domains import load_domain

    domain_file, problem_file = _bad(tmp_path)
    monkeypatch.setenv("BAD", "exit")
    domain = load_domain(domain_file)
    encoding = Encoding(compile_task(domain, read_problem(Path(problem_file), domain)))
    program = encoding.parse_program("(move t2 t2)")  # b2 into r2
    simulator = Simulator(encoding)
    for run in (simulator.evaluate, simulator.trace):
        with pytest.raises(OperatorError, match=r"operator \(move b2 r2\) .* called sys.exit\(3\)"):
            run(program)


@pytest.mark.parametrize(
    ("source", "expected"),
    [
        (
            "import sys\nfrom sinergy import Domain\ndomain = Domain('x')\nsys.exit(0)\n",
            ":4: domain file called sys.exit(0)",
        ),
        ("import sys\nsys.exit('bye')\n", ":2: domain file called sys.exit('bye')"),
        ("raise KeyboardInterrupt\n", ":1: domain file raised KeyboardInterrupt"),
    ],
    ids=["exit-0", "exit-text", "interrupt"],
)
def test_a_domain_file_that_exits_at_import_is_bad_input(tmp_path, source, expected):
    """sys.exit(0) at import was sinergy's exit status: 0, and no plan."""
    path = _write(tmp_path, "dom.py", source)
    proc = run_process([*SINERGY, "solve", str(path), "fig3", "--generations", "1"], timeout=60)
    assert proc.returncode == 2, proc.stderr
    assert expected in proc.stderr and proc.stderr.count("\n") == 1


def test_a_thread_a_domain_file_leaves_running_does_not_keep_the_process(tmp_path):
    source = (
        "import threading, time\nfrom sinergy.domains.briefcase import domain\n"
        "threading.Thread(target=time.sleep, args=(3600,)).start()\n"
    )
    path = _write(tmp_path, "dom.py", source)
    plan = tmp_path / "plan.txt"
    args = [*SINERGY, "solve", str(path), "fig3", "--generations", "5", "--no-progress", "--plan-file", str(plan)]
    proc = run_process(args, timeout=120)  # it waited for the thread: an hour
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "; cost = 2 (unit cost)"  # flushed before the end
    assert plan.read_text() == proc.stdout


# -- the time limit holds in every phase ---------------------------------------------------------

HANG_DOMAIN = """
import os, signal, time, multiprocessing
from sinergy import Domain, Object, World

domain = Domain("hang")
START = time.time()
MODE = os.environ["HANG"]
AFTER = float(os.environ.get("HANG_AFTER", "1"))

@domain.concept
class Ball(Object): ...

@domain.concept
class Room(Object): ...

at = domain.predicate("at", Ball, Room)


@domain.operator
def move(w: World, b: Ball, r: Room) -> bool:
    if time.time() > START + AFTER:  # hidden state: from then on, every call misbehaves
        worker = multiprocessing.parent_process() is not None
        if MODE == "loop":
            while True:
                pass
        if MODE == "stop" and worker:
            os.kill(os.getpid(), signal.SIGSTOP)
        if MODE == "c" and worker:  # as C code that never returns to Python: no handler runs
            signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGALRM})
            time.sleep(3600)
    if w.is_fact(at, b, r):
        return False
    for s in list(w.values(at, b)):
        w.delete_fact(at, b, s)
    w.add_fact(at, b, r)
    return True
"""

LIMIT = 3.0
SLACK = 0.5  # the bound is a second past the limit; this much more for a loaded machine's scheduling


def _hang(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, mode: str, run_cli, *flags: str
) -> tuple[int, str, str, float]:
    import time

    monkeypatch.setenv("HANG", mode)
    domain = _write(tmp_path, "hang.py", HANG_DOMAIN)
    start = time.perf_counter()  # as the command's own clock: after Python's start-up and imports
    code, out, err = run_cli("solve", str(domain), str(_write(tmp_path, "p.pddl", BAD_PROBLEM.replace("bad", "hang"))),
                             "--time-limit", str(LIMIT), "--no-progress", *flags)  # fmt: skip
    return code, out, err, time.perf_counter() - start


@pytest.mark.parametrize("workers", ["1", "2"])
def test_an_operator_that_hangs_in_the_re_trace_ends_the_command_within_a_second_of_its_limit(
    tmp_path, monkeypatch, run_cli, workers
):
    """The best program's re-trace and the plan's re-check had no time guard: an operator with
    hidden state looped there forever (deaf to SIGINT and SIGTERM too). With workers, the
    coordinator re-checks a solving plan as soon as one comes in: if that was before the operator
    began to loop, the plan is a solution (checked here with the operator behaving), else the
    re-check is cut short as with one worker; either way within a second of the limit."""
    code, out, err, seconds = _hang(tmp_path, monkeypatch, "loop", run_cli, "--workers", workers)
    assert seconds < LIMIT + 1 + SLACK, seconds
    assert out.strip().splitlines()[-1].startswith("; cost = ")
    if code == 1 or workers == "1":
        assert code == 1 and "its re-check was cut short" in err, err
        return
    assert code == 0, err
    monkeypatch.setenv("HANG", "off")  # the same domain, its operator never misbehaving
    problem = tmp_path / "p.pddl"
    checked, said, _ = run_cli("validate", str(tmp_path / "hang.py"), str(problem), str(_write(tmp_path, "plan", out)))
    assert checked == 0 and said.startswith("valid"), said


@pytest.mark.parametrize("mode", ["stop", "c"])
def test_a_stuck_worker_is_killed_and_does_not_keep_the_run_past_its_limit(tmp_path, monkeypatch, run_cli, mode):
    """A worker SIGSTOPped, or in C code whose timer cannot fire, was waited on forever."""
    import multiprocessing

    code, out, err, seconds = _hang(tmp_path, monkeypatch, mode, run_cli, "--workers", "2", "--islands", "2")
    assert code in (0, 1), err
    late = round(OVERTIME + STUCK, 2)
    assert f"did not answer {late} s past the time limit: killed" in err and "stopped: worker-died" in err
    assert out.strip().splitlines()[-1].startswith("; cost = ")
    assert seconds < LIMIT + 1 + SLACK, seconds
    assert not multiprocessing.active_children()


def _slow_simulators(monkeypatch: pytest.MonkeyPatch, seconds: float) -> None:
    """Every run's simulator takes ``seconds`` to build (as goals of 2^18 bindings, or a large
    relaxed task, did)."""
    import time

    import sinergy.gp.run

    class Slow(sinergy.gp.run.Simulator):
        def __init__(self, *args, **kwargs):
            time.sleep(seconds)
            super().__init__(*args, **kwargs)

    monkeypatch.setattr(sinergy.gp.run, "Simulator", Slow)


@pytest.mark.parametrize("workers", ["1", "2"])
def test_building_the_runs_simulators_counts_in_the_time_limit(run_cli, monkeypatch, workers):
    import time

    _slow_simulators(monkeypatch, 30)
    start = time.perf_counter()
    code, out, err = run_cli(
        "solve", "briefcase", "fig3", "--time-limit", "1", "--workers", workers, "--islands", workers
    )
    assert code == 1 and out == "", err
    assert "the time limit (1 s) passed before the run began" in err
    assert time.perf_counter() - start < 1 + 1 + SLACK


def test_a_run_whose_set_up_is_slow_gets_what_is_left_of_its_limit(run_cli, monkeypatch):
    """The relaxed task was built before the run's clock started: 30 s took 32.1 s."""
    import time

    _slow_simulators(monkeypatch, 1.5)
    start = time.perf_counter()
    code, out, err = run_cli("solve", "briefcase", "BP-6", "--time-limit", "2.5", "--no-progress", "--workers", "1")
    assert code in (0, 1) and "stopped: time-limit" in err, err
    assert time.perf_counter() - start < 2.5 + 1 + SLACK  # it stopped after 4 s and more


# -- memory ---------------------------------------------------------------------------------------


def _big_briefcase(tmp_path: Path, objects: int, locations: int) -> Path:
    """A briefcase-adl problem of ``objects`` objects over ``locations`` locations (30,000 over 10:
    1.1 MB, states of 330 kB and 3,000 children a node)."""
    import random

    rng = random.Random(1)
    init = " ".join(f"(at o{i} l{rng.randrange(locations)})" for i in range(objects))
    goal = " ".join(f"(at o{i} l{rng.randrange(locations)})" for i in range(objects))
    text = f"""(define (problem bp-big) (:domain briefcase-adl)
      (:objects {" ".join(f"l{i}" for i in range(locations))} - location b1 - briefcase
                {" ".join(f"o{i}" for i in range(objects))} - obj)
      (:init (at b1 l0) {init}) (:goal (and {goal})))"""
    return _write(tmp_path, "bp-big.pddl", text)


def _with_data_limit(megabytes: int, *args: str) -> list[str]:
    """The command line ``sinergy ARGS`` in a process whose data size the kernel bounds (as a
    machine with that much memory would, cheaply)."""
    import sys

    boot = (
        "import os, resource, sys;"
        f"resource.setrlimit(resource.RLIMIT_DATA, ({megabytes << 20}, resource.RLIM_INFINITY));"
        "os.execv(sys.executable, [sys.executable, '-m', 'sinergy', *sys.argv[1:]])"
    )
    return [sys.executable, "-c", boot, *args]


def test_a_large_problem_under_the_default_flags_stays_within_a_small_memory(tmp_path):
    """Local search kept a copy of every child state of a node: 100,000 objects took all of
    23 GB; 30,000 here need 1.1 GB that way, and 210 MB now."""
    problem = _big_briefcase(tmp_path, 30_000, 10)
    domain = str(shared_path("paper/domains/bp-adl.pddl"))
    # the goals' own fitness: the ground h_FF of 30,000 objects passes its cap, and the lifted one
    # costs seconds a state here (the local search's child states are what this test measures)
    args = ["solve", domain, str(problem), "--generations", "2", "--workers", "1", "--no-progress"]
    args += ["--fitness", "goals"]
    proc = run_process(_with_data_limit(400, *args), timeout=600)
    assert proc.returncode in (0, 1), proc.stderr  # was 3: MemoryError, in the first generation's climb
    assert "Traceback" not in proc.stderr and "stopped: generations" in proc.stderr
    assert proc.stdout.strip().splitlines()[-1].startswith("; cost = ")


def test_memory_limit_too_small_for_the_problem_is_one_clear_error(tmp_path):
    problem = _big_briefcase(tmp_path, 30_000, 10)
    domain = str(shared_path("paper/domains/bp-adl.pddl"))
    args = [*SINERGY, "solve", domain, str(problem), "--memory-limit", "100M", "--workers", "1", "--no-progress"]
    proc = run_process(args, timeout=300)
    assert proc.returncode == 2, proc.stderr
    assert (
        proc.stderr
        == "sinergy: error: out of memory: this problem needs more than the memory limit of 100 MB (--memory-limit)\n"
    )


@pytest.mark.parametrize("value", ["lots", "-5", "12", "3X"])
def test_bad_memory_limits_are_bad_input(run_cli, value):
    code, _, err = run_cli("solve", "briefcase", "fig3", "--memory-limit", value)
    assert code == 2 and err.startswith("sinergy: error: --memory-limit: ") and err.count("\n") == 1


def test_memory_limit_sizes():
    from sinergy.app.memory import MINIMUM, default_limit, parse_size

    assert parse_size("512") == parse_size("512M") == parse_size("512mb") == 512 << 20
    assert parse_size("2G") == 2 << 30 and parse_size("1.5g") == 3 << 29 and parse_size("100000k") == 100000 << 10
    assert parse_size("0") is None and parse_size("none") is None
    limit = default_limit(2)
    assert limit is None or limit >= MINIMUM


def test_the_limit_is_set_for_the_command_and_put_back(run_cli):
    import resource

    before = resource.getrlimit(resource.RLIMIT_DATA)
    seen = []
    import sinergy.app.cli as cli

    original = cli._solve

    def spy(args):
        seen.append(resource.getrlimit(resource.RLIMIT_DATA)[0])
        return original(args)

    cli._solve = spy
    try:
        code, _, _ = run_cli("solve", "briefcase", "fig3", "--memory-limit", "3G", "--generations", "2")
    finally:
        cli._solve = original
    assert code == 0 and seen == [min(3 << 30, before[0]) if before[0] != resource.RLIM_INFINITY else 3 << 30]
    assert resource.getrlimit(resource.RLIMIT_DATA) == before


@pytest.mark.parametrize("islands", [1, 2])
def test_running_out_of_memory_in_a_run_ends_it_with_the_best_plan_so_far(monkeypatch, islands):
    """As at a time limit: ``stopped: memory-limit``, the best plan so far (the domain's own code
    running out is its error instead: above)."""
    import sinergy
    from sinergy.gp.run import Run

    original = Run._climb
    calls = [0]

    def climb(self, *args, **kwargs):
        calls[0] += 1
        if self.generation >= 3:
            raise MemoryError
        return original(self, *args, **kwargs)

    monkeypatch.setattr(Run, "_climb", climb)
    result = sinergy.solve("briefcase", "BP-4", seed=1, generations=50, islands=islands, workers=1)
    assert result.stats.stopped == "memory-limit"
    assert result.stats.generations == 3 and result.plan is not None


def test_local_search_without_its_children_states_searches_the_same(monkeypatch):
    """Children past CHILD_BYTES carry no state and are rebuilt when taken: the same climb."""
    import sinergy.gp.local
    from sinergy.gp.local import LocalSearch
    from sinergy.gp.simulator import Simulator
    from sinergy.solving.load import load

    encoding = load("briefcase", "BP-6").encoding

    def climb() -> tuple:
        local = LocalSearch(encoding, Simulator(encoding))
        local.world.reset()
        facts = bytes(local.world.facts)
        start = local.goal.evaluate(local.world)[0]
        found = local.climb(facts, 0.0, start, 2000)
        return found.steps, found.fitness, found.evaluations, [s[1] is None for s in local.successors(facts, 0.0)]

    kept = climb()
    monkeypatch.setattr(sinergy.gp.local, "CHILD_BYTES", 1)  # no child keeps its state
    rebuilt = climb()
    assert kept[:3] == rebuilt[:3] and kept[2] > 0
    assert not any(kept[3]) and all(rebuilt[3])


def _big_goal(tmp_path: Path) -> tuple[Path, Path]:
    """A goal of 2^18 bindings (two variables over 512 objects): 25.7 s compiling at a 10 s limit."""
    domain = """(define (domain big-goal) (:requirements :strips :typing :universal-preconditions)
      (:types t) (:predicates (p ?a - t) (q ?a ?b - t))
      (:action go :parameters (?x ?y - t) :precondition (p ?x) :effect (q ?x ?y)))"""
    objects = " ".join(f"o{i}" for i in range(512))
    problem = f"""(define (problem bg) (:domain big-goal) (:objects {objects} - t) (:init (p o0))
      (:goal (forall (?a ?b - t) (q ?a ?b))))"""
    return _write(tmp_path, "d.pddl", domain), _write(tmp_path, "p.pddl", problem)


def _nested_foralls(tmp_path: Path) -> tuple[Path, Path]:
    """An effect of 13 nested foralls (8,192 bindings a step): 16 s at a 10 s limit."""
    effect = "(q ?x)"
    for i in range(13):
        effect = f"(forall (?w{i} - t) {effect})"
    domain = f"""(define (domain nested) (:requirements :strips :typing :conditional-effects)
      (:types t) (:predicates (p ?a - t) (q ?a - t))
      (:action go :parameters (?x - t) :precondition (p ?x) :effect {effect}))"""
    problem = "(define (problem ne) (:domain nested) (:objects a b - t) (:init (p a) (p b)) (:goal (and (q a) (q b))))"
    return _write(tmp_path, "d.pddl", domain), _write(tmp_path, "p.pddl", problem)


@pytest.mark.parametrize("task", [_big_goal, _nested_foralls], ids=["2^18-goal", "13-nested-foralls"])
@pytest.mark.parametrize("workers", ["1", "2"])
def test_large_goals_and_effects_end_within_a_second_of_the_limit(tmp_path, run_cli, task, workers):
    import time

    domain, problem = task(tmp_path)
    start = time.perf_counter()
    code, out, err = run_cli(
        "solve", str(domain), str(problem), "--time-limit", "3", "--workers", workers, "--no-progress"
    )
    seconds = time.perf_counter() - start
    assert code in (0, 1) and "Traceback" not in err, err
    assert seconds < 3 + 1 + SLACK, seconds


LATE_DOMAIN = BAD_DOMAIN.replace(
    """    if WHERE == "operator" and w.name(b) == "b2" and w.name(r) == "r2":""",
    """    CALLS[0] += 1
    if WHERE == "operator" and CALLS[0] > int(os.environ.get("BAD_AFTER", "0")) and w.name(b) == "b2":""",
).replace('WHAT = os.environ.get("BAD", "exit")', 'WHAT = os.environ.get("BAD", "exit")\nCALLS = [0]')


@pytest.mark.parametrize("after", ["300", "3000"])
@pytest.mark.parametrize(
    "flags", [("--workers", "2", "--binding", "applicable"), ("--workers", "1"), ("--workers", "2")]
)
def test_an_operator_with_hidden_state_that_exits_later_is_one_clear_error_in_every_phase(tmp_path, flags, after):
    """Its call applied once and exited when replayed (local search rebuilding a state: an
    internal error, 'an island's worker failed: SystemExit: 3')."""
    domain = _write(tmp_path, "late.py", LATE_DOMAIN)
    problem = _write(tmp_path, "late.pddl", BAD_PROBLEM)
    env = {**os.environ, "BAD": "exit", "BAD_IN": "operator", "BAD_AFTER": after}
    args = [*SINERGY, "solve", str(domain), str(problem), "--time-limit", "5", "--no-progress", *flags]
    proc = run_process(args, env=env, timeout=120)
    assert proc.returncode in (0, 1, 2), proc.stderr
    if proc.returncode == 2:
        assert proc.stderr.count("\n") == 1 and "operator (move b2 " in proc.stderr and "sys.exit(3)" in proc.stderr
    assert "internal error" not in proc.stderr


def test_a_thread_an_operator_leaves_running_in_a_worker_does_not_hold_its_end(tmp_path, run_cli, monkeypatch):
    import time

    source = HANG_DOMAIN.replace(
        """        if MODE == "loop":""",
        """        if MODE == "thread" and worker and not STARTED:
            import threading
            STARTED.append(threading.Thread(target=time.sleep, args=(3600,)))
            STARTED[0].start()
        if MODE == "loop":""",
    ).replace("START = time.time()", "START = time.time()\nSTARTED = []")
    monkeypatch.setenv("HANG", "thread")
    domain = _write(tmp_path, "thread.py", source)
    problem = _write(tmp_path, "p.pddl", BAD_PROBLEM.replace("bad", "hang"))
    start = time.perf_counter()
    code, out, err = run_cli(
        "solve", str(domain), str(problem), "--time-limit", str(LIMIT), "--workers", "2", "--no-progress"
    )
    assert code in (0, 1), err
    assert time.perf_counter() - start < LIMIT + 1 + SLACK  # each worker was waited on 5 s, then killed


def test_a_domain_compiled_under_another_file_name_still_builds():
    """An operator's ``file:line`` comes from its code object: reading the source of code compiled
    under a name that is not its file (a notebook, ``exec``) gave a wrong line or raised
    ``tokenize.TokenError``."""
    from sinergy import Domain

    source = "domain = Domain('x')\n@domain.operator\ndef noop(w) -> bool:\n    return True\n"
    namespace: dict[str, object] = {"Domain": Domain}
    exec(compile(source, __file__, "exec"), namespace)  # under this file's name, whose lines differ
    domain = namespace["domain"]
    assert isinstance(domain, Domain) and domain.operators["noop"].source == f"{__file__}:2"
